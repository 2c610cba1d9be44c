// The library boundary: a scene built in code, and every edit of a Renderer, is refused where a
// loaded scene would be, by the one validation (strata::validate, scene/validate.cpp), with
// ErrorKind::BadInput and a message that names the field.
//
// Validation.* need no OpenCL device (scripts/sanitize runs them under ASan + UBSan with no
// platform): validate() itself, the loader's use of it, the Renderer constructor's host-side work
// on accepted scenes (key ids, object centres) and set_object_transform's host-side half.
// RendererValidation.* check the same refusals through a Renderer on the device.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "context_access.hpp"
#include "runtime.hpp"
#include "scene_edit.hpp"
#include "strata/error.hpp"
#include "strata/renderer.hpp"
#include "strata/scene.hpp"
#include "test_support.hpp"
#include "validate.hpp"

namespace strata {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The message of the BadInput `call` throws; a failure (and "") when it throws nothing or
// another kind.
template <typename F>
std::string bad_input(F&& call) {
  try {
    call();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return {};
}

#define EXPECT_REFUSED(call, fragment)                                         \
  do {                                                                         \
    const std::string msg_ = bad_input([&] { call; });                         \
    EXPECT_NE(msg_.find(fragment), std::string::npos) << "message: " << msg_;  \
    EXPECT_EQ(msg_.find('\n'), std::string::npos) << "one line: " << msg_;     \
  } while (0)

// Two objects of two triangles each, two materials, a light: valid as built.
Scene two_objects() {
  Scene s = test::triangle_scene({{-1, -1, 0}, {0, -1, 0}, {-1, 0, 0},  {0, -1, 0}, {0, 0, 0}, {-1, 0, 0},
                                  {0, 0, -1},  {1, 0, -1}, {0, 1, -1},  {1, 0, -1}, {1, 1, -1}, {0, 1, -1}},
                                 64, 48, {1, 0, 0}, 0.5f);
  s.materials.push_back(s.materials[0]);
  s.triangle_material = {0, 0, 1, 1};
  s.objects = {{"a", 0, 2}, {"b", 2, 2}};
  s.lights.push_back(Light{});
  return s;
}

TEST(Validation, ACodeBuiltSceneAndTheDemoScenePass) {
  EXPECT_NO_THROW(validate(two_objects()));
  EXPECT_NO_THROW(validate(default_scene()));
  EXPECT_NO_THROW(validate(Scene{}));  // no triangles, no objects: an empty image
}

TEST(Validation, ObjectRangesMustLieInTheTriangleList) {
  Scene s = two_objects();
  s.objects[1].triangle_count = 3;  // an overrun of one
  EXPECT_REFUSED(validate(s), "<memory>: objects[1].triangle_count is 3: triangles 2 .. 4 run past the scene's 4 triangles");
  s.objects[1] = {"b", 2, 4000000000u};  // a large one (the constructor's SIGSEGV)
  EXPECT_REFUSED(validate(s), "objects[1].triangle_count is 4000000000");
  s.objects[1] = {"b", 4000000000u, 1};
  EXPECT_REFUSED(validate(s), "objects[1].first_triangle is 4000000000, past the scene's 4 triangles");
  s.objects[1] = {"b", 4, 0};  // empty, at the end: fine
  EXPECT_NO_THROW(validate(s));
}

TEST(Validation, MirrorAndEnvironmentObjectsMustExist) {
  Scene s = two_objects();
  Mirror m;
  m.object = 2;
  m.normal = {0, 0, 1};
  s.mirrors.push_back(m);
  EXPECT_REFUSED(validate(s), "<memory>: mirrors[0].object is 2, but the scene has 2 objects");
  s.mirrors[0].object = 0;
  EXPECT_NO_THROW(validate(s));
  s.objects.push_back({"empty", 4, 0});
  s.mirrors[0].object = 2;
  EXPECT_REFUSED(validate(s), "mirrors[0].object is object 2, which has no triangles");
  s.mirrors[0].object = 0;
  s.mirrors[0].normal = {0, 0, 2};
  EXPECT_REFUSED(validate(s), "mirrors[0].normal must be a finite unit vector");
  s.mirrors[0].normal = {0, 0, 1};
  s.mirrors[0].reflectivity = 1.5f;
  EXPECT_REFUSED(validate(s), "mirrors[0].reflectivity must be in [0, 1], got 1.5");
  s.mirrors.clear();

  s.environment.present = true;
  s.environment.dynamic = true;
  s.environment.dynamic_object = 7;
  EXPECT_REFUSED(validate(s), "<memory>: environment.dynamic_object is 7, but the scene has 3 objects");
  s.environment.dynamic_object = 1;
  EXPECT_NO_THROW(validate(s));
  s.environment.dynamic_size = 2;
  EXPECT_REFUSED(validate(s), "environment.dynamic_size must be in [4, 2048], got 2");
}

TEST(Validation, EnvironmentMapsBoxesAndCapturePoints) {
  Scene s = two_objects();
  Environment& e = s.environment;
  e.present = true;
  e.map.kind = EnvironmentMap::LatLong;
  e.map.width = 4;
  e.map.height = 2;
  e.map.rgba.assign(4 * 8, 0.5f);
  EXPECT_NO_THROW(validate(s));
  e.map.rgba.pop_back();
  EXPECT_REFUSED(validate(s), "<memory>: environment.map: lat-long map holds 31 floats, its size needs 32");
  e.map.rgba.push_back(kNaN);
  EXPECT_REFUSED(validate(s), "environment.map.rgba[31] must be finite");
  e.map.rgba.back() = 0;
  e.map.kind = EnvironmentMap::Cube;
  EXPECT_REFUSED(validate(s), "environment.map: cube faces must be square, not 4x2");
  e.map.kind = EnvironmentMap::Kind(3);
  EXPECT_REFUSED(validate(s), "environment.map: unknown environment map kind 3");
  e.map.kind = EnvironmentMap::LatLong;
  e.intensity = -1;
  EXPECT_REFUSED(validate(s), "environment.intensity must be in [0, 1e6], got -1");
  e.intensity = 1;
  e.box = true;
  e.box_min = {1, -1, -1};
  e.box_max = {-1, 1, 1};
  EXPECT_REFUSED(validate(s), "environment.box_max must exceed box_min on every axis");
  e.box_min = {-1, -1, -1};
  e.box_max = {1, 1, 1};
  EXPECT_NO_THROW(validate(s));
  e.capture_set = true;
  e.capture = {2, 0, 0};
  EXPECT_REFUSED(validate(s), "environment.capture must lie inside the box");
  e.box = false;
  EXPECT_REFUSED(validate(s), "environment.capture_set is only for a box or a dynamic map");

  // A dynamic map captured at its object's centre: the centre must be inside the box.
  Scene d = two_objects();
  d.environment.present = true;
  d.environment.dynamic = true;
  d.environment.dynamic_object = 1;  // centre (0.5, 0.5, -1)
  d.environment.box = true;
  d.environment.box_min = {-3, -3, -0.5f};
  d.environment.box_max = {3, 3, 3};
  EXPECT_REFUSED(validate(d), "environment.dynamic_object (its centre [0.5, 0.5, -1] is the capture point) must lie inside the box");
  d.environment.box_min.z = -3;
  EXPECT_NO_THROW(validate(d));
  d.positions[6].x = kNaN;
  EXPECT_REFUSED(validate(d), "environment.dynamic_object has a non-finite vertex");
}

TEST(Validation, TheCameraIsCheckedAsTheLoaderChecksIt) {
  Scene s = two_objects();
  auto with = [&](auto&& edit) {
    Scene t = s;
    edit(t.camera);
    return t;
  };
  EXPECT_REFUSED(validate(with([](Camera& c) { c.target = c.eye; })), "<memory>: camera.target must differ from eye");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.up = {0, 0, -3}; })), "camera.up must not be parallel to the view direction");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.up = {0, 0, 0}; })), "camera.up must not be the zero vector");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.fov_y_deg = 0; })), "camera.fov_y_deg must be in (0, 180), got 0");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.fov_y_deg = 180; })), "camera.fov_y_deg must be in (0, 180), got 180");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.near = 200; })), "camera.far must be finite and greater than near, got near 200, far 100");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.near = 0; })), "camera.near must be finite and > 0, got 0");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.far = INFINITY; })), "camera.far must be finite");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.eye.y = kNaN; })), "camera.eye must be finite, got [0, nan, 5]");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.target.x = INFINITY; })), "camera.target must be finite");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.up.z = kNaN; })), "camera.up must be finite");
  EXPECT_REFUSED(validate(with([](Camera& c) { c.eye = {3e38f, 3e38f, 5}; })), "camera view-projection overflows a float");
  EXPECT_NO_THROW(validate(with([](Camera& c) { c.up = {0, 0.001f, -1}; })));  // nearly, not quite parallel
}

