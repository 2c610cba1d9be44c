// strata — the BSP tree of the `bsp` transparency method: object-space depth ordering.
//
// Built once on the host from a static scene's triangles and reused for every view. Each node's
// plane is the plane of one of its triangles; triangles coplanar with it (either facing) are kept
// at the node, the others go to the front or back subtree, and those straddling the plane are
// split into pieces. Traversing far subtree, node, near subtree for the eye lists every piece
// back to front: a piece listed later is never behind (along any ray from the eye) a piece listed
// earlier, so rasterizing in that order with "over" blending composites correctly.
//
// Geometry is handled in double. A vertex is on a plane when its distance is within `epsilon()`:
//   epsilon = 1e-6 * max(bounding-box diagonal, largest |coordinate|)
// The input is float, whose rounding is ~6e-8 of a coordinate's magnitude, so 1e-6 of the larger
// of the scene's size and its distance from the origin is 8-16 float ulps: vertices meant to be
// coplanar (faces of a box, quads split into triangles) stay coplanar, and no split leaves a
// sliver thinner than that; it is still ~1/1000 of a pixel for a scene spanning 1000 pixels.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "strata/scene.hpp"

namespace strata::detail {

struct BspStats {
  double build_ms = 0;            // host time of BspTree::build
  uint32_t nodes = 0;             // one per splitting plane
  uint32_t splits = 0;            // triangles split by a plane (each into 2 or 3 pieces)
  uint32_t depth = 0;             // nodes on the longest root-to-leaf path (0 for an empty tree)
  uint32_t input_triangles = 0;   // the scene's triangles
  uint32_t output_triangles = 0;  // pieces in the tree (input + pieces added by splits)
};

// A plane n·x = d with |n| = 1; distance(p) > 0 on the front side (where n points).
struct BspPlane {
  glm::dvec3 normal{0, 0, 1};
  double offset = 0;
  double distance(const glm::dvec3& p) const {
    return normal.x * p.x + normal.y * p.y + normal.z * p.z - offset;
  }
};

// A triangle being partitioned: vertices counter-clockwise from the front, per-vertex normals.
struct BspTriangle {
  std::array<glm::dvec3, 3> position;
  std::array<glm::dvec3, 3> normal;
  uint32_t material = 0;
  uint32_t source = 0;  // index of the scene triangle this is (a piece of)
};

enum class BspSide { Coplanar, Front, Back, Straddling };

// Classifies `t` against `plane` (vertices within `epsilon` count as on it). A straddling triangle
// is split along the plane into 2 or 3 pieces appended to `front` and `back`; positions and
// normals are interpolated along the cut edges (normals renormalised), winding, material and
// source are kept. Otherwise `t` is appended to `front`, `back` or neither (Coplanar) unchanged.
BspSide split_triangle(const BspTriangle& t, const BspPlane& plane, double epsilon,
                       std::vector<BspTriangle>& front, std::vector<BspTriangle>& back);

struct BspNode {
  static constexpr uint32_t kNone = 0xffffffffu;
  BspPlane plane;                // the plane of one of this node's triangles
  uint32_t splitter = kNone;     // the scene triangle whose plane it is (kNone: none had area)
  uint32_t front = kNone;        // child node on the plane's front side, or kNone
  uint32_t back = kNone;         // child node on the back side, or kNone
  uint32_t first_triangle = 0;   // this node's (coplanar) pieces: [first, first + count)
  uint32_t triangle_count = 0;
};

// One step of telling a scene triangle's fragments apart by the pieces it was split into: at
// `node`, the part of the triangle in that node's subtree has pieces on both sides of the node's
// plane (or at the node itself and on one side). A fragment goes to `front` or `back`, each a
// piece index or kDecision | the index of the next decision; where the part has no piece on one
// side, that side's target is its piece at the node itself (coplanar with the plane, a piece
// listed between the two sides in every back-to-front order).
//
// The renderer decides by comparing the fragment's depth key with that of a triangle kept at the
// node (coplanar with its plane) at the same pixel: candidates()[first_candidate, + count) are
// those to look for, the node's splitter first, then the others kept at the node whose pieces
// there come within candidate_reach() of where the plane cuts this triangle (the line along
// which the comparison is close; elsewhere any of them gives the same answer). A quad's two
// triangles are the common case: the fragment must be compared with the one that covers its
// pixel. `distance` holds the node plane's signed distances of the scene triangle's vertices
// 0, 1, 2, so a point of barycentrics (u, v) is on the front side iff distance[0] +
// u (distance[1] - distance[0]) + v (distance[2] - distance[0]) > 0: the geometric decision,
// for when no candidate has a setup record in the view.
struct BspDecision {
  static constexpr uint32_t kDecision = 0x80000000u;
  uint32_t node = 0;
  uint32_t front = 0, back = 0;
  uint32_t first_candidate = 0, candidate_count = 0;
  std::array<double, 3> distance{};
};

class BspTree {
 public:
  // Builds the tree from all of `scene`'s triangles. Deterministic: the same scene gives the same
  // tree, bit for bit. Iterative (no recursion): any depth is fine.
  static BspTree build(const Scene& scene);

