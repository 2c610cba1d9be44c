// Environment mapping in the shading: a reflective surface shows the map at its reflection
// vector r = 2 (N·V) N − V, in every parameterization.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "context_access.hpp"
#include "strata/environment.hpp"
#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "dynamic_cube_map.hpp"
#include "pipeline.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

using test::smooth_latlong;

// A camera looking down −z at a mirror-like quad in z = 0 (reflectivity 1, no local light).
Scene reflective_quad() {
  Scene s = parse_scene(R"({"camera":{"eye":[0.3,0.2,3],"target":[0,0,0],"fov_y_deg":50,"near":0.5,"far":10},
    "image":{"width":96,"height":72,"background":[0,0,0,1]}, "lights":[],
    "objects":[{"primitive":{"type":"quad","size":[6,6]},
      "material":{"ambient":0,"diffuse":0,"specular":0,"reflectivity":1}}]})",
                        "envquad", ".");
  s.environment.present = true;
  s.environment.map = smooth_latlong();
  s.environment.source = "<synthetic>";
  return s;
}

TEST(EnvShading, ReflectiveSurfaceShowsTheMapAtTheReflectionVector) {
  Scene s = reflective_quad();
  Renderer r(test::context(), s);
  Frame f = r.render({});
  // the expected colour: the map sampled at r for each pixel's surface point
  glm::dmat4 vp = glm::perspective(glm::radians(50.0), 96.0 / 72.0, 0.5, 10.0) *
                  glm::lookAt(glm::dvec3(0.3, 0.2, 3), glm::dvec3(0), glm::dvec3(0, 1, 0));
  glm::dmat4 inv = glm::inverse(vp);
  glm::dvec3 eye(0.3, 0.2, 3);
  std::vector<Vec3> dirs;
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x) {
      glm::dvec4 far = inv * glm::dvec4(2.0 * (x + 0.5) / 96 - 1.0, 1.0 - 2.0 * (y + 0.5) / 72, 1.0, 1.0);
      glm::dvec3 d = glm::normalize(glm::dvec3(far) / far.w - eye);
      glm::dvec3 p = eye + d * (-eye.z / d.z), v = glm::normalize(eye - p), n(0, 0, 1);
      glm::dvec3 rr = 2.0 * glm::dot(n, v) * n - v;
      dirs.push_back({float(rr.x), float(rr.y), float(rr.z)});
    }
  std::vector<Vec4> want = sample_environment(test::context(), s.environment.map, dirs);
  double worst = 0;
  for (size_t p = 0; p < want.size(); ++p) {
    const float* got = &f.image.rgba[4 * p];
    worst = std::max({worst, std::abs(double(got[0]) - want[p].x), std::abs(double(got[1]) - want[p].y),
                      std::abs(double(got[2]) - want[p].z)});
  }
  RecordProperty("max_abs_error", std::to_string(worst));
  // float barycentric interpolation of the surface point against the double ray intersection:
  // a direction error of ~1e-6 rad moves a sample of this smooth map by far less than 1e-4
  EXPECT_LE(worst, 1e-4);
}

TEST(EnvShading, EveryParameterizationShowsTheSameSurroundings) {
  Scene s = reflective_quad();
  Renderer r(test::context(), s);
  RenderOptions o;
  o.envmap = EnvmapKind::latlong;
  Image latlong = r.render(o).image;
  o.envmap = EnvmapKind::cube;
  Image cube = r.render(o).image;
  o.envmap = EnvmapKind::sphere;
  Image sphere = r.render(o).image;
  double ec = image_error(cube, latlong).max_abs, es = image_error(sphere, latlong).max_abs;
  RecordProperty("cube_vs_latlong_max_abs", std::to_string(ec));
  RecordProperty("sphere_vs_latlong_max_abs", std::to_string(es));
  // resampling a smooth map at a quarter of its width (cube) or its height (sphere): ~1e-3
  EXPECT_LE(ec, 5e-3);
  EXPECT_LE(es, 5e-3);
  EXPECT_GT(ec + es, 0.0) << "the conversions really ran";
  EXPECT_THROW(parse_envmap_kind("octahedral"), Error);
  o.envmap = EnvmapKind(99);
  EXPECT_THROW(r.render(o), Error);
}

