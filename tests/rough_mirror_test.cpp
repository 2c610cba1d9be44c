// Rough planar mirrors (docs/reflections.md "Rough mirrors"): roughness 0 keeps today's bits, the
// lobe filter keeps a uniform reflection uniform, roughness 1 stays bounded, the scene key is
// checked, and the filtered reflection against the ray tracer's importance-sampled GGX rays —
// closer to it than the sharp reflection is, and by how much at each roughness.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "strata/renderer.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

using test::mirror_scene;

Image raster(const Scene& s, Method method = Method::abuffer) {
  RenderOptions o;
  o.method = method;
  return Renderer(test::context(), s).render(o).image;
}

Image traced(const Scene& s, int samples) {
  RenderOptions o;
  o.reflections = ReflectionMode::raytrace;
  o.raytrace_samples = samples;
  return Renderer(test::context(), s).render(o).image;
}

TEST(RoughMirror, RoughnessZeroIsTheSharpMirrorBitForBit) {
  Scene s = mirror_scene(96, 72);
  Scene zero = s;
  zero.mirrors[0].roughness = 0.0f;
  Image a = raster(s), b = raster(zero);
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  EXPECT_EQ(0, std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)));
  // and a rough one differs there (the test could not pass by ignoring the key)
  Scene rough = s;
  rough.mirrors[0].roughness = 0.4f;
  EXPECT_GT(image_error(a, raster(rough)).over_1_255, 0.01);
}

// With nothing to reflect but the background, every lobe sample sees the same colour: the
// normalized filter must give the sharp mirror's pixels (to float rounding), at any roughness.
TEST(RoughMirror, AUniformReflectionStaysUniform) {
  Scene s = parse_scene(R"({"camera":{"eye":[0,2,3],"target":[0,0,0],"fov_y_deg":50},
    "image":{"width":80,"height":60,"background":[0.3,0.5,0.7,1]},
    "lights":[{"type":"directional","direction":[0,-1,-0.3],"color":[1,1,1]}],
    "objects":[{"name":"m","primitive":{"type":"plane","size":[4,4]},"material":{"color":[0.2,0.2,0.2]}}],
    "mirrors":[{"object":"m","reflectivity":0.9}]})",
                        "uniform", ".");
  Image sharp = raster(s);
  for (float rho : {0.2f, 0.6f, 1.0f}) {
    Scene r = s;
    r.mirrors[0].roughness = rho;
    ImageError e = image_error(sharp, raster(r));
    EXPECT_LE(e.max_abs, 1e-5) << "roughness " << rho;
  }
}

TEST(RoughMirror, RoughnessOneIsBoundedAndNeverNaN) {
  Scene s = mirror_scene(96, 72);
  s.mirrors[0].roughness = 1.0f;
  s.mirrors[0].reflectivity = 1.0f;
  for (Method m : {Method::opaque, Method::abuffer, Method::wboit}) {
    Image img = raster(s, m);
    Image sharp = raster(mirror_scene(96, 72), m);
    float top = 0;
    for (float v : sharp.rgba) top = std::max(top, v);
    for (size_t i = 0; i < img.rgba.size(); ++i) {
      ASSERT_TRUE(std::isfinite(img.rgba[i])) << i;
      ASSERT_GE(img.rgba[i], 0.0f) << i;
      // a convex combination of what the view shows and the background: never above their maximum
      ASSERT_LE(img.rgba[i], std::max(top, 1.0f) + 1e-5f) << i;
    }
  }
}

TEST(RoughMirror, TheSceneKeyIsChecked) {
  const std::string base = R"({"objects":[{"name":"m","primitive":{"type":"plane","size":[1,1]}}],
    "mirrors":[{"object":"m","roughness":)";
  EXPECT_EQ(parse_scene(base + "0.25}]}", "ok", ".").mirrors[0].roughness, 0.25f);
  std::string what = test::error_message([&] { parse_scene(base + "1.5}]}", "bad.json", "."); });
  EXPECT_NE(what.find("bad.json"), std::string::npos) << what;
  EXPECT_NE(what.find("roughness"), std::string::npos) << what;
  Scene s = mirror_scene(32, 24);
  s.mirrors[0].roughness = -0.1f;
  std::string v = test::error_message([&] { Renderer(test::context(), s); });
  EXPECT_NE(v.find("roughness"), std::string::npos) << v;
}

// The lobe filter against the ray tracer (1024 GGX rays a pixel: its own noise measured below
// 1e-3 RMSE against 4096): closer than the sharp reflection at every roughness. Measured RMSE
// 0.0037 / 0.0077 / 0.0220 at roughness 0.15 / 0.3 / 0.6 against the sharp reflection's
// 0.0097 / 0.0206 / 0.0444; the bound 0.03 leaves room for float rounding across devices, and
// the factor 0.75 keeps it honest: the filter must clearly beat not filtering at all.
TEST(RoughMirror, AgainstTheRayTracer) {
  for (float rho : {0.15f, 0.3f, 0.6f}) {
    Scene s = mirror_scene(160, 120);
    s.mirrors[0].roughness = rho;
    Image ref = traced(s, 1024);
    ImageError rough = image_error(raster(s), ref);
    Scene sharp = s;
    sharp.mirrors[0].roughness = 0;
    ImageError plain = image_error(raster(sharp), ref);
    std::printf("roughness %.2f: filtered RMSE %.4f (%.2f%% > 1/255), sharp RMSE %.4f (%.2f%%)\n", rho, rough.rmse,
                100 * rough.over_1_255, plain.rmse, 100 * plain.over_1_255);
    RecordProperty("rmse_" + std::to_string(int(rho * 100)), std::to_string(rough.rmse));
    RecordProperty("sharp_rmse_" + std::to_string(int(rho * 100)), std::to_string(plain.rmse));
    EXPECT_LT(rough.rmse, 0.75 * plain.rmse) << "roughness " << rho;
    EXPECT_LE(rough.rmse, 0.03) << "roughness " << rho;
  }
}

}  // namespace
}  // namespace strata
