// Environment maps: addressing against OpenEXR's CubeMap helpers and OpenImageIO's
// TextureSystem::environment(), the classic sphere-map formula, seamless cube filtering,
// the converters and the loaders. Maps are small and synthetic (colour = f(direction) or random
// texels) so that every expected value is known.
#include <gtest/gtest.h>

#include <OpenEXR/ImfEnvmap.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "context_access.hpp"
#include "environment_map.hpp"
#include "runtime.hpp"
#include "strata/environment.hpp"
#include "strata/error.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

constexpr double kPi = 3.14159265358979323846;

detail::Runtime& rt() { return detail::runtime_of(test::context()); }

struct D3 {
  double x, y, z;
};

Vec3 to_vec(D3 d) { return {float(d.x), float(d.y), float(d.z)}; }
D3 normalized(D3 d) {
  double l = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  return {d.x / l, d.y / l, d.z / l};
}

std::vector<Vec3> random_directions(uint32_t seed, int n) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<Vec3> out;
  while (int(out.size()) < n) {
    Vec3 v{g(rng), g(rng), g(rng)};
    float l = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    if (l < 1e-3f) continue;
    out.push_back({v.x / l, v.y / l, v.z / l});
  }
  return out;
}

// The test's own copy of the conventions (docs/environment-maps.md), in double.
D3 latlong_dir(double s, double t) {
  double lon = (s - 0.5) * 2 * kPi, lat = (0.5 - t) * kPi;
  return {-std::sin(lon) * std::cos(lat), std::sin(lat), std::cos(lon) * std::cos(lat)};
}
// OpenGL's face table inverted: the point of face f with sc/|ma| = a, tc/|ma| = b.
D3 cube_point(int f, double a, double b) {
  switch (f) {
    case 0: return {1, -b, -a};
    case 1: return {-1, -b, a};
    case 2: return {a, 1, b};
    case 3: return {a, -1, -b};
    case 4: return {a, -b, 1};
    default: return {-a, -b, -1};
  }
}
// (s, t) of direction d on face f (whether or not f is d's major face).
std::array<double, 2> face_st(int f, D3 d) {
  double sc, tc, ma;
  switch (f) {
    case 0: sc = -d.z, tc = -d.y, ma = std::abs(d.x); break;
    case 1: sc = d.z, tc = -d.y, ma = std::abs(d.x); break;
    case 2: sc = d.x, tc = d.z, ma = std::abs(d.y); break;
    case 3: sc = d.x, tc = -d.z, ma = std::abs(d.y); break;
    case 4: sc = d.x, tc = -d.y, ma = std::abs(d.z); break;
    default: sc = -d.x, tc = -d.y, ma = std::abs(d.z); break;
  }
  return {0.5 * (sc / ma + 1), 0.5 * (tc / ma + 1)};
}

// A smooth colour of direction, alpha 1.
std::array<float, 4> smooth(D3 d) {
  d = normalized(d);
  return {float(0.5 + 0.4 * d.x + 0.1 * d.y * d.z), float(0.5 + 0.3 * d.y - 0.2 * d.x * d.x),
          float(0.4 + 0.25 * d.z + 0.2 * d.x * d.y), 1.0f};
}

template <typename F>
EnvironmentMap make_latlong(int w, int h, F f) {
  EnvironmentMap m;
  m.kind = EnvironmentMap::LatLong;
  m.width = w;
  m.height = h;
  m.rgba.resize(size_t(w) * h * 4);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      auto c = f(latlong_dir((i + 0.5) / w, (j + 0.5) / h), i, j);
      std::copy(c.begin(), c.end(), m.rgba.begin() + (size_t(j) * w + i) * 4);
    }
  return m;
}

template <typename F>
EnvironmentMap make_cube(int n, F f) {
  EnvironmentMap m;
  m.kind = EnvironmentMap::Cube;
  m.width = m.height = n;
  m.rgba.resize(size_t(n) * n * 6 * 4);
  for (int face = 0; face < 6; ++face)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        auto c = f(cube_point(face, (i + 0.5) * 2 / n - 1, (j + 0.5) * 2 / n - 1), face, i, j);
        std::copy(c.begin(), c.end(), m.rgba.begin() + ((size_t(face) * n + j) * n + i) * 4);
      }
  return m;
}

std::array<float, 4> random_texel(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  return {u(rng), u(rng), u(rng), 1.0f};
}

float max_channel_diff(const Vec4& a, const Vec4& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z), std::abs(a.w - b.w)});
}
Vec4 texel(const EnvironmentMap& m, int face, int i, int j) {
  const float* p = &m.rgba[((size_t(face) * m.height + j) * m.width + i) * 4];
  return {p[0], p[1], p[2], p[3]};
}
Vec4 avg(std::initializer_list<Vec4> v) {
  Vec4 s;
  for (const Vec4& x : v) s = {s.x + x.x, s.y + x.y, s.z + x.z, s.w + x.w};
  float n = float(v.size());
  return {s.x / n, s.y / n, s.z / n, s.w / n};
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / ("strata_env_" + name)).string();
}

void write_float_image(const std::string& path, int w, int h, const std::vector<float>& rgba,
                       const char* textureformat = nullptr) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << path;
  OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::FLOAT);
  if (textureformat) spec.attribute("textureformat", textureformat);
  ASSERT_TRUE(out->open(path, spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, rgba.data())) << out->geterror();
  ASSERT_TRUE(out->close());
}

// ---- the kernel file -----------------------------------------------------------------------------

TEST(EnvKernels, EnvmapClBuildsOnItsOwn) {
  const std::string opts = "-cl-std=CL1.2 -I " STRATA_SOURCE_DIR "/include -I " STRATA_SOURCE_DIR "/kernels";
  std::string src(detail::embedded_kernel("envmap.cl"));
  ASSERT_FALSE(src.empty());
  EXPECT_NO_THROW(detail::build_program(rt().context(), rt().device(), src, opts, rt().info().name));
}