TEST(EnvShading, NonReflectiveMaterialsIgnoreTheMap) {
  Scene s = reflective_quad();
  s.materials[0].reflectivity = 0;
  s.materials[0].ambient = 0.5f;
  Renderer r(test::context(), s);
  Frame f = r.render({});
  for (size_t p = 0; p < f.image.rgba.size(); p += 4) ASSERT_FLOAT_EQ(f.image.rgba[p], 0.5f * s.materials[0].color.x);
}

}  // namespace
}  // namespace strata

namespace strata {
namespace {

// A reflective object alone in a distant environment, rasterized with environment mapping and
// ray traced (the reflected rays that miss sample the same map).
ImageError env_vs_raytrace(const std::string& primitive, double* fraction_off) {
  Scene s = parse_scene(R"({"camera":{"eye":[0.4,0.9,3.2],"target":[0,0,0],"fov_y_deg":40,"near":0.3,"far":20},
    "image":{"width":128,"height":96,"background":[0,0,0,1]},
    "lights":[{"type":"directional","direction":[-0.3,-1,-0.4],"color":[0.6,0.6,0.6]}],
    "objects":[{"primitive":)" + primitive + R"(,"material":{"color":[0.8,0.8,0.8],"ambient":0.05,"diffuse":0.2,"reflectivity":0.85}}]})",
                        "env-object", ".");
  s.environment.present = true;
  s.environment.map = smooth_latlong();
  Renderer r(test::context(), s);
  Image raster = r.render({}).image;
  RenderOptions rt;
  rt.reflections = ReflectionMode::raytrace;
  Image traced = r.render(rt).image;
  ImageError e = image_error(raster, traced);
  *fraction_off = e.over_1_255;
  return e;
}

// Environment mapping approximates reflections off arbitrary surfaces: exact for a convex
// object in a distant environment, wrong where a non-convex object sees itself. Both as
// measured numbers.
TEST(EnvShading, ExactForAConvexObjectWrongWhereAConcaveOneSeesItself) {
  double sphere_off = 0, torus_off = 0;
  ImageError sphere = env_vs_raytrace(R"({"type":"sphere","radius":1,"segments":48,"rings":24})", &sphere_off);
  ImageError torus = env_vs_raytrace(R"({"type":"torus","major_radius":0.9,"minor_radius":0.35,"segments":64})",
                                     &torus_off);
  RecordProperty("sphere_rmse", std::to_string(sphere.rmse));
  RecordProperty("sphere_pixels_over_1_255", std::to_string(sphere_off));
  RecordProperty("torus_rmse", std::to_string(torus.rmse));
  RecordProperty("torus_pixels_over_1_255", std::to_string(torus_off));
  // sphere: the same reflection vector and map in both; only silhouette pixels may differ
  EXPECT_LE(sphere_off, 0.005);
  EXPECT_LE(sphere.rmse, 5e-3);
  // torus: its inner side reflects the torus itself in the ray tracer, the map in the raster
  // (measured: RMSE 0.0124 against the sphere's 0.0023, 0.74% of pixels against 0.14%)
  RecordProperty("torus_max_abs", std::to_string(torus.max_abs));
  EXPECT_GT(torus.rmse, 4 * sphere.rmse);
  EXPECT_GT(torus_off, 2 * sphere_off);
  EXPECT_GT(torus.max_abs, 0.1) << "where the torus sees itself the map is plainly wrong";
}

}  // namespace
}  // namespace strata