TEST(Validation, ArraysIndicesAndNumbers) {
  Scene s = two_objects();
  auto refused = [&](auto&& edit, const std::string& fragment) {
    Scene t = s;
    edit(t);
    EXPECT_REFUSED(validate(t), fragment);
  };
  refused([](Scene& t) { t.positions.pop_back(); }, "<memory>: positions has 11 entries, want 3 per triangle (12");
  refused([](Scene& t) { t.normals.push_back({}); }, "normals has 13 entries, want 3 per triangle (12");
  refused([](Scene& t) { t.triangle_material[3] = 2; }, "triangle_material[3] is 2, but the scene has 2 materials");
  refused([](Scene& t) { t.normals[5].y = kNaN; }, "normals[5] must be finite");
  refused([](Scene& t) { t.width = 0; }, "width and height must be in [1, 8192], got 0x48");
  refused([](Scene& t) { t.height = 9000; }, "width and height must be in [1, 8192], got 64x9000");
  refused([](Scene& t) { t.background.w = 2; }, "background must be finite, non-negative, with alpha in [0, 1]");
  refused([](Scene& t) { t.background.x = kNaN; }, "background must be finite");
  refused([](Scene& t) { t.materials[1].alpha = 1.5f; }, "materials[1].alpha must be in [0, 1], got 1.5");
  refused([](Scene& t) { t.materials[0].color.y = -1; }, "materials[0].color must be finite and non-negative");
  refused([](Scene& t) { t.materials[0].shininess = kNaN; }, "materials[0].shininess must be finite and >= 0");
  refused([](Scene& t) { t.materials[0].reflectivity = 2; }, "materials[0].reflectivity must be in [0, 1]");
  refused([](Scene& t) { t.materials[0].model = ShadingModel(9); }, "materials[0].model must be Unlit or Phong, got 9");
  refused([](Scene& t) { t.lights[0].direction = {0, 0, 0}; }, "lights[0].direction must be finite and non-zero");
  refused([](Scene& t) { t.lights[0].color.x = INFINITY; }, "lights[0].color must be finite and non-negative");
  refused([](Scene& t) { t.lights[0].type = LightType(5); }, "lights[0].type must be Directional or Point, got 5");
  refused([](Scene& t) { t.lights[0] = {LightType::Point, {}, {kNaN, 0, 0}, {1, 1, 1}}; }, "lights[0].position must be finite");
}

