// Anti-aliasing (RenderOptions::samples). The patterns are the standard ones; an edge pixel takes
// the fraction of its samples a triangle covers. Sample shading: the resolve is exactly the
// average of the per-sample frames, for every method, with mirrors and environment maps.
// Multisample (the default): abuffer's one pass shades once per pixel and matches the multisample
// reference, the per-sample methods shade at the centre too; the exact methods match the exact
// reference at the same samples; 4 samples against the 16× supersampled reference is within a
// stated bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "generated_scenes.hpp"
#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

// float32 front-to-back compositing against the float64 reference, as the single-sample
// method-vs-reference tests (transparency_test.cpp kExactTolerance): each layer adds a rounding
// of ~6e-8 relative; 2^-10 is the bound docs/methods.md gives. Averaging samples cannot raise it:
// |mean(a_k) − mean(r_k)| ≤ max_k |a_k − r_k|.
constexpr double kExactTolerance = 1.0 / 1024;
// The averages themselves: the device sums 4 float images (values ≤ 1 here) in float, the
// reference in double, so they differ by a few float ulps of 1 (6e-8 each) at most.
constexpr double kAverageRounding = 1e-6;
// The 4-sample error against the 16-sample reference on the demo scene at 256 × 192
// (docs/rasterization.md §8): measured RMSE 0.0034 (0.0094 at 1 sample). The bound leaves the
// demo scene room to change (the frame is deterministic, so no noise needs it); the test also
// asserts 4 samples at most half the single-sample error.
constexpr double kFourSampleRmseBound = 0.005;

// The methods whose result is the exact composite on the random scene below (docs/methods.md);
// kbuffer is exact only where no pixel has more than K fragments, so it is checked by depth.
const std::set<std::string> kExact = {"abuffer", "peel", "dual-peel", "bsp"};


std::array<float, 16> clip_of(const Scene& s, const RenderOptions& o) {
  if (o.use_view_projection) {
    std::array<float, 16> m{};
    std::copy(o.view_projection, o.view_projection + 16, m.begin());
    return m;
  }
  return view_projection(s.camera, o.width > 0 ? o.width : s.width, o.height > 0 ? o.height : s.height);
}

// `o` at sample `k` of `samples` alone: one sample, its offset matrix.
RenderOptions at_sample(const Scene& s, const RenderOptions& o, int samples, int k) {
  RenderOptions one = o;
  one.samples = 1;
  one.use_view_projection = true;
  std::array<float, 16> m = sample_view_projection(clip_of(s, o), o.width > 0 ? o.width : s.width,
                                                   o.height > 0 ? o.height : s.height,
                                                   sample_positions(samples)[size_t(k)]);
  std::copy(m.begin(), m.end(), one.view_projection);
  return one;
}

// The resolve's float operations on the host: the sum in sample order, the last one added, then
// times 1/samples.
Image average(const std::vector<Image>& images) {
  Image out = images[0];
  const float scale = 1.0f / float(images.size());
  std::vector<float> sum = images[0].rgba;
  for (size_t k = 1; k + 1 < images.size(); ++k)
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += images[k].rgba[i];
  for (size_t i = 0; i < sum.size(); ++i) out.rgba[i] = (sum[i] + images.back().rgba[i]) * scale;
  return out;
}