namespace strata {
namespace {

// A room of six unlit walls of distinct colours around a reflective sphere of radius `radius`
// at the centre, its environment a dynamic cube map rendered from the sphere's centre. Each
// wall's two halves differ (full and half brightness), so a face stored upside down shows.
Scene room(float radius, const std::string& ball_at = "[0,0,0]", const std::string& env_extra = "",
           const std::string& target = "[0,0,0]") {
  std::string walls;
  struct Wall {
    const char* rotate;
    float centre[3], half[3];  // the wall's centre, and its second half's direction
    float color[3];
  };
  const Wall faces[6] = {{"[0,90,0]", {-3, 0, 0}, {0, 1, 0}, {1, 0, 0}},  {"[0,-90,0]", {3, 0, 0}, {0, 1, 0}, {0, 1, 0}},
                         {"[90,0,0]", {0, -3, 0}, {0, 0, 1}, {0, 0, 1}},  {"[-90,0,0]", {0, 3, 0}, {0, 0, -1}, {1, 1, 0}},
                         {"[0,0,0]", {0, 0, -3}, {0, 1, 0}, {0, 1, 1}},   {"[0,180,0]", {0, 0, 3}, {0, 1, 0}, {1, 0, 1}}};
  auto v3 = [](float x, float y, float z) {
    return "[" + std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(z) + "]";
  };
  for (const Wall& w : faces)
    for (int h = 0; h < 2; ++h) {
      float sgn = h ? 1.5f : -1.5f, k = h ? 0.5f : 1.0f;
      walls += std::string(R"({"primitive":{"type":"quad","size":[6,3]},"transform":{"rotate_deg":)") + w.rotate +
               R"(,"translate":)" +
               v3(w.centre[0] + sgn * w.half[0], w.centre[1] + sgn * w.half[1], w.centre[2] + sgn * w.half[2]) +
               R"(},"material":{"model":"unlit","color":)" + v3(k * w.color[0], k * w.color[1], k * w.color[2]) + "}},";
    }
  return parse_scene(R"({"camera":{"eye":[0.5,0.4,2.5],"target":)" + target + R"(,"fov_y_deg":45,"near":0.1,"far":20},
    "image":{"width":96,"height":72,"background":[0,0,0,1]}, "lights":[],
    "objects":[)" + walls + R"({"name":"ball","primitive":{"type":"sphere","radius":)" + std::to_string(radius) +
                         R"(,"segments":48,"rings":24},"transform":{"translate":)" + ball_at +
                         R"(},"material":{"ambient":0,"diffuse":0,"reflectivity":1}}],
    "environment":{"dynamic":"ball","size":64)" + env_extra + "}}",
                     "room", ".");
}

TEST(DynamicCubeMap, FacesSeeTheWallsInTheirDirections) {
  Scene s = room(0.3f);
  detail::Pipeline p(detail::runtime_of(test::context()), s);
  auto opaque = detail::find_method(Method::opaque).make();
  const Object& ball = s.objects.back();
  EnvironmentMap cube = detail::render_cube_map(p, glm::vec3(0), 32, ball.first_triangle, ball.triangle_count,
                                                RenderOptions{.method = Method::opaque}, *opaque);
  ASSERT_EQ(cube.kind, EnvironmentMap::Cube);
  // looked up through the library in directions into each wall's two halves, the map shows the
  // wall's colour at full and at half brightness: the faces are where and how OpenGL has them
  struct Probe {
    Vec3 dir;
    float color[3];
  };
  const Probe probes[] = {
      {{1, -0.5f, 0.1f}, {0, 1, 0}}, {{1, 0.5f, 0.1f}, {0, 0.5f, 0}},          // +x wall: green
      {{-1, -0.5f, 0.1f}, {1, 0, 0}}, {{-1, 0.5f, 0.1f}, {0.5f, 0, 0}},        // −x: red
      {{0.1f, -1, -0.5f}, {0, 0, 1}}, {{0.1f, -1, 0.5f}, {0, 0, 0.5f}},        // −y: blue
      {{0.1f, 1, 0.5f}, {1, 1, 0}}, {{0.1f, 1, -0.5f}, {0.5f, 0.5f, 0}},       // +y: yellow
      {{0.1f, -0.5f, -1}, {0, 1, 1}}, {{0.1f, 0.5f, -1}, {0, 0.5f, 0.5f}},     // −z: cyan
      {{0.1f, -0.5f, 1}, {1, 0, 1}}, {{0.1f, 0.5f, 1}, {0.5f, 0, 0.5f}}};      // +z: magenta
  std::vector<Vec3> dirs;
  for (const Probe& pr : probes) dirs.push_back(pr.dir);
  std::vector<Vec4> e = sample_environment(test::context(), cube, dirs);
  for (size_t i = 0; i < dirs.size(); ++i) {
    EXPECT_NEAR(e[i].x, probes[i].color[0], 1e-5f) << "probe " << i;
    EXPECT_NEAR(e[i].y, probes[i].color[1], 1e-5f) << "probe " << i;
    EXPECT_NEAR(e[i].z, probes[i].color[2], 1e-5f) << "probe " << i;
  }
  // with the ball at the centre, its reflection against the ray-traced one
  Renderer r(test::context(), s);
  RenderOptions rt;
  rt.reflections = ReflectionMode::raytrace;
  ImageError err = image_error(r.render({}).image, r.render(rt).image);
  RecordProperty("small_sphere_rmse", std::to_string(err.rmse));
  EXPECT_LE(err.rmse, 0.05) << "a small sphere: the map from its centre is nearly what it reflects";
}

TEST(DynamicCubeMap, ErrorGrowsWithTheObjectsSizeAgainstItsEnvironment) {
  double small = 0, large = 0;
  for (auto [radius, err] : {std::pair{0.25f, &small}, std::pair{1.5f, &large}}) {
    Scene s = room(radius);
    Renderer r(test::context(), s);
    RenderOptions rt;
    rt.reflections = ReflectionMode::raytrace;
    *err = image_error(r.render({}).image, r.render(rt).image).rmse;
  }
  RecordProperty("radius_0.25_rmse", std::to_string(small));
  RecordProperty("radius_1.5_rmse", std::to_string(large));
  EXPECT_GT(large, 1.5 * small) << "environment mapping: the object should be small compared to the environment";
}

}  // namespace
}  // namespace strata

