// The ray-traced reflection reference (host/raytrace.cpp): camera and shading against the
// rasterizer, the planar mirror against the raster technique, what only ray tracing sees
// (mirrors in mirrors), determinism over thread counts, and a reflective sphere.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "context_access.hpp"
#include "raytrace.hpp"
#include "runtime.hpp"
#include "strata/reference.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

using detail::RayTracer;
using detail::RaytraceOptions;

using test::mirror_scene;

// Two parallel mirrors facing each other across a ball, seen obliquely from between them.
Scene facing_mirrors(int w, int h) {
  return parse_scene(R"({"camera":{"eye":[1.2,1.4,1.0],"target":[-0.2,0.9,-1.5],"fov_y_deg":50,"near":0.1,"far":30},
    "image":{"width":)" + std::to_string(w) + R"(,"height":)" + std::to_string(h) + R"(,"background":[0.3,0.3,0.35,1]},
    "lights":[{"type":"directional","direction":[-0.3,-1,-0.4],"color":[0.9,0.9,0.9]},
              {"type":"point","position":[0,2.5,0],"color":[0.4,0.4,0.4]}],
    "objects":[
      {"name":"a","primitive":{"type":"quad","size":[5,3]},"transform":{"translate":[0,1.2,-1.5]},
       "material":{"color":[0.25,0.25,0.3],"specular":0.2}},
      {"name":"b","primitive":{"type":"quad","size":[5,3]},"transform":{"translate":[0,1.2,1.5],"rotate_deg":[0,180,0]},
       "material":{"color":[0.3,0.25,0.25],"specular":0.2}},
      {"name":"floor","primitive":{"type":"plane","size":[6,3]},"material":{"color":[0.2,0.6,0.2]}},
      {"name":"ball","primitive":{"type":"sphere","radius":0.4,"segments":24,"rings":12},"transform":{"translate":[-0.3,0.7,0]},
       "material":{"color":[0.9,0.5,0.1],"specular":0.5,"shininess":20}}],
    "mirrors":[{"object":"a","reflectivity":0.85},{"object":"b","reflectivity":0.85}]})",
                     "facing", ".");
}

// A sphere (reflectivity `r`) on a green floor, a red box beside it, and an unlit yellow wall
// behind the camera that only a reflection can show. Odd image sides: the centre pixel's ray
// is the camera's axis through the sphere's centre.
Scene sphere_scene(float r, int w = 81, int h = 61) {
  return parse_scene(R"({"camera":{"eye":[0,1,4],"target":[0,1,0],"fov_y_deg":40,"near":0.1,"far":30},
    "image":{"width":)" + std::to_string(w) + R"(,"height":)" + std::to_string(h) + R"(,"background":[0.1,0.1,0.2,1]},
    "lights":[{"type":"directional","direction":[-0.3,-1,-0.6],"color":[1,1,1]}],
    "objects":[
      {"name":"ball","primitive":{"type":"sphere","radius":0.8,"segments":48,"rings":24},"transform":{"translate":[0,1,0]},
       "material":{"color":[0.5,0.5,0.5],"specular":0.4,"shininess":40,"reflectivity":)" + std::to_string(r) + R"(}},
      {"name":"floor","primitive":{"type":"plane","size":[12,12]},"material":{"color":[0.1,0.8,0.1]}},
      {"name":"box","primitive":{"type":"box","size":[0.8,0.8,0.8]},"transform":{"translate":[-1.6,0.4,0.5]},
       "material":{"color":[0.9,0.1,0.1]}},
      {"name":"wall","primitive":{"type":"quad","size":[20,10]},"transform":{"translate":[0,1,7],"rotate_deg":[0,180,0]},
       "material":{"model":"unlit","color":[1,1,0]}}]})",
                     "sphere", ".");
}

Image traced(const Scene& s, RaytraceOptions o = {}) { return RayTracer(s).render(s.camera, s.width, s.height, o); }