TEST(AntiAlias, SamplePositionsAreTheStandardPatterns) {
  for (int n : {1, 2, 4, 8, 16}) {
    const auto& p = sample_positions(n);
    ASSERT_EQ(p.size(), size_t(n));
    std::set<std::pair<int, int>> distinct;
    for (const SamplePosition& s : p) {
      EXPECT_GE(s.x, -8) << n;  // inside the pixel: [-8, 8) sixteenths of the centre
      EXPECT_LT(s.x, 8) << n;
      EXPECT_GE(s.y, -8) << n;
      EXPECT_LT(s.y, 8) << n;
      distinct.insert({s.x, s.y});
    }
    EXPECT_EQ(distinct.size(), size_t(n)) << n;
  }
  EXPECT_EQ(sample_positions(1)[0].x, 0);
  // Vulkan's standard 4-sample locations from the pixel's corner: (0.375, 0.125), (0.875, 0.375),
  // (0.125, 0.625), (0.625, 0.875)
  const double vulkan4[4][2] = {{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(0.5 + sample_positions(4)[size_t(k)].x / 16.0, vulkan4[k][0]) << k;
    EXPECT_EQ(0.5 + sample_positions(4)[size_t(k)].y / 16.0, vulkan4[k][1]) << k;
  }
  // the last of Vulkan's 16: (0.0625, 0.0)
  EXPECT_EQ(sample_positions(16)[15].x, -7);
  EXPECT_EQ(sample_positions(16)[15].y, -8);
}

TEST(AntiAlias, OtherSampleCountsAreRefused) {
  for (int n : {0, 3, 5, 32, -4}) {
    EXPECT_THROW(sample_positions(n), Error) << n;
    Scene s = test::triangle_scene({{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}}, 16, 16);
    Renderer r(test::context(), s);
    RenderOptions o;
    o.samples = n;
    std::string msg = test::error_message([&] { r.render(o); });
    EXPECT_NE(msg.find("samples must be 1, 2, 4, 8 or 16, got " + std::to_string(n)), std::string::npos) << msg;
    o.reflections = ReflectionMode::raytrace;
    EXPECT_NE(test::error_message([&] { r.render(o); }).find("samples"), std::string::npos);
  }
  Scene s = test::triangle_scene({{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}}, 16, 16);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.samples = 4;
  o.read_nearest_keys = true;
  EXPECT_NE(test::error_message([&] { r.render(o); }).find("read_nearest_keys"), std::string::npos);
  o.read_nearest_keys = false;
  EXPECT_NE(test::error_message([&] { r.fragments(o); }).find("one sample at a time"), std::string::npos);
  o.sample = 4;
  EXPECT_NE(test::error_message([&] { r.fragments(o); }).find("RenderOptions::sample must be in 0..3, got 4"),
            std::string::npos);
  o.sample_shading = true;
  EXPECT_NE(test::error_message([&] { r.fragments(o); }).find("one sample position at a time"), std::string::npos);
}

// An opaque white rectangle over a black background, in a 16 × 16 image whose clip matrix is the
// identity (x_px = (x + 1)·8, y_px = (1 − y)·8): from (−4, −4) to (8.5 + 4.5/16, 8.5 − 1.5/16)
// pixels, edges that pass between sample positions (those are whole sixteenths), so a pixel's
// value is the fraction of its samples inside, counted here from sample_positions.
struct Rectangle {
  static constexpr double right = 8.5 + 4.5 / 16, bottom = 8.5 - 1.5 / 16;
  Scene scene;
  Rectangle() {
    auto ndc = [](double px, double py) { return Vec3{float(px / 8 - 1), float(1 - py / 8), 0.0f}; };
    Vec3 a = ndc(-4, -4), b = ndc(right, -4), c = ndc(right, bottom), d = ndc(-4, bottom);
    scene = test::triangle_scene({a, b, c, a, c, d}, 16, 16);
    scene.background = {0, 0, 0, 1};
  }
  // the covered fraction of pixel (i, j)'s samples; `sx`, `sy` flip the pattern's axes
  static double expected(int i, int j, int samples, int sx = 1, int sy = 1) {
    int in = 0;
    for (const SamplePosition& s : sample_positions(samples))
      in += (i + 0.5 + sx * s.x / 16.0 < right) && (j + 0.5 + sy * s.y / 16.0 < bottom);
    return double(in) / samples;
  }
};

TEST(AntiAlias, EdgePixelsTakeTheFractionOfTheirSamplesCovered) {
  Rectangle rect;
  Renderer r(test::context(), rect.scene);
  RenderOptions o = test::with_matrix(glm::mat4(1.0f));
  o.method = Method::opaque;
  for (int samples : {1, 4, 8}) {
    o.samples = samples;
    Frame f = r.render(o);
    EXPECT_EQ(f.stats.samples, samples);
    std::set<double> seen;
    bool flipped_differs = false;
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i) {
        const float* px = &f.image.rgba[(size_t(j) * 16 + size_t(i)) * 4];
        const double want = Rectangle::expected(i, j, samples);
        for (int c = 0; c < 3; ++c) ASSERT_EQ(double(px[c]), want) << samples << " samples, pixel " << i << "," << j;
        EXPECT_EQ(px[3], 1.0f);
        seen.insert(want);
        flipped_differs |= Rectangle::expected(i, j, samples, -1, 1) != want ||
                           Rectangle::expected(i, j, samples, 1, -1) != want;
      }
    if (samples == 1) {
      EXPECT_EQ(seen, (std::set<double>{0.0, 1.0})) << "one sample: aliased, every pixel in or out";
    } else {
      // partially covered edge pixels, among them the corner pixel (8, 8)
      EXPECT_GE(seen.size(), 4u) << samples << " samples";
      EXPECT_GT(Rectangle::expected(8, 8, samples), 0.0);
      EXPECT_LT(Rectangle::expected(8, 8, samples), 1.0);
    }
    // with 8 samples the pattern is not symmetric: a sample offset of the wrong sign on either
    // axis would give another image, so the test pins the direction of the offsets
    if (samples == 8) {
      EXPECT_TRUE(flipped_differs);
    }
  }
}

