// The BSP tree of the `bsp` method: planes, splits, coplanar triangles, back-to-front order
// (checked by casting rays), determinism, statistics, build time.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <glm/geometric.hpp>

#include "bsp_tree.hpp"
#include "strata/scene.hpp"

using namespace strata;
using strata::detail::BspNode;
using strata::detail::BspPlane;
using strata::detail::BspSide;
using strata::detail::BspTree;
using strata::detail::BspTriangle;

namespace {

using Tri = std::array<glm::dvec3, 3>;

Vec3 to_f(const glm::dvec3& v) {
  return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
}
glm::dvec3 to_d(const Vec3& v) { return {v.x, v.y, v.z}; }

// A scene of the given triangles with face normals, material t % 3.
Scene make_scene(const std::vector<Tri>& tris) {
  Scene s;
  s.camera.eye = {1, 2, 3};
  s.width = 64;
  s.height = 48;
  s.lights.push_back(Light{});
  for (int m = 0; m < 3; ++m) {
    Material mat;
    mat.name = m == 0 ? "m0" : (m == 1 ? "m1" : "m2");
    mat.alpha = 0.5f;
    s.materials.push_back(mat);
  }
  for (size_t t = 0; t < tris.size(); ++t) {
    glm::dvec3 n = glm::cross(tris[t][1] - tris[t][0], tris[t][2] - tris[t][0]);
    double len = glm::length(n);
    n = len > 0 ? n / len : glm::dvec3(0, 0, 1);
    for (const glm::dvec3& p : tris[t]) {
      s.positions.push_back(to_f(p));
      s.normals.push_back(to_f(n));
    }
    s.triangle_material.push_back(static_cast<uint32_t>(t % 3));
  }
  s.objects.push_back(Object{"all", 0, s.triangle_count()});
  return s;
}

// `count` random triangles with vertices within `size` of a centre in [-1, 1]^3: at size 0.5
// they intersect a lot. `coplanar` more lie in the plane z = 0.25 (half of them facing down).
std::vector<Tri> random_triangles(uint32_t seed, int count, double size, int coplanar = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Tri> tris;
  for (int i = 0; i < count; ++i) {
    glm::dvec3 c(unit(rng), unit(rng), unit(rng));
    Tri t;
    for (glm::dvec3& p : t) p = c + size * glm::dvec3(unit(rng), unit(rng), unit(rng));
    tris.push_back(t);
  }
  for (int i = 0; i < coplanar; ++i) {
    glm::dvec3 c(unit(rng), unit(rng), 0.25);
    Tri t;
    for (glm::dvec3& p : t) p = c + size * glm::dvec3(unit(rng), unit(rng), 0.0);
    bool up = glm::cross(t[1] - t[0], t[2] - t[0]).z > 0;
    if (up != (i % 2 == 0)) std::swap(t[1], t[2]);
    tris.push_back(t);
  }
  return tris;
}

Tri piece(const BspTree& tree, uint32_t i) {
  return {tree.positions()[3 * i], tree.positions()[3 * i + 1], tree.positions()[3 * i + 2]};
}
Tri scene_triangle(const Scene& s, uint32_t i) {
  return {to_d(s.positions[3 * i]), to_d(s.positions[3 * i + 1]), to_d(s.positions[3 * i + 2])};
}
double area(const Tri& t) { return 0.5 * glm::length(glm::cross(t[1] - t[0], t[2] - t[0])); }
BspPlane plane_of(const Tri& t) {
  BspPlane p;
  p.normal = glm::normalize(glm::cross(t[1] - t[0], t[2] - t[0]));
  p.offset = glm::dot(p.normal, t[0]);
  return p;
}
double max_distance(const BspPlane& plane, const Tri& t) {
  return std::max({std::abs(plane.distance(t[0])), std::abs(plane.distance(t[1])),
                   std::abs(plane.distance(t[2]))});
}

// The pieces of the subtree under `node` (kNone: none).
std::vector<uint32_t> subtree_pieces(const BspTree& tree, uint32_t node) {
  std::vector<uint32_t> out, stack;
  if (node != BspNode::kNone) stack.push_back(node);
  while (!stack.empty()) {
    const BspNode& n = tree.nodes()[stack.back()];
    stack.pop_back();
    for (uint32_t i = 0; i < n.triangle_count; ++i) out.push_back(n.first_triangle + i);
    if (n.front != BspNode::kNone) stack.push_back(n.front);
    if (n.back != BspNode::kNone) stack.push_back(n.back);
  }
  return out;
}

// Möller–Trumbore, double, both facings: the ray parameter of the hit or -1.
double intersect(const glm::dvec3& o, const glm::dvec3& d, const Tri& t) {
  glm::dvec3 e1 = t[1] - t[0], e2 = t[2] - t[0];
  glm::dvec3 p = glm::cross(d, e2);
  double det = glm::dot(e1, p);
  if (det == 0) return -1;
  double inv = 1.0 / det;
  glm::dvec3 s = o - t[0];
  double u = glm::dot(s, p) * inv;
  if (u < 0 || u > 1) return -1;
  glm::dvec3 q = glm::cross(s, e1);
  double v = glm::dot(d, q) * inv;
  if (v < 0 || u + v > 1) return -1;
  double dist = glm::dot(e2, q) * inv;
  return dist > 1e-9 ? dist : -1;
}

}  // namespace