// ---- cube maps against OpenEXR -----------------------------------------------------------------
//
// OpenEXR (ImfEnvmap.h) selects the face by the same major axis, ties to x then y, and gives a
// position in face (pif) with pif/(N−1) = ((c1/|ma| + 1)/2, (c2/|ma| + 1)/2) for the face's two
// other axes in order (y, z for ±x; x, z for ±y; x, y for ±z): its pixel centres 0 and N−1 lie on
// the cube's edges, where OpenGL's texel edges lie. With (px, py) = pif/(N−1), strata's (s, t) is
//   +x: (1−py, 1−px)   −x: (py, 1−px)   +y: (px, py)   −y: (px, 1−py)   +z: (px, 1−py)   −z: (1−px, 1−py)
// and in OpenEXR's N×6N image (CubeMap::pixelPosition), face f's pixel (c, r) − (0, f·N) is
//   (c, r)/(N−1) = (1−s, t) for ±x, ±z and (s, 1−t) for ±y,
// i.e. every OpenEXR face is the OpenGL face mirrored (left-right for the side faces, top-bottom
// for ±y): OpenEXR's faces read correctly from inside a right-handed world, OpenGL's (RenderMan's)
// from inside a left-handed one. strata's texel position is x = s·N − ½, y = t·N − ½.
std::array<double, 2> exr_pif_to_st(int face, double px, double py) {
  switch (face) {
    case 0: return {1 - py, 1 - px};
    case 1: return {py, 1 - px};
    case 2: return {px, py};
    case 3: return {px, 1 - py};
    case 4: return {px, 1 - py};
    default: return {1 - px, 1 - py};
  }
}

TEST(EnvCube, FaceSelectionAndAddressingMatchOpenEXR) {
  const int N = 64;
  const IMATH_NAMESPACE::Box2i dw(IMATH_NAMESPACE::V2i(0, 0), IMATH_NAMESPACE::V2i(N - 1, 6 * N - 1));
  std::vector<Vec3> dirs = random_directions(11, 20000);
  // exact ties of the major axis, axes and unnormalized directions
  for (Vec3 d : std::vector<Vec3>{{1, 1, 0.25f}, {-1, 1, 0.5f}, {0.5f, 1, 1}, {0.5f, -1, -1}, {1, 0.2f, 1},
                                  {-1, 0.2f, -1}, {1, 1, 1}, {-1, -1, -1}, {1, -1, 1}, {1, 0, 0}, {0, -1, 0},
                                  {0, 0, 1}, {0, 0, -3}, {7, -2, 3}})
    dirs.push_back(d);
  std::vector<Vec4> ours = detail::environment_address(rt(), EnvironmentMap::Cube, N, N, dirs);
  double max_st = 0, max_layout = 0, max_dir = 0;
  int face_mismatch = 0;
  std::vector<Vec4> coords;
  std::vector<IMATH_NAMESPACE::V3f> exr_dirs;
  for (size_t k = 0; k < dirs.size(); ++k) {
    IMATH_NAMESPACE::V3f d(dirs[k].x, dirs[k].y, dirs[k].z);
    Imf::CubeMapFace face;
    IMATH_NAMESPACE::V2f pif;
    Imf::CubeMap::faceAndPixelPosition(d, dw, face, pif);
    int f = int(ours[k].x);
    if (f != int(face)) {
      ++face_mismatch;
      ADD_FAILURE() << "direction (" << d.x << ", " << d.y << ", " << d.z << "): strata face " << f << ", OpenEXR "
                    << int(face);
      continue;
    }
    double s = ours[k].y, t = ours[k].z;
    auto st = exr_pif_to_st(f, pif.x / (N - 1.0), pif.y / (N - 1.0));
    max_st = std::max({max_st, std::abs(st[0] - s) * N, std::abs(st[1] - t) * N});  // in strata texels
    // the N×6N layout
    IMATH_NAMESPACE::V2f pos = Imf::CubeMap::pixelPosition(face, dw, pif);
    double c = pos.x / (N - 1.0), r = (double(pos.y) - f * N) / (N - 1.0);
    bool y_face = f == 2 || f == 3;
    double es = y_face ? c : 1 - c, et = y_face ? 1 - r : r;
    max_layout = std::max({max_layout, std::abs(es - s) * N, std::abs(et - t) * N});
    coords.push_back({float(f), float(s), float(t), 0});
    exr_dirs.push_back(Imf::CubeMap::direction(face, dw, pif));
  }
  EXPECT_EQ(face_mismatch, 0);
  // the inverse: strata's (face, s, t) -> direction against OpenEXR's direction(face, pif)
  std::vector<Vec4> back = detail::environment_direction(rt(), EnvironmentMap::Cube, coords);
  for (size_t k = 0; k < back.size(); ++k) {
    IMATH_NAMESPACE::V3f e = exr_dirs[k].normalized();
    max_dir = std::max({max_dir, double(std::abs(back[k].x - e.x)), double(std::abs(back[k].y - e.y)),
                        double(std::abs(back[k].z - e.z))});
  }
  RecordProperty("max_st_texels", std::to_string(max_st));
  std::printf("  cube vs OpenEXR over %zu directions: faces all equal; |Δ(s,t)|·N ≤ %.3g texels, layout ≤ %.3g "
              "texels, |Δdirection| ≤ %.3g\n",
              dirs.size(), max_st, max_layout, max_dir);
  EXPECT_LT(max_st, 1e-3);
  EXPECT_LT(max_layout, 1e-3);
  EXPECT_LT(max_dir, 1e-5);
}

// ---- lat-long maps against OpenImageIO ----------------------------------------------------------

