// The device rasterizer against the scalar reference of docs/rasterization.md, and the
// properties every method relies on: watertight coverage, the fill rule, clipping, rejection.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <random>

#include "device_scene.hpp"
#include "reference_raster.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

using test::context;

Fragments device_fragments(const Scene& s, const glm::mat4& m) {
  Renderer r(context(), s);
  return r.fragments(test::with_matrix(m));
}

// The triangle (scene index) of a device fragment's key: its id is the key id.
uint32_t prim_of(const Fragments& f, uint64_t key) { return f.primitive_of_key.at(uint32_t(key & 0xffffffffu)); }

// Per pixel, the device's triangles in storage order.
std::vector<uint32_t> prims_at(const Fragments& f, size_t p) {
  std::vector<uint32_t> out;
  for (uint32_t k = 0; k < f.count[p]; ++k) out.push_back(prim_of(f, f.key[f.offset[p] + k]));
  return out;
}

float key_depth(uint64_t key) {
  uint32_t bits = uint32_t(key >> 32);
  float z;
  std::memcpy(&z, &bits, 4);
  return z;
}

// Depth tolerance: kernel and reference evaluate the same binary32 formula in the same order
// without contraction, so they agree bit for bit; 1e-6 (a few ulps at depth ~0.9) only leaves
// room for a device compiler that reassociates.
constexpr float kDepthTolerance = 1e-6f;

struct Comparison {
  size_t pixels_differing_coverage = 0;
  float max_depth_error = 0;
};

Comparison compare_with_reference(const std::vector<Vec3>& positions, const glm::mat4& m, int w, int h,
                                  ref::RefStats* ref_stats, FrameStats* dev_stats) {
  Scene s = test::triangle_scene(positions, w, h);
  Fragments f = device_fragments(s, m);
  ref::RefOptions opt;
  opt.clip = ref::ClipInterpolation::FromInside;
  auto rf = ref::rasterize(positions, m, w, h, ref_stats, opt);
  std::vector<std::vector<std::pair<uint32_t, float>>> per_pixel(size_t(w) * h);
  for (const auto& fr : rf) per_pixel[size_t(fr.y) * w + fr.x].push_back({fr.prim, fr.z});
  const std::vector<uint32_t> ids = key_ids(s);
  Comparison c;
  for (size_t p = 0; p < per_pixel.size(); ++p) {
    auto& want = per_pixel[p];
    // the device stores a pixel's fragments in key-id order (docs/rasterization.md §6), the
    // reference makes them in primitive order; a pixel belongs to one fan triangle of a
    // primitive, so the reference's sequence in key-id order is the device's
    std::stable_sort(want.begin(), want.end(), [&](const auto& a, const auto& b) { return ids[a.first] < ids[b.first]; });
    auto got = prims_at(f, p);
    bool same = got.size() == want.size();
    for (size_t k = 0; same && k < got.size(); ++k) same = got[k] == want[k].first;
    if (!same) {
      ++c.pixels_differing_coverage;
      continue;
    }
    for (size_t k = 0; k < got.size(); ++k)
      c.max_depth_error = std::max(c.max_depth_error, std::abs(key_depth(f.key[f.offset[p] + k]) - want[k].second));
  }
  if (dev_stats) *dev_stats = f.stats;
  return c;
}

TEST(Raster, MatchesReferenceOnRandomScenes) {
  const int w = 320, h = 240;
  for (uint32_t seed : {1u, 2u, 3u}) {
    auto pos = test::random_triangles(seed, 300);
    auto m = ref::view_projection(test::camera_for_random(), w, h);
    ref::RefStats rs;
    FrameStats ds;
    Comparison c = compare_with_reference(pos, m, w, h, &rs, &ds);
    EXPECT_EQ(c.pixels_differing_coverage, 0u) << "seed " << seed;
    EXPECT_LE(c.max_depth_error, kDepthTolerance) << "seed " << seed;
    EXPECT_EQ(ds.clipped, rs.clipped);
    EXPECT_EQ(ds.culled, rs.culled);
    EXPECT_EQ(ds.degenerate, rs.degenerate);
    EXPECT_GT(ds.clipped + ds.culled, 0u) << "the random scene should exercise clipping";
  }
}