TEST(BspTree, EmptyScene) {
  Scene s = make_scene({});
  BspTree tree = BspTree::build(s);
  EXPECT_TRUE(tree.nodes().empty());
  EXPECT_EQ(tree.triangle_count(), 0u);
  EXPECT_EQ(tree.stats().nodes, 0u);
  EXPECT_EQ(tree.stats().depth, 0u);
  EXPECT_EQ(tree.stats().splits, 0u);
  std::vector<uint32_t> order{7, 8};
  tree.back_to_front(glm::vec3(0, 0, 5), order);
  EXPECT_TRUE(order.empty());
  Scene split = tree.split_scene(s);
  EXPECT_EQ(split.triangle_count(), 0u);
}

TEST(BspTree, SingleTriangle) {
  Scene s = make_scene({Tri{glm::dvec3(0, 0, 0), glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0)}});
  BspTree tree = BspTree::build(s);
  ASSERT_EQ(tree.nodes().size(), 1u);
  EXPECT_EQ(tree.stats().depth, 1u);
  EXPECT_EQ(tree.stats().input_triangles, 1u);
  EXPECT_EQ(tree.stats().output_triangles, 1u);
  EXPECT_EQ(tree.nodes()[0].plane.normal, glm::dvec3(0, 0, 1));
  EXPECT_EQ(tree.nodes()[0].plane.offset, 0.0);
  for (glm::vec3 eye : {glm::vec3(0, 0, 5), glm::vec3(0, 0, -5), glm::vec3(0.2f, 0.2f, 0)}) {
    std::vector<uint32_t> order;
    tree.back_to_front(eye, order);
    EXPECT_EQ(order, std::vector<uint32_t>{0});
  }
  EXPECT_EQ(tree.source_triangle(), std::vector<uint32_t>{0});
}