namespace strata {
namespace {

// ---- parallax correction (box projection) ------------------------------------------------------

struct BoxErrors {
  double box = 0, distant = 0;  // RMSE against the ray tracer, with and without the box
  double between = 0;           // RMSE between the two raster images
};

BoxErrors box_errors(const Scene& s, const RenderOptions& base = {}) {
  Renderer r(test::context(), s);
  RenderOptions with = base, without = base, rt;
  without.envmap_box = false;
  rt.reflections = ReflectionMode::raytrace;
  Image traced = r.render(rt).image, boxed = r.render(with).image, distant = r.render(without).image;
  return {image_error(boxed, traced).rmse, image_error(distant, traced).rmse, image_error(boxed, distant).rmse};
}

// The room of DynamicCubeMap (walls at ±3) is the box; the map is rendered from the room's
// centre. A large ball away from the centre sees the walls from where it is, not from the centre:
// the distant lookup shows the walls from the wrong place, the box-projected one from the right.
TEST(EnvBox, AnOffCentreObjectIsCloserToTheRayTracerWithBoxProjection) {
  const std::string box = R"(,"box":{"min":[-3,-3,-3],"max":[3,3,3]},"capture":[0,0,0])";
  BoxErrors off = box_errors(room(0.9f, "[1.1,-0.8,-0.9]", box, "[1.1,-0.8,-0.9]"));
  RecordProperty("off_centre_box_rmse", std::to_string(off.box));
  RecordProperty("off_centre_distant_rmse", std::to_string(off.distant));
  EXPECT_LT(off.box, 0.5 * off.distant) << "box " << off.box << " distant " << off.distant;
  // at the capture point the two lookups agree (a ball centred there: the parallax is its radius
  // against the walls' distance)
  BoxErrors centred = box_errors(room(0.25f, "[0,0,0]", box));
  RecordProperty("centred_box_rmse", std::to_string(centred.box));
  RecordProperty("centred_distant_rmse", std::to_string(centred.distant));
  RecordProperty("centred_box_vs_distant_rmse", std::to_string(centred.between));
  EXPECT_LE(centred.box, centred.distant + 1e-3);
  EXPECT_LT(centred.between, 0.5 * off.between);
  // the box is off by choice, and a capture point outside the box is refused
  Scene bad = room(0.9f, "[1.1,-0.8,-0.9]", R"(,"box":{"min":[-3,-3,-3],"max":[3,3,3]})");
  bad.environment.capture_set = false;  // the ball's centre: inside the box, fine
  EXPECT_NO_THROW(Renderer(test::context(), bad).render({}));
  bad.environment.box_min = {2, -3, -3};  // now the ball's centre is outside
  EXPECT_THROW(Renderer(test::context(), bad).render({}), Error);
}

// A static cube map of the room (rendered from its centre) with the room as its box, around a
// ball alone: the ray tracer's misses see the map box-projected too, so with the box raster and
// ray tracer model the same room; the distant lookup does not.
TEST(EnvBox, AStaticBoxedMapIsTracedAndRasterizedAlike) {
  Scene walls = room(0.9f, "[1.1,-0.8,-0.9]");
  detail::Pipeline p(detail::runtime_of(test::context()), walls);
  auto opaque = detail::find_method(Method::opaque).make();
  const Object& ball = walls.objects.back();
  EnvironmentMap cube = detail::render_cube_map(p, glm::vec3(0), 128, ball.first_triangle, ball.triangle_count,
                                                RenderOptions{.method = Method::opaque}, *opaque);
  Scene alone = parse_scene(R"({"camera":{"eye":[0.5,0.4,2.5],"target":[1.1,-0.8,-0.9],"fov_y_deg":45,"near":0.1,"far":20},
    "image":{"width":96,"height":72,"background":[0,0,0,1]}, "lights":[],
    "objects":[{"name":"ball","primitive":{"type":"sphere","radius":0.9,"segments":48,"rings":24},
      "transform":{"translate":[1.1,-0.8,-0.9]},"material":{"ambient":0,"diffuse":0,"reflectivity":1}}]})",
                            "alone", ".");
  alone.environment.present = true;
  alone.environment.map = cube;
  alone.environment.box = true;
  alone.environment.box_min = {-3, -3, -3};
  alone.environment.box_max = {3, 3, 3};
  BoxErrors e = box_errors(alone);
  RecordProperty("static_box_rmse", std::to_string(e.box));
  RecordProperty("static_distant_rmse", std::to_string(e.distant));
  // the same map and lookup on both sides: silhouette pixels and float-vs-double directions
  EXPECT_LT(e.box, 0.01);
  EXPECT_GT(e.distant, 5 * e.box);
  // and the boxed map stands in for the room itself: on the ball, the traced room and the traced
  // boxed map differ by the map's resolution only (128 texels per wall)
  Renderer real(test::context(), room(0.9f, "[1.1,-0.8,-0.9]", "", "[1.1,-0.8,-0.9]"));
  Renderer model(test::context(), alone);
  RenderOptions rt;
  rt.reflections = ReflectionMode::raytrace;
  Image a = model.render(rt).image, b = real.render(rt).image;
  std::vector<bool> on_ball;
  for (uint64_t k : model.render({.read_nearest_keys = true}).nearest_key) on_ball.push_back(k != ~0ull);
  double sum = 0;
  size_t n = 0;
  for (size_t px = 0; px < on_ball.size(); ++px)
    if (on_ball[px])
      for (size_t c = 0; c < 3; ++c, ++n) sum += std::pow(double(a.rgba[4 * px + c]) - b.rgba[4 * px + c], 2);
  ASSERT_GT(n, 3000u) << "the ball covers a good part of the image";
  double model_err = std::sqrt(sum / double(n));
  RecordProperty("boxed_map_vs_room_traced_rmse", std::to_string(model_err));
  EXPECT_LT(model_err, 0.05);
}

