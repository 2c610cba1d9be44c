// strata — unit tests of the scalar reference rasterizer (testsupport/reference_raster.*) against
// hand-computed truths and analytic geometry. The device rasterizer is checked against this
// reference elsewhere; here the reference itself is checked against docs/rasterization.md.
#include "reference_raster.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace {

namespace R = strata::ref;
using strata::Vec3;
using Pixel = std::pair<int, int>;  // (i, j)
using PixelSet = std::set<Pixel>;

// A triangle given directly in pixel coordinates (y down), for use with R::pixel_matrix.
void add_px(std::vector<Vec3>& p, float x0, float y0, float x1, float y1, float x2, float y2, float z = 0.5f) {
  p.push_back({x0, y0, z});
  p.push_back({x1, y1, z});
  p.push_back({x2, y2, z});
}

void add_world(std::vector<Vec3>& p, Vec3 a, Vec3 b, Vec3 c) {
  p.push_back(a);
  p.push_back(b);
  p.push_back(c);
}

PixelSet covered(const std::vector<R::RefFragment>& frags, int prim = -1) {
  PixelSet s;
  for (const R::RefFragment& f : frags)
    if (prim < 0 || f.prim == static_cast<uint32_t>(prim)) s.insert({f.x, f.y});
  return s;
}

PixelSet row(const PixelSet& s, int j) {
  PixelSet r;
  for (const Pixel& p : s)
    if (p.second == j) r.insert(p);
  return r;
}

PixelSet col(const PixelSet& s, int i) {
  PixelSet r;
  for (const Pixel& p : s)
    if (p.first == i) r.insert(p);
  return r;
}

PixelSet span_row(int j, int i0, int i1) {
  PixelSet r;
  for (int i = i0; i <= i1; ++i) r.insert({i, j});
  return r;
}

PixelSet span_col(int i, int j0, int j1) {
  PixelSet r;
  for (int j = j0; j <= j1; ++j) r.insert({i, j});
  return r;
}

uint32_t count_at(const std::vector<uint32_t>& counts, int width, int i, int j) {
  return counts[static_cast<size_t>(j) * static_cast<size_t>(width) + static_cast<size_t>(i)];
}

// Reverses the winding of every triangle (swaps vertices 1 and 2).
std::vector<Vec3> reversed(std::vector<Vec3> p) {
  for (size_t t = 0; t + 2 < p.size(); t += 3) std::swap(p[t + 1], p[t + 2]);
  return p;
}

// ---- analytic helpers (double) -----------------------------------------------------------------

glm::dvec3 dv(const Vec3& v) { return {v.x, v.y, v.z}; }
float fl(int k) { return static_cast<float>(k); }
// a·b rounded to float on its own, whatever -ffp-contract this file is compiled with.
float rmul(float a, float b) {
  volatile float r = a * b;
  return r;
}

struct Hit {
  bool ok = false;
  double t = 0, u = 0, v = 0;
};

// Möller–Trumbore, both sides; u, v are the weights of p1 and p2.
Hit ray_triangle(glm::dvec3 o, glm::dvec3 d, glm::dvec3 p0, glm::dvec3 p1, glm::dvec3 p2) {
  Hit h;
  const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
  const glm::dvec3 pv = glm::cross(d, e2);
  const double det = glm::dot(e1, pv);
  if (std::fabs(det) < 1e-300) return h;
  const double inv = 1.0 / det;
  const glm::dvec3 tv = o - p0;
  h.u = glm::dot(tv, pv) * inv;
  const glm::dvec3 qv = glm::cross(tv, e1);
  h.v = glm::dot(d, qv) * inv;
  h.t = glm::dot(e2, qv) * inv;
  h.ok = true;
  return h;
}

glm::dvec3 unproject(const glm::dmat4& inv, double nx, double ny, double nz) {
  const glm::dvec4 w = inv * glm::dvec4(nx, ny, nz, 1.0);
  return glm::dvec3(w) / w.w;
}

// Checks every fragment's perspective-correct (u, v) and depth against the intersection of the
// pixel centre's ray with the source triangle; returns the number of fragments checked.
size_t check_against_rays(const std::vector<Vec3>& pos, const glm::mat4& m, int width, int height,
                          double uv_tol, double z_tol) {
  const std::vector<R::RefFragment> frags = R::rasterize(pos, m, width, height, nullptr);
  const glm::dmat4 md(m);
  const glm::dmat4 inv = glm::inverse(md);
  for (const R::RefFragment& f : frags) {
    const double nx = (f.x + 0.5) / (0.5 * width) - 1.0;
    const double ny = 1.0 - (f.y + 0.5) / (0.5 * height);
    const glm::dvec3 a = unproject(inv, nx, ny, -1.0);
    const glm::dvec3 b = unproject(inv, nx, ny, 1.0);
    const size_t t = f.prim;
    const Hit h = ray_triangle(a, b - a, dv(pos[3 * t]), dv(pos[3 * t + 1]), dv(pos[3 * t + 2]));
    EXPECT_TRUE(h.ok);
    EXPECT_NEAR(f.u, h.u, uv_tol) << "pixel " << f.x << "," << f.y << " prim " << f.prim;
    EXPECT_NEAR(f.v, h.v, uv_tol) << "pixel " << f.x << "," << f.y << " prim " << f.prim;
    const glm::dvec3 p = a + h.t * (b - a);
    const glm::dvec4 c = md * glm::dvec4(p, 1.0);
    const double zw = (c.z / c.w) * 0.5 + 0.5;
    EXPECT_NEAR(f.z, zw, z_tol) << "pixel " << f.x << "," << f.y << " prim " << f.prim;
  }
  return frags.size();
}

TEST(ReferenceRaster, BuiltWithoutFpContraction) {
  EXPECT_TRUE(R::fp_contract_is_off()) << "compile testsupport/reference_raster.cpp with -ffp-contract=off";
}

// ---- §1 ----------------------------------------------------------------------------------------

TEST(ReferenceRaster, ViewProjectionConventions) {
  strata::Camera cam;
  cam.eye = {0, 0, 5};
  cam.target = {0, 0, 0};
  cam.up = {0, 1, 0};
  cam.fov_y_deg = 45.0f;
  cam.near = 0.5f;
  cam.far = 20.0f;
  const int W = 200, H = 100;
  const glm::mat4 m = R::view_projection(cam, W, H);

  const glm::vec4 c0 = R::transform(m, {0, 0, 0});
  EXPECT_NEAR(c0.x, 0.0, 1e-6);
  EXPECT_NEAR(c0.y, 0.0, 1e-6);
  EXPECT_NEAR(c0.w, 5.0, 1e-6);  // w = distance along the view axis
  const glm::vec4 cn = R::transform(m, {0, 0, 4.5f});
  EXPECT_NEAR(cn.z / cn.w, -1.0, 1e-6);  // near plane → clip z = −w (OpenGL)
  const glm::vec4 cf = R::transform(m, {0, 0, -15.0f});
  EXPECT_NEAR(cf.z / cf.w, 1.0, 1e-5);  // far plane → clip z = +w
  const double t = std::tan(glm::radians(22.5));
  const glm::vec4 cx = R::transform(m, {static_cast<float>(5.0 * t * 2.0), 0, 0});  // aspect 2
  EXPECT_NEAR(cx.x / cx.w, 1.0, 1e-6);
  const glm::vec4 cy = R::transform(m, {0, static_cast<float>(5.0 * t), 0});
  EXPECT_NEAR(cy.y / cy.w, 1.0, 1e-6);  // +y world is up: top of the image (y_px = 0)

  // Rounded from the double product: compare with GLM's float computation loosely, with the
  // double one exactly.
  const glm::dmat4 md = glm::perspectiveRH_NO(glm::radians(45.0), 2.0, 0.5, 20.0) *
                        glm::lookAtRH(glm::dvec3(0, 0, 5), glm::dvec3(0), glm::dvec3(0, 1, 0));
  for (int col = 0; col < 4; ++col)
    for (int r = 0; r < 4; ++r) EXPECT_EQ(m[col][r], static_cast<float>(md[col][r]));
}