TEST(EnvLatLong, MatchesOpenImageIOEnvironmentBilinear) {
  const int W = 64, H = 32;
  std::mt19937 rng(5);
  // random texels: any difference in addressing or wrapping shows
  EnvironmentMap m = make_latlong(W, H, [&](D3, int, int) { return random_texel(rng); });
  // TIFF, not OpenEXR: OIIO reads an OpenEXR lat-long with OpenEXR's envmap convention
  // ("oiio:sampleborder" = 1: border texel centres on the poles and the seam), a TIFF with the
  // default texel centres at ((i + 1/2)/W, (j + 1/2)/H) that strata uses.
  const std::string path = temp_path("latlong_oiio.tif");
  write_float_image(path, W, H, m.rgba, "LatLong Environment");

  OIIO::TextureSystem* ts = OIIO::TextureSystem::create(false);
  ts->attribute("latlong_up", "y");
  ts->attribute("autotile", 0);
  OIIO::ustring fmt;
  ASSERT_TRUE(ts->get_texture_info(OIIO::ustring(path), 0, OIIO::ustring("textureformat"), OIIO::TypeDesc::STRING, &fmt))
      << ts->geterror();
  ASSERT_EQ(fmt.string(), "LatLong Environment");

  std::vector<Vec3> dirs = random_directions(23, 5000);
  // the axes, the seam (−z) and the north pole; near the south pole too, but not exactly on it:
  // there (t = 1 exactly) OIIO 2.4 returns the bilinear row sample without its pole fade, unlike
  // its own limit, while strata returns the limit, the bottom row's mean (checked below)
  for (Vec3 d : std::vector<Vec3>{{0, 1, 0}, {0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0.3f, 0.99f, 0.1f},
                                  {1e-4f, -1, 0}, {0, -1, -1e-4f}})
    dirs.push_back(d);
  std::vector<Vec4> ours = sample_environment(test::context(), m, dirs);
  OIIO::TextureOpt opt;
  opt.interpmode = OIIO::TextureOpt::InterpBilinear;
  opt.mipmode = OIIO::TextureOpt::MipModeNoMIP;
  double max_diff = 0, sum2 = 0;
  for (size_t k = 0; k < dirs.size(); ++k) {
    float r[4] = {0, 0, 0, 0};
    Imath::V3f R(dirs[k].x, dirs[k].y, dirs[k].z), zero(0, 0, 0);
    ASSERT_TRUE(ts->environment(OIIO::ustring(path), opt, R, zero, zero, 4, r)) << ts->geterror();
    double d = max_channel_diff(ours[k], {r[0], r[1], r[2], r[3]});
    max_diff = std::max(max_diff, d);
    sum2 += d * d;
  }
  OIIO::TextureSystem::destroy(ts);
  std::remove(path.c_str());
  std::vector<float> dev = detail::device_texels(m);
  Vec4 south_mean{dev[m.rgba.size() + 4], dev[m.rgba.size() + 5], dev[m.rgba.size() + 6], dev[m.rgba.size() + 7]};
  EXPECT_LT(max_channel_diff(sample_environment(test::context(), m, {{0, -1, 0}})[0], south_mean), 1e-6f);
  std::printf("  lat-long vs OIIO environment() over %zu directions (random texels in [0,1]): max |Δ| = %.3g, rms %.3g\n",
              dirs.size(), max_diff, std::sqrt(sum2 / double(dirs.size())));
  EXPECT_LT(max_diff, 2e-5);
}

TEST(EnvLatLong, TexelCentresReturnTheirTexelAndDirectionsRoundTrip) {
  const int W = 32, H = 16;
  std::mt19937 rng(9);
  EnvironmentMap m = make_latlong(W, H, [&](D3, int, int) { return random_texel(rng); });
  std::vector<Vec3> dirs;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) dirs.push_back(to_vec(latlong_dir((i + 0.5) / W, (j + 0.5) / H)));
  std::vector<Vec4> got = sample_environment(test::context(), m, dirs);
  double max_diff = 0;
  std::vector<float> dev = detail::device_texels(m);  // the pole means follow the texels
  ASSERT_EQ(dev.size(), m.rgba.size() + 8);
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      Vec4 want = texel(m, 0, i, j);
      if (j == 0 || j == H - 1) {  // the edge rows fade to the pole's mean with weight (1 − ½)²
        const float* p = &dev[m.rgba.size() + (j == 0 ? 0 : 4)];
        want = {0.75f * want.x + 0.25f * p[0], 0.75f * want.y + 0.25f * p[1], 0.75f * want.z + 0.25f * p[2],
                0.75f * want.w + 0.25f * p[3]};
      }
      max_diff = std::max(max_diff, double(max_channel_diff(got[j * W + i], want)));
    }
  EXPECT_LT(max_diff, 1e-3);
  // direction -> (s, t) -> direction
  std::vector<Vec3> rnd = random_directions(3, 2000);
  std::vector<Vec4> st = detail::environment_address(rt(), EnvironmentMap::LatLong, W, H, rnd);
  std::vector<Vec4> back = detail::environment_direction(rt(), EnvironmentMap::LatLong, st);
  double max_err = 0;
  for (size_t k = 0; k < rnd.size(); ++k)
    max_err = std::max({max_err, double(std::abs(back[k].x - rnd[k].x)), double(std::abs(back[k].y - rnd[k].y)),
                        double(std::abs(back[k].z - rnd[k].z))});
  EXPECT_LT(max_err, 2e-5);
}

// ---- sphere maps ------------------------------------------------------------------------------

TEST(EnvSphere, FormulaMatchesTheSeedAndRoundTrips) {
  const int S = 128;
  std::vector<Vec3> dirs = random_directions(31, 5000);
  std::vector<Vec3> scaled;  // the formula is applied to the normalized direction
  for (Vec3 d : dirs) scaled.push_back({3 * d.x, 3 * d.y, 3 * d.z});
  std::vector<Vec4> uv = detail::environment_address(rt(), EnvironmentMap::Sphere, S, S, scaled);
  double max_uv = 0, max_rt = 0;
  std::vector<Vec4> coords;
  std::vector<Vec3> kept;
  for (size_t k = 0; k < dirs.size(); ++k) {
    D3 r{dirs[k].x, dirs[k].y, dirs[k].z};
    r = normalized(r);
    double m = 2 * std::sqrt(r.x * r.x + r.y * r.y + (r.z + 1) * (r.z + 1));
    double u = r.x / m + 0.5, v = r.y / m + 0.5;
    ASSERT_EQ(uv[k].z, 1.0f);
    // the sphere map's (u, v) is ill-conditioned only right at the singular direction
    if (r.z > -0.999) max_uv = std::max({max_uv, std::abs(u - uv[k].x), std::abs(v - uv[k].y)});
    if (r.z > -0.99) {
      coords.push_back(uv[k]);
      kept.push_back(dirs[k]);
    }
  }
  std::vector<Vec4> back = detail::environment_direction(rt(), EnvironmentMap::Sphere, coords);
  for (size_t k = 0; k < back.size(); ++k) {
    EXPECT_EQ(back[k].w, 1.0f);
    max_rt = std::max({max_rt, double(std::abs(back[k].x - kept[k].x)), double(std::abs(back[k].y - kept[k].y)),
                       double(std::abs(back[k].z - kept[k].z))});
  }
  std::printf("  sphere (u,v) vs the classic formula (double): max |Δ| = %.3g; dir->(u,v)->dir for r_z > -0.99: max "
              "|Δ| = %.3g over %zu\n",
              max_uv, max_rt, back.size());
  EXPECT_LT(max_uv, 1e-6);
  EXPECT_LT(max_rt, 5e-5);
  // outside the unit disc there is no direction
  std::vector<Vec4> outside = detail::environment_direction(rt(), EnvironmentMap::Sphere, {{0.99f, 0.99f, 0, 0}});
  EXPECT_EQ(outside[0].w, 0.0f);
}

