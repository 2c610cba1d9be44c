// Glossy reflection (docs/reflections.md "Glossy reflections", docs/environment-maps.md "Glossy
// prefiltering"): the split-sum table against an independent integration, the prefiltered chain
// of a constant map, roughness 0 against today's bits, bounded failure cases, and rough spheres
// against the ray tracer's importance-sampled GGX.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <glm/glm.hpp>
#include <memory>

#include "context_access.hpp"
#include "environment_map.hpp"
#include "raytrace.hpp"
#include "strata/environment.hpp"
#include "strata/image_io.hpp"
#include "strata/reference.hpp"
#include "strata/renderer.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

detail::Runtime& runtime() { return detail::runtime_of(test::context()); }

// (A, B) of the split sum by midpoint quadrature over the light direction's hemisphere (θ, φ),
// not by sampling half vectors: ∫ (1 − Fc, Fc)·D(h)·G2/(4 (n·v)(n·l)) (n·l) dω.
glm::dvec2 split_sum_quadrature(double nv, double roughness, int nt = 1000, int np = 500) {
  const double alpha = roughness * roughness, a2 = alpha * alpha, pi = 3.14159265358979323846;
  const glm::dvec3 v(std::sqrt(1 - nv * nv), 0, nv);
  double a = 0, b = 0;
  const double dt = 0.5 * pi / nt, dp = 2 * pi / np;
  for (int i = 0; i < nt; ++i) {
    double th = (i + 0.5) * dt, st = std::sin(th), ct = std::cos(th);
    for (int j = 0; j < np; ++j) {
      double ph = (j + 0.5) * dp;
      glm::dvec3 l(st * std::cos(ph), st * std::sin(ph), ct);
      glm::dvec3 h = glm::normalize(v + l);
      double nh = h.z, vh = glm::dot(v, h);
      double q = nh * nh * (a2 - 1) + 1, d = a2 / (pi * q * q);
      double f = d * detail::ggx_smith_g2(nv, ct, alpha) / (4 * nv * ct) * ct * st * dt * dp;
      double fc = std::pow(1 - vh, 5);
      a += (1 - fc) * f;
      b += fc * f;
    }
  }
  return {a, b};
}

TEST(GlossySplitSum, MatchesAnIndependentIntegration) {
  const double nvs[] = {0.2, 0.5, 0.9}, rs[] = {0.5, 0.75, 1.0};
  std::vector<Vec2> queries;
  double worst = 0;
  for (double r : rs)
    for (double nv : nvs) {
      glm::dvec2 q = split_sum_quadrature(nv, r), s = detail::split_sum(nv, r);
      std::printf("n·v %.2f roughness %.2f: quadrature (%.5f, %.5f), Hammersley (%.5f, %.5f)\n", nv, r, q.x, q.y, s.x,
                  s.y);
      worst = std::max({worst, std::abs(q.x - s.x), std::abs(q.y - s.y)});
      queries.push_back({float(nv), float(r)});
    }
  RecordProperty("hammersley_vs_quadrature_max", std::to_string(worst));
  // 4096 Hammersley half vectors against the 1000 × 500 midpoint rule (which moves by < 1e-5 at
  // 2000 × 1000): measured 2.2e-3 at n·v 0.2, roughness 0.5 (the estimator's variance at grazing
  // n·v), ≤ 3e-4 elsewhere
  EXPECT_LE(worst, 3e-3);
  // the device's bilinear lookup between the table's cells against the integral itself
  std::vector<Vec2> got = detail::lookup_split_sum(runtime(), queries);
  double worst_lookup = 0;
  for (size_t i = 0; i < queries.size(); ++i) {
    glm::dvec2 q = split_sum_quadrature(queries[i].x, queries[i].y);
    std::printf("lookup at (%.2f, %.2f): (%.5f, %.5f)\n", queries[i].x, queries[i].y, got[i].x, got[i].y);
    worst_lookup = std::max({worst_lookup, std::abs(q.x - got[i].x), std::abs(q.y - got[i].y)});
  }
  RecordProperty("device_lookup_vs_quadrature_max", std::to_string(worst_lookup));
  // a 32 × 32 table, bilinear: the interpolation error of a smooth function at 1/32 spacing
  EXPECT_LE(worst_lookup, 5e-3);
}