TEST(ReferenceRaster, TransformOperandOrder) {
  glm::mat4 m(0.0f);
  m[0][0] = 1.0f;
  m[1][0] = 1.0f;
  m[2][0] = 1.0f;
  m[3][3] = 1.0f;
  // ((1·1 + 1·1e8) + 1·(−1e8)) + 0 = 0 in float (1e8 + 1 rounds to 1e8); other orders give 1.
  const glm::vec4 c = R::transform(m, {1.0f, 1.0e8f, -1.0e8f});
  EXPECT_EQ(c.x, 0.0f);
  EXPECT_EQ(c.w, 1.0f);
}

TEST(ReferenceRaster, FrontFacingIsCounterClockwiseInWorld) {
  strata::Camera cam;  // eye (0,0,5) looking at the origin
  const glm::mat4 m = R::view_projection(cam, 64, 64);
  std::vector<Vec3> p;
  add_world(p, {-1, -1, 0}, {1, -1, 0}, {0, 1, 0});  // counter-clockwise seen from +z
  R::RefStats st;
  const auto frags = R::rasterize(p, m, 64, 64, &st);
  ASSERT_FALSE(frags.empty());
  for (const auto& f : frags) EXPECT_FALSE(f.back_facing);
  const auto back = R::rasterize(reversed(p), m, 64, 64, nullptr);
  ASSERT_EQ(back.size(), frags.size());
  for (const auto& f : back) EXPECT_TRUE(f.back_facing);
  EXPECT_EQ(covered(back), covered(frags));
}

// ---- §4: the top-left rule on hand-made cases --------------------------------------------------

TEST(ReferenceRaster, TopLeftSquareHalves) {
  const int W = 16, H = 16;
  const glm::mat4 m = R::pixel_matrix(W, H);
  // Upper-left half of the square of pixel centres [2.5, 8.5]²: the left (x = 2.5) and top
  // (y = 2.5) edges are included, the hypotenuse x + y = 11 (a right edge) is not.
  PixelSet upper;
  for (int i = 0; i < W; ++i)
    for (int j = 0; j < H; ++j)
      if (i >= 2 && j >= 2 && i + j <= 9) upper.insert({i, j});
  ASSERT_EQ(upper.size(), 21u);
  // Lower-right half: the hypotenuse is now a left edge (included); x = 8.5 and y = 8.5 are
  // right and bottom edges (excluded).
  PixelSet lower;
  for (int i = 0; i < W; ++i)
    for (int j = 0; j < H; ++j)
      if (i <= 7 && j <= 7 && i + j >= 10) lower.insert({i, j});
  ASSERT_EQ(lower.size(), 15u);

  std::vector<Vec3> a, b;
  add_px(a, 2.5f, 2.5f, 2.5f, 8.5f, 8.5f, 2.5f);  // area2 < 0: front-facing
  add_px(b, 8.5f, 2.5f, 8.5f, 8.5f, 2.5f, 8.5f);  // area2 > 0: back-facing
  for (int flip = 0; flip < 2; ++flip) {
    const std::vector<Vec3> pa = flip ? reversed(a) : a;
    const std::vector<Vec3> pb = flip ? reversed(b) : b;
    const auto fa = R::rasterize(pa, m, W, H, nullptr);
    const auto fb = R::rasterize(pb, m, W, H, nullptr);
    EXPECT_EQ(covered(fa), upper) << "flip " << flip;
    EXPECT_EQ(covered(fb), lower) << "flip " << flip;
    for (const auto& f : fa) EXPECT_EQ(f.back_facing, flip == 1);
    for (const auto& f : fb) EXPECT_EQ(f.back_facing, flip == 0);
    // The two halves share the hypotenuse: their union is the 6×6 square, each pixel once.
    std::vector<Vec3> both = pa;
    both.insert(both.end(), pb.begin(), pb.end());
    const auto counts = R::pixel_counts(R::rasterize(both, m, W, H, nullptr), W, H);
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i)
        EXPECT_EQ(count_at(counts, W, i, j), (i >= 2 && i <= 7 && j >= 2 && j <= 7) ? 1u : 0u) << i << "," << j;
  }
  // Vertices on pixel centres: (2,2) (top-left corner) is covered, (8,2) and (2,8) are not.
  const PixelSet s = covered(R::rasterize(a, m, W, H, nullptr));
  EXPECT_TRUE(s.count({2, 2}));
  EXPECT_FALSE(s.count({8, 2}));
  EXPECT_FALSE(s.count({2, 8}));
}

TEST(ReferenceRaster, TopLeftSingleEdges) {
  const int W = 16, H = 16;
  const glm::mat4 m = R::pixel_matrix(W, H);
  for (int flip = 0; flip < 2; ++flip) {
    auto frags = [&](std::vector<Vec3> p) {
      return covered(R::rasterize(flip ? reversed(p) : p, m, W, H, nullptr));
    };
    {  // top edge y = 3.5 through centres of row 3: included, except where it meets a right edge
      std::vector<Vec3> p;
      add_px(p, 1.5f, 3.5f, 9.5f, 3.5f, 5.5f, 9.0f);
      const PixelSet s = frags(p);
      EXPECT_EQ(row(s, 3), span_row(3, 1, 8)) << "flip " << flip;
      EXPECT_TRUE(row(s, 2).empty());
      EXPECT_TRUE(s.count({1, 3}));   // vertex on a centre where the top and a left edge meet
      EXPECT_FALSE(s.count({9, 3}));  // vertex on a centre where the top and a right edge meet
    }
    {  // bottom edge y = 7.5: row 7 excluded entirely
      std::vector<Vec3> p;
      add_px(p, 5.5f, 1.0f, 1.5f, 7.5f, 9.5f, 7.5f);
      const PixelSet s = frags(p);
      EXPECT_TRUE(row(s, 7).empty()) << "flip " << flip;
      EXPECT_EQ(row(s, 6), span_row(6, 2, 8));
    }
    {  // left edge x = 2.5: column 2 included between the vertices (which meet right edges)
      std::vector<Vec3> p;
      add_px(p, 2.5f, 1.5f, 2.5f, 9.5f, 8.0f, 5.5f);
      const PixelSet s = frags(p);
      EXPECT_EQ(col(s, 2), span_col(2, 2, 8)) << "flip " << flip;
      EXPECT_TRUE(col(s, 1).empty());
    }
    {  // right edge x = 8.5: column 8 excluded entirely
      std::vector<Vec3> p;
      add_px(p, 8.5f, 1.5f, 8.5f, 9.5f, 3.0f, 5.5f);
      const PixelSet s = frags(p);
      EXPECT_TRUE(col(s, 8).empty()) << "flip " << flip;
      EXPECT_EQ(col(s, 7), span_col(7, 2, 8));
    }
    {  // a vertex on a pixel centre at a top-left corner: covered
      std::vector<Vec3> p;
      add_px(p, 4.5f, 4.5f, 4.5f, 6.0f, 6.0f, 4.5f);
      EXPECT_EQ(frags(p), (PixelSet{{4, 4}, {5, 4}, {4, 5}})) << "flip " << flip;
    }
    {  // the mirrored triangle: its vertex on (4,4) is a bottom-right corner; nothing is covered
      std::vector<Vec3> p;
      add_px(p, 4.5f, 4.5f, 3.0f, 4.5f, 4.5f, 3.0f);
      R::RefStats st;
      const auto f = R::rasterize(flip ? reversed(p) : p, m, W, H, &st);
      EXPECT_TRUE(f.empty()) << "flip " << flip;
      EXPECT_EQ(st.setup_triangles, 1u);
      EXPECT_EQ(st.degenerate, 0u);
    }
  }
}