TEST(Raster, MatchesReferenceAtOddSizesAndTileEdges) {
  // sizes that are not multiples of the 16-pixel tile, and one tile wide
  for (auto [w, h] : {std::pair{97, 61}, std::pair{16, 16}, std::pair{1, 1}, std::pair{513, 17}}) {
    auto pos = test::random_triangles(7, 120);
    auto m = ref::view_projection(test::camera_for_random(), w, h);
    Comparison c = compare_with_reference(pos, m, w, h, nullptr, nullptr);
    EXPECT_EQ(c.pixels_differing_coverage, 0u) << w << "x" << h;
    EXPECT_LE(c.max_depth_error, kDepthTolerance);
  }
}

// Triangles of a pixel or two, as a dense mesh far away makes them: the fragment lists count and
// fill a record whose box is at most 2×2 pixels of one tile from its pixel centres directly
// (kernels/tile.cl small_record), larger or tile-straddling ones by rows. Both must give the
// reference rasterizer's coverage and depths. Positions are in clip space (identity matrix, w =
// 1), a pixel 2/w wide; centres are random, so boxes of 1×1 up to 3×3 pixels (a quarter of the
// triangles three times as large) and ones across a tile edge all occur (checked below from the
// reference's fragments).
TEST(Raster, SmallTrianglesMatchReference) {
  const int w = 160, h = 96;
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> cx(-1.0f, 1.0f), off(-1.3f, 1.3f), z(-0.9f, 0.9f);
  std::vector<Vec3> pos;
  for (int t = 0; t < 4000; ++t) {
    const float x = cx(rng), y = cx(rng), d = z(rng), size = t % 4 == 0 ? 3.0f : 1.0f;  // a quarter larger
    for (int k = 0; k < 3; ++k)
      pos.push_back({x + size * off(rng) * 2.0f / w, y + size * off(rng) * 2.0f / h, d + 0.01f * off(rng)});
  }
  const glm::mat4 m(1.0f);
  Comparison c = compare_with_reference(pos, m, w, h, nullptr, nullptr);
  EXPECT_EQ(c.pixels_differing_coverage, 0u);
  EXPECT_LE(c.max_depth_error, kDepthTolerance);
  // the scene has both kinds: triangles whose covered pixels fit a 2×2 box in one tile (their
  // covered centres from setup's test, StSetupTri::centres: one wrong bit there fails the
  // comparison above), and others
  auto rf = ref::rasterize(pos, m, w, h, nullptr, ref::RefOptions{});
  std::map<uint32_t, std::array<int, 4>> box;  // per triangle: min x, min y, max x, max y of its fragments
  for (const auto& f : rf) {
    auto [it, fresh] = box.try_emplace(f.prim, std::array<int, 4>{f.x, f.y, f.x, f.y});
    auto& b = it->second;
    if (!fresh) b = {std::min(b[0], f.x), std::min(b[1], f.y), std::max(b[2], f.x), std::max(b[3], f.y)};
  }
  size_t small = 0, other = 0;
  for (const auto& [prim, b] : box) {
    const bool fits = b[2] - b[0] <= 1 && b[3] - b[1] <= 1 && b[0] / 16 == b[2] / 16 && b[1] / 16 == b[3] / 16;
    (fits ? small : other) += 1;
  }
  EXPECT_GT(small, 1000u);
  EXPECT_GT(other, 100u);
}