TEST(AntiAlias, TheResolveIsTheAverageOfTheSampleFramesForEveryMethod) {
  Scene s = test::transparent_triangles(5, 120, 20, 96, 72);
  s.objects.clear();  // the painter's methods need objects: one per 10 triangles
  for (uint32_t t = 0; t < s.triangle_count(); t += 10)
    s.objects.push_back({"o" + std::to_string(t), t, std::min(10u, s.triangle_count() - t)});
  Renderer r(test::context(), s);
  for (const MethodInfo& m : methods()) {
    RenderOptions o;
    o.method = m.method;
    o.samples = 4;
    o.sample_shading = true;
    Frame f = r.render(o);
    EXPECT_FALSE(f.stats.multisample_pass) << m.name;
    std::vector<Image> per_sample;
    uint64_t fragments = 0;
    uint32_t passes = 0;
    for (int k = 0; k < 4; ++k) {
      Frame one = r.render(at_sample(s, o, 4, k));
      per_sample.push_back(one.image);
      fragments += one.stats.fragments;
      passes += one.stats.passes;
    }
    EXPECT_TRUE(test::same_bits(f.image, average(per_sample))) << m.name;
    EXPECT_EQ(f.stats.samples, 4) << m.name;
    EXPECT_EQ(f.stats.fragments, fragments) << m.name << ": the samples' fragments, summed";
    EXPECT_EQ(f.stats.passes, passes) << m.name;
    EXPECT_FALSE(test::same_bits(per_sample[0], per_sample[1])) << m.name << ": the samples see different positions";
  }
}