// ---- §4: exactness of the integer test ---------------------------------------------------------

TEST(ReferenceRaster, EdgeEquationsMatchDirectEvaluation) {
  std::mt19937 rng(12345);
  const int W = 8192, H = 8192;
  const glm::mat4 m = R::pixel_matrix(W, H);
  std::uniform_real_distribution<float> big(-9000.0f, 17000.0f);  // inside the guard band
  std::uniform_real_distribution<float> off(-6.0f, 6.0f);
  size_t checked = 0;
  for (int n = 0; n < 300; ++n) {
    std::vector<Vec3> p;
    const float cx = big(rng), cy = big(rng);
    const float s = (n % 3 == 0) ? 500.0f : 1.0f;  // some huge, some tiny triangles
    add_px(p, cx + s * off(rng), cy + s * off(rng), cx + s * off(rng), cy + s * off(rng), cx + s * off(rng),
           cy + s * off(rng));
    R::RefStats st;
    const auto tris = R::setup(p, m, W, H, &st);
    EXPECT_EQ(st.clipped, 0u);
    for (const auto& t : tris) {
      EXPECT_LT(t.area2, 0);
      int64_t minX = INT64_MAX, maxX = INT64_MIN, minY = INT64_MAX, maxY = INT64_MIN;
      for (const auto& v : t.vtx) {
        minX = std::min<int64_t>(minX, v.X);
        maxX = std::max<int64_t>(maxX, v.X);
        minY = std::min<int64_t>(minY, v.Y);
        maxY = std::max<int64_t>(maxY, v.Y);
      }
      for (int e = 0; e < 3; ++e) {
        EXPECT_LT(std::llabs(t.A[e]), int64_t(1) << 24);
        EXPECT_LT(std::llabs(t.B[e]), int64_t(1) << 24);
      }
      // Sample pixels in and a little around the unclamped box: both forms agree, and nothing
      // outside the (unclamped) box is covered.
      const int i0 = static_cast<int>(R::floor_div(minX, 256)) - 2, i1 = static_cast<int>(R::floor_div(maxX, 256)) + 2;
      const int j0 = static_cast<int>(R::floor_div(minY, 256)) - 2, j1 = static_cast<int>(R::floor_div(maxY, 256)) + 2;
      const int step_i = std::max(1, (i1 - i0) / 60), step_j = std::max(1, (j1 - j0) / 60);
      for (int j = j0; j <= j1; j += step_j)
        for (int i = i0; i <= i1; i += step_i) {
          const bool a = R::covers(t, i, j);
          ASSERT_EQ(a, R::covers_direct(t, i, j)) << i << "," << j;
          const int64_t px = 256 * int64_t(i) + 128, py = 256 * int64_t(j) + 128;
          if (a) {
            EXPECT_TRUE(px >= minX && px <= maxX && py >= minY && py <= maxY);
          }
          ++checked;
        }
    }
  }
  EXPECT_GT(checked, 10000u);
  EXPECT_EQ(R::floor_div(-1, 256), -1);
  EXPECT_EQ(R::floor_div(-256, 256), -1);
  EXPECT_EQ(R::floor_div(-257, 256), -2);
  EXPECT_EQ(R::floor_div(255, 256), 0);
  EXPECT_EQ(R::floor_div(256, 256), 1);
}

// ---- shared edges: exactly once ----------------------------------------------------------------

TEST(ReferenceRaster, SharedEdgeThroughPixelCentres) {
  const int W = 64, H = 64;
  const glm::mat4 m = R::pixel_matrix(W, H);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pix(8, 55);
  std::uniform_real_distribution<float> jitter(-25.0f, 25.0f);
  for (int n = 0; n < 200; ++n) {
    // Shared edge P→Q through the centres C1, C2 (P = C1 − (C2 − C1)/2, Q = C2 + (C2 − C1)/2).
    const int i1 = pix(rng), j1 = pix(rng), i2 = pix(rng), j2 = pix(rng);
    if (i1 == i2 && j1 == j2) continue;
    const float c1x = fl(i1) + 0.5f, c1y = fl(j1) + 0.5f, c2x = fl(i2) + 0.5f, c2y = fl(j2) + 0.5f;
    const float px = c1x - 0.5f * (c2x - c1x), py = c1y - 0.5f * (c2y - c1y);
    const float qx = c2x + 0.5f * (c2x - c1x), qy = c2y + 0.5f * (c2y - c1y);
    // R and S on opposite sides of the line.
    const float nx = -(qy - py), ny = qx - px;
    const float mx = 0.5f * (px + qx), my = 0.5f * (py + qy);
    const float ra = std::fabs(jitter(rng)) * 0.1f + 0.2f, sa = std::fabs(jitter(rng)) * 0.1f + 0.2f;
    const float ja = jitter(rng) * 0.03f, jb = jitter(rng) * 0.03f;  // along the edge
    const float rx = mx + ra * nx + ja * (qx - px), ry = my + ra * ny + ja * (qy - py);
    const float sx = mx - sa * nx + jb * (qx - px), sy = my - sa * ny + jb * (qy - py);
    std::vector<Vec3> p;
    if (n % 2) add_px(p, px, py, qx, qy, rx, ry);
    else add_px(p, qx, qy, px, py, rx, ry);
    if (n % 3) add_px(p, qx, qy, px, py, sx, sy);
    else add_px(p, px, py, qx, qy, sx, sy);
    R::RefStats st;
    const auto frags = R::rasterize(p, m, W, H, &st);
    const auto counts = R::pixel_counts(frags, W, H);
    for (uint32_t c : counts) ASSERT_LE(c, 1u) << "case " << n;
    if (st.setup_triangles == 2 && st.clipped == 0) {
      EXPECT_EQ(count_at(counts, W, i1, j1), 1u) << "case " << n;
      EXPECT_EQ(count_at(counts, W, i2, j2), 1u) << "case " << n;
    }
  }
}

TEST(ReferenceRaster, JitteredGridCoversScreenExactlyOnce) {
  const int W = 96, H = 80;
  const glm::mat4 m = R::pixel_matrix(W, H);
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> jit(-0.2f, 0.2f);  // quads stay convex
  std::uniform_int_distribution<int> coin(0, 1);
  const int nx = 17, ny = 15;
  const float cell = 7.3f;
  std::vector<Vec3> grid;
  for (int b = 0; b <= ny; ++b)
    for (int a = 0; a <= nx; ++a) {
      const bool border = a == 0 || b == 0 || a == nx || b == ny;
      const float x = -8.0f + fl(a) * cell + (border ? 0.0f : jit(rng) * cell);
      const float y = -9.0f + fl(b) * cell + (border ? 0.0f : jit(rng) * cell);
      grid.push_back({x, y, 0.25f + 0.01f * static_cast<float>(a)});
    }
  auto g = [&](int a, int b) { return grid[static_cast<size_t>(b) * (nx + 1) + static_cast<size_t>(a)]; };
  std::vector<Vec3> p;
  for (int b = 0; b < ny; ++b)
    for (int a = 0; a < nx; ++a) {
      const Vec3 v00 = g(a, b), v10 = g(a + 1, b), v01 = g(a, b + 1), v11 = g(a + 1, b + 1);
      std::array<std::array<Vec3, 3>, 2> t;
      if (coin(rng)) t = {{{v00, v10, v11}, {v00, v11, v01}}};
      else t = {{{v00, v10, v01}, {v10, v11, v01}}};
      for (auto& tri : t) {
        if (coin(rng)) std::swap(tri[1], tri[2]);  // random winding
        add_world(p, tri[0], tri[1], tri[2]);
      }
    }
  R::RefStats st;
  const auto frags = R::rasterize(p, m, W, H, &st);
  EXPECT_EQ(st.triangles, static_cast<uint32_t>(2 * nx * ny));
  EXPECT_EQ(st.clipped + st.culled + st.nan, 0u);
  const auto counts = R::pixel_counts(frags, W, H);
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) ASSERT_EQ(count_at(counts, W, i, j), 1u) << i << "," << j;
}