// Binning's tile lists hold, for every triangle, the tiles where each edge at the corner of the
// tile's part of the bounding box that maximises it is >= 0 (one tile, untested, for a box in one
// tile): setup's touch bits for spans of up to 2 × 2 tiles, binning's row intervals for larger
// ones (kernels/binning.cl touched_row). Counted here from the reference's edge equations tile by
// tile, for triangles from a few pixels to most of the image, some of them cut by its edges (the
// box clamped; all inside the guard band, so none is clipped), at a size that is not a whole
// number of tiles. Positions are in clip space (identity matrix, w = 1).
TEST(Raster, BinEntriesAreTheTilesEachEdgeReaches) {
  const int w = 333, h = 250;
  std::mt19937 rng(59);
  std::uniform_real_distribution<float> centre(-1.1f, 1.1f), off(-1.0f, 1.0f), z(-0.9f, 0.9f);
  std::vector<Vec3> pos;
  for (int t = 0; t < 400; ++t) {
    const float x = centre(rng), y = centre(rng), d = z(rng);
    const float size = t % 4 == 0 ? 0.8f : t % 4 == 1 ? 0.25f : t % 4 == 2 ? 0.08f : 0.03f;  // in clip units
    for (int k = 0; k < 3; ++k) pos.push_back({x + size * off(rng), y + size * off(rng), d});
  }
  const glm::mat4 m(1.0f);
  ref::RefStats rs;
  const auto tris = ref::setup(pos, m, w, h, &rs);
  ASSERT_EQ(rs.clipped + rs.culled, 0u) << "the scene is meant to stay inside the guard band";
  uint64_t want = 0;
  size_t multi = 0, large = 0, records = 0;
  for (const auto& t : tris) {
    // setup drops a small triangle (a box of at most 2 × 2 pixels, vertices less than 4 pixels
    // apart: edge steps below 1024 sub-pixels) that covers none of its box's pixel centres
    int64_t span_x = 0, span_y = 0;
    for (int e = 0; e < 3; ++e) span_x = std::max(span_x, std::abs(t.B[e])), span_y = std::max(span_y, std::abs(t.A[e]));
    if (t.bbox[2] - t.bbox[0] <= 1 && t.bbox[3] - t.bbox[1] <= 1 && span_x < 1024 && span_y < 1024) {
      bool covered = false;
      for (int j = t.bbox[1]; j <= t.bbox[3]; ++j)
        for (int i = t.bbox[0]; i <= t.bbox[2]; ++i) covered = covered || ref::covers(t, i, j);
      if (!covered) continue;
    }
    records += 1;
    const int tx0 = t.bbox[0] / 16, ty0 = t.bbox[1] / 16, tx1 = t.bbox[2] / 16, ty1 = t.bbox[3] / 16;
    if (tx0 == tx1 && ty0 == ty1) {
      want += 1;
      continue;
    }
    multi += 1;
    large += (tx1 - tx0 > 1 || ty1 - ty0 > 1) ? 1 : 0;
    for (int ty = ty0; ty <= ty1; ++ty)
      for (int tx = tx0; tx <= tx1; ++tx) {
        const int64_t x0 = std::max(t.bbox[0], tx * 16), x1 = std::min(t.bbox[2], tx * 16 + 15);
        const int64_t y0 = std::max(t.bbox[1], ty * 16), y1 = std::min(t.bbox[3], ty * 16 + 15);
        bool touched = true;
        for (int e = 0; e < 3; ++e)
          touched = touched && t.A[e] * (t.A[e] > 0 ? x1 : x0) + t.B[e] * (t.B[e] > 0 ? y1 : y0) + t.K[e] >= 0;
        want += touched ? 1 : 0;
      }
  }
  EXPECT_GT(multi, 100u);
  EXPECT_GT(large, 50u);
  Scene s = test::triangle_scene(pos, w, h);
  Renderer r(context(), s);
  const Frame f = r.render(test::with_matrix(m));
  EXPECT_EQ(f.stats.setup_triangles, records);
  EXPECT_EQ(f.stats.bin_entries, want);
}