TEST(AntiAlias, EveryMethodAtFourSamplesAgainstTheReferenceAtFourSamples) {
  Scene s = test::transparent_triangles(3, 250, 40, 160, 120);
  s.objects.clear();
  for (uint32_t t = 0; t < s.triangle_count(); t += 10)
    s.objects.push_back({"o" + std::to_string(t), t, std::min(10u, s.triangle_count() - t)});
  Renderer r(test::context(), s);
  RenderOptions o;
  o.samples = 4;
  const Image reference = exact_reference(r, o);
  std::vector<Image> sample_refs;
  for (int k = 0; k < 4; ++k) sample_refs.push_back(composite_exact(r.fragments(at_sample(s, o, 4, k)), s.background));
  for (const MethodInfo& m : methods()) {
    RenderOptions mo = o;
    mo.method = m.method;
    if (m.name == "kbuffer") mo.layers = 8;
    Frame f = r.render(mo);
    const double err = image_error(f.image, reference).max_abs;
    double worst_sample = 0;  // the method's own error, per sample
    for (int k = 0; k < 4; ++k)
      worst_sample =
          std::max(worst_sample, image_error(r.render(at_sample(s, mo, 4, k)).image, sample_refs[size_t(k)]).max_abs);
    RecordProperty(m.name + "_4_samples_max_abs", std::to_string(err));
    std::printf("[ aa ] %-12s 4 samples vs the 4-sample reference: max abs %.3g (worst single sample %.3g)\n",
                m.name.c_str(), err, worst_sample);
    const bool exact = kExact.count(m.name) || (m.name == "kbuffer" && f.stats.max_depth_complexity <= 8);
    if (exact) {
      EXPECT_LE(err, kExactTolerance) << m.name;
    }
    // no method's error grows by averaging: at most its worst sample's
    EXPECT_LE(err, worst_sample + kAverageRounding) << m.name;
  }
}

// The opaque method, the painter's methods, kbuffer and peel-classic are exact where their
// scenes allow: all opaque (the nearest fragment is the composite), separated objects (the
// painter's order is the key's; at most K fragments a pixel; no coplanar fragments).
TEST(AntiAlias, OpaqueAndPainterMethodsMatchTheReferenceWhereTheyAreExact) {
  Scene opaque_scene = test::transparent_triangles(4, 200, 0, 160, 120, 1.0f, 0.0f);
  Renderer ro(test::context(), opaque_scene);
  RenderOptions o;
  o.samples = 4;
  o.method = Method::opaque;
  EXPECT_LE(image_error(ro.render(o).image, exact_reference(ro, o)).max_abs, kExactTolerance);

  Scene sep = parse_scene(R"({"camera":{"eye":[0,0,5],"target":[0,0,0],"fov_y_deg":45,"near":0.5,"far":20},
    "image":{"width":96,"height":72,"background":[0.2,0.2,0.2,1]}, "lights": [],
    "objects":[
      {"primitive":{"type":"quad","size":[2,2]},"transform":{"translate":[0.3,0,1],"rotate_deg":[0,0,17]},"material":{"model":"unlit","color":[1,0,0],"alpha":0.5}},
      {"primitive":{"type":"quad","size":[2,2]},"transform":{"translate":[0,0.3,0],"rotate_deg":[0,0,-11]},"material":{"model":"unlit","color":[0,1,0],"alpha":0.6}},
      {"primitive":{"type":"quad","size":[2,2]},"transform":{"translate":[-0.3,0,-1]},"material":{"model":"unlit","color":[0,0,1],"alpha":0.7}}]})",
                          "separated", ".");
  Renderer rs(test::context(), sep);
  RenderOptions so;
  so.samples = 4;
  const Image ref = exact_reference(rs, so);
  // and kbuffer (depth 3 ≤ K = 4) and peel-classic (no coplanar fragments) are exact there too
  for (Method m : {Method::sorted, Method::convex, Method::abuffer, Method::kbuffer, Method::peel_classic}) {
    so.method = m;
    EXPECT_LE(image_error(rs.render(so).image, ref).max_abs, kExactTolerance) << to_string(m);
  }
}