// ---- the map's resolution ----------------------------------------------------------------------

// A detailed lat-long map: 32 × 16 cells of distinct colours, so that the sampled resolution
// shows in a reflection.
EnvironmentMap checker_latlong(int w) {
  return test::latlong_map(w, [](int x, int y, int width, int height) {
    int cx = x * 32 / width, cy = y * 16 / height;
    float a = (cx + cy) % 2 ? 0.9f : 0.15f;
    return std::array<float, 4>{a, 0.2f + 0.6f * float(cx % 4) / 3.0f, 0.2f + 0.6f * float(cy % 3) / 2.0f, 1.0f};
  });
}

// The bench's "error against the ray tracer versus map resolution" through envmap_size: for a
// sphere in a distant environment, the error falls as the sampled map gets finer.
TEST(EnvShading, ErrorAgainstTheRayTracerFallsWithTheMapResolution) {
  Scene s = parse_scene(R"({"camera":{"eye":[0.4,0.9,3.2],"target":[0,0,0],"fov_y_deg":40,"near":0.3,"far":20},
    "image":{"width":128,"height":96,"background":[0,0,0,1]}, "lights":[],
    "objects":[{"primitive":{"type":"sphere","radius":1,"segments":64,"rings":32},
      "material":{"ambient":0,"diffuse":0,"specular":0,"reflectivity":1}}]})",
                        "sweep", ".");
  s.environment.present = true;
  s.environment.map = checker_latlong(512);
  Renderer r(test::context(), s);
  RenderOptions rt;
  rt.reflections = ReflectionMode::raytrace;
  Image traced = r.render(rt).image;
  for (const char* kind : {"cube", "latlong"}) {
    std::vector<int> sizes = std::string(kind) == "cube" ? std::vector<int>{8, 16, 32, 64, 128, 256}
                                                         : std::vector<int>{32, 64, 128, 256, 512};
    std::vector<double> err;
    for (int n : sizes) {
      RenderOptions o;
      o.envmap = parse_envmap_kind(kind);
      o.envmap_size = n;
      err.push_back(image_error(r.render(o).image, traced).rmse);
      RecordProperty(std::string(kind) + "_" + std::to_string(n) + "_rmse", std::to_string(err.back()));
    }
    // non-increasing, up to resampling noise: the cells' edges fall differently on each grid
    // (measured steps all downwards; 2e-3 is a few percent of the coarsest error)
    for (size_t i = 1; i < err.size(); ++i) EXPECT_LE(err[i], err[i - 1] + 2e-3) << kind << " " << sizes[i];
    EXPECT_LT(err.back(), 0.3 * err.front()) << kind;
  }
  // the lat-long at its own size is the map as loaded: the same image as envmap_size 0
  RenderOptions same, zero;
  same.envmap_size = 512;
  EXPECT_EQ(image_error(r.render(same).image, r.render(zero).image).max_abs, 0.0);
  RenderOptions bad;
  bad.envmap_size = -1;
  EXPECT_THROW(r.render(bad), Error);
  bad.envmap_size = 20000;
  EXPECT_THROW(r.render(bad), Error);
}

}  // namespace
}  // namespace strata