// Long slivers reaching in from far outside the image (inside the guard band, so unclipped), their
// base a pixel or two long and about a pixel inside a border: their box, clamped to the image, is
// at most 2×2 pixels, while their vertices are thousands of pixels apart. Setup tests small boxes for a covered
// pixel centre before writing a record (kernels/setup.cl covers_a_centre); that test must not
// take such a triangle for a small one. Positions are in clip space (identity matrix, w = 1).
TEST(Raster, SliversFromOutsideTheImageKeepTheirBorderPixels) {
  const int w = 64, h = 48;
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Vec3> pos;
  for (int t = 0; t < 400; ++t) {
    // the apex 20..60 image-widths out (at most ~1900 pixels: inside the guard band) and level
    // with the base, the base 1..2.5 pixels long and 0.5..1.5 pixels inside one of the borders
    float far = 20.0f + 40.0f * u(rng), in = 0.5f + u(rng), len = 1.0f + 1.5f * u(rng), z = u(rng) - 0.5f;
    float a = 1.6f * u(rng) - 0.8f;
    float ix = -1.0f + 2.0f * in / float(w), iy = -1.0f + 2.0f * in / float(h);
    float lx = 2.0f * len / float(w), ly = 2.0f * len / float(h);
    // corner bases 0.5..0.9 pixels in, half as long: the clamped box is 2×2 at most
    float cx = -1.0f + (1.0f + 0.8f * u(rng)) / float(w), cy = -1.0f + (1.0f + 0.8f * u(rng)) / float(h);
    switch (t % 6) {
      case 0: pos.insert(pos.end(), {{-far, a + 0.5f * ly, z}, {ix, a + ly, z}, {ix, a, z}}); break;
      case 1: pos.insert(pos.end(), {{far, a + 0.5f * ly, z}, {-ix, a, z}, {-ix, a + ly, z}}); break;
      case 2: pos.insert(pos.end(), {{a + 0.5f * lx, -far, z}, {a, iy, z}, {a + lx, iy, z}}); break;
      case 3: pos.insert(pos.end(), {{a + 0.5f * lx, far, z}, {a + lx, -iy, z}, {a, -iy, z}}); break;
      // from far out beyond a corner, the base across the corner pixel: both edge steps and both
      // offsets are thousands of pixels (products beyond 32 bits)
      case 4: pos.insert(pos.end(), {{-far, -far, z}, {cx + 0.5f * lx, cy, z}, {cx, cy + 0.5f * ly, z}}); break;
      default: pos.insert(pos.end(), {{far, far, z}, {-cx - 0.5f * lx, -cy, z}, {-cx, -cy - 0.5f * ly, z}}); break;
    }
  }
  // big triangles with one corner just inside the image's corner: the clamped box is at most
  // 2×2, and the far edge is thousands of pixels from its pixels
  for (int t = 0; t < 40; ++t) {
    float far = 20.0f + 40.0f * u(rng), z = u(rng) - 0.5f;
    float cx = -1.0f + (1.0f + 0.8f * u(rng)) / float(w), cy = -1.0f + (1.0f + 0.8f * u(rng)) / float(h);
    if (t % 2) pos.insert(pos.end(), {{cx, cy, z}, {cx, -far, z}, {-far, cy, z}});
    else pos.insert(pos.end(), {{-cx, -cy, z}, {-cx, far, z}, {far, -cy, z}});
  }
  ref::RefStats rs;
  FrameStats ds;
  Comparison c = compare_with_reference(pos, glm::mat4(1.0f), w, h, &rs, &ds);
  EXPECT_EQ(c.pixels_differing_coverage, 0u);
  EXPECT_LE(c.max_depth_error, kDepthTolerance);
  EXPECT_EQ(ds.clipped, 0u) << "the slivers should stay inside the guard band";
  EXPECT_GT(ds.fragments, 200u) << "the slivers should cover pixels at the border";
}