// A fan around a centre at an odd sub-pixel position. Every pixel whose centre is strictly inside
// the fan polygon (including on the spokes) is covered exactly once, nothing outside is covered.
void check_fan(int N, bool spokes_through_centres, uint32_t seed) {
  const int W = 256, H = 256;
  const glm::mat4 m = R::pixel_matrix(W, H);
  const float cx = 100.37f, cy = 80.61f;
  const double Cx = std::rint(static_cast<double>(cx) * 256.0), Cy = std::rint(static_cast<double>(cy) * 256.0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> rad(40.0, 60.0);
  std::vector<std::array<double, 2>> outer;  // fixed point
  for (int k = 0; k < N; ++k) {
    const double ang = 2.0 * std::numbers::pi * k / N + 0.1;
    const double r = rad(rng);
    if (spokes_through_centres && k % 2 == 0) {
      // Through the pixel centre nearest to C + (r/2)·dir: the outer vertex is C + 2·(P − C).
      const double qx = std::floor((cx + 0.5 * r * std::cos(ang))) * 256.0 + 128.0;
      const double qy = std::floor((cy + 0.5 * r * std::sin(ang))) * 256.0 + 128.0;
      outer.push_back({2.0 * qx - Cx, 2.0 * qy - Cy});
    } else {
      outer.push_back({std::rint((cx + r * std::cos(ang)) * 256.0), std::rint((cy + r * std::sin(ang)) * 256.0)});
    }
  }
  std::vector<Vec3> p;
  for (int k = 0; k < N; ++k) {
    const auto& a = outer[static_cast<size_t>(k)];
    const auto& b = outer[static_cast<size_t>((k + 1) % N)];
    // Alternate the winding and the position of the shared centre within the triangle.
    const Vec3 c{cx, cy, 0.5f};
    const Vec3 va{static_cast<float>(a[0] / 256.0), static_cast<float>(a[1] / 256.0), 0.5f};
    const Vec3 vb{static_cast<float>(b[0] / 256.0), static_cast<float>(b[1] / 256.0), 0.5f};
    switch (k % 3) {
      case 0: add_world(p, c, va, vb); break;
      case 1: add_world(p, vb, c, va); break;
      default: add_world(p, va, c, vb); break;
    }
  }
  R::RefStats st;
  const auto tris = R::setup(p, m, W, H, &st);
  ASSERT_EQ(st.setup_triangles, static_cast<uint32_t>(N));
  for (const auto& t : tris) {  // the shared centre snapped as expected
    bool found = false;
    for (const auto& v : t.vtx) found = found || (v.X == static_cast<int32_t>(Cx) && v.Y == static_cast<int32_t>(Cy));
    EXPECT_TRUE(found);
  }
  const auto counts = R::pixel_counts(R::rasterize(p, m, W, H, nullptr), W, H);
  // Classify centres with exact integer arithmetic against the outer boundary (a star-shaped
  // polygon around C): inside iff within the wedge's triangle; on the outer edge → don't care.
  size_t inside_pixels = 0;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      const int64_t PX = 256 * int64_t(i) + 128, PY = 256 * int64_t(j) + 128;
      int state = 0;  // 0 outside, 1 inside (incl. spokes), 2 on the outer boundary
      for (int k = 0; k < N && state == 0; ++k) {
        const int64_t ax = static_cast<int64_t>(outer[static_cast<size_t>(k)][0]);
        const int64_t ay = static_cast<int64_t>(outer[static_cast<size_t>(k)][1]);
        const int64_t bx = static_cast<int64_t>(outer[static_cast<size_t>((k + 1) % N)][0]);
        const int64_t by = static_cast<int64_t>(outer[static_cast<size_t>((k + 1) % N)][1]);
        const int64_t c_x = static_cast<int64_t>(Cx), c_y = static_cast<int64_t>(Cy);
        auto e = [](int64_t x0, int64_t y0, int64_t x1, int64_t y1, int64_t x, int64_t y) {
          return (x1 - x0) * (y - y0) - (y1 - y0) * (x - x0);
        };
        int64_t e0 = e(c_x, c_y, ax, ay, PX, PY), e1 = e(ax, ay, bx, by, PX, PY), e2 = e(bx, by, c_x, c_y, PX, PY);
        if (e(c_x, c_y, ax, ay, bx, by) < 0) { e0 = -e0; e1 = -e1; e2 = -e2; }
        if (e0 >= 0 && e1 >= 0 && e2 >= 0) state = (e1 == 0) ? 2 : 1;
      }
      const uint32_t n = count_at(counts, W, i, j);
      ASSERT_LE(n, 1u) << i << "," << j;
      if (state == 1) {
        ++inside_pixels;
        EXPECT_EQ(n, 1u) << i << "," << j;
      } else if (state == 0) {
        EXPECT_EQ(n, 0u) << i << "," << j;
      }
    }
  EXPECT_GT(inside_pixels, 1000u);
  EXPECT_EQ(count_at(counts, W, 100, 80), 1u);
}

TEST(ReferenceRaster, FanAroundOddSubpixelCentre) {
  check_fan(7, false, 1);
  check_fan(7, true, 2);
  check_fan(16, true, 3);
  check_fan(31, true, 4);
}

// ---- closed meshes -----------------------------------------------------------------------------

std::vector<Vec3> octahedron(Vec3 c, float r) {
  std::vector<Vec3> p;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      for (int sz = -1; sz <= 1; sz += 2) {
        const Vec3 a{c.x + fl(sx) * r, c.y, c.z}, b{c.x, c.y + fl(sy) * r, c.z}, d{c.x, c.y, c.z + fl(sz) * r};
        if (sx * sy * sz > 0) add_world(p, a, b, d);
        else add_world(p, a, d, b);
      }
  return p;
}

// An axis-aligned cube [−1, 1]³ · s + c with n×n quads per face (n a power of two so that shared
// edge vertices are bit-identical), counter-clockwise seen from outside.
std::vector<Vec3> subdivided_cube(int n, Vec3 c, float s) {
  std::vector<Vec3> p;
  auto g = [n](int k) { return -1.0f + 2.0f * static_cast<float>(k) / static_cast<float>(n); };
  // Face: normal axis `ax` with sign `sg`; tangent axes (ua, va) with u × v = normal.
  struct Face { int ax, sg, ua, va; bool flip; };
  const Face faces[6] = {{0, 1, 1, 2, false}, {0, -1, 1, 2, true}, {1, 1, 2, 0, false},
                         {1, -1, 2, 0, true}, {2, 1, 0, 1, false}, {2, -1, 0, 1, true}};
  for (const Face& f : faces)
    for (int b = 0; b < n; ++b)
      for (int a = 0; a < n; ++a) {
        auto vert = [&](int ka, int kb) {
          float q[3];
          q[f.ax] = static_cast<float>(f.sg);
          q[f.ua] = g(ka);
          q[f.va] = g(kb);
          return Vec3{c.x + s * q[0], c.y + s * q[1], c.z + s * q[2]};
        };
        const Vec3 v00 = vert(a, b), v10 = vert(a + 1, b), v11 = vert(a + 1, b + 1), v01 = vert(a, b + 1);
        if (!f.flip) {
          add_world(p, v00, v10, v11);
          add_world(p, v00, v11, v01);
        } else {
          add_world(p, v00, v11, v10);
          add_world(p, v00, v01, v11);
        }
      }
  return p;
}