TEST(BspSplit, PiecesCoverTheTriangleOnItsPlane) {
  // A tilted triangle, split by planes that leave 1 vertex on one side (3 pieces) or pass
  // through a vertex (2 pieces).
  BspTriangle t;
  t.position = {glm::dvec3(0.1, -0.2, 0.3), glm::dvec3(1.3, 0.4, -0.2), glm::dvec3(0.2, 1.1, 0.7)};
  t.normal = {glm::normalize(glm::dvec3(0, 0, 1)), glm::normalize(glm::dvec3(1, 0, 1)),
              glm::normalize(glm::dvec3(0, 1, 1))};
  t.material = 5;
  t.source = 42;
  Tri tri = t.position;
  BspPlane tri_plane = plane_of(tri);
  struct Case {
    BspPlane plane;
    size_t pieces;
  };
  BspPlane through_vertex;  // through vertex 0 and the middle of edge 1-2
  through_vertex.normal =
      glm::normalize(glm::cross(0.5 * (tri[1] + tri[2]) - tri[0], tri_plane.normal));
  through_vertex.offset = glm::dot(through_vertex.normal, tri[0]);
  BspPlane oblique;
  oblique.normal = glm::normalize(glm::dvec3(1, 1, 0.5));
  oblique.offset = glm::dot(oblique.normal, glm::dvec3(0.5, 0.4, 0.3));
  BspPlane y_cut;
  y_cut.normal = glm::dvec3(0, 1, 0);
  y_cut.offset = 0.5;
  for (const Case& c : {Case{through_vertex, 2}, Case{oblique, 3}, Case{y_cut, 3}}) {
    std::vector<BspTriangle> front, back;
    ASSERT_EQ(detail::split_triangle(t, c.plane, 1e-9, front, back), BspSide::Straddling);
    EXPECT_EQ(front.size() + back.size(), c.pieces);
    EXPECT_FALSE(front.empty());
    EXPECT_FALSE(back.empty());
    double total = 0;
    for (const auto* side : {&front, &back}) {
      for (const BspTriangle& p : *side) {
        total += area(p.position);
        EXPECT_LE(max_distance(tri_plane, p.position), 1e-12);
        // Same facing (winding) as the original.
        EXPECT_GT(glm::dot(glm::cross(p.position[1] - p.position[0], p.position[2] - p.position[0]),
                           tri_plane.normal),
                  0.0);
        for (size_t k = 0; k < 3; ++k) {
          double d = c.plane.distance(p.position[k]);
          if (side == &front) {
            EXPECT_GE(d, -1e-12);
          } else {
            EXPECT_LE(d, 1e-12);
          }
          EXPECT_NEAR(glm::length(p.normal[k]), 1.0, 1e-12);
        }
        EXPECT_EQ(p.material, 5u);
        EXPECT_EQ(p.source, 42u);
      }
    }
    EXPECT_NEAR(total, area(tri), 1e-9 * area(tri));
  }
  // Not straddling: passed through unchanged.
  BspPlane below;
  below.normal = glm::dvec3(0, 0, 1);
  below.offset = -1;
  std::vector<BspTriangle> front, back;
  EXPECT_EQ(detail::split_triangle(t, below, 1e-9, front, back), BspSide::Front);
  ASSERT_EQ(front.size(), 1u);
  EXPECT_TRUE(back.empty());
  EXPECT_EQ(front[0].position, t.position);
  front.clear();
  EXPECT_EQ(detail::split_triangle(t, tri_plane, 1e-9, front, back), BspSide::Coplanar);
  EXPECT_TRUE(front.empty() && back.empty());
}

TEST(BspTree, StraddlingTriangleIsSplitKeepingAreaAndPlane) {
  // A horizontal triangle and a vertical one crossing it: whichever is the root, the other
  // straddles its plane.
  Scene s = make_scene({Tri{glm::dvec3(-1, -1, 0), glm::dvec3(1, -1, 0), glm::dvec3(0, 1, 0)},
                        Tri{glm::dvec3(-0.5, 0, -0.7), glm::dvec3(0.6, 0.1, -0.6),
                            glm::dvec3(0.1, -0.1, 0.8)}});
  BspTree tree = BspTree::build(s);
  EXPECT_EQ(tree.stats().splits, 1u);
  EXPECT_GE(tree.triangle_count(), 3u);
  EXPECT_LE(tree.triangle_count(), 4u);
  std::array<double, 2> areas{0, 0};
  std::array<int, 2> pieces{0, 0};
  for (uint32_t i = 0; i < tree.triangle_count(); ++i) {
    uint32_t src = tree.source_triangle()[i];
    ASSERT_LT(src, 2u);
    areas[src] += area(piece(tree, i));
    ++pieces[src];
    EXPECT_LE(max_distance(plane_of(scene_triangle(s, src)), piece(tree, i)), 1e-12);
    EXPECT_EQ(tree.triangle_material()[i], s.triangle_material[src]);
  }
  EXPECT_EQ(std::min(pieces[0], pieces[1]), 1);
  for (uint32_t src = 0; src < 2; ++src) {
    double original = area(scene_triangle(s, src));
    EXPECT_NEAR(areas[src], original, 1e-9 * original) << "source " << src;
  }
}