namespace strata {
namespace {

TEST(EnvBox, SceneKeysAreChecked) {
  auto scene = [](const std::string& env) {
    return R"({"objects":[{"name":"ball","primitive":{"type":"sphere","radius":0.5}}],
      "environment":{"dynamic":"ball")" + env + "}}";
  };
  Scene s = parse_scene(scene(R"(,"box":{"min":[-3,-1,-2],"max":[3,2,2]},"capture":[0.5,0,0])"), "ok.json", ".");
  EXPECT_TRUE(s.environment.box);
  EXPECT_FLOAT_EQ(s.environment.box_min.y, -1.0f);
  EXPECT_FLOAT_EQ(s.environment.box_max.x, 3.0f);
  EXPECT_TRUE(s.environment.capture_set);
  EXPECT_FLOAT_EQ(s.environment.capture.x, 0.5f);
  auto message = [&](const std::string& env) {
    return test::error_message([&] { parse_scene(scene(env), "bad.json", "."); });
  };
  EXPECT_NE(message(R"(,"box":{"min":[-3,-1,-2]})").find("bad.json:2:"), std::string::npos);
  EXPECT_NE(message(R"(,"box":{"min":[-3,-1,-2]})").find("needs \"min\" and \"max\""), std::string::npos);
  EXPECT_NE(message(R"(,"box":{"min":[-3,-1,-2],"max":[3,-1,2]})").find("max must exceed min"), std::string::npos);
  EXPECT_NE(message(R"(,"box":{"min":[-3,-1,-2],"max":[3,1,2]},"capture":[0,1,0])").find("inside the box"),
            std::string::npos);
  // a capture point means nothing for a distant map without a box
  std::string dir = ::testing::TempDir();
  write_image(Image{8, 4, std::vector<float>(8 * 4 * 4, 0.5f)}, dir + "/strata-envbox.exr");
  std::string no_box = test::error_message([&] {
    parse_scene(R"({"environment":{"latlong":"strata-envbox.exr","capture":[0,0,0]}})", "bad.json", dir);
  });
  EXPECT_NE(no_box.find("bad.json:1:"), std::string::npos) << no_box;
  EXPECT_NE(no_box.find("only with a box or a dynamic map"), std::string::npos) << no_box;
  std::remove((dir + "/strata-envbox.exr").c_str());
}

}  // namespace
}  // namespace strata