// The singular direction r = (0, 0, −1) returns the rim colour, which texels outside the disc
// hold: for a converted map the source's value at −z, approached continuously from every side.
TEST(EnvSphere, SingularDirectionIsTheRimColour) {
  const int S = 64;
  EnvironmentMap pano = make_latlong(128, 64, [](D3 d, int, int) { return smooth(d); });
  EnvironmentMap ball = latlong_to_sphere(test::context(), pano, S);
  Vec4 want = sample_environment(test::context(), pano, {{0, 0, -1}})[0];
  std::vector<Vec3> dirs{{0, 0, -1}, {0, 0, -7}, {0, 0, 0}};
  for (int k = 0; k < 16; ++k) {  // 1e-3 rad from −z, all around
    double phi = k * 2 * kPi / 16;
    dirs.push_back({float(1e-3 * std::cos(phi)), float(1e-3 * std::sin(phi)), -1.0f});
  }
  std::vector<Vec4> got = sample_environment(test::context(), ball, dirs);
  for (const Vec4& c : got) {
    EXPECT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z) && std::isfinite(c.w));
  }
  EXPECT_LT(max_channel_diff(got[0], want), 1e-6f) << "the source's value at -z";
  EXPECT_LT(max_channel_diff(got[0], got[1]), 1e-7f);
  // 1e-3 rad away the quadratic in the angle has moved by ~1e-3 of its span to the 1.5-texel
  // circle (≈ 0.6 rad at 64 texels), across which this map changes by < 0.3: < 1e-3
  double worst = 0;
  for (size_t k = 3; k < got.size(); ++k) worst = std::max(worst, double(max_channel_diff(got[k], got[0])));
  EXPECT_LT(worst, 1e-3);
  // a map with a constant rim ring gives exactly that constant
  EnvironmentMap flat;
  flat.kind = EnvironmentMap::Sphere;
  flat.width = flat.height = 16;
  flat.rgba.assign(16 * 16 * 4, 0.625f);
  EXPECT_LT(max_channel_diff(sample_environment(test::context(), flat, {{0, 0, -1}})[0], {0.625f, 0.625f, 0.625f, 0.625f}),
            1e-6f);
  // maps under 8 texels keep the rim average (under 4, the corner texels are inside the disc)
  for (int side : {3, 7}) {
    flat.width = flat.height = side;
    flat.rgba.assign(size_t(side * side * 4), 0.25f);
    EXPECT_LT(max_channel_diff(sample_environment(test::context(), flat, {{0, 0, -1}})[0], {0.25f, 0.25f, 0.25f, 0.25f}),
              1e-6f)
        << side;
  }
}

// ---- seamless cube filtering ----------------------------------------------------------------

TEST(EnvCube, EdgesAndCornersAverageTheAdjacentFaces) {
  const int N = 8;
  std::mt19937 rng(77);
  EnvironmentMap cube = make_cube(N, [&](D3, int, int, int) { return random_texel(rng); });
  auto face_of = [](int axis, double sign) { return 2 * axis + (sign > 0 ? 0 : 1); };
  auto own_texel = [&](int f, D3 d) {
    auto st = face_st(f, d);
    int i = std::clamp(int(std::floor(st[0] * N)), 0, N - 1), j = std::clamp(int(std::floor(st[1] * N)), 0, N - 1);
    return texel(cube, f, i, j);
  };
  std::vector<Vec3> dirs;
  std::vector<Vec4> expected;
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      int c = 3 - a - b;
      for (double sa : {1.0, -1.0})
        for (double sb : {1.0, -1.0})
          for (int k = 0; k < N; ++k) {  // along the edge, at texel centres
            double p[3];
            p[a] = sa;
            p[b] = sb;
            p[c] = (2 * k + 1.0) / N - 1;
            D3 d{p[0], p[1], p[2]};
            dirs.push_back(to_vec(d));
            expected.push_back(avg({own_texel(face_of(a, sa), d), own_texel(face_of(b, sb), d)}));
          }
    }
  for (double sx : {1.0, -1.0})
    for (double sy : {1.0, -1.0})
      for (double sz : {1.0, -1.0}) {
        D3 d{sx, sy, sz};
        dirs.push_back(to_vec(d));
        expected.push_back(avg({own_texel(face_of(0, sx), d), own_texel(face_of(1, sy), d), own_texel(face_of(2, sz), d)}));
      }
  std::vector<Vec4> got = sample_environment(test::context(), cube, dirs);
  double max_diff = 0;
  for (size_t k = 0; k < dirs.size(); ++k) max_diff = std::max(max_diff, double(max_channel_diff(got[k], expected[k])));
  std::printf("  cube edges (96 directions) and corners (8): max |Δ| against the face average = %.3g\n", max_diff);
  EXPECT_LT(max_diff, 1e-5);
}

TEST(EnvCube, FilteringIsContinuousAcrossEdges) {
  const int N = 8;
  std::mt19937 rng(78);
  EnvironmentMap cube = make_cube(N, [&](D3, int, int, int) { return random_texel(rng); });
  // random points on the 12 edges, stepped by ±eps across the edge (in face coordinates)
  const double eps = 1e-4;
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> dirs;
  for (int n = 0; n < 3000; ++n) {
    int a = n % 3, b = (a + 1 + (n / 3) % 2) % 3, c = 3 - a - b;
    double sa = (n / 6) % 2 ? 1 : -1, sb = (n / 12) % 2 ? 1 : -1, along = u(rng);
    for (double side : {-eps, eps}) {
      double p[3];
      p[a] = sa * (1 + side);  // side > 0: face a is the major face; side < 0: face b
      p[b] = sb * (1 - side);
      p[c] = along;
      dirs.push_back(to_vec({p[0], p[1], p[2]}));
    }
  }
  // and points near the corners
  for (int n = 0; n < 800; ++n) {
    double sx = n % 2 ? 1 : -1, sy = (n / 2) % 2 ? 1 : -1, sz = (n / 4) % 2 ? 1 : -1;
    double dx = u(rng) * 1e-4, dy = u(rng) * 1e-4, dz = u(rng) * 1e-4;
    dirs.push_back(to_vec({sx * (1 + dx), sy * (1 + dy), sz * (1 + dz)}));
    dirs.push_back(to_vec({sx * (1 - dx), sy * (1 - dz), sz * (1 - dy)}));
  }
  std::vector<Vec4> got = sample_environment(test::context(), cube, dirs);
  double max_jump = 0;
  for (size_t k = 0; k + 1 < got.size(); k += 2) max_jump = std::max(max_jump, double(max_channel_diff(got[k], got[k + 1])));
  // a step of 2·eps in face coordinates is eps·N texels; texels differ by at most 1
  std::printf("  cube continuity: steps of <= %.1e texels across edges/corners change the sample by <= %.3g\n",
              2 * eps * N, max_jump);
  EXPECT_LT(max_jump, 20 * eps * N);
}