TEST(BspTree, NodePlanesComeFromTheirTrianglesAndPartitionSpace) {
  Scene s = make_scene(random_triangles(7, 150, 0.5, 10));
  BspTree tree = BspTree::build(s);
  const double eps = tree.epsilon();
  EXPECT_GT(eps, 0.0);
  // Every piece is in exactly one node.
  std::vector<int> owner(tree.triangle_count(), 0);
  for (const BspNode& node : tree.nodes()) {
    ASSERT_GT(node.triangle_count, 0u);
    bool plane_from_a_triangle = false;
    for (uint32_t i = node.first_triangle; i < node.first_triangle + node.triangle_count; ++i) {
      ++owner[i];
      // Coplanar pieces are kept at the node (either facing).
      EXPECT_LE(max_distance(node.plane, piece(tree, i)), eps);
      Tri src = scene_triangle(s, tree.source_triangle()[i]);
      BspPlane p = plane_of(src);
      if (glm::dot(p.normal, node.plane.normal) > 1 - 1e-12 && std::abs(p.offset - node.plane.offset) < 1e-12)
        plane_from_a_triangle = true;
    }
    EXPECT_TRUE(plane_from_a_triangle);
    EXPECT_NEAR(glm::length(node.plane.normal), 1.0, 1e-12);
    // Subtrees on their sides, and no piece of a triangle coplanar with the node in them: those
    // stay at the node. (A piece of a triangle that is not coplanar may be, when cut further.)
    for (uint32_t i : subtree_pieces(tree, node.front)) {
      for (const glm::dvec3& v : piece(tree, i)) EXPECT_GE(node.plane.distance(v), -eps);
      EXPECT_GT(max_distance(node.plane, scene_triangle(s, tree.source_triangle()[i])), eps);
    }
    for (uint32_t i : subtree_pieces(tree, node.back)) {
      for (const glm::dvec3& v : piece(tree, i)) EXPECT_LE(node.plane.distance(v), eps);
      EXPECT_GT(max_distance(node.plane, scene_triangle(s, tree.source_triangle()[i])), eps);
    }
  }
  for (int c : owner) EXPECT_EQ(c, 1);
  // Pieces of each source add up to it.
  std::vector<double> areas(s.triangle_count(), 0.0);
  for (uint32_t i = 0; i < tree.triangle_count(); ++i) areas[tree.source_triangle()[i]] += area(piece(tree, i));
  for (uint32_t t = 0; t < s.triangle_count(); ++t) {
    double original = area(scene_triangle(s, t));
    EXPECT_NEAR(areas[t], original, 1e-9 * original) << "triangle " << t;
  }
}

TEST(BspTree, CoplanarTrianglesStayAtTheirNode) {
  // Three triangles in z = 0 (one facing down, overlapping the first): one node, no splits.
  std::vector<Tri> tris{Tri{glm::dvec3(-1, -1, 0), glm::dvec3(1, -1, 0), glm::dvec3(0, 1, 0)},
                        Tri{glm::dvec3(-0.5, -0.5, 0), glm::dvec3(0, 0.8, 0), glm::dvec3(0.7, -0.4, 0)},
                        Tri{glm::dvec3(3, 3, 0), glm::dvec3(4, 3, 0), glm::dvec3(3, 4, 0)}};
  BspTree flat = BspTree::build(make_scene(tris));
  ASSERT_EQ(flat.nodes().size(), 1u);
  EXPECT_EQ(flat.nodes()[0].triangle_count, 3u);
  EXPECT_EQ(flat.stats().splits, 0u);
  EXPECT_EQ(flat.stats().depth, 1u);
  // Plus a triangle above and one below: still the three share a node, whatever the root.
  tris.push_back(Tri{glm::dvec3(0, 0, 1), glm::dvec3(1, 0, 1), glm::dvec3(0, 1, 1.2)});
  tris.push_back(Tri{glm::dvec3(0, 0, -1), glm::dvec3(0, 1, -1.3), glm::dvec3(1, 0, -1)});
  BspTree tree = BspTree::build(make_scene(tris));
  EXPECT_EQ(tree.stats().splits, 0u);
  bool found = false;
  for (const BspNode& node : tree.nodes()) {
    std::vector<uint32_t> sources;
    for (uint32_t i = node.first_triangle; i < node.first_triangle + node.triangle_count; ++i)
      sources.push_back(tree.source_triangle()[i]);
    std::sort(sources.begin(), sources.end());
    if (sources == std::vector<uint32_t>{0, 1, 2}) found = true;
  }
  EXPECT_TRUE(found);
}