// A fan of triangles around a centre at odd sub-pixel offsets: every pixel inside the fan's
// outline is covered exactly once, none outside.
TEST(Raster, FanIsWatertight) {
  const int w = 256, h = 256;
  const float cx = 100.37f, cy = 80.61f;
  std::vector<Vec3> pos;
  const int n = 13;
  for (int k = 0; k < n; ++k) {
    int k1 = (k + 1) % n;  // the last triangle closes the fan on the first one's vertex, bit for bit
    float a0 = 6.2831853f * float(k) / n, a1 = 6.2831853f * float(k1) / n;
    float r0 = 60.0f + 7.3f * float(k % 3), r1 = 60.0f + 7.3f * float(k1 % 3);
    // winding is irrelevant: back-facing triangles are re-oriented in setup
    pos.push_back({cx, cy, 0.5f});
    pos.push_back({cx + r0 * std::cos(a0), cy + r0 * std::sin(a0), 0.5f});
    pos.push_back({cx + r1 * std::cos(a1), cy + r1 * std::sin(a1), 0.5f});
  }
  Scene s = test::triangle_scene(pos, w, h);
  Fragments f = device_fragments(s, ref::pixel_matrix(w, h));
  auto rf = ref::rasterize(pos, ref::pixel_matrix(w, h), w, h);
  auto rc = ref::pixel_counts(rf, w, h);
  size_t inside = 0;
  for (size_t p = 0; p < f.count.size(); ++p) {
    ASSERT_LE(f.count[p], 1u) << "double coverage at pixel " << p % w << "," << p / w;
    ASSERT_EQ(f.count[p], rc[p]);
    int x = int(p % w), y = int(p / w);
    float dx = float(x) + 0.5f - cx, dy = float(y) + 0.5f - cy;
    // well inside the smallest radius: must be covered (a crack would show as 0)
    if (dx * dx + dy * dy < 55.0f * 55.0f) {
      EXPECT_EQ(f.count[p], 1u) << "crack at " << x << "," << y;
      ++inside;
    }
  }
  EXPECT_GT(inside, 9000u);
}

// A closed convex mesh seen from outside: every pixel of its silhouette has one front and one
// back fragment — 0 or 2 fragments, never 1 or 3.
TEST(Raster, ClosedMeshCoversEachPixelTwice) {
  Scene s = parse_scene(R"({"camera":{"eye":[0.31,0.43,4.1],"target":[0,0,0],"fov_y_deg":40,"near":0.5,"far":20},
    "image":{"width":200,"height":150},
    "objects":[{"primitive":{"type":"sphere","radius":1.2,"segments":24,"rings":16},"material":{"model":"unlit"}}]})",
                        "closed-mesh", ".");
  Renderer r(context(), s);
  Fragments f = r.fragments({});
  size_t covered = 0;
  for (size_t p = 0; p < f.count.size(); ++p) {
    ASSERT_TRUE(f.count[p] == 0 || f.count[p] == 2) << "pixel " << p % 200 << "," << p / 200 << " has "
                                                   << f.count[p];
    covered += f.count[p] == 2;
  }
  EXPECT_GT(covered, 5000u);
}