// ---- converters ---------------------------------------------------------------------------------

TEST(EnvConvert, LatLongToCubeSamplesLikeTheLatLong) {
  EnvironmentMap pano = make_latlong(256, 128, [](D3 d, int, int) { return smooth(d); });
  EnvironmentMap cube = latlong_to_cube(test::context(), pano, 64);
  ASSERT_EQ(cube.kind, EnvironmentMap::Cube);
  ASSERT_EQ(cube.rgba.size(), size_t(64) * 64 * 6 * 4);
  std::vector<Vec3> dirs = random_directions(41, 4000);
  std::vector<Vec4> a = sample_environment(test::context(), pano, dirs);
  std::vector<Vec4> b = sample_environment(test::context(), cube, dirs);
  double max_diff = 0, max_exact = 0;
  for (size_t k = 0; k < dirs.size(); ++k) {
    max_diff = std::max(max_diff, double(max_channel_diff(a[k], b[k])));
    auto e = smooth({dirs[k].x, dirs[k].y, dirs[k].z});
    max_exact = std::max(max_exact, double(max_channel_diff(b[k], {e[0], e[1], e[2], e[3]})));
  }
  std::printf("  lat-long 256x128 -> cube 64: |cube - lat-long| <= %.3g, |cube - f(dir)| <= %.3g\n", max_diff, max_exact);
  EXPECT_LT(max_diff, 2e-3);
  EXPECT_LT(max_exact, 2e-3);
}

TEST(EnvConvert, CubeToSphereSamplesLikeTheCubeAwayFromTheRim) {
  EnvironmentMap cube = make_cube(64, [](D3 d, int, int, int) { return smooth(d); });
  EnvironmentMap ball = cube_to_sphere(test::context(), cube, 256);
  ASSERT_EQ(ball.kind, EnvironmentMap::Sphere);
  std::vector<Vec3> all = random_directions(42, 6000), dirs;
  for (Vec3 d : all)
    if (d.z > -0.5f) dirs.push_back(d);  // within 120° of the map's centre direction +z
  std::vector<Vec4> a = sample_environment(test::context(), cube, dirs);
  std::vector<Vec4> b = sample_environment(test::context(), ball, dirs);
  double max_diff = 0;
  for (size_t k = 0; k < dirs.size(); ++k) max_diff = std::max(max_diff, double(max_channel_diff(a[k], b[k])));
  std::printf("  cube 64 -> sphere 256: |sphere - cube| <= %.3g over %zu directions with r_z > -0.5\n", max_diff,
              dirs.size());
  EXPECT_LT(max_diff, 3e-3);
  // lat-long -> sphere agrees too
  EnvironmentMap pano = make_latlong(256, 128, [](D3 d, int, int) { return smooth(d); });
  EnvironmentMap ball2 = latlong_to_sphere(test::context(), pano, 256);
  std::vector<Vec4> c = sample_environment(test::context(), ball2, dirs);
  double max2 = 0;
  for (size_t k = 0; k < dirs.size(); ++k) max2 = std::max(max2, double(max_channel_diff(a[k], c[k])));
  EXPECT_LT(max2, 3e-3);
}

// ---- sphere maps near the singular direction −z ---------------------------------------------
//
// Near −z every direction is near a sphere map's rim: the last texel ring of an N-texel map spans
// about 4/sqrt(N) rad around −z (20° at 128 texels), and a bilinear lookup there also reads texels
// whose centres lie outside the disc. Measured per band of the angle from −z: the share of
// directions off by more than 1/255 (any colour channel or alpha) against the map converted from,
// the mean signed difference (sphere − source, over RGB) and the largest difference.

struct BandError {
  double share_off = 0, mean = 0, max = 0;
};

// `count` directions uniform over the solid angle between a0 and a1 rad from −z.
std::vector<Vec3> directions_from_minus_z(uint32_t seed, double a0, double a1, int count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> out;
  for (int k = 0; k < count; ++k) {
    double c = std::cos(a0) + (std::cos(a1) - std::cos(a0)) * u(rng), sn = std::sqrt(std::max(0.0, 1 - c * c));
    double phi = 2 * kPi * u(rng);
    out.push_back({float(sn * std::cos(phi)), float(sn * std::sin(phi)), float(-c)});
  }
  return out;
}

BandError band_error(const EnvironmentMap& source, const EnvironmentMap& ball, const std::vector<Vec3>& dirs) {
  std::vector<Vec4> a = sample_environment(test::context(), source, dirs);
  std::vector<Vec4> b = sample_environment(test::context(), ball, dirs);
  BandError e;
  for (size_t k = 0; k < dirs.size(); ++k) {
    double d = max_channel_diff(a[k], b[k]);
    e.share_off += d > 1.0 / 255.0 ? 1.0 : 0.0;
    e.max = std::max(e.max, d);
    e.mean += (double(b[k].x - a[k].x) + double(b[k].y - a[k].y) + double(b[k].z - a[k].z)) / 3;
  }
  e.share_off /= double(dirs.size());
  e.mean /= double(dirs.size());
  return e;
}

// The map with (0, 0, 0, 0) in every texel outside the disc: what the converters wrote once.
EnvironmentMap black_outside_the_disc(EnvironmentMap m) {
  for (int j = 0; j < m.height; ++j)
    for (int i = 0; i < m.width; ++i) {
      double a = 2 * (i + 0.5) / m.width - 1, b = 1 - 2 * (j + 0.5) / m.height;
      if (a * a + b * b > 1) std::fill_n(m.rgba.begin() + long((size_t(j) * m.width + i) * 4), 4, 0.0f);
    }
  return m;
}