TEST(BspTree, BackToFrontOrderHoldsAlongEveryRay) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    Scene s = make_scene(random_triangles(seed, 200, 0.5, 12));
    BspTree tree = BspTree::build(s);
    Scene split = tree.split_scene(s);
    const uint32_t count = split.triangle_count();
    ASSERT_EQ(count, tree.triangle_count());
    std::vector<Tri> pieces(count);  // as rendered: float
    for (uint32_t i = 0; i < count; ++i) {
      pieces[i] = scene_triangle(split, i);
    }
    std::mt19937 rng(100 + seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    // Outside, inside, and on the coplanar group's plane z = 0.25.
    const std::vector<glm::vec3> eyes{{0, 0, 5}, {3, -2, 1}, {0.1f, 0.2f, 0.05f}, {-4, 4, -4},
                                      {0.3f, -0.6f, 0.25f}, {0, 0, -0.9f}};
    // Where each piece is in the tree, to find the plane that orders two pieces: the node of the
    // one whose subtree holds both (lowest common ancestor).
    const auto& nodes = tree.nodes();
    std::vector<uint32_t> node_of(count), parent(nodes.size(), BspNode::kNone), level(nodes.size(), 0);
    for (uint32_t n = 0; n < nodes.size(); ++n) {
      for (uint32_t i = 0; i < nodes[n].triangle_count; ++i) node_of[nodes[n].first_triangle + i] = n;
      for (uint32_t c : {nodes[n].front, nodes[n].back})
        if (c != BspNode::kNone) parent[c] = n;
    }
    for (uint32_t n = 1; n < nodes.size(); ++n) level[n] = level[parent[n]] + 1;  // parents first
    auto ordering_plane = [&](uint32_t a, uint32_t b) -> const BspPlane& {
      uint32_t x = node_of[a], y = node_of[b];
      while (x != y) {
        if (level[x] >= level[y]) x = parent[x]; else y = parent[y];
      }
      return nodes[x].plane;
    };
    // The epsilon slab of a plane (plus the float rounding of the pieces): pieces on one side may
    // reach into it by up to epsilon, so two hits both in it (or the nearer one in it seen by an
    // eye in it) may come in either order; at the node's own plane these are coplanar pieces.
    const double slab = tree.epsilon() + 1e-6;
    long pairs = 0, in_slab = 0, violations = 0;
    for (const glm::vec3& eye_f : eyes) {
      std::vector<uint32_t> order;
      tree.back_to_front(eye_f, order);
      ASSERT_EQ(order.size(), count);
      std::vector<uint32_t> rank(count, 0xffffffffu);
      for (uint32_t k = 0; k < count; ++k) {
        ASSERT_LT(order[k], count);
        ASSERT_EQ(rank[order[k]], 0xffffffffu) << "piece listed twice";
        rank[order[k]] = k;
      }
      const glm::dvec3 eye(eye_f);
      struct Hit {
        uint32_t rank, piece;
        double t;
      };
      std::vector<Hit> hits;
      for (int r = 0; r < 1200; ++r) {
        glm::dvec3 target;
        if (r % 2 == 0) {  // a random point of a random piece: at least one hit
          const Tri& p = pieces[std::min<uint32_t>(count - 1, static_cast<uint32_t>(unit(rng) * count))];
          double a = unit(rng), b = unit(rng);
          if (a + b > 1) a = 1 - a, b = 1 - b;
          target = p[0] + a * (p[1] - p[0]) + b * (p[2] - p[0]);
        } else {
          target = glm::dvec3(unit(rng), unit(rng), unit(rng)) * 3.0 - 1.5;
        }
        glm::dvec3 dir = glm::normalize(target - eye);
        hits.clear();
        for (uint32_t i = 0; i < count; ++i) {
          double t = intersect(eye, dir, pieces[i]);
          if (t > 0) hits.push_back({rank[i], i, t});
        }
        std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.rank < b.rank; });
        for (size_t i = 0; i < hits.size(); ++i) {
          for (size_t j = i + 1; j < hits.size(); ++j) {
            const Hit &a = hits[i], &b = hits[j];  // a drawn before b: a must not be nearer
            ++pairs;
            if (b.t <= a.t + 1e-9) continue;  // a, drawn first, is not nearer: fine
            const BspPlane& plane = ordering_plane(a.piece, b.piece);
            bool ok = std::abs(plane.distance(eye + a.t * dir)) <= slab &&
                      (std::abs(plane.distance(eye + b.t * dir)) <= slab ||
                       std::abs(plane.distance(eye)) <= slab);
            if (ok) ++in_slab;
            if (!ok) {
              ++violations;
              if (violations <= 5)
                ADD_FAILURE() << "seed " << seed << " eye (" << eye.x << "," << eye.y << "," << eye.z
                              << "): piece " << a.piece << " (t=" << a.t << ") drawn before piece "
                              << b.piece << " (t=" << b.t << ")";
            }
          }
        }
      }
    }
    std::printf("[ bsp ] seed %u: %u triangles -> %u pieces, %u nodes, depth %u, %u splits; "
                "%ld ordered hit pairs checked, %ld out of order within an epsilon slab, %ld violations\n",
                seed, s.triangle_count(), count, tree.stats().nodes, tree.stats().depth,
                tree.stats().splits, pairs, in_slab, violations);
    EXPECT_EQ(violations, 0);
    EXPECT_GT(pairs, 10000);
  }
}