TEST(GlossySplitSum, TendsToOneAtRoughnessZeroAndStaysBounded) {
  // α → 0: G → 1, the lobe a delta; F0·A + B = 1 for F0 = 1 at every angle, and B the Schlick
  // term (1 − n·v)⁵
  for (double nv : {0.1, 0.3, 0.6, 1.0}) {
    glm::dvec2 s = detail::split_sum(nv, 0.01);
    EXPECT_NEAR(s.x + s.y, 1.0, 2e-3) << "n·v " << nv;
    EXPECT_NEAR(s.y, std::pow(1 - nv, 5), 2e-3) << "n·v " << nv;
  }
  // the table's first row (roughness 1/64) and its device lookup, and every cell bounded
  std::vector<Vec2> q;
  for (int i = 0; i <= 20; ++i) q.push_back({float(i) / 20, 0.0f});
  for (int i = 0; i <= 20; ++i) q.push_back({float(i) / 20, 1.0f});
  q.push_back({-1.0f, 0.5f});
  q.push_back({2.0f, 2.0f});
  q.push_back({NAN, 0.5f});
  std::vector<Vec2> got = detail::lookup_split_sum(runtime(), q);
  for (size_t i = 0; i < q.size(); ++i) {
    ASSERT_TRUE(std::isfinite(got[i].x) && std::isfinite(got[i].y)) << i;
    EXPECT_GE(got[i].x, 0.0f);
    EXPECT_GE(got[i].y, 0.0f);
    EXPECT_LE(got[i].x + got[i].y, 1.0f + 1e-3f) << i;
  }
  for (int i = 8; i <= 20; ++i) EXPECT_NEAR(got[size_t(i)].x + got[size_t(i)].y, 1.0f, 0.01f) << "n·v " << q[size_t(i)].x;
  const std::vector<float>& table = detail::split_sum_table();
  for (size_t i = 0; i < table.size(); i += 2)
    ASSERT_TRUE(std::isfinite(table[i]) && table[i] >= 0 && table[i + 1] >= 0 && table[i] + table[i + 1] <= 1.0f + 1e-3f)
        << "cell " << i / 2 << ": " << table[i] << ", " << table[i + 1];
}

EnvironmentMap constant_map(EnvironmentMap::Kind kind, int w, Vec4 c) {
  EnvironmentMap m;
  m.kind = kind;
  m.width = w;
  m.height = kind == EnvironmentMap::LatLong ? w / 2 : w;
  m.rgba.resize(m.texel_count() * 4);
  for (size_t i = 0; i < m.texel_count(); ++i) {
    m.rgba[4 * i] = c.x;
    m.rgba[4 * i + 1] = c.y;
    m.rgba[4 * i + 2] = c.z;
    m.rgba[4 * i + 3] = c.w;
  }
  return m;
}

TEST(GlossyPrefilter, AConstantEnvironmentStaysConstant) {
  const Vec4 c{0.25f, 1.5f, 3.0f, 1.0f};
  for (auto kind : {EnvironmentMap::LatLong, EnvironmentMap::Cube, EnvironmentMap::Sphere}) {
    EnvironmentMap m = constant_map(kind, kind == EnvironmentMap::Cube ? 32 : 64, c);
    std::vector<EnvironmentMap> levels = detail::prefiltered_levels(runtime(), m);
    ASSERT_EQ(levels.size(), size_t(detail::kGlossyLevels - 1));
    double worst = 0;
    for (const EnvironmentMap& l : levels)
      for (size_t i = 0; i < l.texel_count(); ++i)
        for (int k = 0; k < 4; ++k)
          worst = std::max(worst, std::abs(double(l.rgba[4 * i + size_t(k)]) - double((&c.x)[k])) / double((&c.x)[k]));
    RecordProperty(std::string("relative_max_") + kind_name(kind), std::to_string(worst));
    // float sums of up to 128 weighted samples: a few ulps
    EXPECT_LE(worst, 1e-5) << kind_name(kind);
  }
}