// The sample sum is one more image in device memory, counted where the frame reports it (a
// Context of its own: device_bytes is the Context's peak).
TEST(AntiAlias, TheSampleSumIsCountedInDeviceMemory) {
  Context ctx;
  Rectangle rect;
  Renderer r(ctx, rect.scene);
  RenderOptions o = test::with_matrix(glm::mat4(1.0f));
  o.method = Method::abuffer;
  const uint64_t one = r.render(o).stats.device_bytes;
  o.samples = 4;
  o.sample_shading = true;
  const uint64_t four = r.render(o).stats.device_bytes;
  EXPECT_EQ(four - one, 16u * 16u * 16u) << "16 × 16 pixels of float4";
  // abuffer's one multisample pass resolves in the kernel: no sum, and no other buffer
  Context ctx2;
  Renderer r2(ctx2, rect.scene);
  o.samples = 1;
  o.sample_shading = false;
  const uint64_t one2 = r2.render(o).stats.device_bytes;
  o.samples = 4;
  Frame f = r2.render(o);
  EXPECT_TRUE(f.stats.multisample_pass);
  EXPECT_EQ(f.stats.device_bytes, one2);
}

// Mirrors and environment maps go through the same path: each sample's frame, reflections
// included, then the average; and inside a mirror the anti-aliased raster matches the ray tracer
// at the same samples (the reflections line up per sample).
TEST(AntiAlias, MirrorsAndEnvironmentMapsPerSample) {
  const std::string ex = STRATA_SOURCE_DIR "/scene/examples/";
  for (const std::string& file : {std::string("planar-mirror.json"), std::string("sphere-envmap.json"),
                                  std::string("glass-and-mirrors.json")}) {
    Scene s = load_scene(ex + file);
    Renderer r(test::context(), s);
    for (Method m : {Method::opaque, Method::abuffer, Method::wboit}) {
      RenderOptions o;
      o.method = m;
      o.width = 160;
      o.height = 120;
      o.samples = 4;
      o.sample_shading = true;
      Frame f = r.render(o);
      std::vector<Image> per_sample;
      for (int k = 0; k < 4; ++k) per_sample.push_back(r.render(at_sample(s, o, 4, k)).image);
      EXPECT_TRUE(test::same_bits(f.image, average(per_sample))) << file << " " << to_string(m);
      if (!s.mirrors.empty()) {
        EXPECT_GT(f.stats.reflection_passes, 0u) << file;
      }
    }
  }
  {  // the unmasked reflection (stencil off, opaque) too: per sample, then averaged
    Scene s = test::mirror_scene(160, 120);
    Renderer r(test::context(), s);
    RenderOptions o;
    o.method = Method::opaque;
    o.stencil = false;
    o.samples = 4;
    o.sample_shading = true;
    Frame f = r.render(o);
    std::vector<Image> per_sample;
    for (int k = 0; k < 4; ++k) per_sample.push_back(r.render(at_sample(s, o, 4, k)).image);
    EXPECT_TRUE(test::same_bits(f.image, average(per_sample))) << "no stencil";
  }
  // Inside the mirror (the pixels its reflection changes), pixels off the ray tracer's 4-sample
  // image by more than 1/64: the aliased frame misses every partly covered pixel of the reflected
  // edges; the anti-aliased one only where a sample falls within the 1/512 pixel by which
  // snapping moves an edge (docs/rasterization.md §3), a few pixels.
  Scene s = test::mirror_scene(160, 120);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::opaque;
  o.samples = 4;
  RenderOptions rt = o;
  rt.reflections = ReflectionMode::raytrace;
  RenderOptions plain = o;
  plain.mirrors = false;
  const Image traced = r.render(rt).image, smooth = r.render(o).image, unreflected = r.render(plain).image;
  o.samples = 1;
  const Image aliased = r.render(o).image;
  auto diff = [](const Image& a, const Image& b, size_t p) {
    double d = 0;
    for (size_t c = 0; c < 4; ++c) d = std::max(d, double(std::abs(a.rgba[4 * p + c] - b.rgba[4 * p + c])));
    return d;
  };
  size_t mirror = 0, over_aliased = 0, over_smooth = 0;
  for (size_t p = 0; p < traced.rgba.size() / 4; ++p) {
    if (!(diff(smooth, unreflected, p) > 0)) continue;
    ++mirror;
    over_aliased += diff(aliased, traced, p) > 1.0 / 64;
    over_smooth += diff(smooth, traced, p) > 1.0 / 64;
  }
  std::printf("[ aa ] mirror scene, %zu mirror pixels off the 4-sample ray tracer by > 1/64: %zu at 1 sample, %zu at 4\n",
              mirror, over_aliased, over_smooth);
  RecordProperty("mirror_pixels_over_1_64_at_1", std::to_string(over_aliased));
  RecordProperty("mirror_pixels_over_1_64_at_4", std::to_string(over_smooth));
  EXPECT_GT(mirror, 1000u);
  EXPECT_GT(over_aliased, 100u);
  EXPECT_LE(over_smooth * 20, over_aliased);
}