// The exact method (the opaque one on an opaque scene gives the same image), `depth` mirror levels.
Image raster(const Scene& s, int depth = 4) {
  Renderer r(test::context(), s);
  RenderOptions o;
  o.method = Method::abuffer;
  o.reflection_depth = depth;
  return r.render(o).image;
}

size_t pixels_differing(const Image& a, const Image& b, float by) {
  size_t n = 0;
  for (size_t p = 0; p < a.rgba.size() / 4; ++p)
    for (size_t k = 0; k < 4; ++k)
      if (std::abs(a.rgba[4 * p + k] - b.rgba[4 * p + k]) > by) {
        ++n;
        break;
      }
  return n;
}

TEST(Raytrace, MatchesTheRasterizerWithoutReflections) {
  // camera, coverage at pixel centres, two-sided Phong, every hit composited in key order: the
  // same image up to silhouette pixels (measured: 0.05% of pixels off by more than 1/255 here,
  // RMSE 2e-3; the transparent default scene 0.07%)
  for (const Scene& s : {mirror_scene(160, 120, false), [] {
         Scene d = default_scene();
         d.width = 160;
         d.height = 120;
         return d;
       }()}) {
    ImageError e = image_error(traced(s), raster(s));
    RecordProperty(s.source == "mirror" ? "plain_over_1_255" : "default_over_1_255", std::to_string(e.over_1_255));
    EXPECT_LT(e.over_1_255, 0.005) << s.source;
    EXPECT_LT(e.rmse, 0.01) << s.source;
  }
}

TEST(Raytrace, MatchesTheRasterizedPlanarMirror) {
  Scene s = mirror_scene(160, 120);
  ImageError e = image_error(raster(s), traced(s));
  RecordProperty("planar_rmse", std::to_string(e.rmse));
  RecordProperty("planar_over_1_255", std::to_string(e.over_1_255));
  // the bounds of PlanarReflection.RasterMatchesRayTracedMirror
  EXPECT_LE(e.over_1_255, 0.001);
  EXPECT_LE(e.rmse, 1e-3);
}

TEST(Raytrace, MirrorsSeeEachOther) {
  Scene s = facing_mirrors(120, 90);
  RayTracer rt(s);
  Image one = rt.render(s.camera, s.width, s.height, {.max_depth = 1});
  Image four = rt.render(s.camera, s.width, s.height, {.max_depth = 4});
  // the raster renders the same levels: at depth 1 each mirror shows the other with its own
  // colour only; more levels show the mirrors in each other
  ImageError e1 = image_error(raster(s, 1), one), e4 = image_error(raster(s, 4), four);
  RecordProperty("facing_depth1_vs_raster_over_1_255", std::to_string(e1.over_1_255));
  RecordProperty("facing_depth4_vs_raster_over_1_255", std::to_string(e4.over_1_255));
  EXPECT_LE(e1.over_1_255, 0.002);
  EXPECT_LE(e4.over_1_255, 0.002);
  size_t differ = pixels_differing(one, four, 1.0f / 255);
  RecordProperty("facing_depth1_vs_4_pixels", std::to_string(differ));
  EXPECT_GT(differ, size_t(s.width) * size_t(s.height) / 10) << "self-reflection changes a good part of the image";
  Image zero = rt.render(s.camera, s.width, s.height, {.max_depth = 0});
  EXPECT_GT(pixels_differing(zero, one, 1.0f / 255), size_t(s.width) * size_t(s.height) / 4);
}

TEST(Raytrace, SameBitsWithAnyThreadCount) {
  for (const Scene& s : {mirror_scene(97, 61), facing_mirrors(64, 48)}) {
    RayTracer rt(s);
    Image a = rt.render(s.camera, s.width, s.height, {.threads = 1});
    Image b = rt.render(s.camera, s.width, s.height, {.threads = 2});
    Image c = rt.render(s.camera, s.width, s.height, {.threads = 5});
    ASSERT_EQ(a.rgba.size(), b.rgba.size());
    EXPECT_EQ(std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)), 0) << s.source;
    EXPECT_EQ(std::memcmp(a.rgba.data(), c.rgba.data(), a.rgba.size() * sizeof(float)), 0) << s.source;
  }
}