// A roughness-1 prefiltered level of a map that is 1 on the upper hemisphere and 0 below is
// smooth and in [0, 1]; the glossy sample at any roughness stays within the map's range.
TEST(GlossyPrefilter, RoughLevelsStayWithinTheMapsRange) {
  EnvironmentMap m = test::latlong_map(128, [](int, int y, int, int h) {
    float v = y < h / 2 ? 1.0f : 0.0f;
    return std::array<float, 4>{v, v, v, 1.0f};
  });
  std::vector<Vec3> dirs;
  for (int i = 0; i < 400; ++i) {
    double z = -1 + 2 * (i + 0.5) / 400, phi = 2.39996 * i, r = std::sqrt(1 - z * z);
    dirs.push_back({float(r * std::cos(phi)), float(z), float(r * std::sin(phi))});
  }
  for (float rough : {0.0f, 0.1f, 0.3f, 0.55f, 1.0f}) {
    std::vector<Vec4> e = detail::sample_glossy(runtime(), m, rough, dirs);
    for (const Vec4& v : e) {
      ASSERT_TRUE(std::isfinite(v.x)) << rough;
      EXPECT_GE(v.x, -1e-6f);
      EXPECT_LE(v.x, 1.0f + 1e-5f);
    }
    // straight up sees the bright half whatever the roughness, mostly
    EXPECT_GT(e[399].x, 0.6f) << rough;
  }
}


// test::smooth_latlong is linear in the direction d: (0.5 + 0.4 d.y, 0.5 + 0.3 d.z, 0.5 − 0.3 d.x).
// The n = v = r prefilter of a linear map is then the map at n with its linear part scaled by the
// lobe's mean cosine c(ρ) = Σ(n·l)² / Σ(n·l) over GGX half vectors (2/3 at ρ = 1, analytically):
// an absolute check of the chain, independent of any other prefilter.
TEST(GlossyPrefilter, ALinearEnvironmentBlursByTheLobesMeanCosine) {
  auto mean_cosine = [](double rough) {
    const double a = rough * rough, a2 = a * a;
    double num = 0, den = 0;
    const int n = 1 << 16;
    for (int i = 0; i < n; ++i) {
      double x1 = (i + 0.5) / n, ct = std::sqrt((1 - x1) / (1 + (a2 - 1) * x1)), nl = 2 * ct * ct - 1;
      if (nl > 0) num += nl * nl, den += nl;
    }
    return num / den;
  };
  EXPECT_NEAR(mean_cosine(1.0), 2.0 / 3.0, 1e-4);
  EnvironmentMap cube = latlong_to_cube(test::context(), test::smooth_latlong(256), 64);
  for (float rough : {0.25f, 0.5f, 0.75f, 1.0f}) {
    EnvironmentMap m = detail::prefilter_environment(runtime(), cube, rough, 32, 32);
    const double c = mean_cosine(rough);
    std::vector<Vec4> coords;
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 32; ++i) coords.push_back({float(f), (float(i) + 0.5f) / 32, (float(j) + 0.5f) / 32, 0});
    std::vector<Vec4> dirs = detail::environment_direction(runtime(), EnvironmentMap::Cube, coords);
    double worst = 0, fit_num = 0, fit_den = 0;
    for (size_t k = 0; k < dirs.size(); ++k) {
      const Vec4& d = dirs[k];
      double want[3] = {0.5 + c * 0.4 * d.y, 0.5 + c * 0.3 * d.z, 0.5 - c * 0.3 * d.x};
      double lin[3] = {0.4 * d.y, 0.3 * d.z, -0.3 * d.x};
      for (int ch = 0; ch < 3; ++ch) {
        double got = m.rgba[4 * k + size_t(ch)];
        worst = std::max(worst, std::abs(got - want[ch]));
        fit_num += (got - 0.5) * lin[ch];
        fit_den += lin[ch] * lin[ch];
      }
    }
    std::printf("roughness %.2f: mean cosine %.4f, strata's chain %.4f (least squares), max error %.4f\n", rough, c,
                fit_num / fit_den, worst);
    RecordProperty("linear_max_error_r" + std::to_string(int(rough * 100)), std::to_string(worst));
    // measured 0.0020, 0.0026, 0.0040, 0.0071 (c 0.972, 0.861, 0.736, 0.651): what the mip filter
    // adds to the lobe (each sample reads a box of its own footprint), shrinking with the sample
    // count (512: ≤ 0.0017); with the footprint biased one level coarser (Karis's and cmgen's
    // K = 4) it was 0.0047 … 0.029
    EXPECT_LE(worst, 0.01) << rough;
  }
}