// The demo scene against its 16× supersampled reference (every sample shaded at its own
// position: the image's ground truth), at 1 sample, 4 samples multisample (the default: shaded
// once per pixel) and 4 samples with sample shading. Bound: docs/rasterization.md §8.
TEST(AntiAlias, FourSamplesAgainstTheSupersampledReference) {
  Scene s = default_scene();
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::abuffer;
  o.mirrors = false;  // the fragments' reference composites no reflections
  o.width = 256;
  o.height = 192;
  RenderOptions ss = o;
  ss.samples = 16;
  ss.sample_shading = true;
  const Image reference = exact_reference(r, ss);
  ImageError e1 = image_error(r.render(o).image, reference);
  o.samples = 4;
  Frame ms = r.render(o);
  EXPECT_TRUE(ms.stats.multisample_pass);
  ImageError e4 = image_error(ms.image, reference);
  o.sample_shading = true;
  ImageError e4s = image_error(r.render(o).image, reference);
  std::printf("[ aa ] demo 256x192 abuffer vs the 16× supersampled reference: 1 sample RMSE %.5f max %.3f "
              "over-1/255 %.4f; 4 samples multisample RMSE %.5f max %.3f over-1/255 %.4f; 4 samples sample "
              "shading RMSE %.5f max %.3f over-1/255 %.4f\n",
              e1.rmse, e1.max_abs, e1.over_1_255, e4.rmse, e4.max_abs, e4.over_1_255, e4s.rmse, e4s.max_abs,
              e4s.over_1_255);
  RecordProperty("rmse_1_sample", std::to_string(e1.rmse));
  RecordProperty("rmse_4_samples", std::to_string(e4.rmse));
  RecordProperty("rmse_4_samples_sample_shading", std::to_string(e4s.rmse));
  EXPECT_LE(e4.rmse, 0.5 * e1.rmse);
  EXPECT_LE(e4.rmse, kFourSampleRmseBound);
  EXPECT_LE(e4s.rmse, kFourSampleRmseBound);
}

