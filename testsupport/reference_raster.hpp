// strata — an independent scalar reference of the rasterization contract (docs/rasterization.md).
//
// Written from the document alone, not from kernels/setup.cl or kernels/tile.cl, so that the
// test suite can check the device rasterizer against it: identical coverage and primitives,
// depth and barycentrics within a bound. Everything here is deliberately plain and slow: every
// pixel of a triangle's bounding box is tested with the exact 64-bit integer edge equations
// (no tile trick), and all float arithmetic is binary32 in the order the contract writes it.
//
// reference_raster.cpp must be compiled with -ffp-contract=off (no fused multiply-add).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "strata/scene.hpp"

namespace strata::ref {

// §2/§3 constants of the contract.
inline constexpr float kGuardBandPx = 16384.0f;  // L
inline constexpr int kSubpixelBits = 8;
inline constexpr int kSubpixelOne = 1 << kSubpixelBits;  // 256
inline constexpr int kMaxImageSide = 8192;

// §1: M = P · V computed in double (GLM, right-handed, clip z in [-w, w]) and rounded to float.
glm::mat4 view_projection(const strata::Camera& camera, int width, int height);

// A test helper: the float matrix that maps world (x, y, z) to clip space with w = 1 such that
// x_px = x, y_px = y (pixels, y down) and window depth = z. Exact when width and height are powers
// of two and x, y are multiples of 1/256 of moderate size; otherwise within float rounding.
glm::mat4 pixel_matrix(int width, int height);

// §1: clip coordinates of a world-space point, float32, in the contract's operand order.
glm::vec4 transform(const glm::mat4& m, const strata::Vec3& p);

// A clip-space vertex carrying the source triangle's barycentric coordinates (§2, §5).
struct ClipVertex {
  glm::vec4 c{0.0f};
  float u = 0.0f, v = 0.0f;
};

// §2: d(c) of clip plane `plane` (0 near, 1 far, 2 left, 3 right, 4 top, 5 bottom guard band).
float plane_distance(int plane, const glm::vec4& c, float gx, float gy);
float guard_band_x(int width);   // G_x = 2·L/W (float)
float guard_band_y(int height);  // G_y = 2·L/H (float)

enum class ClipOutcome { Inside, Clipped, Culled };

// How a Sutherland–Hodgman intersection is computed.
//  FromInside (the contract, §2): in + t·(out − in) with t = d(in) / (d(in) − d(out)). The point
//    depends only on the unordered edge, so clipped shared edges stay bit-identical.
//  AlongWalk (superseded first draft of §2, kept only to demonstrate why): for the edge a → b,
//    a + t·(b − a) with t = d(a) / (d(a) − d(b)). The point depends on the walk direction, so two
//    triangles sharing a clipped edge can snap it differently and cover pixels on it twice.
enum class ClipInterpolation { FromInside, AlongWalk };

struct RefOptions {
  ClipInterpolation clip = ClipInterpolation::FromInside;
};

// §2: clips a source triangle (three finite clip-space vertices). Inside: `out` is the triangle
// unchanged. Culled: all three vertices are outside one plane; `out` is empty. Clipped: `out` is the
// Sutherland–Hodgman polygon (possibly with fewer than 3 vertices, i.e. vanished).
ClipOutcome clip_triangle(const ClipVertex (&tri)[3], float gx, float gy, std::vector<ClipVertex>& out,
                          ClipInterpolation mode = ClipInterpolation::FromInside);

// §3: one projected and snapped vertex with the per-vertex values of the §5 planes.
struct ScreenVertex {
  float x_px = 0, y_px = 0;  // before snapping
  int32_t X = 0, Y = 0;      // fixed point, 8 sub-pixel bits
  float z = 0;               // window depth
  float inv_w = 0;           // 1/w
  float u_w = 0, v_w = 0;    // u/w, v/w
  float u = 0, v = 0;        // the carried barycentrics themselves (for inspection)
};
ScreenVertex project(const ClipVertex& cv, int width, int height);

// §5: an attribute plane f(i, j) = (f0 + fx·((i + 0.5) − x0)) + fy·((j + 0.5) − y0).
struct Plane {
  float f0 = 0, fx = 0, fy = 0;
};

// One accepted (oriented, non-degenerate) triangle after setup (§4, §5).
struct RefTriangle {
  uint32_t prim = 0;
  bool back_facing = false;
  ScreenVertex vtx[3];       // oriented order (vertices 1 and 2 swapped when back-facing)
  int64_t area2 = 0;         // of the oriented triangle: always < 0
  int64_t A[3]{}, B[3]{}, K[3]{};  // covered(i, j) iff A·i + B·j + K >= 0 for all three edges
  int32_t bias[3]{};         // 0 for top-left edges, 1 otherwise
  int bbox[4]{};             // min i, min j, max i, max j: inclusive pixels whose centres lie in
                             // the snapped vertices' box, clamped to the image (never empty)
  float x0 = 0, y0 = 0;      // planes' origin: vertex 0 in pixels (X0/256, Y0/256)
  Plane z, inv_w, u_w, v_w;
};

struct RefFragment {
  int x = 0, y = 0;
  float z = 0;
  uint32_t prim = 0;
  float u = 0, v = 0;
  bool back_facing = false;
};

struct RefStats {
  uint32_t triangles = 0;        // input (source) triangles
  uint32_t clipped = 0;          // source triangles that needed clipping (not counting culled ones)
  uint32_t culled = 0;           // source triangles with all three vertices outside one plane
  uint32_t degenerate = 0;       // post-clip triangles with area2 == 0 after snapping
  uint32_t nan = 0;              // source triangles with a non-finite clip coordinate
  uint32_t setup_triangles = 0;  // accepted triangles after clipping whose box holds a pixel centre
};

// §2–§5 up to the accepted triangles, in primitive order (and fan order within a primitive);
// strata's setup emits them in key-id order (§6), the same triangles.
std::vector<RefTriangle> setup(const std::vector<strata::Vec3>& positions, const glm::mat4& m,
                               int width, int height, RefStats* stats = nullptr,
                               const RefOptions& options = {});

// §4: the contract's coverage test (A·i + B·j + K >= 0, int64) at pixel (i, j).
bool covers(const RefTriangle& t, int i, int j);
// §4: the same, evaluated directly as E(PX, PY) − b >= 0 at PX = 256·i + 128, PY = 256·j + 128.
bool covers_direct(const RefTriangle& t, int i, int j);

// §5: the fragment of a covered pixel (depth clamped to [0, 1], NaN → 0; perspective-correct u, v).
RefFragment fragment(const RefTriangle& t, int i, int j);

// Everything: every fragment, in primitive order (strata stores a pixel's in key-id order, §6);
// within a primitive by fan triangle, then row (j) and column (i). Throws std::invalid_argument for a bad size or positions.size() % 3 != 0.
std::vector<RefFragment> rasterize(const std::vector<strata::Vec3>& positions, const glm::mat4& m,
                                   int width, int height, RefStats* stats = nullptr,
                                   const RefOptions& options = {});

// §6: key = (as_uint(z) << 32) | key id, with key_ids[prim] the scene's key ids
// (strata::key_ids); nullptr takes key id = prim, for bare positions without a scene (whose
// key ids as a Scene would depend on normals and materials too).
uint64_t fragment_key(const RefFragment& f, const std::vector<uint32_t>* key_ids = nullptr);

// Per pixel (row-major, width·height) smallest key; ~0ull where no fragment.
std::vector<uint64_t> nearest_keys(const std::vector<RefFragment>& fragments, int width, int height,
                                   const std::vector<uint32_t>* key_ids = nullptr);
// Per pixel (row-major) number of fragments.
std::vector<uint32_t> pixel_counts(const std::vector<RefFragment>& fragments, int width, int height);

// True when this translation unit does not fuse a·b − c into one rounding (a self-check that the
// build passes -ffp-contract=off; a contracted build would disagree with the contract).
bool fp_contract_is_off();

// Floor division of a by a positive b (64-bit).
int64_t floor_div(int64_t a, int64_t b);

}  // namespace strata::ref