// Pixel centres exactly on edges: covered on top and left edges only (docs §4).
TEST(Raster, TopLeftRule) {
  const int w = 16, h = 16;
  auto m = ref::pixel_matrix(w, h);
  // Axis-aligned right triangle with legs through pixel centres: x = 2.5 (left edge), y = 3.5
  // (top edge), hypotenuse from (12.5, 3.5) to (2.5, 13.5).
  std::vector<Vec3> pos = {{2.5f, 3.5f, 0.5f}, {2.5f, 13.5f, 0.5f}, {12.5f, 3.5f, 0.5f}};
  Scene s = test::triangle_scene(pos, w, h);
  Fragments f = device_fragments(s, m);
  auto at = [&](int x, int y) { return f.count[size_t(y) * w + x]; };
  EXPECT_EQ(at(2, 3), 1u) << "top-left corner: on the top and the left edge";
  EXPECT_EQ(at(5, 3), 1u) << "on the top edge";
  EXPECT_EQ(at(2, 8), 1u) << "on the left edge";
  EXPECT_EQ(at(1, 8), 0u);
  EXPECT_EQ(at(5, 2), 0u);
  EXPECT_EQ(at(7, 8), 0u) << "on the hypotenuse (a right/bottom edge): not covered";
  EXPECT_EQ(at(6, 8), 1u);
  // the mirrored triangle: its vertical edge at x = 12.5 is a right edge, its horizontal edge at
  // y = 13.5 a bottom edge
  std::vector<Vec3> mir = {{12.5f, 13.5f, 0.5f}, {12.5f, 3.5f, 0.5f}, {2.5f, 13.5f, 0.5f}};
  Fragments g = device_fragments(test::triangle_scene(mir, w, h), m);
  auto at2 = [&](int x, int y) { return g.count[size_t(y) * w + x]; };
  EXPECT_EQ(at2(12, 8), 0u) << "on the right edge";
  EXPECT_EQ(at2(8, 13), 0u) << "on the bottom edge";
  EXPECT_EQ(at2(11, 12), 1u);
  EXPECT_EQ(at2(7, 8), 1u) << "the shared hypotenuse belongs to this triangle";
  // together: every pixel of the square [2..12] x [3..13] exactly once, except the right and
  // bottom borders
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint32_t want = (x >= 2 && x <= 11 && y >= 3 && y <= 12) ? 1u : 0u;
      EXPECT_EQ(at(x, y) + at2(x, y), want) << x << "," << y;
    }
}

TEST(Raster, SubPixelSnapping) {
  // A vertex snaps to the nearest 1/256 pixel: a triangle whose left edge lies at x = 3.5 − 1/1024
  // snaps onto the pixel centre (3.5) and covers it; at 3.5 + 1/256 it does not.
  const int w = 16, h = 16;
  auto m = ref::pixel_matrix(w, h);
  for (auto [x, covered] : {std::pair{3.5f - 1.0f / 1024, 1u}, std::pair{3.5f + 1.0f / 256, 0u}}) {
    std::vector<Vec3> pos = {{x, 1.0f, 0.5f}, {x, 14.0f, 0.5f}, {12.0f, 1.0f, 0.5f}};
    Fragments f = device_fragments(test::triangle_scene(pos, w, h), m);
    EXPECT_EQ(f.count[size_t(5) * w + 3], covered) << "left edge at x = " << x;
  }
}

Camera front_camera() {
  Camera c;
  c.eye = {0, 0, 0};
  c.target = {0, 0, -1};
  c.near = 1.0f;
  c.far = 10.0f;
  c.fov_y_deg = 60;
  return c;
}

TEST(Raster, NearPlaneClippingAndBehindCamera) {
  const int w = 64, h = 48;
  Camera cam = front_camera();
  auto m = ref::view_projection(cam, w, h);
  // crosses the near plane (z = −1): one vertex behind the eye
  std::vector<Vec3> crossing = {{-1, -1, -3}, {1, -1, -3}, {0, 0.5f, 2}};
  // entirely behind the camera
  std::vector<Vec3> behind = {{-1, -1, 2}, {1, -1, 2}, {0, 1, 2}};
  std::vector<Vec3> both = crossing;
  both.insert(both.end(), behind.begin(), behind.end());
  ref::RefStats rs;
  FrameStats ds;
  Comparison c = compare_with_reference(both, m, w, h, &rs, &ds);
  EXPECT_EQ(c.pixels_differing_coverage, 0u);
  EXPECT_EQ(ds.clipped, 1u);
  EXPECT_EQ(ds.culled, 1u);
  EXPECT_GE(ds.setup_triangles, 1u);
  Fragments f = device_fragments(test::triangle_scene(both, w, h), m);
  EXPECT_GT(f.key.size(), 0u);
  for (uint64_t k : f.key) {
    EXPECT_EQ(prim_of(f, k), 0u) << "only the crossing triangle may produce fragments";
    float z = key_depth(k);
    EXPECT_GE(z, 0.0f);
    EXPECT_LE(z, 1.0f);
  }
}