// abuffer's one multisample pass (kernels/methods/abuffer.cl raster_exact_ms): one pass, each
// fragment (a triangle's pixel with a covered sample) shaded once, each sample composited
// exactly — the multisample reference's image (the fragments of each sample at its position,
// coloured at the centre: composite_exact per sample, averaged) at 2, 4, 8 and 16 samples, in the
// plain and the tint program; and, for unlit materials (the colour is the same at any point),
// the sample-shading frame's too.
TEST(AntiAlias, MultisampleIsOnePassShadedOncePerPixelAndExactPerSample) {
  Scene s = test::transparent_triangles(11, 220, 30, 160, 120);
  Renderer r(test::context(), s);
  RenderOptions one;
  one.method = Method::abuffer;
  const Frame single = r.render(one);
  for (int n : {2, 4, 8, 16}) {
    RenderOptions o = one;
    o.samples = n;
    Frame f = r.render(o);
    EXPECT_TRUE(f.stats.multisample_pass) << n;
    EXPECT_FALSE(f.stats.multisample_fallback) << n;
    EXPECT_EQ(f.stats.passes, 1u) << n;
    EXPECT_EQ(f.stats.samples, n);
    // shaded once: at least the centres' fragments, far fewer than a render per sample
    EXPECT_GE(f.stats.fragments, single.stats.fragments) << n;
    EXPECT_LT(f.stats.fragments, single.stats.fragments * 3 / 2) << n;
    const ImageError e = image_error(f.image, exact_reference(r, o));
    EXPECT_LE(e.max_abs, kExactTolerance) << n << " samples";
    RenderOptions ps = o;
    ps.sample_shading = true;
    Frame per = r.render(ps);
    EXPECT_FALSE(per.stats.multisample_pass);
    // unlit, so the same image, but for samples within 1/512 pixel of an edge: sample shading moves
    // the geometry by the sample's offset before snapping it (docs/rasterization.md §3), so such a
    // sample may fall on the other side — a pixel changes by at most that sample's share, 1/n
    const ImageError ep = image_error(f.image, per.image);
    EXPECT_LE(ep.over_1_255, 0.002) << n;
    EXPECT_LE(ep.max_abs, 1.0 / n + 1e-6) << n;
    if (n == 4) {  // the same frame twice: the same bits
      EXPECT_TRUE(test::same_bits(f.image, r.render(o).image));
    }
  }
  Scene tinted = s;
  for (size_t m = 0; m < tinted.materials.size(); m += 2) tinted.materials[m].transmittance = {1.0f, 0.4f, 0.2f};
  Renderer rt(test::context(), tinted);
  RenderOptions o = one;
  o.samples = 4;
  Frame f = rt.render(o);
  EXPECT_TRUE(f.stats.multisample_pass);
  EXPECT_LE(image_error(f.image, exact_reference(rt, o)).max_abs, kExactTolerance) << "tinted";
}

// Shading once per pixel: a shaded (Phong, textured) scene's multisample frame is the multisample
// reference's, and differs from sample shading only by where it shades; the per-sample methods
// (peel: a frame per sample position, shaded at the pixel's centre) give the same image.
TEST(AntiAlias, MultisampleShadesAtThePixelCentreInEveryMethod) {
  Scene s = bench::foliage_scene(24, 160, 120);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::abuffer;
  o.samples = 4;
  Frame f = r.render(o);
  ASSERT_TRUE(f.stats.multisample_pass);
  const Image reference = exact_reference(r, o);
  const ImageError e = image_error(f.image, reference);
  EXPECT_LE(e.max_abs, kExactTolerance);
  RenderOptions peel = o;
  peel.method = Method::peel;
  Frame fp = r.render(peel);
  EXPECT_FALSE(fp.stats.multisample_pass);
  // peel's frames move the geometry by each sample's offset before snapping it to 1/256 pixel, so
  // a sample within 1/512 pixel of an edge may fall on the other side (docs/rasterization.md §3):
  // a few pixels, each by at most one sample's share; elsewhere only float rounding
  const ImageError ep = image_error(fp.image, reference);
  std::printf("[ aa ] foliage 160x120, 4 samples: abuffer multisample vs its reference max abs %.3g; peel (a frame "
              "per sample, shaded at the centre) RMSE %.2g, %.4f%% of pixels over 1/255\n",
              e.max_abs, ep.rmse, 100 * ep.over_1_255);
  EXPECT_LE(ep.over_1_255, 0.002);
  EXPECT_LE(ep.rmse, 0.002);
  RenderOptions ps = o;
  ps.sample_shading = true;
  const ImageError es = image_error(r.render(ps).image, f.image);
  EXPECT_GT(es.max_abs, 0.0) << "shading at the samples' own positions moves the textures and highlights";
}

