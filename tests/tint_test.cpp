// Coloured transmission (Material::transmittance, docs/methods.md "Coloured transmission"): red
// glass passes red, every exact method composites per channel as the float64 reference does, the
// approximate methods' error is measured, and a scene's alpha-only materials keep their bits in
// the tint variant of the kernels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

// float32 against float64, as Transparency's exact methods: a rounding of ~6e-8 relative a layer.
constexpr double kExactTolerance = 1.0 / 1024;

const std::vector<std::string> kExact = {"abuffer", "peel", "dual-peel", "bsp"};
const std::vector<std::string> kEveryBlending = {"abuffer", "peel",  "peel-classic", "dual-peel", "kbuffer", "wboit",
                                                 "wavg",    "sorted", "convex",      "bsp"};

bool all_finite(const Image& im) {
  return std::all_of(im.rgba.begin(), im.rgba.end(), [](float v) { return std::isfinite(v); });
}

Image render(Renderer& r, const std::string& method, int layers = 0) {
  RenderOptions o;
  o.method = parse_method(method);
  o.layers = layers;
  return r.render(o).image;
}

// Panes facing the camera over all of a 32×32 image, front first, over a white background:
// each {alpha, colour, transmittance}, unlit.
struct Pane {
  float alpha;
  Vec3 color, transmittance;
};
Scene panes(const std::vector<Pane>& ps) {
  std::string objects;
  for (size_t i = 0; i < ps.size(); ++i) {
    const Pane& p = ps[i];
    auto v = [](Vec3 c) {
      return "[" + std::to_string(c.x) + "," + std::to_string(c.y) + "," + std::to_string(c.z) + "]";
    };
    objects += std::string(i ? "," : "") + R"({"primitive":{"type":"quad","size":[8,8]},"transform":{"translate":[0,0,)" +
               std::to_string(-1.0 * double(i)) + R"(]},"material":{"model":"unlit","color":)" + v(p.color) +
               R"(,"alpha":)" + std::to_string(p.alpha) + R"(,"transmittance":)" + v(p.transmittance) + "}}";
  }
  // the camera off the quads' centre, so that no pixel centre lies on their diagonals
  return parse_scene(R"({"camera":{"eye":[0.0137,0.0071,3],"target":[0.0137,0.0071,0],"fov_y_deg":40,"near":0.5,"far":20},
    "image":{"width":32,"height":32,"background":[1,1,1,1]},"objects":[)" +
                         objects + "]}",
                     "panes", ".");
}

// The expected pixel, composited front to back per channel in double.
std::array<double, 4> expected(const std::vector<Pane>& ps) {
  std::array<double, 4> acc{0, 0, 0, 0}, T{1, 1, 1, 1};
  for (const Pane& p : ps) {
    const double a = p.alpha, c[3] = {p.color.x, p.color.y, p.color.z},
                 t[3] = {p.transmittance.x, p.transmittance.y, p.transmittance.z};
    for (int k = 0; k < 3; ++k) acc[size_t(k)] += T[size_t(k)] * a * c[k];
    acc[3] += T[3] * a;
    for (int k = 0; k < 3; ++k) T[size_t(k)] *= (1 - a) * t[k];
    T[3] *= 1 - a;
  }
  for (size_t k = 0; k < 4; ++k) acc[k] += T[k];
  return acc;
}

double max_diff(const Image& im, const std::array<double, 4>& want) {
  double d = 0;
  for (size_t p = 0; p < im.rgba.size() / 4; ++p)
    for (size_t k = 0; k < 4; ++k) d = std::max(d, std::abs(double(im.rgba[4 * p + k]) - want[k]));
  return d;
}