void check_closed(const std::vector<Vec3>& mesh, bool convex, const char* name) {
  strata::Camera cam;
  cam.eye = {2.3f, 1.7f, 3.1f};
  cam.target = {0.05f, -0.03f, 0.02f};
  cam.fov_y_deg = 50.0f;
  cam.near = 0.5f;
  cam.far = 20.0f;
  const int W = 160, H = 120;
  const glm::mat4 m = R::view_projection(cam, W, H);
  R::RefStats st;
  const auto frags = R::rasterize(mesh, m, W, H, &st);
  EXPECT_EQ(st.clipped + st.culled + st.nan + st.degenerate, 0u) << name;
  std::vector<R::RefFragment> front, back;
  for (const auto& f : frags) (f.back_facing ? back : front).push_back(f);
  const auto cf = R::pixel_counts(front, W, H), cb = R::pixel_counts(back, W, H);
  size_t area = 0;
  for (size_t k = 0; k < cf.size(); ++k) {
    ASSERT_EQ(cf[k], cb[k]) << name << " pixel " << k % W << "," << k / W;
    if (convex) {
      ASSERT_LE(cf[k], 1u) << name << " pixel " << k % W << "," << k / W;
    }
    if (cf[k]) ++area;
  }
  EXPECT_GT(area, 1500u) << name;
  EXPECT_GE(cf[static_cast<size_t>(H / 2) * W + W / 2], 1u) << name;
  // Front faces are nearer than back faces at every pixel of a convex mesh.
  if (convex) {
    const auto kf = R::nearest_keys(front, W, H), kb = R::nearest_keys(back, W, H);
    for (size_t k = 0; k < kf.size(); ++k)
      if (cf[k]) {
        const float zf = std::bit_cast<float>(static_cast<uint32_t>(kf[k] >> 32));
        const float zb = std::bit_cast<float>(static_cast<uint32_t>(kb[k] >> 32));
        EXPECT_LE(zf, zb + 1e-6f) << name;
      }
  }
}

TEST(ReferenceRaster, ClosedMeshesCoverEachPixelOncePerSide) {
  check_closed(octahedron({0, 0, 0}, 1.2f), true, "octahedron");
  check_closed(subdivided_cube(4, {0, 0, 0}, 0.9f), true, "cube4");
  check_closed(subdivided_cube(8, {0.1f, -0.05f, 0.0f}, 0.8f), true, "cube8");
  std::vector<Vec3> two = subdivided_cube(4, {-0.4f, 0, 0}, 0.6f);
  const std::vector<Vec3> other = octahedron({0.5f, 0.2f, -0.6f}, 0.9f);
  two.insert(two.end(), other.begin(), other.end());
  check_closed(two, false, "cube+octahedron");
}

// ---- §3: snapping ------------------------------------------------------------------------------

TEST(ReferenceRaster, SubpixelSnapping) {
  const int W = 64, H = 64;
  const glm::mat4 m = R::pixel_matrix(W, H);
  struct Case { float x; int32_t X; };
  const Case cases[] = {
      {10.4999f, 2688},        // 2687.97 → 2688
      {10.5001f, 2688},        // 2688.03 → 2688
      {10.498f, 2687},         // 2687.488 → 2687
      {10.5019f, 2688},        // 2688.486 → 2688
      {10.5021f, 2689},        // 2688.538 → 2689
      {10.498046875f, 2688},   // 2687.5 → ties to even: 2688
      {10.501953125f, 2688},   // 2688.5 → 2688
      {10.505859375f, 2690},   // 2689.5 → 2690
      {-0.001953125f, 0},      // −0.5 → −0 → 0
      {-0.005859375f, -2},     // −1.5 → −2
  };
  for (const Case& c : cases) {
    std::vector<Vec3> p;
    add_px(p, c.x, 2.0f, c.x, 30.0f, 25.0f, 16.25f);
    const auto tris = R::setup(p, m, W, H, nullptr);
    ASSERT_EQ(tris.size(), 1u);
    int hits = 0;
    for (const auto& v : tris[0].vtx)
      if (v.Y == 512 || v.Y == 7680) {
        EXPECT_EQ(v.X, c.X) << "x_px = " << c.x;
        ++hits;
      }
    EXPECT_EQ(hits, 2);
    for (const auto& v : tris[0].vtx)
      if (v.Y != 512 && v.Y != 7680) {
        EXPECT_EQ(v.X, 6400);
        EXPECT_EQ(v.Y, 4160);
      }
  }
  // The snapped left edge decides column 10: on the edge (X = 2688, x = 10.5) it is covered.
  for (const Case& c : {Case{10.5019f, 1}, Case{10.5021f, 0}, Case{10.4999f, 1}, Case{10.4980f, 1}}) {
    std::vector<Vec3> p;
    add_px(p, c.x, 2.0f, c.x, 30.0f, 25.0f, 16.25f);
    const PixelSet s = covered(R::rasterize(p, m, W, H, nullptr));
    EXPECT_EQ(s.count({10, 16}), static_cast<size_t>(c.X)) << "x_px = " << c.x;
    EXPECT_EQ(s.count({9, 16}), 0u);
  }
  // y snaps the same way (y down).
  std::vector<Vec3> p;
  add_px(p, 3.0f, 7.498046875f, 30.0f, 7.501953125f, 12.0f, 20.0f);
  const auto tris = R::setup(p, m, W, H, nullptr);
  ASSERT_EQ(tris.size(), 1u);
  std::set<int32_t> ys;
  for (const auto& v : tris[0].vtx) ys.insert(v.Y);
  EXPECT_EQ(ys, (std::set<int32_t>{1920, 5120}));  // 1919.5 → 1920, 1920.5 → 1920, 20 → 5120
}

// ---- §2: clipping ------------------------------------------------------------------------------