  // A copy of `original` whose triangles are the tree's pieces (in piece order, as float), in one
  // object "bsp"; camera, image, background, lights and materials are kept.
  Scene split_scene(const Scene& original) const;

  // Writes into `order` the indices of all pieces, back to front for `eye`: for each node, the
  // subtree on the far side of its plane, the node's own pieces, then the near side. An eye on a
  // plane takes that plane's back side as its near side. Iterative with an explicit stack.
  void back_to_front(const glm::vec3& eye, std::vector<uint32_t>& order) const;

  // Whether `eye` is on the front side of node `node`'s plane: the decision back_to_front takes
  // (the front child is the near one iff true). An eye on the plane is on its back side.
  bool eye_in_front(uint32_t node, const glm::vec3& eye) const;

  // Per scene triangle, where its fragments start: its only piece's index when the tree kept it
  // whole (or all its pieces at one node), else kDecision | its first decision's index. Walking
  // the decisions ends at a piece of that triangle; the pieces reached are each triangle's first
  // piece at its node (the others of that node have the same place in every order).
  const std::vector<uint32_t>& source_root() const { return source_root_; }
  const std::vector<BspDecision>& decisions() const { return decisions_; }
  const std::vector<uint32_t>& candidates() const { return candidates_; }
  // How near (in scene units: 1000 epsilon, 1/1000 of the scene's size) a coplanar triangle's
  // piece must come to a decision's cut to be one of its candidates. The comparison with the
  // wrong coplanar triangle can only differ within a fraction of a pixel of the cut (snapping
  // moves vertices by up to 1/512 pixel), and 1/1000 of the scene is more than that in any view
  // where the scene is over a few pixels wide; a larger reach only lists more candidates.
  double candidate_reach() const { return 1000.0 * epsilon_; }
  // The piece holding the point of barycentrics (u, v) of scene triangle `source`, by the
  // decisions' plane distances (the geometric walk; the renderer compares depths instead).
  uint32_t piece_at(uint32_t source, double u, double v) const;

  // Per piece: the scene triangle it comes from.
  const std::vector<uint32_t>& source_triangle() const { return source_; }
  // Per piece: material index, and vertices / normals in double (3 per piece).
  const std::vector<uint32_t>& triangle_material() const { return material_; }
  const std::vector<glm::dvec3>& positions() const { return positions_; }
  const std::vector<glm::dvec3>& normals() const { return normals_; }
  uint32_t triangle_count() const { return static_cast<uint32_t>(source_.size()); }

  // Nodes; the root is node 0 (none when the scene has no triangles). Node pieces are contiguous
  // and nodes own disjoint ranges covering all pieces.
  const std::vector<BspNode>& nodes() const { return nodes_; }
  double epsilon() const { return epsilon_; }
  const BspStats& stats() const { return stats_; }

 private:
  void build_decisions(const Scene& scene);
  void add_candidates(BspDecision& d, uint32_t source, const std::array<glm::dvec3, 3>& v, bool kept);

  std::vector<BspNode> nodes_;
  std::vector<glm::dvec3> positions_, normals_;
  std::vector<uint32_t> material_, source_;
  std::vector<uint32_t> source_root_;
  std::vector<BspDecision> decisions_;
  std::vector<uint32_t> candidates_;
  double epsilon_ = 0;
  BspStats stats_;
};

}  // namespace strata::detail