// The per-source decisions the renderer walks for each fragment: every point of a scene
// triangle, walked by the planes' distances, reaches a piece of that triangle at a node whose
// cell holds the point (to the epsilon slab of each plane on the way), and the walk passes only
// nodes that split the triangle's part (or keep part of it).
TEST(BspTree, DecisionsLeadEveryPointOfATriangleToAPieceWhoseCellHoldsIt) {
  using strata::detail::BspDecision;
  for (uint32_t seed : {1u, 2u}) {
    Scene s = make_scene(random_triangles(seed, 200, 0.5, 12));
    BspTree tree = BspTree::build(s);
    const auto& nodes = tree.nodes();
    const uint32_t pieces = tree.triangle_count();
    std::vector<uint32_t> node_of(pieces), parent(nodes.size(), BspNode::kNone);
    std::vector<bool> front_child(nodes.size(), false);
    for (uint32_t n = 0; n < nodes.size(); ++n) {
      for (uint32_t i = 0; i < nodes[n].triangle_count; ++i) node_of[nodes[n].first_triangle + i] = n;
      if (nodes[n].front != BspNode::kNone) parent[nodes[n].front] = n, front_child[nodes[n].front] = true;
      if (nodes[n].back != BspNode::kNone) parent[nodes[n].back] = n;
    }
    ASSERT_EQ(tree.source_root().size(), s.triangle_count());
    size_t extra_candidates = 0;
    for (const BspDecision& d : tree.decisions()) {
      ASSERT_LT(d.node, nodes.size());
      EXPECT_NE(nodes[d.node].splitter, BspNode::kNone);
      for (uint32_t t : {d.front, d.back})
        ASSERT_LT(t & ~BspDecision::kDecision, (t & BspDecision::kDecision) ? tree.decisions().size() : pieces);
      // the splitter first, then other triangles with a piece at the node, each once
      ASSERT_GE(d.candidate_count, 1u);
      ASSERT_LE(d.first_candidate + d.candidate_count, tree.candidates().size());
      EXPECT_EQ(tree.candidates()[d.first_candidate], nodes[d.node].splitter);
      for (uint32_t c = d.first_candidate + 1; c < d.first_candidate + d.candidate_count; ++c) {
        const BspNode& nd = nodes[d.node];
        bool kept = false;
        for (uint32_t q = nd.first_triangle; q < nd.first_triangle + nd.triangle_count; ++q)
          kept |= tree.source_triangle()[q] == tree.candidates()[c];
        EXPECT_TRUE(kept) << "candidate " << tree.candidates()[c] << " has no piece at node " << d.node;
        for (uint32_t e = d.first_candidate; e < c; ++e) EXPECT_NE(tree.candidates()[e], tree.candidates()[c]);
        ++extra_candidates;
      }
    }
    EXPECT_GT(extra_candidates, 0u) << "the coplanar triangles are near some cuts";
    std::vector<uint32_t> pieces_of(s.triangle_count(), 0);
    for (uint32_t p = 0; p < pieces; ++p) ++pieces_of[tree.source_triangle()[p]];
    const double slab = tree.epsilon() + 1e-9;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    long walked = 0, split_sources = 0;
    for (uint32_t src = 0; src < s.triangle_count(); ++src) {
      uint32_t root = tree.source_root()[src];
      if (pieces_of[src] == 1) {
        ASSERT_FALSE(root & BspDecision::kDecision) << "a source kept whole is its own piece";
        EXPECT_EQ(tree.source_triangle()[root], src);
        continue;
      }
      ++split_sources;
      EXPECT_TRUE(root & BspDecision::kDecision) << "source " << src << " has " << pieces_of[src] << " pieces";
      Tri t = scene_triangle(s, src);
      for (int k = 0; k < 64; ++k) {
        double u = unit(rng), v = unit(rng);
        if (u + v > 1) u = 1 - u, v = 1 - v;
        glm::dvec3 x = t[0] + u * (t[1] - t[0]) + v * (t[2] - t[0]);
        uint32_t p = tree.piece_at(src, u, v);
        ASSERT_LT(p, pieces);
        ASSERT_EQ(tree.source_triangle()[p], src);
        uint32_t leaf = node_of[p];
        EXPECT_LE(std::abs(nodes[leaf].plane.distance(x)), slab) << "the piece's node is the triangle's plane";
        for (uint32_t n = leaf; parent[n] != BspNode::kNone; n = parent[n]) {
          double dist = nodes[parent[n]].plane.distance(x);
          EXPECT_TRUE(front_child[n] ? dist >= -slab : dist <= slab)
              << "seed " << seed << " source " << src << ": point on the wrong side of node " << parent[n];
        }
        ++walked;
      }
    }
    std::printf("[ bsp ] seed %u: %ld of %u triangles split, %zu decisions, %ld points walked\n", seed,
                split_sources, s.triangle_count(), tree.decisions().size(), walked);
    EXPECT_GT(split_sources, 10);
  }
}