TEST(ReferenceRaster, SutherlandHodgmanOrderAndBarycentrics) {
  const float gx = R::guard_band_x(64), gy = R::guard_band_y(64);
  EXPECT_EQ(gx, 512.0f);
  R::ClipVertex tri[3];
  tri[0].c = {-1000.0f, 0.0f, 0.0f, 1.0f};
  tri[1].c = {0.0f, 100.0f, 0.0f, 1.0f};
  tri[1].u = 1.0f;
  tri[2].c = {0.0f, -100.0f, 0.0f, 1.0f};
  tri[2].v = 1.0f;
  std::vector<R::ClipVertex> out;
  ASSERT_EQ(R::clip_triangle(tri, gx, gy, out), R::ClipOutcome::Clipped);
  // Left plane d = x + 512: d0 = −488, d1 = d2 = 512. Walk 0→1 (emit I01), 1→2 (emit v1),
  // 2→0 (emit v2, I20): [I01, v1, v2, I20]. Each intersection is interpolated from its inside end:
  // I01 = v1 + t10·(v0 − v1), t10 = d1/(d1 − d0); I20 = v2 + t20·(v0 − v2), t20 = d2/(d2 − d0).
  ASSERT_EQ(out.size(), 4u);
  const float t10 = 512.0f / (512.0f + 488.0f);
  EXPECT_EQ(out[0].c.x, rmul(t10, -1000.0f));
  EXPECT_EQ(out[0].c.y, 100.0f + rmul(t10, -100.0f));
  EXPECT_EQ(out[0].u, 1.0f - t10);
  EXPECT_EQ(out[0].v, 0.0f);
  EXPECT_EQ(out[1].c.y, 100.0f);
  EXPECT_EQ(out[2].c.y, -100.0f);
  const float t20 = 512.0f / (512.0f + 488.0f);
  EXPECT_EQ(out[3].c.x, rmul(t20, -1000.0f));
  EXPECT_EQ(out[3].c.y, -100.0f + rmul(t20, 100.0f));
  EXPECT_EQ(out[3].u, 0.0f);
  EXPECT_EQ(out[3].v, 1.0f - t20);
  // The superseded walk-direction rule computes I01 from v0 instead.
  std::vector<R::ClipVertex> walk;
  ASSERT_EQ(R::clip_triangle(tri, gx, gy, walk, R::ClipInterpolation::AlongWalk), R::ClipOutcome::Clipped);
  ASSERT_EQ(walk.size(), 4u);
  const float t01 = -488.0f / (-488.0f - 512.0f);
  EXPECT_EQ(walk[0].c.x, -1000.0f + rmul(t01, 1000.0f));
  EXPECT_EQ(walk[0].c.y, rmul(t01, 100.0f));
  EXPECT_EQ(walk[0].u, t01);
  EXPECT_EQ(walk[3].c.x, out[3].c.x);  // I20 is walked from its inside end anyway
  EXPECT_NEAR(out[0].c.x, -512.0, 1e-3);
  EXPECT_NEAR(out[3].c.x, -512.0, 1e-3);

  // Fully outside one plane: culled. All inside: unchanged.
  R::ClipVertex far_tri[3];
  for (int k = 0; k < 3; ++k) far_tri[k].c = {0.1f * fl(k), 0.0f, 2.0f, 1.0f};
  EXPECT_EQ(R::clip_triangle(far_tri, gx, gy, out), R::ClipOutcome::Culled);
  EXPECT_TRUE(out.empty());
  R::ClipVertex in_tri[3];
  for (int k = 0; k < 3; ++k) in_tri[k].c = {0.1f * fl(k), 0.2f, 0.3f, 1.0f};
  EXPECT_EQ(R::clip_triangle(in_tri, gx, gy, out), R::ClipOutcome::Inside);
  EXPECT_EQ(out.size(), 3u);
}

strata::Camera forward_camera() {
  strata::Camera cam;
  cam.eye = {0, 0, 0};
  cam.target = {0, 0, -1};
  cam.up = {0, 1, 0};
  cam.fov_y_deg = 60.0f;
  cam.near = 0.5f;
  cam.far = 50.0f;
  return cam;
}

TEST(ReferenceRaster, TriangleCrossingTheNearPlane) {
  const int W = 128, H = 128;
  const glm::mat4 m = R::view_projection(forward_camera(), W, H);
  std::vector<Vec3> p;
  add_world(p, {-1.0f, -1.0f, -3.0f}, {1.0f, -1.0f, -3.0f}, {0.0f, -0.5f, 1.0f});  // third behind the eye
  R::RefStats st;
  const auto frags = R::rasterize(p, m, W, H, &st);
  EXPECT_EQ(st.triangles, 1u);
  EXPECT_EQ(st.clipped, 1u);
  EXPECT_EQ(st.culled, 0u);
  EXPECT_EQ(st.setup_triangles, 2u);  // near plane: a quad, fanned into 2 triangles
  ASSERT_GT(frags.size(), 100u);
  float zmin = 1.0f, zmax = 0.0f;
  for (const auto& f : frags) {
    EXPECT_EQ(f.prim, 0u);
    EXPECT_GE(f.z, 0.0f);
    EXPECT_LE(f.z, 1.0f);
    EXPECT_GE(f.u, -1e-4f);
    EXPECT_GE(f.v, -1e-4f);
    EXPECT_LE(f.u + f.v, 1.0f + 1e-4f);
    zmin = std::min(zmin, f.z);
    zmax = std::max(zmax, f.z);
  }
  EXPECT_LT(zmin, zmax);
  // The two vertices made by the near plane have window depth 0 (clip z = −w).
  size_t on_near = 0;
  std::set<std::pair<int32_t, int32_t>> seen;
  for (const auto& t : R::setup(p, m, W, H, nullptr))
    for (const auto& v : t.vtx)
      if (seen.insert({v.X, v.Y}).second && std::fabs(v.z) < 1e-5f) ++on_near;
  EXPECT_EQ(on_near, 2u);
  EXPECT_EQ(seen.size(), 4u);
  const auto counts = R::pixel_counts(frags, W, H);
  for (uint32_t c : counts) EXPECT_LE(c, 1u);  // the two fan triangles do not overlap
  // The bottom row under the near-plane cut is covered; u, v, z agree with the pixel rays.
  EXPECT_GE(count_at(counts, W, W / 2, H - 1), 1u);
  check_against_rays(p, m, W, H, 1e-4, 1e-5);
}

TEST(ReferenceRaster, TriangleBehindTheCameraOrBeyondFarIsCulled) {
  const int W = 64, H = 64;
  const glm::mat4 m = R::view_projection(forward_camera(), W, H);
  std::vector<Vec3> p;
  add_world(p, {-1.0f, -1.0f, 2.0f}, {1.0f, -1.0f, 2.0f}, {0.0f, 1.0f, 3.0f});       // behind the eye
  add_world(p, {-1.0f, -1.0f, -60.0f}, {1.0f, -1.0f, -60.0f}, {0.0f, 1.0f, -70.0f});  // beyond far
  add_world(p, {-1.0f, -1.0f, -0.2f}, {1.0f, -1.0f, -0.3f}, {0.0f, 1.0f, -0.4f});     // before near
  R::RefStats st;
  const auto frags = R::rasterize(p, m, W, H, &st);
  EXPECT_TRUE(frags.empty());
  EXPECT_EQ(st.triangles, 3u);
  EXPECT_EQ(st.culled, 3u);
  EXPECT_EQ(st.clipped, 0u);
  EXPECT_EQ(st.setup_triangles, 0u);
}

std::vector<Vec3> huge_quad() {
  // Two triangles of a quad ±1e5 pixels around the image: far beyond the ±16384 guard band. The
  // shared diagonal x = y runs through the pixel centres (i, i).
  std::vector<Vec3> p;
  add_px(p, -1.0e5f, -1.0e5f, -1.0e5f, 1.0e5f, 1.0e5f, 1.0e5f);
  add_px(p, -1.0e5f, -1.0e5f, 1.0e5f, 1.0e5f, 1.0e5f, -1.0e5f);
  return p;
}

TEST(ReferenceRaster, HugeTrianglesAreGuardBandClipped) {
  const int W = 64, H = 48;
  const glm::mat4 m = R::pixel_matrix(W, H);
  const std::vector<Vec3> p = huge_quad();
  R::RefStats st;
  const auto frags = R::rasterize(p, m, W, H, &st);
  EXPECT_EQ(st.clipped, 2u);
  EXPECT_EQ(st.culled, 0u);
  for (const auto& t : R::setup(p, m, W, H, nullptr))
    for (const auto& v : t.vtx) {
      EXPECT_LE(std::fabs(v.x_px - 0.5f * fl(W)), 16384.0f * (1.0f + 1e-5f));
      EXPECT_LE(std::fabs(v.y_px - 0.5f * fl(H)), 16384.0f * (1.0f + 1e-5f));
    }
  const auto counts = R::pixel_counts(frags, W, H);
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) EXPECT_EQ(count_at(counts, W, i, j), 1u) << i << "," << j;
  // One single triangle far beyond the screen on all sides covers each pixel exactly once.
  std::vector<Vec3> q;
  add_px(q, -3.0e5f, -2.0e5f, 2.0e5f, 4.0e5f, 3.0e5f, -3.0e5f, 0.3f);
  const auto fq = R::rasterize(q, m, W, H, &st);
  EXPECT_EQ(st.clipped, 1u);
  for (uint32_t c : R::pixel_counts(fq, W, H)) EXPECT_EQ(c, 1u);
  for (const auto& f : fq) EXPECT_NEAR(f.z, 0.3f, 1e-6f);
}