// The documented choice (scene.hpp, docs/reliability.md): a non-finite vertex position is not
// refused; setup drops the triangle and counts it in FrameStats::nan.
TEST(Validation, NonFiniteVertexPositionsAreAccepted) {
  Scene s = two_objects();
  s.positions[4] = {kNaN, 0, 0};
  s.positions[7] = {INFINITY, 0, 0};
  EXPECT_NO_THROW(validate(s));
}

// The loader runs the same validation: a problem only it finds (the capture point of a dynamic
// map with a box is the object's centre) is refused at load time, naming the field.
TEST(Validation, TheLoaderRunsIt) {
  const std::string text = R"({"objects": [{"name": "ball", "primitive": {"type": "sphere", "radius": 0.5},
    "transform": {"translate": [2.5, 0, 0]}}],
    "environment": {"dynamic": "ball", "box": {"min": [-2, -2, -2], "max": [2, 2, 2]}}})";
  EXPECT_REFUSED(parse_scene(text, "room.json", ""),
                 "room.json: environment.dynamic_object (its centre [2.5, ");
}

// The host-side work of the Renderer constructor on an accepted scene (the triangles' key ids,
// the objects' centres), on random code-built scenes; under scripts/sanitize this runs with ASan.
TEST(Validation, AcceptedScenesGoThroughTheConstructorsHostWork) {
  std::mt19937 rng(18);
  for (int round = 0; round < 50; ++round) {
    Scene s = test::triangle_scene(test::random_triangles(uint32_t(round), 1 + round % 13), 32, 32);
    test::random_unlit_materials(s, rng, 0.2f, 0.8f, 2);
    std::uniform_int_distribution<uint32_t> cut(0, s.triangle_count());
    uint32_t a = cut(rng), b = cut(rng);
    if (a > b) std::swap(a, b);
    s.objects = {{"head", 0, a}, {"middle", a, b - a}, {"tail", b, s.triangle_count() - b}, {"all", 0, s.triangle_count()}};
    ASSERT_NO_THROW(validate(s)) << round;
    std::vector<uint32_t> ids = key_ids(s);
    EXPECT_EQ(ids.size(), s.triangle_count());
    for (const Object& o : s.objects) {
      Vec3 c = detail::object_centre(s, o);
      EXPECT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z)) << round;
    }
  }
}