TEST(BspTree, BuildIsDeterministic) {
  Scene s = make_scene(random_triangles(11, 300, 0.4, 8));
  BspTree a = BspTree::build(s), b = BspTree::build(s);
  ASSERT_EQ(a.nodes().size(), b.nodes().size());
  for (size_t i = 0; i < a.nodes().size(); ++i) {
    EXPECT_EQ(a.nodes()[i].plane.normal, b.nodes()[i].plane.normal);
    EXPECT_EQ(a.nodes()[i].plane.offset, b.nodes()[i].plane.offset);
    EXPECT_EQ(a.nodes()[i].front, b.nodes()[i].front);
    EXPECT_EQ(a.nodes()[i].back, b.nodes()[i].back);
    EXPECT_EQ(a.nodes()[i].first_triangle, b.nodes()[i].first_triangle);
    EXPECT_EQ(a.nodes()[i].triangle_count, b.nodes()[i].triangle_count);
  }
  EXPECT_EQ(a.positions(), b.positions());
  EXPECT_EQ(a.normals(), b.normals());
  EXPECT_EQ(a.source_triangle(), b.source_triangle());
  EXPECT_EQ(a.triangle_material(), b.triangle_material());
  EXPECT_EQ(a.source_root(), b.source_root());
  ASSERT_EQ(a.decisions().size(), b.decisions().size());
  for (size_t i = 0; i < a.decisions().size(); ++i) {
    EXPECT_EQ(a.decisions()[i].node, b.decisions()[i].node);
    EXPECT_EQ(a.decisions()[i].front, b.decisions()[i].front);
    EXPECT_EQ(a.decisions()[i].back, b.decisions()[i].back);
    EXPECT_EQ(a.decisions()[i].distance, b.decisions()[i].distance);
    EXPECT_EQ(a.decisions()[i].first_candidate, b.decisions()[i].first_candidate);
    EXPECT_EQ(a.decisions()[i].candidate_count, b.decisions()[i].candidate_count);
  }
  EXPECT_EQ(a.candidates(), b.candidates());
  std::vector<uint32_t> oa, ob;
  a.back_to_front(glm::vec3(0.3f, 2, -4), oa);
  b.back_to_front(glm::vec3(0.3f, 2, -4), ob);
  EXPECT_EQ(oa, ob);
}