// Why §2 interpolates from the inside end: with the walk-direction rule a + t·(b − a),
// t = d(a)/(d(a) − d(b)) (an earlier draft), the two triangles of the huge quad walk the shared
// diagonal in opposite directions, get intersection points an ulp apart, snap them differently,
// and every pixel centre on the diagonal is covered twice. From the inside end they are identical.
TEST(ReferenceRaster, ClippedSharedEdgeIsIndependentOfWalkDirection) {
  const int W = 64, H = 48;
  const glm::mat4 m = R::pixel_matrix(W, H);
  const std::vector<Vec3> p = huge_quad();
  const R::RefOptions along{R::ClipInterpolation::AlongWalk};
  const auto contract = R::setup(p, m, W, H, nullptr);
  const auto walk = R::setup(p, m, W, H, nullptr, along);
  // The diagonal's clipped end points as seen by each source triangle.
  auto diagonal_ends = [](const std::vector<R::RefTriangle>& tris, uint32_t prim) {
    std::set<std::pair<int32_t, int32_t>> ends;
    for (const auto& t : tris)
      if (t.prim == prim)
        for (const auto& v : t.vtx)
          if (std::fabs(v.x_px - v.y_px) < 0.5f) ends.insert({v.X, v.Y});
    return ends;
  };
  EXPECT_EQ(diagonal_ends(contract, 0), diagonal_ends(contract, 1));
  EXPECT_EQ(diagonal_ends(contract, 0).size(), 2u);
  EXPECT_NE(diagonal_ends(walk, 0), diagonal_ends(walk, 1));
  size_t twice = 0;
  for (uint32_t c : R::pixel_counts(R::rasterize(p, m, W, H, nullptr, along), W, H)) twice += c == 2;
  EXPECT_GT(twice, 0u);
}

// A floor under the camera that extends behind it: many triangles cross the near plane and share
// clipped edges; every pixel of the floor is covered exactly once.
TEST(ReferenceRaster, FloorCrossingTheNearPlane) {
  strata::Camera cam;
  cam.eye = {0.13f, 1.0f, 0.07f};
  cam.target = {0.0f, 0.2f, -1.0f};
  cam.fov_y_deg = 70.0f;
  cam.near = 0.5f;
  cam.far = 200.0f;
  const int W = 160, H = 120;
  const glm::mat4 m = R::view_projection(cam, W, H);
  std::vector<Vec3> p;
  const int n = 24;
  auto g = [](int k) { return -12.0f + 1.0f * static_cast<float>(k); };
  for (int b = 0; b < n; ++b)
    for (int a = 0; a < n; ++a) {
      const Vec3 v00{g(a), 0.0f, g(b)}, v10{g(a + 1), 0.0f, g(b)}, v01{g(a), 0.0f, g(b + 1)},
          v11{g(a + 1), 0.0f, g(b + 1)};
      add_world(p, v00, v01, v11);  // counter-clockwise seen from above (+y)
      add_world(p, v00, v11, v10);
    }
  R::RefStats st;
  const auto frags = R::rasterize(p, m, W, H, &st);
  EXPECT_GT(st.clipped, 10u);
  EXPECT_GT(st.culled, 10u);
  for (const auto& f : frags) EXPECT_FALSE(f.back_facing);
  const auto counts = R::pixel_counts(frags, W, H);
  for (uint32_t c : counts) EXPECT_LE(c, 1u);
  for (int j = H / 2 + 10; j < H; ++j)  // well below the horizon: all floor
    for (int i = 0; i < W; ++i) EXPECT_EQ(count_at(counts, W, i, j), 1u) << i << "," << j;
}

TEST(ReferenceRaster, BoundingBoxAndDroppedTriangles) {
  const int W = 64, H = 64;
  const glm::mat4 m = R::pixel_matrix(W, H);
  {  // box of pixel centres: vertices at x ∈ [2.5, 9.5], y ∈ [3.2, 7.9] → i ∈ [2, 9], j ∈ [3, 7]
    std::vector<Vec3> p;
    add_px(p, 2.5f, 3.2f, 9.5f, 5.0f, 4.0f, 7.9f);
    R::RefStats st;
    const auto tris = R::setup(p, m, W, H, &st);
    ASSERT_EQ(tris.size(), 1u);
    EXPECT_EQ(st.setup_triangles, 1u);
    EXPECT_EQ(tris[0].bbox[0], 2);
    EXPECT_EQ(tris[0].bbox[1], 3);
    EXPECT_EQ(tris[0].bbox[2], 9);
    EXPECT_EQ(tris[0].bbox[3], 7);
  }
  {  // clamped to the image
    std::vector<Vec3> p;
    add_px(p, -20.0f, -30.0f, 100.0f, 5.0f, 4.0f, 90.0f);
    const auto tris = R::setup(p, m, W, H, nullptr);
    ASSERT_EQ(tris.size(), 1u);
    EXPECT_EQ(tris[0].bbox[0], 0);
    EXPECT_EQ(tris[0].bbox[1], 0);
    EXPECT_EQ(tris[0].bbox[2], W - 1);
    EXPECT_EQ(tris[0].bbox[3], H - 1);
  }
  {  // a small triangle between pixel centres: its box holds no centre, it is dropped uncounted
    std::vector<Vec3> p;
    add_px(p, 10.6f, 10.6f, 11.4f, 10.7f, 10.8f, 11.45f);
    R::RefStats st;
    EXPECT_TRUE(R::setup(p, m, W, H, &st).empty());
    EXPECT_EQ(st.setup_triangles, 0u);
    EXPECT_EQ(st.degenerate, 0u);
  }
  {  // a degenerate triangle counts as degenerate even when its box is empty too
    std::vector<Vec3> p;
    add_px(p, 10.6f, 10.6f, 10.8f, 10.8f, 11.0f, 11.0f);
    R::RefStats st;
    EXPECT_TRUE(R::setup(p, m, W, H, &st).empty());
    EXPECT_EQ(st.degenerate, 1u);
  }
}

TEST(ReferenceRaster, OffscreenTriangleInsideTheGuardBand) {
  const int W = 64, H = 64;
  const glm::mat4 m = R::pixel_matrix(W, H);
  std::vector<Vec3> p;
  add_px(p, -500.0f, 10.0f, -400.0f, 20.0f, -450.0f, 40.0f);  // left of the image, not clipped
  R::RefStats st;
  const auto frags = R::rasterize(p, m, W, H, &st);
  EXPECT_TRUE(frags.empty());
  EXPECT_EQ(st.clipped + st.culled + st.degenerate, 0u);
  EXPECT_EQ(st.setup_triangles, 0u);  // its clamped box holds no pixel centre: dropped
}

// ---- degenerate and non-finite input -----------------------------------------------------------