// A camera before two spheres in the smooth synthetic environment: `a` in view, `b` out of
// view (behind the camera).
Scene two_spheres(float rough_a, Vec3 f0_a, float rough_b) {
  Scene s = parse_scene(R"({"camera":{"eye":[0,0.3,3.4],"target":[0,0,0],"fov_y_deg":40,"near":0.3,"far":20},
    "image":{"width":128,"height":96,"background":[0,0,0,1]},
    "lights":[{"type":"directional","direction":[-0.3,-1,-0.4],"color":[0.6,0.6,0.6]}],
    "objects":[{"name":"a","primitive":{"type":"sphere","radius":1,"segments":48,"rings":24},
      "material":{"color":[0.8,0.6,0.4],"ambient":0.05,"diffuse":0.3,"reflectivity":0.9}},
      {"name":"b","primitive":{"type":"sphere","radius":0.5},"transform":{"translate":[0,0,9]},
      "material":{"color":[0.8,0.8,0.8],"reflectivity":0.5}}]})",
                        "two-spheres", ".");
  s.materials[0].roughness = rough_a;
  s.materials[0].f0 = f0_a;
  s.materials[1].roughness = rough_b;
  s.environment.present = true;
  s.environment.map = test::smooth_latlong();
  s.environment.source = "<synthetic>";
  return s;
}

TEST(GlossyShading, RoughnessZeroKeepsTodaysBitsWithTheChainUploaded) {
  // the out-of-view sphere's roughness makes the scene upload the prefiltered chain; the mirror
  // sphere in view must not change by a bit, in every parameterization
  for (auto kind : {EnvmapKind::as_loaded, EnvmapKind::cube, EnvmapKind::sphere}) {
    RenderOptions o;
    o.envmap = kind;
    Renderer plain(test::context(), two_spheres(0, {-1, -1, -1}, 0));
    Renderer chained(test::context(), two_spheres(0, {-1, -1, -1}, 0.5f));
    EXPECT_TRUE(test::same_bits(plain.render(o).image, chained.render(o).image)) << to_string(kind);
  }
}

// Raster against the ray tracer, RMSE over RGB; the ray tracer at 256 samples.
ImageError glossy_vs_raytrace(const Scene& s, EnvmapKind kind, Image* raster_out = nullptr) {
  Renderer r(test::context(), s);
  RenderOptions o;
  o.envmap = kind;
  Image raster = r.render(o).image;
  o.reflections = ReflectionMode::raytrace;
  Image traced = r.render(o).image;
  if (raster_out) *raster_out = raster;
  return image_error(raster, traced);
}