TEST(Raytrace, AReflectiveSphereShowsItsSurroundings) {
  Scene s = sphere_scene(0.8f), matte = sphere_scene(0.0f);
  Image shiny = traced(s), plain = traced(matte);
  for (float v : shiny.rgba) ASSERT_TRUE(std::isfinite(v));
  int w = s.width, cx = w / 2, cy = s.height / 2;
  auto at = [&](const Image& im, int x, int y, int k) { return double(im.rgba[(size_t(y) * w + x) * 4 + size_t(k)]); };
  // the centre's reflected ray goes straight back past the camera to the yellow wall
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(at(shiny, cx, cy, k), 0.8 * (k < 2 ? 1.0 : 0.0) + 0.2 * at(plain, cx, cy, k), 1e-5) << k;
  EXPECT_EQ(at(shiny, cx, cy, 3), 1.0);
  // below the equator the sphere mirrors the green floor: more green there than matte
  double g_shiny = 0, g_plain = 0;
  for (int y = cy + 4; y < cy + 12; ++y) {
    g_shiny += at(shiny, cx, y, 1) - at(shiny, cx, y, 0);
    g_plain += at(plain, cx, y, 1) - at(plain, cx, y, 0);
  }
  EXPECT_GT(g_shiny, g_plain + 1.0);
  // without reflectivity, the ray tracer is the rasterizer again
  EXPECT_LT(image_error(plain, raster(matte)).over_1_255, 0.005);
}

TEST(Raytrace, MissesGiveThePremultipliedBackground) {
  Scene s = mirror_scene(40, 30);
  s.background = {0.5f, 0.6f, 0.8f, 0.5f};
  Image im = traced(s);
  EXPECT_FLOAT_EQ(im.rgba[0], 0.25f);  // the top-left corner sees the sky
  EXPECT_FLOAT_EQ(im.rgba[1], 0.3f);
  EXPECT_FLOAT_EQ(im.rgba[2], 0.4f);
  EXPECT_FLOAT_EQ(im.rgba[3], 0.5f);
  EXPECT_THROW(RayTracer(s).render(s.camera, 0, 10, {}), Error);
  Scene empty;
  empty.background = {0.1f, 0.2f, 0.3f, 1};
  Image e = RayTracer(empty).render(empty.camera, 8, 8, {});
  EXPECT_FLOAT_EQ(e.rgba[4 * 63 + 2], 0.3f);
}

// The environment stays on the device across ray-traced frames: a later frame sends only its
// reflected misses' directions, not the map.
TEST(Raytrace, KeepsTheEnvironmentOnTheDeviceAcrossFrames) {
  Scene s = sphere_scene(0.8f);
  s.environment.present = true;
  s.environment.map.kind = EnvironmentMap::LatLong;
  s.environment.map.width = 512;
  s.environment.map.height = 256;
  s.environment.map.rgba.assign(size_t(512) * 256 * 4, 0.5f);
  Renderer r(test::context(), s);
  RenderOptions o;
  o.reflections = ReflectionMode::raytrace;
  Image first = r.render(o).image;
  detail::Runtime& runtime = detail::runtime_of(test::context());
  uint64_t before = runtime.uploaded_bytes();
  Image second = r.render(o).image;
  uint64_t sent = runtime.uploaded_bytes() - before;
  RecordProperty("second_frame_upload_bytes", std::to_string(sent));
  EXPECT_GT(sent, 0u) << "the misses' directions";
  EXPECT_LE(sent, uint64_t(s.width) * s.height * 16) << "at most one direction (float4) per pixel";
  EXPECT_EQ(image_error(first, second).max_abs, 0.0);
}

}  // namespace
}  // namespace strata