TEST(ReferenceRaster, DegenerateAndNonFinite) {
  const int W = 32, H = 32;
  const glm::mat4 m = R::pixel_matrix(W, H);
  std::vector<Vec3> p;
  add_px(p, 1.0f, 1.0f, 5.0f, 5.0f, 9.0f, 9.0f);        // 0: collinear
  add_px(p, 4.0f, 4.0f, 4.001f, 4.0f, 4.0f, 4.001f);    // 1: collapses when snapped
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  add_px(p, nan, 1.0f, 20.0f, 1.0f, 10.0f, 20.0f);      // 2: NaN
  add_px(p, 1.0f, 1.0f, inf, 1.0f, 10.0f, 20.0f);       // 3: infinity
  add_px(p, 2.0f, 2.0f, 2.0f, 12.0f, 12.0f, 2.0f);      // 4: fine
  R::RefStats st;
  const auto frags = R::rasterize(p, m, W, H, &st);
  EXPECT_EQ(st.triangles, 5u);
  EXPECT_EQ(st.degenerate, 2u);
  EXPECT_EQ(st.nan, 2u);
  EXPECT_EQ(st.setup_triangles, 1u);
  EXPECT_EQ(st.clipped + st.culled, 0u);
  ASSERT_FALSE(frags.empty());
  for (const auto& f : frags) EXPECT_EQ(f.prim, 4u);
}

// §5: on a long sliver the float products (x1 − x0)(y2 − y0) and (x2 − x0)(y1 − y0) can round to
// the same value although the exact area is not 0. D therefore comes from the integer area2, and
// the sliver gets finite planes: a depth inside the triangle's depth range, finite u, v.
TEST(ReferenceRaster, SliverWithCancellingFloatProductsHasFinitePlanes) {
  const int W = 256, H = 256;
  const glm::mat4 m = R::pixel_matrix(W, H);
  std::vector<Vec3> p;
  add_px(p, -64498 / 256.0f, 7052 / 256.0f, 29758 / 256.0f, 42330 / 256.0f, -13210 / 256.0f, 26248 / 256.0f);
  R::RefStats st;
  const auto tris = R::setup(p, m, W, H, &st);
  ASSERT_EQ(tris.size(), 1u);
  EXPECT_EQ(st.degenerate, 0u);
  EXPECT_LT(tris[0].area2, 0);
  // the products in double differ but round to the same float: the cancellation D avoids
  const auto& v = tris[0].vtx;
  auto d = [](int32_t a, int32_t b) { return static_cast<double>(a - b) / 256.0; };
  const double p1 = d(v[1].X, v[0].X) * d(v[2].Y, v[0].Y), p2 = d(v[2].X, v[0].X) * d(v[1].Y, v[0].Y);
  EXPECT_NE(p1, p2);
  EXPECT_EQ(static_cast<float>(p1), static_cast<float>(p2));
  const auto frags = R::rasterize(p, m, W, H, nullptr);
  ASSERT_EQ(frags.size(), 1u);
  EXPECT_EQ(frags[0].x, 44);
  EXPECT_EQ(frags[0].y, 138);
  // add_px puts every vertex at window depth 0.5: the plane must reproduce it, not NaN → 0
  EXPECT_NEAR(frags[0].z, 0.5f, 1e-3f);
  EXPECT_TRUE(std::isfinite(frags[0].u));
  EXPECT_TRUE(std::isfinite(frags[0].v));
}

// ---- §5: depth and perspective-correct barycentrics ---------------------------------------------

TEST(ReferenceRaster, PerspectiveCorrectBarycentricsMatchRays) {
  strata::Camera cam;
  cam.eye = {0.3f, 0.2f, 4.0f};
  cam.target = {0.0f, 0.0f, 0.0f};
  cam.up = {0.0f, 1.0f, 0.0f};
  cam.fov_y_deg = 50.0f;
  cam.near = 0.5f;
  cam.far = 20.0f;
  const int W = 256, H = 192;
  const glm::mat4 m = R::view_projection(cam, W, H);
  std::vector<Vec3> p;
  add_world(p, {-1.2f, -0.8f, -0.5f}, {1.3f, -0.6f, 0.9f}, {0.1f, 1.1f, -2.0f});  // strongly slanted
  add_world(p, {-1.5f, 0.9f, 1.0f}, {-0.2f, 1.4f, -1.0f}, {-1.0f, -0.3f, 0.2f});  // the other winding
  const size_t n = check_against_rays(p, m, W, H, 1e-4, 2e-5);
  EXPECT_GT(n, 3000u);
  const auto frags = R::rasterize(p, m, W, H, nullptr);
  bool any_front = false, any_back = false;
  for (const auto& f : frags) (f.back_facing ? any_back : any_front) = true;
  EXPECT_TRUE(any_front);
  EXPECT_TRUE(any_back);
  // Perspective correction matters here: affine interpolation would be far off somewhere.
  check_against_rays(reversed(p), m, W, H, 1e-4, 2e-5);
}

TEST(ReferenceRaster, VertexBarycentricsAtPixelCentres) {
  // In pixel space (w = 1) u, v are affine: at a pixel centre that is a vertex they are exact.
  const int W = 32, H = 32;
  const glm::mat4 m = R::pixel_matrix(W, H);
  std::vector<Vec3> p;
  p.push_back({2.5f, 2.5f, 0.1f});
  p.push_back({2.5f, 20.5f, 0.4f});
  p.push_back({26.5f, 2.5f, 0.7f});
  for (int flip = 0; flip < 2; ++flip) {
    const auto frags = R::rasterize(flip ? reversed(p) : p, m, W, H, nullptr);
    bool found = false;
    for (const auto& f : frags) {
      if (f.x == 2 && f.y == 2) {  // vertex 0
        found = true;
        EXPECT_EQ(f.u, 0.0f);
        EXPECT_EQ(f.v, 0.0f);
        EXPECT_NEAR(f.z, 0.1f, 1e-6f);
      }
      if (f.x == 2 && f.y == 11) {  // halfway along the edge 0 → 1 (source vertex order)
        const float u = flip ? 0.0f : 0.5f, v = flip ? 0.5f : 0.0f;
        EXPECT_NEAR(f.u, u, 1e-6f);
        EXPECT_NEAR(f.v, v, 1e-6f);
      }
    }
    EXPECT_TRUE(found);
  }
}

// ---- §6: keys ----------------------------------------------------------------------------------

TEST(ReferenceRaster, KeysOrderByDepthThenPrimitive) {
  const int W = 32, H = 32;
  const glm::mat4 m = R::pixel_matrix(W, H);
  std::vector<Vec3> p;
  add_px(p, 1.0f, 1.0f, 1.0f, 20.0f, 20.0f, 1.0f, 0.75f);  // 0: far
  add_px(p, 1.0f, 1.0f, 1.0f, 20.0f, 20.0f, 1.0f, 0.25f);  // 1: near
  add_px(p, 1.0f, 1.0f, 1.0f, 20.0f, 20.0f, 1.0f, 0.25f);  // 2: coplanar with 1
  const auto frags = R::rasterize(p, m, W, H, nullptr);
  for (size_t k = 1; k < frags.size(); ++k) EXPECT_LE(frags[k - 1].prim, frags[k].prim);  // primitive order
  const auto keys = R::nearest_keys(frags, W, H);
  const auto counts = R::pixel_counts(frags, W, H);
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      const uint64_t k = keys[static_cast<size_t>(j) * W + static_cast<size_t>(i)];
      const uint32_t c = count_at(counts, W, i, j);
      if (c == 0) {
        EXPECT_EQ(k, ~0ull);
      } else {
        EXPECT_EQ(c, 3u);
        EXPECT_EQ(k & 0xFFFFFFFFu, 1u);
        EXPECT_EQ(static_cast<uint32_t>(k >> 32), std::bit_cast<uint32_t>(0.25f));
      }
    }
  R::RefFragment f;
  f.z = 0.5f;
  f.prim = 7;
  EXPECT_EQ(R::fragment_key(f), (uint64_t{0x3F000000u} << 32) | 7u);
}

}  // namespace