// wboit's and wavg's one multisample pass (kernels/methods/wboit.cl raster_wboit_ms): one pass,
// each fragment shaded once and accumulated into the samples it covers with its depth there, each
// sample resolved on its own. On unlit materials (the colour is the same at any point) it is the
// sample-shading frame's image (a frame per sample position), but for the samples within 1/512
// pixel of an edge, which snapping after the offset may move across it (a pixel then changes by at
// most that sample's share, 1/n); in the plain and the tint program.
TEST(AntiAlias, WboitAndWavgMultisampleInOnePass) {
  Scene s = test::transparent_triangles(13, 200, 20, 160, 120);
  Scene tinted = s;
  for (size_t m = 0; m < tinted.materials.size(); m += 3) tinted.materials[m].transmittance = {0.3f, 1.0f, 0.5f};
  for (const Scene* sc : {&s, &tinted}) {
    Renderer r(test::context(), *sc);
    for (Method m : {Method::wboit, Method::wavg})
      for (int n : {2, 4, 16}) {
        RenderOptions o;
        o.method = m;
        o.samples = n;
        Frame f = r.render(o);
        EXPECT_TRUE(f.stats.multisample_pass) << to_string(m) << " " << n;
        EXPECT_EQ(f.stats.passes, 1u);
        RenderOptions ps = o;
        ps.sample_shading = true;
        Frame per = r.render(ps);
        EXPECT_FALSE(per.stats.multisample_pass);
        const ImageError e = image_error(f.image, per.image);
        EXPECT_LE(e.over_1_255, 0.002) << to_string(m) << " " << n << (sc == &tinted ? " tinted" : "");
        EXPECT_LE(e.max_abs, 1.0 / n + 1e-5) << to_string(m) << " " << n << (sc == &tinted ? " tinted" : "");
        EXPECT_LE(e.rmse, 2e-3) << to_string(m) << " " << n;
      }
  }
}

// A tile of more than 256 triangles: raster_exact_ms leaves it to the fragment lists, composited
// one sample at a time into the image; with a budget below one such tile, the frame is rendered
// once per sample instead. Both give the multisample reference's image.
TEST(AntiAlias, MultisampleCrowdedTilesFromFragmentListsPerSample) {
  std::mt19937 rng(29);
  Scene s = test::crowded_tile(300, rng);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::abuffer;
  o.samples = 4;
  Frame f = r.render(o);
  EXPECT_TRUE(f.stats.multisample_pass);
  EXPECT_FALSE(f.stats.multisample_fallback);
  EXPECT_EQ(f.stats.passes, 1u + 2u * 4u) << "the one pass, then count and composite per sample";
  EXPECT_GT(f.stats.fragment_bytes, 0u);
  const Image reference = exact_reference(r, o);
  EXPECT_LE(image_error(f.image, reference).max_abs, kExactTolerance);
  o.memory_budget = 24;  // one fragment: below the crowded tile's
  Frame g = r.render(o);
  EXPECT_FALSE(g.stats.multisample_pass);
  EXPECT_TRUE(g.stats.multisample_fallback);
  // a frame per sample position moves the geometry before snapping it: a sample within 1/512
  // pixel of an edge may fall on the other side (a pixel then moves by at most 1/4)
  const ImageError eg = image_error(g.image, reference);
  EXPECT_LE(eg.over_1_255, 0.002);
  EXPECT_LE(eg.max_abs, 0.25 + 1e-6);
  EXPECT_LE(eg.rmse, 2e-3);
}

// A frame that renders mirror reflections reads them per sample: abuffer takes the per-sample
// path there (a pass per sample position, shaded at the centre), and with mirrors off, the one
// pass again.
TEST(AntiAlias, MirrorsTakeThePerSamplePath) {
  Scene s = test::mirror_scene(160, 120);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::abuffer;
  o.samples = 4;
  Frame f = r.render(o);
  EXPECT_FALSE(f.stats.multisample_pass);
  EXPECT_GT(f.stats.reflection_passes, 0u);
  o.mirrors = false;
  EXPECT_TRUE(r.render(o).stats.multisample_pass);
}

}  // namespace
}  // namespace strata