TEST(GlossyShading, RoughSpheresAgainstTheRayTracer) {
  struct Row {
    float rough;
    Vec3 f0;
    double bound;
  };
  const Vec3 none{-1, -1, -1}, gold{1.0f, 0.78f, 0.34f};
  // bounds: about 1.4× the largest of the two lookups measured (docs/reflections.md's table).
  // What remains is the split sum's n = v = r lobe (round and centred on the dominant direction,
  // where GGX's lobe stretches at grazing angles), the chain's interpolation between roughness
  // levels, and the ray tracer's own noise (RMSE ≈ 0.002 at 256 samples, TwoSeedsAgreeToTheirNoise);
  // at roughness 0 the silhouette pixels (Fresnel's bright rim, max 0.48 on 0.07% of pixels)
  const Row rows[] = {{0.0f, gold, 0.008}, {0.25f, none, 0.0045}, {0.5f, none, 0.013},
                      {0.5f, gold, 0.009}, {0.8f, gold, 0.0065}, {1.0f, none, 0.006}};
  for (const Row& row : rows) {
    for (auto kind : {EnvmapKind::as_loaded, EnvmapKind::cube}) {
      ImageError e = glossy_vs_raytrace(two_spheres(row.rough, row.f0, 0), kind);
      std::printf("roughness %.2f f0 %s %s: RMSE %.5f, max %.4f, %.2f%% off by > 1/255\n", row.rough,
                  row.f0.x < 0 ? "none" : "gold", to_string(kind).c_str(), e.rmse, e.max_abs, 100 * e.over_1_255);
      RecordProperty("rmse_r" + std::to_string(int(row.rough * 100)) + (row.f0.x < 0 ? "" : "_f0") + "_" +
                         to_string(kind),
                     std::to_string(e.rmse));
      EXPECT_LE(e.rmse, row.bound) << row.rough << " " << to_string(kind);
    }
  }
}

TEST(GlossyShading, GrazingAnglesAndRoughnessOneAreBoundedAndNeverNaN) {
  for (float rough : {0.0f, 0.05f, 0.5f, 1.0f}) {
    Scene s = two_spheres(rough, {1, 1, 1}, 0);
    s.materials[0].reflectivity = 1;
    Renderer r(test::context(), s);
    Image im = r.render({}).image;
    float hi = 0;
    for (float v : im.rgba) {
      ASSERT_TRUE(std::isfinite(v)) << rough;
      hi = std::max(hi, v);
    }
    // reflectivity 1, F0 1: at most the map's largest value (0.9) plus the lights' Phong terms
    EXPECT_LE(hi, 1.6f) << rough;
  }
}

// The ray tracer's noise: two seeds against each other.
TEST(GlossyRaytrace, TwoSeedsAgreeToTheirNoise) {
  Scene s = two_spheres(0.5f, {1.0f, 0.78f, 0.34f}, 0);
  auto env = std::make_shared<detail::DeviceEnvironment>(runtime(), s.environment.map);
  detail::RayTracer rt(s, [env](const std::vector<Vec3>& d) { return env->sample(d); });
  detail::RaytraceOptions a, b;
  b.seed = 1;
  Image ia = rt.render(s.camera, s.width, s.height, a), ib = rt.render(s.camera, s.width, s.height, b);
  Image ia2 = rt.render(s.camera, s.width, s.height, a);
  EXPECT_TRUE(test::same_bits(ia, ia2)) << "a fixed seed repeats";
  a.threads = 1;
  EXPECT_TRUE(test::same_bits(ia, rt.render(s.camera, s.width, s.height, a))) << "any thread count";
  ImageError e = image_error(ia, ib);
  std::printf("ray tracer, roughness 0.5, 256 samples, seeds 0 and 1: RMSE %.6f, max %.5f\n", e.rmse, e.max_abs);
  RecordProperty("seed_rmse", std::to_string(e.rmse));
  EXPECT_GT(e.rmse, 0.0) << "the seeds differ";
  // measured 0.0027 (each image's own noise ≈ 0.0027/√2); the largest differences are rim pixels,
  // where G₂·(v·h)/((n·h)(n·v)) varies most between samples
  EXPECT_LE(e.rmse, 4e-3);
}