// The renderer's default conversion of a 256×128 lat-long (a sphere map as tall as it, 128) of
// the smooth map the shading tests use, against that lat-long, in 5° bands from −z; and, for
// scale, a band far from the rim (60–65°). Lookups beyond 1.5 texels inside the rim interpolate in
// the angle from −z towards the rim colour (kernels/envmap.cl env_sample_sphere); with the
// converters' old black outside the disc, the same measurement shows the defect.
TEST(EnvConvert, SphereMapsMatchTheirLatLongSourceNearTheSingularDirection) {
  EnvironmentMap pano = test::smooth_latlong(256);
  EnvironmentMap ball = latlong_to_sphere(test::context(), pano, 128);
  EnvironmentMap black = black_outside_the_disc(ball);
  // outside the disc: the lat-long's value at −z
  Vec4 rim = sample_environment(test::context(), pano, {{0, 0, -1}})[0];
  EXPECT_LT(max_channel_diff(texel(ball, 0, 0, 0), rim), 1e-6f);
  EXPECT_LT(max_channel_diff(texel(ball, 0, 127, 127), rim), 1e-6f);
  const double kDeg = kPi / 180;
  const int bands[5][2] = {{0, 5}, {5, 10}, {10, 15}, {15, 20}, {60, 65}};
  double far_max = 0;
  for (int k = 0; k < 5; ++k) {
    std::vector<Vec3> dirs = directions_from_minus_z(uint32_t(100 + k), bands[k][0] * kDeg, bands[k][1] * kDeg, 20000);
    BandError e = band_error(pano, ball, dirs), old = band_error(pano, black, dirs);
    std::string band = std::to_string(bands[k][0]) + "-" + std::to_string(bands[k][1]);
    std::printf("  sphere 128 from lat-long 256x128, %5s deg from -z: %5.1f%% off by > 1/255, mean %+.5f, max %.4f"
                "   (black outside the disc instead: %5.1f%%, mean %+.4f, max %.3f)\n",
                band.c_str(), 100 * e.share_off, e.mean, e.max, 100 * old.share_off, old.mean, old.max);
    RecordProperty("share_off_" + band, std::to_string(e.share_off));
    RecordProperty("max_" + band, std::to_string(e.max));
    RecordProperty("black_share_off_" + band, std::to_string(old.share_off));
    if (k == 4) {
      far_max = e.max;
      continue;
    }
    // Two bilinear reconstructions of this smooth map (the lat-long's and the sphere map's) and,
    // within 1.5 texels of the rim, the quadratic in the angle: measured max 0.0013, 0.0016,
    // 0.0023, 0.0028, no direction off by 1/255; 60–65° from −z, 0.0003. The factor of 4–9 is
    // the sphere map's coarse sampling near −z (its outer texel rings are 20°, 8.4°, 6.5° wide,
    // the 1.5-texel circle is 24.9° from −z; 60° from −z a texel spans 3.6°). Bound: 1/255, the
    // issue's criterion. Before (black outside, bilinear up to the rim): 99.8%, 98.0%, 87.7%,
    // 70.9% off, mean −0.146, −0.111, −0.052, −0.009, max 0.93 (alpha); with −z outside but
    // bilinear up to the rim: 90.2%, 62.6%, 65.6%, 60.5% off, max 0.097, 0.063, 0.029, 0.020.
    EXPECT_EQ(e.share_off, 0.0) << band << " deg";
    EXPECT_LT(e.max, 1.0 / 255.0) << band << " deg";
    EXPECT_LT(std::abs(e.mean), 2e-4) << band << " deg";
    if (k == 0) {
      EXPECT_GT(old.share_off, 0.9) << "the measurement sees black outside the disc";
    }
  }
  EXPECT_LT(far_max, 1.0 / 255.0);
}

// The same near −z for a cube source (cube 64 -> sphere 256).
TEST(EnvConvert, SphereMapsFromACubeStayCloseNearTheSingularDirection) {
  EnvironmentMap cube = make_cube(64, [](D3 d, int, int, int) { return smooth(d); });
  EnvironmentMap ball = cube_to_sphere(test::context(), cube, 256);
  std::vector<Vec4> rim = sample_environment(test::context(), cube, {{0, 0, -1}});
  EXPECT_LT(max_channel_diff(texel(ball, 0, 0, 0), rim[0]), 1e-6f);
  EXPECT_LT(max_channel_diff(texel(ball, 0, 255, 255), rim[0]), 1e-6f);
  const double kDeg = kPi / 180;
  for (int k = 0; k < 3; ++k) {
    std::vector<Vec3> dirs = directions_from_minus_z(uint32_t(200 + k), 5 * k * kDeg, 5 * (k + 1) * kDeg, 20000);
    BandError e = band_error(cube, ball, dirs);
    std::printf("  sphere 256 from cube 64, %2d-%2d deg from -z: %.1f%% off by > 1/255, max %.4f\n", 5 * k,
                5 * k + 5, 100 * e.share_off, e.max);
    // measured: see the comment of the lat-long test; bound 1/255 for the same reason
    EXPECT_LT(e.max, 1.0 / 255.0) << 5 * k << "-" << 5 * k + 5 << " deg";
  }
}

TEST(EnvConvert, RejectsBadSizesAndKinds) {
  EnvironmentMap pano = make_latlong(8, 4, [](D3 d, int, int) { return smooth(d); });
  EXPECT_THROW(latlong_to_cube(test::context(), pano, 0), Error);
  EXPECT_THROW(cube_to_sphere(test::context(), pano, 16), Error);
  EnvironmentMap broken = pano;
  broken.rgba.pop_back();
  EXPECT_THROW(latlong_to_sphere(test::context(), broken, 16), Error);
}

// ---- box projection (parallax correction) ----------------------------------------------------

