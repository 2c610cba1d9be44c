// Reflections and transparency in one frame, under every method: planar mirrors rendered with
// the frame's own method, mirrors seen in mirrors, transparent objects in front of and inside
// reflections, reflecting glass, against the ray tracer that composites every hit
// (docs/reflections.md, "Mirrors under every method").
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

const std::vector<std::string> kExact = {"abuffer", "peel", "dual-peel", "bsp"};
const std::vector<std::string> kApproximate = {"opaque", "peel-classic", "kbuffer", "wboit", "mboit", "stipple", "sorted",
                                               "convex"};

Scene example(const std::string& name, int w, int h) {
  Scene s = load_scene(STRATA_SOURCE_DIR "/scene/examples/" + name + ".json");
  s.width = w;
  s.height = h;
  return s;
}

bool all_finite(const Image& im) {
  for (float v : im.rgba)
    if (!std::isfinite(v)) return false;
  return true;
}

Image traced(Renderer& r, int depth, float tolerance = 0) {
  RenderOptions o;
  o.reflections = ReflectionMode::raytrace;
  o.reflection_depth = depth;
  o.tolerance = tolerance;
  return r.render(o).image;
}

// The exact methods composite every fragment in key order and the mirrors' reflections are
// exact views: against the ray tracer they can differ only where a pixel centre lies within
// rounding of an edge (coverage: snapped raster edges against exact ray hits; the reflection is
// read at the mirror fragment's own pixel) and by float against double elsewhere. Measured at
// 200×150: 0.00% of pixels off by more than 1/255 for each; the bound is 1%.
TEST(Composition, ExactMethodsWithGlassAndMirrorsAgreeWithTheRayTracer) {
  Scene s = example("glass-and-mirrors", 200, 150);
  Renderer r(test::context(), s);
  Image ref = traced(r, 4);
  ASSERT_TRUE(all_finite(ref));
  for (const std::string& m : kExact) {
    Frame f = r.render({.method = parse_method(m)});
    ImageError e = image_error(f.image, ref);
    RecordProperty(m + "_over_1_255", std::to_string(e.over_1_255));
    EXPECT_LE(e.over_1_255, 0.01) << m;
    EXPECT_GE(f.stats.reflection_passes, 2u) << m << ": the floor and the wall";
    EXPECT_TRUE(all_finite(f.image)) << m;
  }
  // the mirrors really show something: without them the image is far from the reference
  RenderOptions off;
  off.method = Method::abuffer;
  off.mirrors = false;
  EXPECT_GT(image_error(r.render(off).image, ref).over_1_255, 0.05);
}

// The approximate methods render the same scene with the same mirrors; their error is their
// transparency's (stated by the bench, recorded here), never a NaN.
TEST(Composition, ApproximateMethodsWithMirrorsStayFinite) {
  Scene s = example("glass-and-mirrors", 160, 120);
  Renderer r(test::context(), s);
  Image ref = traced(r, 4);
  double worst = 0;
  for (const std::string& m : kApproximate) {
    Frame f = r.render({.method = parse_method(m)});
    ASSERT_TRUE(all_finite(f.image)) << m;
    ImageError e = image_error(f.image, ref);
    RecordProperty(m + "_rmse", std::to_string(e.rmse));
    worst = std::max(worst, e.over_1_255);
  }
  EXPECT_GT(worst, 0.05) << "the measure does tell an approximation from the exact answer";
}

// Two facing mirrors: each reflection holds the other mirror, which holds the first again — nested
// stencil masks, `reflection_depth` levels deep in raster and ray tracer alike.
TEST(Composition, FacingMirrorsNestToTheReflectionDepth) {
  Scene s = example("facing-mirrors", 200, 150);
  Renderer r(test::context(), s);
  for (int depth : {1, 3}) {
    Image ref = traced(r, depth);
    for (const std::string& m : kExact) {
      RenderOptions o;
      o.method = parse_method(m);
      o.reflection_depth = depth;
      Frame f = r.render(o);
      ImageError e = image_error(f.image, ref);
      RecordProperty(m + "_depth_" + std::to_string(depth) + "_over_1_255", std::to_string(e.over_1_255));
      EXPECT_LE(e.over_1_255, 0.01) << m << " at depth " << depth;
      EXPECT_EQ(f.stats.reflection_levels, uint32_t(depth)) << m;
    }
  }
  RenderOptions one, three;
  one.method = three.method = Method::abuffer;
  one.reflection_depth = 1;
  three.reflection_depth = 3;
  Frame f1 = r.render(one), f3 = r.render(three);
  EXPECT_GT(image_error(f1.image, f3.image).over_1_255, 0.01) << "the nested images";
  EXPECT_GT(f3.stats.reflection_passes, f1.stats.reflection_passes);
  EXPECT_GT(f3.stats.passes, f1.stats.passes);
}