// scene/examples/glossy.json (four spheres of rising roughness in Blender's courtyard, whose sun
// is ~55 in a 1024 × 512 map) against the ray tracer at 256 samples.
TEST(GlossyScene, ExampleAgainstTheRayTracer) {
  Scene s = load_scene(STRATA_SOURCE_DIR "/scene/examples/glossy.json");
  RenderOptions o;
  o.width = 200;
  o.height = 100;
  Renderer r(test::context(), s);
  Image raster = r.render(o).image;
  o.reflections = ReflectionMode::raytrace;
  Image traced = r.render(o).image;
  ImageError e = image_error(raster, traced);
  std::printf("glossy.json 200x100: RMSE %.4f, max %.3f, %.2f%% off by > 1/255\n", e.rmse, e.max_abs,
              100 * e.over_1_255);
  RecordProperty("rmse", std::to_string(e.rmse));
  for (float v : raster.rgba) ASSERT_TRUE(std::isfinite(v));
  // the sun: its few texels dominate the RMSE (max ≈ 11 at silhouettes and in the rough
  // reflections, where 256 samples still see it as noise); measured 0.057 (0.066 at 400 × 200)
  EXPECT_LE(e.rmse, 0.08);
}

TEST(GlossyScene, KeysAreChecked) {
  auto load = [](const std::string& material) {
    return parse_scene(R"({"objects":[{"primitive":{"type":"quad"},"material":)" + material + "}]}", "g.json", ".");
  };
  EXPECT_EQ(load(R"({"roughness":0.4,"f0":0.04})").materials[0].f0.y, 0.04f);
  EXPECT_EQ(load(R"({"f0":[1,0.5,0.25]})").materials[0].f0.z, 0.25f);
  EXPECT_EQ(load(R"({"roughness":0.4})").materials[0].roughness, 0.4f);
  EXPECT_FALSE(load("{}").materials[0].has_f0());
  for (const char* bad : {R"({"roughness":1.5})", R"({"roughness":-0.1})", R"({"f0":2})", R"({"f0":[1,2,0]})",
                          R"({"f0":[1,1]})", R"({"f0":"x"})"}) {
    std::string msg = test::error_message([&] { load(bad); });
    EXPECT_NE(msg.find("g.json"), std::string::npos) << bad << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  Scene s = load("{}");
  s.materials[0].roughness = NAN;
  EXPECT_NE(test::error_message([&] { validate(s); }).find("roughness"), std::string::npos);
  s.materials[0].roughness = 0;
  s.materials[0].f0 = {0.5f, 1.5f, 0};
  EXPECT_NE(test::error_message([&] { validate(s); }).find("f0"), std::string::npos);
}

// Filament's cmgen (Debian's libfilament-tools 1.9.25) prefilters the same environment: its
// roughness blur (--extract-blur, GGX with α = roughness², 1024 samples, its own mip-filtered
// importance sampling, one level coarser than the samples' footprint) of a 64² cube against
// strata's envmap_prefilter of the same 64² cube.
// cmgen's faces are matched to strata's at roughness 0 (each of its faces to the strata face and
// orientation that fits it best: its lat-long reading and face layout are its own), then that
// match is used at every roughness.
TEST(GlossyCmgen, PrefilteredLevelsMatchFilament) {
  if (std::system("command -v cmgen >/dev/null 2>&1 && command -v oiiotool >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "cmgen (libfilament-tools) or oiiotool is not installed (scripts/setup)";
  const std::string dir = ::testing::TempDir() + "strata-cmgen";
  std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str());
  EnvironmentMap src = test::smooth_latlong(256);
  Image im{src.width, src.height, src.rgba};
  write_image(im, dir + "/rgba.exr");
  ASSERT_EQ(std::system(("oiiotool '" + dir + "/rgba.exr' --ch R,G,B -o '" + dir + "/env.exr'").c_str()), 0);
  const int n = 64;
  EnvironmentMap cube = latlong_to_cube(test::context(), src, n);
  auto faces_of = [&](float rough) {
    const std::string out = dir + "/r" + std::to_string(int(rough * 1000));
    std::string cmd = "cmgen -q --no-mirror -s " + std::to_string(n) + " -f exr --extract='" + out + "'" +
                      (rough > 0 ? " --extract-blur=" + std::to_string(rough) : "") + " '" + dir + "/env.exr'";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::vector<Image> f;
    for (const char* name : {"px", "nx", "py", "ny", "pz", "nz"}) f.push_back(read_image(out + "/env/" + name + ".exr"));
    return f;
  };
  // texel (i, j) of strata face `face` under orientation o (bit 0: flip x, 1: flip y, 2: transpose)
  auto at = [&](const EnvironmentMap& m, int face, int o, int i, int j) {
    if (o & 4) std::swap(i, j);
    if (o & 1) i = n - 1 - i;
    if (o & 2) j = n - 1 - j;
    return &m.rgba[((size_t(face) * n + size_t(j)) * n + size_t(i)) * 4];
  };
  auto face_rmse = [&](const Image& f, const EnvironmentMap& m, int face, int o) {
    double sum = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
          double d = double(f.rgba[(size_t(j) * n + size_t(i)) * 4 + size_t(c)]) - at(m, face, o, i, j)[c];
          sum += d * d;
        }
    return std::sqrt(sum / (3.0 * n * n));
  };
  std::vector<Image> base = faces_of(0);
  int match_face[6], match_o[6];
  double worst0 = 0;
  for (int k = 0; k < 6; ++k) {
    ASSERT_EQ(base[size_t(k)].width, n);
    double best = 1e30;
    for (int face = 0; face < 6; ++face)
      for (int o = 0; o < 8; ++o) {
        double e = face_rmse(base[size_t(k)], cube, face, o);
        if (e < best) best = e, match_face[k] = face, match_o[k] = o;
      }
    worst0 = std::max(worst0, best);
  }
  std::printf("cmgen vs strata, roughness 0 (the conversion alone): RMSE %.5f\n", worst0);
  // two lat-long → cube conversions (cmgen's filter and strata's bilinear texel-centre sample):
  // measured 0.0075
  EXPECT_LE(worst0, 0.01) << "the faces were matched";
  // measured 0.0031, 0.0031, 0.0076, 0.0122, 0.0182 (0.5% … 2.9% of the mean): the difference
  // grows with roughness, cmgen's lod bias (K = 4) widening its lobe (docs/environment-maps.md);
  // the bounds hold these numbers (×1.3) so that a change shows
  const std::pair<float, double> levels[] = {{0.125f, 0.0045}, {0.25f, 0.0045}, {0.5f, 0.010}, {0.75f, 0.016},
                                             {1.0f, 0.024}};
  for (auto [rough, bound] : levels) {
    std::vector<Image> theirs = faces_of(rough);
    EnvironmentMap ours = detail::prefilter_environment(runtime(), cube, rough, n, n);
    double sum = 0, mean = 0;
    for (int k = 0; k < 6; ++k) {
      double e = face_rmse(theirs[size_t(k)], ours, match_face[k], match_o[k]);
      sum += e * e;
    }
    for (float v : ours.rgba) mean += v;
    mean /= double(ours.rgba.size());
    double rmse = std::sqrt(sum / 6);
    std::printf("cmgen vs strata, roughness %.3f: RMSE %.5f (%.3f%% of the mean %.3f)\n", rough, rmse,
                100 * rmse / mean, mean);
    RecordProperty("cmgen_rmse_r" + std::to_string(int(rough * 1000)), std::to_string(rmse));
    EXPECT_LE(rmse, bound) << rough;
  }
}

}  // namespace
}  // namespace strata