TEST(EnvBox, LooksUpFromTheCapturePointTowardsWhereTheRayLeavesTheBox) {
  EnvironmentMap cube = make_cube(32, [](D3 d, int, int, int) { return smooth(d); });
  detail::EnvironmentBox box{{-3, -2, -4}, {3, 2.5f, 4}, {0.5f, -0.25f, 1}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> ux(-2.9f, 2.9f), uy(-1.9f, 2.4f), uz(-3.9f, 3.9f);
  std::vector<Vec3> dirs = random_directions(12, 2000), points;
  for (size_t i = 0; i < dirs.size(); ++i) points.push_back({ux(rng), uy(rng), uz(rng)});
  // the capture point itself, along every axis and diagonal (the lookup is then r itself)
  std::vector<Vec3> axes = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {1, 1, 1}, {-1, 2, -3}};
  for (const Vec3& a : axes) {
    dirs.push_back(a);
    points.push_back(box.capture);
  }
  std::vector<Vec3> looked;
  std::vector<Vec4> got = detail::sample_environment_box(rt(), cube, box, points, dirs, &looked);
  double worst_angle = 0;
  for (size_t i = 0; i < dirs.size(); ++i) {
    glm::dvec3 p(points[i].x, points[i].y, points[i].z), r(dirs[i].x, dirs[i].y, dirs[i].z);
    glm::dvec3 want = glm::normalize(detail::box_direction(box, p, r));
    // the hit point is on the box: one coordinate at a wall
    glm::dvec3 hit = glm::dvec3(box.capture.x, box.capture.y, box.capture.z) + detail::box_direction(box, p, r);
    double wall = std::min({std::abs(hit.x - 3), std::abs(hit.x + 3), std::abs(hit.y + 2), std::abs(hit.y - 2.5),
                            std::abs(hit.z - 4), std::abs(hit.z + 4)});
    ASSERT_LT(wall, 1e-9) << i;
    ASSERT_GT(glm::dot(hit - p, r), -1e-12) << "the wall is ahead of the point, " << i;
    glm::dvec3 dev = glm::normalize(glm::dvec3(looked[i].x, looked[i].y, looked[i].z));
    worst_angle = std::max(worst_angle, std::acos(std::min(1.0, glm::dot(dev, want))));
  }
  RecordProperty("box_direction_max_angle_rad", std::to_string(worst_angle));
  // float slab distances against double: ~1e-6 of the box size, so a few 1e-6 rad
  EXPECT_LT(worst_angle, 2e-5);
  // at the capture point the box-projected lookup is the plain lookup in r, to float rounding
  std::vector<Vec3> at_axes(dirs.end() - long(axes.size()), dirs.end());
  std::vector<Vec4> plain = sample_environment(test::context(), cube, at_axes);
  for (size_t i = 0; i < axes.size(); ++i)
    EXPECT_LT(max_channel_diff(got[dirs.size() - axes.size() + i], plain[i]), 1e-6f) << i;
  // a ray that never is inside the box keeps its direction (the distant-environment lookup)
  glm::dvec3 away = detail::box_direction(box, {10, 0, 0}, {1, 0.2, 0});
  EXPECT_EQ(away, glm::dvec3(1, 0.2, 0));
  std::vector<Vec3> far_looked;
  detail::sample_environment_box(rt(), cube, box, {{10, 0, 0}}, {{1, 0.2f, 0}}, &far_looked);
  EXPECT_FLOAT_EQ(far_looked[0].x, 1.0f);
  EXPECT_FLOAT_EQ(far_looked[0].y, 0.2f);
}

TEST(EnvBox, RejectsABoxWithoutVolumeAndACapturePointOutsideIt) {
  Environment env;
  env.present = env.box = true;
  env.box_min = {-1, -1, -1};
  env.box_max = {1, 1, 1};
  EXPECT_EQ(detail::environment_box(env, {}, "s.json").capture.x, 0.0f) << "the default: the box's centre";
  env.capture_set = true;
  env.capture = {0.5f, 2, 0};
  EXPECT_EQ(test::error_message([&] { detail::environment_box(env, {}, "s.json"); }),
            "s.json: environment capture point [0.5, 2, 0] is not inside the box [-1, -1, -1] .. [1, 1, 1]");
  env.capture_set = false;
  env.box_max.y = -1;
  EXPECT_EQ(test::error_message([&] { detail::environment_box(env, {}, "s.json"); }),
            "s.json: environment box min [-1, -1, -1] must be below max [1, -1, 1] on every axis");
}

// ---- loaders ------------------------------------------------------------------------------------

using test::error_message;