TEST(Raster, GuardBandClipsHugeTriangles) {
  // Two triangles 10^6 pixels across sharing a diagonal, in front of the camera: guard-band
  // clipping keeps the fixed point in range and the image is covered exactly once per pixel.
  const int w = 128, h = 96;
  Camera cam = front_camera();
  auto m = ref::view_projection(cam, w, h);
  float s = 5000.0f;
  std::vector<Vec3> pos = {{-s, -s, -5}, {s, -s, -5}, {s, s, -5}, {-s, -s, -5}, {s, s, -5}, {-s, s, -5}};
  ref::RefStats rs;
  FrameStats ds;
  Comparison c = compare_with_reference(pos, m, w, h, &rs, &ds);
  EXPECT_EQ(c.pixels_differing_coverage, 0u);
  EXPECT_EQ(ds.clipped, 2u);
  Fragments f = device_fragments(test::triangle_scene(pos, w, h), m);
  for (uint32_t n : f.count) ASSERT_EQ(n, 1u);
}

TEST(Raster, DegenerateAndNanTrianglesAreRejectedAndCounted) {
  const int w = 32, h = 32;
  auto m = ref::pixel_matrix(w, h);
  float nan = std::nanf("");
  std::vector<Vec3> pos = {
      {2, 2, 0.5f},  {20, 20, 0.5f}, {11, 11, 0.5f},  // collinear
      {5, 5, 0.5f},  {5, 5, 0.5f},   {5, 5, 0.5f},    // a point
      {1, 1, 0.5f},  {nan, 3, 0.5f}, {9, 30, 0.5f},   // NaN
      {1, 1, 0.5f},  {30, 2, 0.5f},  {3, 30, 0.5f},   // a good one
  };
  Fragments f = device_fragments(test::triangle_scene(pos, w, h), m);
  EXPECT_EQ(f.stats.degenerate, 2u);
  EXPECT_EQ(f.stats.nan, 1u);
  EXPECT_EQ(f.stats.setup_triangles, 1u);
  for (uint64_t k : f.key) EXPECT_EQ(prim_of(f, k), 3u);
}

// A long sliver whose float area products cancel: the device must give it a finite depth inside
// its range (D comes from the integer area), never the NaN → 0 depth that would put it in front
// of everything.
TEST(Raster, SliverKeepsItsDepth) {
  const int w = 256, h = 256;
  auto m = ref::pixel_matrix(w, h);
  std::vector<Vec3> pos = {{-64498 / 256.0f, 7052 / 256.0f, 0.5f},
                           {29758 / 256.0f, 42330 / 256.0f, 0.5f},
                           {-13210 / 256.0f, 26248 / 256.0f, 0.5f}};
  Fragments f = device_fragments(test::triangle_scene(pos, w, h), m);
  ASSERT_EQ(f.key.size(), 1u);
  EXPECT_NEAR(key_depth(f.key[0]), 0.5f, 1e-3f);
  EXPECT_EQ(f.count[size_t(138) * w + 44], 1u);
}

TEST(Raster, OpaqueKeepsTheNearestKey) {
  const int w = 160, h = 120;
  auto pos = test::random_triangles(11, 200);
  auto m = ref::view_projection(test::camera_for_random(), w, h);
  Scene s = test::triangle_scene(pos, w, h);
  Renderer r(context(), s);
  RenderOptions o = test::with_matrix(m);
  o.read_nearest_keys = true;
  Frame fr = r.render(o);
  ref::RefOptions ro;
  ro.clip = ref::ClipInterpolation::FromInside;
  const std::vector<uint32_t> ids = key_ids(s);
  auto want = ref::nearest_keys(ref::rasterize(pos, m, w, h, nullptr, ro), w, h, &ids);
  ASSERT_EQ(fr.nearest_key.size(), want.size());
  size_t differ = 0;
  for (size_t p = 0; p < want.size(); ++p) differ += fr.nearest_key[p] != want[p];
  EXPECT_EQ(differ, 0u);
}