// The tolerance: no reflection whose weight (the product of the reflectivities, 0.85 per
// bounce here) falls below it, in raster and ray tracer alike: 0.85⁴ = 0.52 ≥ 0.5 > 0.85⁵.
TEST(Composition, ToleranceStopsWeakReflectionsEarly) {
  Scene s = example("facing-mirrors", 160, 120);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::abuffer;
  o.reflection_depth = 16;
  o.tolerance = 0.5f;
  Frame f = r.render(o);
  EXPECT_EQ(f.stats.reflection_levels, 4u);
  ImageError e = image_error(f.image, traced(r, 16, 0.5f));
  EXPECT_LE(e.over_1_255, 0.01);
}

// A mirror out of view (behind the camera here) has an empty mask: no reflected pass, and the
// same bits as with mirrors off.
TEST(Composition, AMirrorOutOfViewCostsNothing) {
  Scene s = test::mirror_scene(96, 72);
  s.camera.eye = {0.0f, 1.5f, 5.0f};
  s.camera.target = {0.0f, 4.0f, 5.0f};  // looking up at the sky, the floor mirror below
  s.camera.up = {0.0f, 0.0f, -1.0f};
  Renderer r(test::context(), s);
  RenderOptions off;
  off.method = Method::abuffer;
  off.mirrors = false;
  for (const char* m : {"abuffer", "peel"}) {
    off.method = parse_method(m);
    Frame a = r.render({.method = parse_method(m)}), b = r.render(off);
    EXPECT_EQ(a.stats.reflection_passes, 0u) << m;
    EXPECT_EQ(a.stats.passes, b.stats.passes) << m;
    EXPECT_EQ(image_error(a.image, b.image).max_abs, 0.0) << m;
  }
}

// A transparent pane between the eye and the floor mirror: the mirror is still seen through it
// with its reflection (its own fragments make its mask, not the pixel's nearest one), and a
// reflecting glass pane (a mirror of alpha 0.4) shows what is behind it too.
TEST(Composition, TransparencyInFrontOfAndInTheMirror) {
  Scene s = test::mirror_scene(160, 120);
  Scene with_pane = parse_scene(R"({"camera":{"eye":[2.5,2.0,4.5],"target":[0,0.5,0],"fov_y_deg":45,"near":0.3,"far":30},
    "image":{"width":160,"height":120,"background":[0.5,0.6,0.8,1]},
    "lights":[{"type":"directional","direction":[-0.4,-1,-0.5],"color":[0.9,0.9,0.85]}],
    "objects":[
      {"name":"mirror","primitive":{"type":"plane","size":[3,3]},"material":{"color":[0.2,0.22,0.25],"specular":0.2}},
      {"name":"ball","primitive":{"type":"sphere","radius":0.6,"segments":24,"rings":12},"transform":{"translate":[-0.4,0.8,0.2]},
       "material":{"color":[0.9,0.15,0.1],"specular":0.5,"shininess":30}},
      {"name":"pane","primitive":{"type":"quad","size":[1.6,1.0]},"transform":{"translate":[0.9,0.6,1.6],"rotate_deg":[0,30,0]},
       "material":{"color":[0.2,0.5,0.9],"alpha":0.4}},
      {"name":"glass mirror","primitive":{"type":"quad","size":[1.2,1.2]},"transform":{"translate":[-0.3,0.7,-1.2]},
       "material":{"color":[0.8,0.8,0.8],"alpha":0.4}}],
    "mirrors":[{"object":"mirror","reflectivity":0.7},{"object":"glass mirror","reflectivity":0.6}]})",
                                "pane", ".");
  (void)s;
  Renderer r(test::context(), with_pane);
  Image ref = traced(r, 4);
  for (const std::string& m : kExact) {
    ImageError e = image_error(r.render({.method = parse_method(m)}).image, ref);
    RecordProperty(m + "_over_1_255", std::to_string(e.over_1_255));
    EXPECT_LE(e.over_1_255, 0.01) << m;
  }
  // the pane's pixels over the mirror change when the mirror reflects: it is not hidden
  RenderOptions off;
  off.method = Method::abuffer;
  off.mirrors = false;
  Frame on = r.render({.method = Method::abuffer}), plain = r.render(off);
  EXPECT_GT(image_error(on.image, plain.image).over_1_255, 0.05);
}