// set_object_transform's checks, on the host.
TEST(Validation, PlacingAnObjectIsChecked) {
  Scene s = two_objects();
  auto place = [&](uint32_t object, const std::array<float, 16>& m) {
    return detail::place_object(s, s.positions, s.normals, s.mirrors, object, m);
  };
  const std::array<float, 16> identity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_EQ(place(1, identity).positions.size(), 6u);
  EXPECT_REFUSED(place(2, identity), "set_object_transform: object is 2, but the scene has 2 objects");
  std::array<float, 16> huge = identity;
  huge[0] = 3e38f;
  huge[12] = 3e38f;  // x' = 3e38·x + 3e38: vertex (1, 0, -1) of object 1 goes to 6e38
  EXPECT_REFUSED(place(1, huge), "set_object_transform: the matrix takes vertex 1 of triangle 2 (object 1) beyond the float range");
  std::array<float, 16> projective = identity;
  projective[3] = 1;
  EXPECT_REFUSED(place(1, projective), "the matrix is not affine");

  // The capture point of a dynamic map (the object's centre) may not leave the box.
  s.environment.present = true;
  s.environment.dynamic = true;
  s.environment.dynamic_object = 1;
  s.environment.box = true;
  s.environment.box_min = {-3, -3, -3};
  s.environment.box_max = {3, 3, 3};
  ASSERT_NO_THROW(validate(s));
  std::array<float, 16> away = identity;
  away[12] = 10;
  EXPECT_REFUSED(place(1, away), "set_object_transform: the object moves a dynamic environment's capture point out of its box");
  EXPECT_NO_THROW(place(0, away));  // another object may go anywhere
}

// ---- through a Renderer ----------------------------------------------------------------------

RenderOptions small(const std::string& method) { return test::sized(method, 32, 24); }