// Setup transforms each distinct vertex once (DeviceScene's vertex table): positions merge only
// when all their bits are equal, so every corner transforms to the bits its own position would.
TEST(Raster, VertexTableMergesEqualBitsOnly) {
  const float nan = std::nanf("");
  std::vector<Vec3> corners = {{1, 2, 3}, {0.0f, 1, 1}, {-0.0f, 1, 1}, {1, 2, 3},     {nan, 0, 0},
                               {nan, 0, 0}, {1, 2, 3.0000002f},        {0.0f, 1, 1}};
  detail::VertexTable t = detail::index_vertices(corners);
  ASSERT_EQ(t.corner.size(), corners.size());
  EXPECT_EQ(t.vertices.size(), 5u) << "+0 and -0 stay apart, equal NaN bits merge, the next float up is distinct";
  EXPECT_EQ(t.corner, (std::vector<uint32_t>{0, 1, 2, 0, 3, 3, 4, 1})) << "numbered in order of first use";
  for (size_t c = 0; c < corners.size(); ++c)
    EXPECT_EQ(std::memcmp(&t.vertices[t.corner[c]], &corners[c], sizeof(Vec3)), 0) << "corner " << c;
  // a large table: every corner finds its own bits back
  auto pos = test::random_triangles(9, 20000);
  std::vector<Vec3> doubled = pos;
  doubled.insert(doubled.end(), pos.begin(), pos.end());
  t = detail::index_vertices(doubled);
  EXPECT_LE(t.vertices.size(), pos.size());
  for (size_t c = 0; c < pos.size(); ++c) ASSERT_EQ(t.corner[c], t.corner[c + pos.size()]) << c;
  for (size_t c = 0; c < doubled.size(); ++c)
    ASSERT_EQ(std::memcmp(&t.vertices[t.corner[c]], &doubled[c], sizeof(Vec3)), 0) << "corner " << c;
}

// A mesh whose vertices are shared (a grid of quads, as real meshes are), crossing the near plane
// and the image's edges: the vertex table path agrees with the reference pixel for pixel, and
// clips exactly the triangles the reference clips.
TEST(Raster, SharedVertexGridMatchesReference) {
  const int w = 200, h = 150, n = 40;
  std::vector<Vec3> pos;
  auto at = [&](int i, int j) {
    float x = -6.0f + 12.0f * float(i) / n, z = -8.0f + 14.0f * float(j) / n;
    return Vec3{x, -1.0f + 0.3f * std::sin(x * 1.7f) * std::cos(z * 1.3f), z};
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      Vec3 a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      pos.insert(pos.end(), {a, b, c, a, c, d});
    }
  Scene s = test::triangle_scene(pos, w, h);
  EXPECT_LT(detail::index_vertices(s.positions).vertices.size(), pos.size() / 5) << "the grid shares its vertices";
  auto m = ref::view_projection(test::camera_for_random(), w, h);
  ref::RefStats rs;
  FrameStats ds;
  Comparison c = compare_with_reference(pos, m, w, h, &rs, &ds);
  EXPECT_EQ(c.pixels_differing_coverage, 0u);
  EXPECT_LE(c.max_depth_error, kDepthTolerance);
  EXPECT_EQ(ds.clipped, rs.clipped);
  EXPECT_EQ(ds.culled, rs.culled);
  EXPECT_GT(ds.clipped, 0u) << "the grid should cross the near plane";
  EXPECT_GT(ds.setup_triangles, 1000u);
}

TEST(Raster, SameBitsOnEveryRun) {
  auto pos = test::random_triangles(5, 400);
  Scene s = test::triangle_scene(pos, 200, 150);
  s.camera = test::camera_for_random();
  Renderer r(context(), s);
  Fragments a = r.fragments({}), b = r.fragments({});
  EXPECT_EQ(a.key, b.key);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.count, b.count);
}

}  // namespace
}  // namespace strata