// White light behind one clear pane of red transmittance comes out red: (1, 0, 0) plus the
// pane's own colour times its alpha. One fragment a pixel: every blending method computes
// c + t·background, exact to float rounding (2e-7 relative; the bound 1e-6).
TEST(Tint, RedGlassPassesRed) {
  const std::vector<Pane> clear = {{0.0f, {0.3f, 0.6f, 0.9f}, {1, 0, 0}}};
  const std::vector<Pane> coloured = {{0.25f, {0.2f, 0.4f, 0.6f}, {1, 0, 0}}};
  for (const auto* ps : {&clear, &coloured}) {
    Scene s = panes(*ps);
    Renderer r(test::context(), s);
    const auto want = expected(*ps);
    if (ps == &clear) {
      EXPECT_EQ(want[0], 1.0);
      EXPECT_EQ(want[1], 0.0);
      EXPECT_EQ(want[2], 0.0);
    }
    for (const std::string& m : kEveryBlending) {
      Image im = render(r, m);
      EXPECT_LE(max_diff(im, want), 1e-6) << m << " alpha " << ps->front().alpha;
    }
    // mboit: one fragment's moments give it no transmittance in front after the resolve's
    // normalization, but it holds a filter's 0 at 1e-6 (as an alpha's 1 at 1 − 1e-6): 1e-6 more
    {
      Image im = render(r, "mboit");
      EXPECT_LE(max_diff(im, want), 2e-6) << "mboit alpha " << ps->front().alpha;
    }
    EXPECT_LE(max_diff(composite_exact(r.fragments({}), s.background), want), 1e-6) << "the reference";
    RenderOptions rt;
    rt.reflections = ReflectionMode::raytrace;
    // the ray tracer composites every hit in double
    Image traced = r.render(rt).image;
    size_t off = 0;
    for (size_t p = 0; p < traced.rgba.size() / 4; ++p)
      for (size_t k = 0; k < 4; ++k)
        if (std::abs(double(traced.rgba[4 * p + k]) - want[k]) > 1e-6) {
          ++off;
          break;
        }
    EXPECT_EQ(off, 0u) << "the ray tracer";
  }
}

// Red glass in front of green glass passes nothing of the background: each lets through only
// what the other stops. The exact methods (and kbuffer within its K, sorted and convex on these
// separated panes) composite per channel in order: within 1e-6 of the double answer.
TEST(Tint, RedBehindGreenPassesNothing) {
  const std::vector<Pane> ps = {{0.2f, {0.9f, 0.1f, 0.1f}, {1, 0.05f, 0.05f}},
                                {0.3f, {0.1f, 0.9f, 0.1f}, {0.05f, 1, 0.05f}},
                                {0.1f, {0.1f, 0.1f, 0.9f}, {0.2f, 0.3f, 1}}};
  Scene s = panes(ps);
  Renderer r(test::context(), s);
  const auto want = expected(ps);
  for (const char* m : {"abuffer", "peel", "dual-peel", "kbuffer", "sorted", "convex", "bsp"})
    EXPECT_LE(max_diff(render(r, m), want), 1e-6) << m;
}

// Random intersecting triangles with random filters (and 40 coplanar duplicates): every exact
// method against composite_exact of the fragments, per channel, within kExactTolerance; abuffer
// and peel composite with the same operations in the same order, so their bits agree.
Scene tinted_triangles(uint32_t seed) {
  Scene s = test::transparent_triangles(seed, 250, 40);
  std::mt19937 rng(seed * 31u);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (Material& m : s.materials) m.transmittance = {u(rng), u(rng), u(rng)};
  return s;
}

TEST(Tint, ExactMethodsMatchTheReferencePerChannel) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    Scene s = tinted_triangles(seed);
    Renderer r(test::context(), s);
    Fragments f = r.fragments({});
    ASSERT_EQ(f.transmittance.size(), f.key.size() * 3) << "a tinted scene's fragments carry their transmittance";
    Image exact = composite_exact(f, s.background);
    Image a = render(r, "abuffer");
    EXPECT_EQ(a.rgba, render(r, "peel").rgba) << "seed " << seed;
    for (const std::string& m : kExact) {
      Image im = render(r, m);
      ImageError e = image_error(im, exact);
      RecordProperty(m + "_seed_" + std::to_string(seed) + "_max_abs", std::to_string(e.max_abs));
      EXPECT_LE(e.max_abs, kExactTolerance) << m << " seed " << seed;
      EXPECT_TRUE(all_finite(im)) << m;
    }
    // the tint matters: the same scene composited as alpha alone is far from it
    Fragments grey = f;
    grey.transmittance.clear();
    EXPECT_GT(image_error(composite_exact(grey, s.background), exact).max_abs, 0.05);
  }
}