TEST(RendererValidation, TheConstructorRefusesBeforeAnyDeviceWork) {
  Context& ctx = test::context();
  const uint64_t before = detail::runtime_of(ctx).uploaded_bytes();
  Scene s = two_objects();
  s.objects[1].triangle_count = 3;
  EXPECT_REFUSED((Renderer(ctx, s)), "<memory>: objects[1].triangle_count is 3");
  s.objects[1].triangle_count = 2;
  s.mirrors.push_back(Mirror{5, {0, 0, 0}, {0, 0, 1}, 0.5f});
  EXPECT_REFUSED((Renderer(ctx, s)), "mirrors[0].object is 5");
  s.mirrors.clear();
  s.environment.present = s.environment.dynamic = true;
  s.environment.dynamic_object = 9;
  EXPECT_REFUSED((Renderer(ctx, s)), "environment.dynamic_object is 9");
  s.environment = {};
  s.camera.target = s.camera.eye;
  EXPECT_REFUSED((Renderer(ctx, s)), "camera.target must differ from eye");
  EXPECT_EQ(detail::runtime_of(ctx).uploaded_bytes(), before) << "a refused scene uploads nothing";
  // The Context is as it was: the fixed scene renders.
  s.camera = Camera{};
  Renderer r(ctx, s);
  EXPECT_EQ(r.render(small("abuffer")).image.width, 32);
}

TEST(RendererValidation, EveryEditIsCheckedAndARefusedEditChangesNothing) {
  Renderer r(test::context(), two_objects());
  const Image good = r.render(small("abuffer")).image;
  const Camera camera = r.scene().camera;

  Camera c = camera;
  c.target = c.eye;
  EXPECT_REFUSED(r.set_camera(c), "set_camera: camera.target must differ from eye");
  c = camera;
  c.up = {0, 0, 1};
  EXPECT_REFUSED(r.set_camera(c), "set_camera: camera.up must not be parallel to the view direction");
  c = camera;
  c.fov_y_deg = 0;
  EXPECT_REFUSED(r.set_camera(c), "set_camera: camera.fov_y_deg must be in (0, 180), got 0");
  c = camera;
  c.near = 500;
  EXPECT_REFUSED(r.set_camera(c), "set_camera: camera.far must be finite and greater than near");

  Material m = r.scene().materials[1];
  m.alpha = kNaN;
  EXPECT_REFUSED(r.set_material(1, m), "set_material: materials[1].alpha must be in [0, 1], got nan");
  EXPECT_REFUSED(r.set_material(2, Material{}), "set_material: index is 2, but the scene has 2 materials");
  Light l;
  l.direction = {0, 0, 0};
  EXPECT_REFUSED(r.set_light(0, l), "set_light: lights[0].direction must be finite and non-zero");
  EXPECT_REFUSED(r.set_light(1, Light{}), "set_light: index is 1, but the scene has 1 lights");
  std::array<float, 16> huge{3e38f, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 3e38f, 0, 0, 1};
  EXPECT_REFUSED(r.set_object_transform(1, huge), "set_object_transform: the matrix takes vertex");
  EXPECT_REFUSED(r.set_object_transform(2, {}), "set_object_transform: object is 2, but the scene has 2 objects");

  // Nothing was applied, and the Renderer renders the same bits.
  EXPECT_EQ(r.scene().camera.fov_y_deg, camera.fov_y_deg);
  EXPECT_EQ(r.scene().camera.target.z, camera.target.z);
  EXPECT_EQ(r.scene().materials[1].alpha, 0.5f);
  Frame after = r.render(small("abuffer"));
  EXPECT_EQ(after.stats.scene_upload_bytes, 0u) << "a refused edit writes nothing to the device";
  EXPECT_EQ(after.image.rgba, good.rgba);
}

// The painter's methods sort objects: a scene of triangles in no object is refused, naming the
// method, rather than drawn in an unspecified order; before any device work.
TEST(RendererValidation, PainterMethodsNeedObjects) {
  Scene s = two_objects();
  s.objects.clear();
  Context ctx;  // its own: no frame has built the program yet
  Renderer r(ctx, s);
  EXPECT_REFUSED(r.render(small("sorted")), "method sorted: the scene has no objects");
  EXPECT_REFUSED(r.render(small("convex")), "method convex: the scene has no objects");
  EXPECT_EQ(detail::runtime_of(ctx).program_builds(), 0u) << "refused before any device work";
  EXPECT_EQ(r.render(small("abuffer")).image.width, 32);  // still usable; other methods need none
}

}  // namespace
}  // namespace strata