TEST(EnvLoad, LatLongAndSphereFiles) {
  EnvironmentMap pano = make_latlong(16, 8, [](D3 d, int, int) { return smooth(d); });
  const std::string path = temp_path("pano.exr");
  write_float_image(path, 16, 8, pano.rgba);
  EnvironmentMap got = load_latlong_map(path);
  EXPECT_EQ(got.kind, EnvironmentMap::LatLong);
  EXPECT_EQ(got.width, 16);
  EXPECT_EQ(got.height, 8);
  EXPECT_EQ(got.rgba, pano.rgba);
  // a sphere map must be square
  std::string msg = error_message([&] { load_sphere_map(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("square"), std::string::npos) << msg;
  const std::string ball = temp_path("ball.exr");
  write_float_image(ball, 8, 8, std::vector<float>(8 * 8 * 4, 0.5f));
  EXPECT_EQ(load_sphere_map(ball).kind, EnvironmentMap::Sphere);
  // missing files are named
  const std::string missing = temp_path("no_such_file.exr");
  msg = error_message([&] { load_latlong_map(missing); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;
  std::remove(path.c_str());
  std::remove(ball.c_str());
}

// A photographed ball shows the backdrop outside the disc; the loader replaces those texels by
// the rim colour, extrapolated to −z from the means over the circles 1.5 and 3 texels inside the
// rim, so that lookups near −z do not blend the backdrop in.
TEST(EnvConvert, LoadedSphereFileTakesTheRimColourOutsideTheDisc) {  // converts on the device
  EnvironmentMap pano = test::smooth_latlong(256);
  EnvironmentMap ball = latlong_to_sphere(test::context(), pano, 128);
  EnvironmentMap photo = black_outside_the_disc(ball);
  const std::string path = temp_path("photo_ball.exr");
  write_float_image(path, 128, 128, photo.rgba);
  EnvironmentMap got = load_sphere_map(path);
  std::remove(path.c_str());
  ASSERT_EQ(got.rgba.size(), photo.rgba.size());
  Vec4 fill = texel(got, 0, 0, 0), exact = texel(ball, 0, 0, 0);  // exact: the lat-long at −z
  size_t inside_changed = 0, outside_not_fill = 0;
  for (int j = 0; j < 128; ++j)
    for (int i = 0; i < 128; ++i) {
      double a = 2 * (i + 0.5) / 128 - 1, b = 1 - 2 * (j + 0.5) / 128;
      if (a * a + b * b <= 1) inside_changed += max_channel_diff(texel(got, 0, i, j), texel(photo, 0, i, j)) != 0.0f;
      else outside_not_fill += max_channel_diff(texel(got, 0, i, j), fill) != 0.0f;
    }
  EXPECT_EQ(inside_changed, 0u);
  EXPECT_EQ(outside_not_fill, 0u);
  double bias = max_channel_diff(fill, exact);
  std::printf("  loaded sphere 128: rim colour (extrapolated) - value at -z = %.4f\n", bias);
  RecordProperty("rim_colour_error", std::to_string(bias));
  // The circle means are even in the angle t from −z; the extrapolation removes their t² term and
  // keeps the t⁴ one: for this map's green, 0.5 + 0.3·z = 0.5 − 0.3·cos t, that is
  // 0.3/24·t1²·t2² = 9e-4 (t1 = 24.9°, t2 = 35.2°); measured 8e-4 (the plain mean over the first
  // circle: 0.028). Bound 2e-3.
  EXPECT_LT(bias, 2e-3);
  const double kDeg = kPi / 180;
  for (int k = 0; k < 4; ++k) {
    std::vector<Vec3> dirs = directions_from_minus_z(uint32_t(300 + k), 5 * k * kDeg, 5 * (k + 1) * kDeg, 20000);
    BandError e = band_error(pano, got, dirs), black = band_error(pano, photo, dirs);
    std::printf("  loaded sphere 128, %2d-%2d deg from -z: %.1f%% off by > 1/255, max %.4f (backdrop kept: %.1f%%, "
                "max %.3f)\n",
                5 * k, 5 * k + 5, 100 * e.share_off, e.max, 100 * black.share_off, black.max);
    // measured max 0.0013, 0.0016, 0.0023, 0.0028, as for the converted map; bound 1/255 as there
    EXPECT_LT(e.max, 1.0 / 255.0) << 5 * k << "-" << 5 * k + 5 << " deg";
    if (k == 0) {
      EXPECT_GT(black.share_off, 0.9) << "the backdrop would show";
    }
  }
}

TEST(EnvLoad, CubeFromSixFacesAndFromCrosses) {
  const int n = 4;
  // face f, texel (i, j) holds (f, i, j, 1)
  EnvironmentMap want = make_cube(n, [](D3, int f, int i, int j) {
    return std::array<float, 4>{float(f), float(i), float(j), 1.0f};
  });
  auto face_image = [&](int f) {
    return std::vector<float>(want.rgba.begin() + size_t(f) * n * n * 4, want.rgba.begin() + size_t(f + 1) * n * n * 4);
  };
  std::array<std::string, 6> paths;
  for (int f = 0; f < 6; ++f) {
    paths[size_t(f)] = temp_path("face" + std::to_string(f) + ".exr");
    write_float_image(paths[size_t(f)], n, n, face_image(f));
  }
  EnvironmentMap six = load_cube_map(paths);
  EXPECT_EQ(six.kind, EnvironmentMap::Cube);
  EXPECT_EQ(six.width, n);
  EXPECT_EQ(six.rgba, want.rgba);

  // crosses: horizontal 4x3 (+y above +z; -x +z +x -z; -y below), vertical 3x4 (-z below -y, rotated 180°)
  auto build_cross = [&](int cols, int rows, const int cells[6][2], bool vertical) {
    std::vector<float> img(size_t(cols) * n * rows * n * 4, 0.0f);
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          bool rot = vertical && f == 5;
          int x = cells[f][0] * n + (rot ? n - 1 - i : i), y = cells[f][1] * n + (rot ? n - 1 - j : j);
          Vec4 t = texel(want, f, i, j);
          float* p = &img[(size_t(y) * cols * n + x) * 4];
          p[0] = t.x, p[1] = t.y, p[2] = t.z, p[3] = t.w;
        }
    return img;
  };
  const int kH[6][2] = {{2, 1}, {0, 1}, {1, 0}, {1, 2}, {1, 1}, {3, 1}};
  const int kV[6][2] = {{2, 1}, {0, 1}, {1, 0}, {1, 2}, {1, 1}, {1, 3}};
  const std::string hpath = temp_path("hcross.exr"), vpath = temp_path("vcross.exr"), bad = temp_path("bad.exr");
  write_float_image(hpath, 4 * n, 3 * n, build_cross(4, 3, kH, false));
  write_float_image(vpath, 3 * n, 4 * n, build_cross(3, 4, kV, true));
  EXPECT_EQ(load_cube_map(hpath).rgba, want.rgba);
  EXPECT_EQ(load_cube_map(vpath).rgba, want.rgba);
  // both crosses are unfoldings of the cube: any two neighbouring pixels of the image, also across
  // a seam between two faces, are neighbouring texels on the cube (directions < 2 texels apart)
  auto max_neighbour_angle = [&](int cols, int rows, const int cells[6][2], bool vertical) {
    auto texel_dir = [&](int x, int y, D3& d) {
      for (int f = 0; f < 6; ++f) {
        int i = x - cells[f][0] * n, j = y - cells[f][1] * n;
        if (i < 0 || i >= n || j < 0 || j >= n) continue;
        if (vertical && f == 5) i = n - 1 - i, j = n - 1 - j;
        d = normalized(cube_point(f, (i + 0.5) * 2 / n - 1, (j + 0.5) * 2 / n - 1));
        return true;
      }
      return false;
    };
    double worst = 0;
    for (int y = 0; y < rows * n; ++y)
      for (int x = 0; x < cols * n; ++x) {
        D3 a, b;
        if (!texel_dir(x, y, a)) continue;
        for (auto [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}})
          if (texel_dir(x + dx, y + dy, b))
            worst = std::max(worst, std::acos(std::clamp(a.x * b.x + a.y * b.y + a.z * b.z, -1.0, 1.0)));
      }
    return worst;
  };
  const double texel_angle = 2.0 / n;  // the largest angle a texel spans (at a face centre)
  EXPECT_LT(max_neighbour_angle(4, 3, kH, false), 1.01 * texel_angle);
  EXPECT_LT(max_neighbour_angle(3, 4, kV, true), 1.01 * texel_angle);
  // wrong aspect and mismatched faces are named errors
  write_float_image(bad, 10, 4, std::vector<float>(10 * 4 * 4, 0.0f));
  std::string msg = error_message([&] { load_cube_map(bad); });
  EXPECT_NE(msg.find(bad), std::string::npos) << msg;
  EXPECT_NE(msg.find("4:3"), std::string::npos) << msg;
  auto mixed = paths;
  mixed[3] = bad;
  msg = error_message([&] { load_cube_map(mixed); });
  EXPECT_NE(msg.find(bad), std::string::npos) << msg;
  for (const auto& p : paths) std::remove(p.c_str());
  for (const auto& p : {hpath, vpath, bad}) std::remove(p.c_str());
}

}  // namespace
}  // namespace strata