// kbuffer is exact while a pixel has at most K fragments: on three panes at K = 8 it is (above);
// here at K = 2, 4 on the random scene its error is its merging's, recorded and never a NaN.
// The approximate methods likewise, on the example scene and the random one.
TEST(Tint, ApproximateMethodsErrorIsMeasuredAndFinite) {
  Scene ex = load_scene(STRATA_SOURCE_DIR "/scene/examples/tinted-glass.json");
  ex.width = 200;
  ex.height = 150;
  Scene rnd = tinted_triangles(4);
  struct Case {
    std::string method;
    int layers;
    double bound[2];  // rmse on the example and on the random scene: the measured values with room
  };
  // measured (rmse): kbuffer 2: 0.048, 0.039; kbuffer 4: 0 (depth ≤ 4), 0.002; wboit 0.245, 0.142;
  // wavg 0.186, 0.168; stipple 0.187, 0.217; sorted 0.065, 0.193; convex 0.063, 0.221;
  // peel-classic 0, 0.010; opaque 0.136, 0.190; mboit (4 moments) 0.121, 0.062
  const std::vector<Case> cases = {{"kbuffer", 2, {0.08, 0.06}},   {"kbuffer", 4, {1e-6, 0.004}},
                                   {"wboit", 0, {0.35, 0.21}},     {"wavg", 0, {0.28, 0.25}},
                                   {"stipple", 0, {0.28, 0.33}},   {"sorted", 0, {0.1, 0.29}},
                                   {"convex", 0, {0.1, 0.33}},     {"peel-classic", 0, {1e-6, 0.016}},
                                   {"opaque", 0, {0.2, 0.29}},     {"mboit", 0, {0.17, 0.09}}};
  for (const Scene* s : {&ex, &rnd}) {
    Renderer r(test::context(), *s);
    Image exact = composite_exact(r.fragments({}), s->background);
    for (const Case& c : cases) {
      Image im = render(r, c.method, c.layers);
      ASSERT_TRUE(all_finite(im)) << c.method;
      ImageError e = image_error(im, exact);
      const std::string name = (s == &ex ? "tinted-glass_" : "random_") + c.method +
                               (c.layers ? "_" + std::to_string(c.layers) : std::string());
      RecordProperty(name + "_rmse", std::to_string(e.rmse));
      RecordProperty(name + "_max_abs", std::to_string(e.max_abs));
      std::printf("%-28s rmse %.5f  max %.5f  over 1/255 %.4f\n", name.c_str(), e.rmse, e.max_abs, e.over_1_255);
      EXPECT_LE(e.rmse, c.bound[s == &ex ? 0 : 1]) << name;
    }
  }
}

// The example scene against the ray tracer, which composites every hit per channel in double:
// the exact methods differ only where a pixel centre lies within rounding of an edge (snapped
// raster edges against exact hits) and by float against double. Bound as
// Composition's: at most 1% of the pixels off by more than 1/255.
TEST(Tint, TintedGlassExampleAgreesWithTheRayTracer) {
  Scene s = load_scene(STRATA_SOURCE_DIR "/scene/examples/tinted-glass.json");
  s.width = 200;
  s.height = 150;
  Renderer r(test::context(), s);
  RenderOptions rto;
  rto.reflections = ReflectionMode::raytrace;
  Image ref = r.render(rto).image;
  ASSERT_TRUE(all_finite(ref));
  for (const std::string& m : kExact) {
    Image im = render(r, m);
    ImageError e = image_error(im, ref);
    RecordProperty(m + "_over_1_255", std::to_string(e.over_1_255));
    std::printf("%-10s vs ray tracer: over 1/255 %.5f  rmse %.6f\n", m.c_str(), e.over_1_255, e.rmse);
    EXPECT_LE(e.over_1_255, 0.01) << m;
  }
  // and the tint shows: with white filters the image is far from it
  Scene grey = s;
  for (Material& m : grey.materials) m.transmittance = {1, 1, 1};
  Renderer rg(test::context(), grey);
  EXPECT_GT(image_error(render(rg, "abuffer"), ref).over_1_255, 0.05);
}