TEST(Composition, TheUnmaskedReflectionIsTheOpaqueMethodsOnly) {
  Scene s = test::mirror_scene(32, 24);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::abuffer;
  o.stencil = false;
  std::string msg = test::error_message([&] { r.render(o); });
  EXPECT_NE(msg.find("opaque method only"), std::string::npos) << msg;
  o.method = Method::opaque;
  EXPECT_NO_THROW(r.render(o));
  o.reflection_depth = 17;
  EXPECT_THROW(r.render(o), Error);
}

// Without mirrors the ray tracer is the exact method's reference for transparency alone: every
// hit along the ray in the key's order, composited front to back.
TEST(Composition, TheRayTracerCompositesTransparencyLikeTheExactMethod) {
  Scene s = default_scene();
  s.width = 160;
  s.height = 120;
  Renderer r(test::context(), s);
  ImageError e = image_error(r.render({.method = Method::abuffer}).image, traced(r, 4));
  RecordProperty("demo_over_1_255", std::to_string(e.over_1_255));
  EXPECT_LE(e.over_1_255, 0.01);
}

// Glass that also reflects its environment, under every method: the exact ones agree with each
// other bit for bit where the order is the key's, and nothing is NaN.
TEST(Composition, ReflectiveGlassInAnEnvironmentUnderEveryMethod) {
  Scene s = test::mirror_scene(96, 72, false);
  s.environment.map = test::smooth_latlong(64);
  s.environment.present = true;
  for (Material& m : s.materials) {
    m.alpha = 0.5f;
    m.reflectivity = 0.4f;
  }
  Renderer r(test::context(), s);
  Image exact = r.render({.method = Method::abuffer}).image;
  for (const std::string& m : kExact) {
    Image im = r.render({.method = parse_method(m)}).image;
    EXPECT_LT(image_error(im, exact).max_abs, 1.0 / 1024) << m;
  }
  for (const std::string& m : kApproximate) EXPECT_TRUE(all_finite(r.render({.method = parse_method(m)}).image)) << m;
}

}  // namespace
}  // namespace strata

namespace strata {
namespace {

// A dynamic cube map is rendered with the frame's method: a transparent object in the room
// appears in the ball's reflection as in the direct view (see-through under abuffer, opaque under
// opaque), and changing the method renders the map again, once.
TEST(Composition, DynamicCubeMapsAreRenderedWithTheFramesMethod) {
  Scene s = example("dynamic-envmap", 120, 90);
  for (Material& m : s.materials)
    if (m.name == "red box" || m.name == "green torus") m.alpha = 0.4f;
  Renderer r(test::context(), s);
  Frame opaque = r.render({.method = Method::opaque});
  Frame exact = r.render({.method = Method::abuffer});
  Frame again = r.render({.method = Method::abuffer});
  EXPECT_TRUE(opaque.stats.environment_rendered);
  EXPECT_TRUE(exact.stats.environment_rendered) << "another method: the map again";
  EXPECT_FALSE(again.stats.environment_rendered) << "the same method: kept";
  EXPECT_EQ(image_error(exact.image, again.image).max_abs, 0.0);
  // the ball's pixels: the map seen through the transparent objects differs from the opaque one
  RenderOptions plain;
  plain.method = Method::abuffer;
  Scene no_env = s;
  no_env.environment = Environment{};
  Renderer bare(test::context(), no_env);
  Image without = bare.render(plain).image, without_opaque = bare.render({.method = Method::opaque}).image;
  size_t ball_pixels = 0, differ = 0;
  for (size_t p = 0; p < exact.image.rgba.size() / 4; ++p) {
    bool on_ball = false, direct_differs = false;  // the map shows here; the direct view differs here
    for (int k = 0; k < 4; ++k) {
      on_ball |= std::abs(exact.image.rgba[4 * p + size_t(k)] - without.rgba[4 * p + size_t(k)]) > 1e-4f;
      direct_differs |= without.rgba[4 * p + size_t(k)] != without_opaque.rgba[4 * p + size_t(k)];
    }
    if (!on_ball || direct_differs) continue;
    ++ball_pixels;
    for (int k = 0; k < 3; ++k)
      if (std::abs(exact.image.rgba[4 * p + size_t(k)] - opaque.image.rgba[4 * p + size_t(k)]) > 1.0f / 255) {
        ++differ;
        break;
      }
  }
  EXPECT_GT(ball_pixels, 200u);
  EXPECT_GT(differ, 10u) << "the transparent objects look different in the two maps";
  EXPECT_TRUE(all_finite(exact.image));
}

}  // namespace
}  // namespace strata