TEST(BspTree, StatsAndSplitScene) {
  std::vector<Tri> tris = random_triangles(5, 200, 0.5);
  tris.push_back(Tri{glm::dvec3(0.1, 0.1, 0.1), glm::dvec3(0.1, 0.1, 0.1), glm::dvec3(0.1, 0.1, 0.1)});
  tris.push_back(Tri{glm::dvec3(0, 0, 0), glm::dvec3(0.5, 0.5, 0.5), glm::dvec3(1, 1, 1)});  // no area
  Scene s = make_scene(tris);
  BspTree tree = BspTree::build(s);
  const auto& st = tree.stats();
  EXPECT_EQ(st.input_triangles, s.triangle_count());
  EXPECT_EQ(st.output_triangles, tree.triangle_count());
  EXPECT_EQ(st.nodes, tree.nodes().size());
  EXPECT_GT(st.splits, 0u);
  EXPECT_GE(st.output_triangles, st.input_triangles + st.splits);
  EXPECT_LE(st.output_triangles, st.input_triangles + 2 * st.splits);
  EXPECT_GE(st.depth, 1u);
  EXPECT_LE(st.depth, st.nodes);
  EXPECT_LE(st.nodes, st.output_triangles);
  EXPECT_GE(st.build_ms, 0.0);
  EXPECT_GT(tree.epsilon(), 0.0);
  std::vector<uint32_t> order;
  tree.back_to_front(glm::vec3(0.1f, 0.1f, 0.1f), order);  // the eye on degenerate triangles
  EXPECT_EQ(order.size(), tree.triangle_count());
  std::vector<uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (uint32_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);

  Scene split = tree.split_scene(s);
  EXPECT_EQ(split.triangle_count(), tree.triangle_count());
  EXPECT_EQ(split.positions.size(), 3 * size_t{split.triangle_count()});
  EXPECT_EQ(split.normals.size(), 3 * size_t{split.triangle_count()});
  ASSERT_EQ(split.objects.size(), 1u);
  EXPECT_EQ(split.objects[0].name, "bsp");
  EXPECT_EQ(split.objects[0].first_triangle, 0u);
  EXPECT_EQ(split.objects[0].triangle_count, split.triangle_count());
  EXPECT_EQ(split.materials.size(), s.materials.size());
  EXPECT_EQ(split.lights.size(), s.lights.size());
  EXPECT_EQ(split.width, s.width);
  EXPECT_EQ(split.height, s.height);
  EXPECT_EQ(split.camera.eye.z, s.camera.eye.z);
  for (uint32_t i = 0; i < split.triangle_count(); ++i) {
    uint32_t src = tree.source_triangle()[i];
    EXPECT_EQ(split.triangle_material[i], s.triangle_material[src]);
    for (int k = 0; k < 3; ++k) {
      const Vec3& n = split.normals[3 * i + k];
      if (area(scene_triangle(s, src)) > 0) {
        EXPECT_NEAR(std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z), 1.0, 1e-6);
      }
    }
  }
}

TEST(BspTree, BuildsThousandsOfSmallTrianglesQuickly) {
  Scene s = make_scene(random_triangles(99, 5000, 0.03));
  auto t0 = std::chrono::steady_clock::now();
  BspTree tree = BspTree::build(s);
  double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::vector<uint32_t> order;
  auto t1 = std::chrono::steady_clock::now();
  const int frames = 20;
  for (int f = 0; f < frames; ++f) tree.back_to_front(glm::vec3(0.1f * static_cast<float>(f), 2, 5), order);
  double traverse_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count() / frames;
  std::printf("[ bsp ] 5000 small triangles: build %.2f ms (stats %.2f ms), %u nodes, %u splits, depth %u, "
              "%u pieces; back_to_front %.3f ms\n",
              wall_ms, tree.stats().build_ms, tree.stats().nodes, tree.stats().splits, tree.stats().depth,
              tree.stats().output_triangles, traverse_ms);
  EXPECT_EQ(order.size(), tree.triangle_count());
  EXPECT_LE(tree.stats().depth, tree.stats().nodes);
}