// A scene's alpha-only materials give the same bits whether or not the scene also has a tinted
// material (which switches the frame to the tint variant of the kernels): (1 − α)·1 is 1 − α,
// and the tint variant composites with the plain program's operations otherwise. Here the
// tinted material is used by no triangle, so the geometry, the key ids and every fragment are
// the alpha scene's.
TEST(Tint, AlphaMaterialsKeepTheirBitsInTheTintVariant) {
  Scene plain = test::transparent_triangles(5, 250, 40);
  Scene tinted = plain;
  Material glass;
  glass.transmittance = {1.0f, 0.2f, 0.1f};
  tinted.materials.push_back(glass);
  Renderer a(test::context(), plain), b(test::context(), tinted);
  std::vector<std::string> methods = kEveryBlending;
  methods.push_back("stipple");
  methods.push_back("opaque");
  methods.push_back("mboit");
  for (const std::string& m : methods) {
    for (int layers : {0, 8}) {
      if (layers && m != "kbuffer") continue;
      Image x = render(a, m, layers), y = render(b, m, layers);
      ImageError e = image_error(x, y);
      RecordProperty(m + (layers ? "_8" : "") + "_max_abs", std::to_string(e.max_abs));
      if (m == "dual-peel" || m == "kbuffer") {
        // the back layers' (dual-peel) and merged slots' (kbuffer beyond K: this scene's pixels
        // have up to ~20 fragments) colour transmittance
        // is the product of their fragments' 1 − α, where the plain program takes 1 − their
        // merged alpha: the same value, rounded differently
        EXPECT_LE(e.max_abs, 1e-5) << m;
      } else {
        EXPECT_TRUE(test::same_bits(x, y)) << m << (layers ? " K=8" : "") << ": max " << e.max_abs;
      }
    }
  }
  // the fragments as read back: the same, with a transmittance of 1 − α in every channel
  Fragments fa = a.fragments({}), fb = b.fragments({});
  EXPECT_EQ(fa.key, fb.key);
  EXPECT_EQ(fa.rgba, fb.rgba);
  ASSERT_EQ(fb.transmittance.size(), fb.key.size() * 3);
  for (size_t i = 0; i < fb.key.size(); ++i)
    for (size_t k = 0; k < 3; ++k) ASSERT_EQ(fb.transmittance[3 * i + k], 1.0f - fb.rgba[4 * i + 3]);
}

// The key in a scene file: parsed, and validated like alpha.
TEST(Tint, TransmittanceKeyIsParsedAndValidated) {
  const std::string head = R"({"camera":{"eye":[0,0,3],"target":[0,0,0]},"image":{"width":8,"height":8},
    "objects":[{"primitive":{"type":"quad"},"material":{"alpha":0.2,"transmittance":)";
  Scene s = parse_scene(head + "[1,0.5,0]}}]}", "key", ".");
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_EQ(s.materials[0].transmittance.x, 1.0f);
  EXPECT_EQ(s.materials[0].transmittance.y, 0.5f);
  EXPECT_EQ(s.materials[0].transmittance.z, 0.0f);
  EXPECT_TRUE(s.materials[0].tinted());
  EXPECT_FALSE(Material{}.tinted());
  EXPECT_THROW(parse_scene(head + "[1,1.5,0]}}]}", "key", "."), Error);
  EXPECT_THROW(parse_scene(head + "[1,1]}}]}", "key", "."), Error);
}

}  // namespace
}  // namespace strata
