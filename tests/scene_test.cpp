// Scene loading: JSON keys and defaults, transforms, primitives, OBJ/MTL and glTF import, errors.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <string>

#include "json_positions.hpp"
#include "strata/error.hpp"
#include "strata/scene.hpp"

using namespace strata;

namespace {

const std::string kData = STRATA_TEST_DATA_DIR;

// These tests look at one key at a time, most of them in scenes without objects: empty scenes
// are allowed here (that they are an error by default is tested in import_test.cpp).
Scene parse(const std::string& text) {
  LoadOptions allow_empty;
  allow_empty.allow_empty = true;
  return parse_scene(text, "test.json", kData, allow_empty);
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for: " << text;
  return {};
}

// "test.json:LINE:COL:" of the first occurrence of `needle` in `text`.
std::string where(const std::string& text, const std::string& needle) {
  std::size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  int line = 1, col = 1;
  for (std::size_t i = 0; i < at; ++i) text[i] == '\n' ? (++line, col = 1) : ++col;
  return "test.json:" + std::to_string(line) + ":" + std::to_string(col) + ":";
}

#define EXPECT_ERROR_AT(text, needle, fragment)                       \
  do {                                                                \
    const std::string msg_ = error_of(text);                          \
    EXPECT_EQ(msg_.rfind(where(text, needle), 0), 0u) << msg_;        \
    EXPECT_NE(msg_.find(fragment), std::string::npos) << msg_;        \
    EXPECT_EQ(msg_.find('\n'), std::string::npos) << msg_;            \
  } while (0)

// Unknown keys load (and are ignored) with one warning line on stderr each.
std::string warnings_of(const std::string& text) {
  testing::internal::CaptureStderr();
  try {
    parse(text);
  } catch (const Error& e) {
    ADD_FAILURE() << "error instead of a warning: " << e.what();
  }
  return testing::internal::GetCapturedStderr();
}

#define EXPECT_WARNING_AT(text, needle, fragment)                                        \
  do {                                                                                   \
    const std::string msg_ = warnings_of(text);                                          \
    EXPECT_EQ(msg_.rfind(where(text, needle) + " warning: ", 0), 0u) << msg_;            \
    EXPECT_NE(msg_.find(fragment), std::string::npos) << msg_;                           \
    EXPECT_EQ(msg_.find('\n'), msg_.size() - 1) << "one line: " << msg_;                 \
  } while (0)

Vec3 sub(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double dot(Vec3 a, Vec3 b) { return double(a.x) * b.x + double(a.y) * b.y + double(a.z) * b.z; }
double length(Vec3 a) { return std::sqrt(dot(a, a)); }
Vec3 face_normal(const Scene& s, std::size_t t) {
  return cross(sub(s.positions[3 * t + 1], s.positions[3 * t]), sub(s.positions[3 * t + 2], s.positions[3 * t]));
}

#define EXPECT_VEC3_NEAR(v, ex, ey, ez, tol) \
  do {                                       \
    EXPECT_NEAR((v).x, ex, tol);             \
    EXPECT_NEAR((v).y, ey, tol);             \
    EXPECT_NEAR((v).z, ez, tol);             \
  } while (0)

double signed_volume(const Scene& s) {
  double v = 0;
  for (std::size_t t = 0; t < s.triangle_count(); ++t)
    v += dot(s.positions[3 * t], cross(s.positions[3 * t + 1], s.positions[3 * t + 2])) / 6;
  return v;
}

// Closed and consistently oriented: every directed edge once, and its reverse once.
void expect_closed(const Scene& s) {
  using P = std::array<float, 3>;
  std::map<std::pair<P, P>, int> edges;
  auto key = [](Vec3 v) { return P{v.x, v.y, v.z}; };
  for (std::size_t t = 0; t < s.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) ++edges[{key(s.positions[3 * t + k]), key(s.positions[3 * t + (k + 1) % 3])}];
  int bad = 0;
  for (const auto& [e, n] : edges) {
    auto rev = edges.find({e.second, e.first});
    if (n != 1 || rev == edges.end() || rev->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0) << "edges not shared by exactly two opposite triangles";
}

// Vertex normals on the front side of their triangle, unit length.
void expect_normals_follow_faces(const Scene& s) {
  for (std::size_t t = 0; t < s.triangle_count(); ++t) {
    Vec3 fn = face_normal(s, t);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(length(s.normals[3 * t + k]), 1.0, 1e-5);
      EXPECT_GT(dot(fn, s.normals[3 * t + k]), 0) << "triangle " << t;
    }
  }
}

Scene primitive(const std::string& prim, const std::string& extra = "") {
  return parse(R"({"objects":[{"primitive":)" + prim + extra + "}]}");
}

}  // namespace

// --- keys and defaults ---------------------------------------------------------------------------

TEST(SceneJson, EmptySceneHasDefaults) {
  Scene s = parse("{}");
  EXPECT_EQ(s.source, "test.json");
  EXPECT_EQ(s.width, 1024);
  EXPECT_EQ(s.height, 768);
  EXPECT_VEC3_NEAR(s.camera.eye, 0, 0, 5, 0);
  EXPECT_VEC3_NEAR(s.camera.target, 0, 0, 0, 0);
  EXPECT_VEC3_NEAR(s.camera.up, 0, 1, 0, 0);
  EXPECT_EQ(s.camera.fov_y_deg, 45.0f);
  EXPECT_EQ(s.camera.near, 0.1f);
  EXPECT_EQ(s.camera.far, 100.0f);
  EXPECT_EQ(s.background.w, 0.0f);
  ASSERT_EQ(s.lights.size(), 1u);  // the headlight
  EXPECT_EQ(s.lights[0].type, LightType::Directional);
  EXPECT_VEC3_NEAR(s.lights[0].direction, 0, 0, -1, 1e-6);
  EXPECT_EQ(s.triangle_count(), 0u);
  EXPECT_TRUE(s.objects.empty());
  EXPECT_TRUE(parse(R"({"lights": []})").lights.empty());
}

TEST(SceneJson, CameraAndImageOverrides) {
  Scene s = parse(R"({"camera": {"eye": [1, 2, 3], "target": [0, 1, 0], "up": [0, 0, 1], "fov_y_deg": 60,
                                 "near": 0.25, "far": 50},
                      "image": {"width": 320, "height": 200, "background": [0.1, 0.2, 0.3]}})");
  EXPECT_VEC3_NEAR(s.camera.eye, 1, 2, 3, 0);
  EXPECT_VEC3_NEAR(s.camera.target, 0, 1, 0, 0);
  EXPECT_VEC3_NEAR(s.camera.up, 0, 0, 1, 0);
  EXPECT_EQ(s.camera.fov_y_deg, 60.0f);
  EXPECT_EQ(s.camera.near, 0.25f);
  EXPECT_EQ(s.camera.far, 50.0f);
  EXPECT_EQ(s.width, 320);
  EXPECT_EQ(s.height, 200);
  EXPECT_FLOAT_EQ(s.background.y, 0.2f);
  EXPECT_EQ(s.background.w, 1.0f);  // three components: opaque
  EXPECT_EQ(parse(R"({"image": {"background": [0, 0, 0, 0.5]}})").background.w, 0.5f);
  EXPECT_EQ(parse(R"({"image": {"width": 1, "height": 8192}})").height, 8192);
}

TEST(SceneJson, Lights) {
  Scene s = parse(R"({"lights": [{"direction": [0, -2, 0], "color": [0.5, 0.5, 1]},
                                 {"type": "point", "position": [1, 2, 3], "color": [1, 0.5, 0], "intensity": 2}]})");
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[0].type, LightType::Directional);
  EXPECT_VEC3_NEAR(s.lights[0].direction, 0, -1, 0, 1e-6);  // normalised
  EXPECT_VEC3_NEAR(s.lights[0].color, 0.5, 0.5, 1, 0);
  EXPECT_EQ(s.lights[1].type, LightType::Point);
  EXPECT_VEC3_NEAR(s.lights[1].position, 1, 2, 3, 0);
  EXPECT_VEC3_NEAR(s.lights[1].color, 2, 1, 0, 0);  // times intensity
  EXPECT_ERROR_AT(R"({"lights": [{"type": "point", "direction": [0, 0, 1]}]})", "\"direction\"", "point light takes 'position'");
  EXPECT_ERROR_AT(R"({"lights": [{"type": "spot"}]})", "\"spot\"", "\"directional\" or \"point\"");
  EXPECT_ERROR_AT(R"({"lights": [{"direction": [0, 0, 0]}]})", "[0, 0, 0]", "zero vector");
}

TEST(SceneJson, MaterialDefaultsAndOverrides) {
  Scene s = primitive(R"({"type": "quad"})");
  ASSERT_EQ(s.materials.size(), 1u);
  const Material def;
  EXPECT_EQ(s.materials[0].model, ShadingModel::Phong);
  EXPECT_EQ(s.materials[0].alpha, def.alpha);
  EXPECT_EQ(s.materials[0].color.x, def.color.x);
  EXPECT_EQ(s.materials[0].name, "quad");  // the object's name
  s = primitive(R"({"type": "quad"})", R"(, "name": "pane", "material": {"model": "unlit", "color": [0.1, 0.2, 0.3],
      "alpha": 0.25, "ambient": 0.3, "diffuse": 0.6, "specular": 0.7, "shininess": 8, "reflectivity": 0.5})");
  ASSERT_EQ(s.materials.size(), 1u);
  const Material& m = s.materials[0];
  EXPECT_EQ(s.objects[0].name, "pane");
  EXPECT_EQ(m.model, ShadingModel::Unlit);
  EXPECT_VEC3_NEAR(m.color, 0.1, 0.2, 0.3, 1e-7);
  EXPECT_EQ(m.alpha, 0.25f);
  EXPECT_FLOAT_EQ(m.ambient, 0.3f);
  EXPECT_FLOAT_EQ(m.diffuse, 0.6f);
  EXPECT_FLOAT_EQ(m.specular, 0.7f);
  EXPECT_EQ(m.shininess, 8.0f);
  EXPECT_EQ(m.reflectivity, 0.5f);
}

TEST(SceneJson, MaterialsAreDeduplicated) {
  Scene s = parse(R"({"objects": [
      {"primitive": {"type": "plane", "segments": 4}},
      {"primitive": {"type": "plane"}, "transform": {"translate": [0, 1, 0]}},
      {"primitive": {"type": "plane"}, "material": {"alpha": 0.5}}]})");
  EXPECT_EQ(s.triangle_count(), 32u + 2 + 2);
  ASSERT_EQ(s.materials.size(), 2u);
  for (uint32_t t = 0; t < 34; ++t) EXPECT_EQ(s.triangle_material[t], 0u);
  EXPECT_EQ(s.triangle_material[34], 1u);
  EXPECT_EQ(s.materials[1].alpha, 0.5f);
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(s.objects[1].first_triangle, 32u);
  EXPECT_EQ(s.objects[2].first_triangle, 34u);
  EXPECT_EQ(s.objects[2].triangle_count, 2u);
}

// --- transforms ----------------------------------------------------------------------------------

TEST(SceneTransform, ScaleRotateTranslateOnKnownVertices) {
  Scene base = primitive(R"({"type": "quad", "size": 2})");
  Scene s = primitive(R"({"type": "quad", "size": 2})",
                      R"(, "transform": {"translate": [1, 2, 3], "rotate_deg": [0, 90, 0], "scale": [2, 1, 1]})");
  ASSERT_EQ(s.positions.size(), base.positions.size());
  bool found = false;
  for (std::size_t i = 0; i < s.positions.size(); ++i) {
    Vec3 p = base.positions[i];
    // scale (2x, y, 0), rotate 90 deg about Y: (0, y, -2x), translate.
    EXPECT_VEC3_NEAR(s.positions[i], 1, p.y + 2, 3 - 2 * p.x, 1e-5);
    EXPECT_VEC3_NEAR(s.normals[i], 1, 0, 0, 1e-6);  // +Z turned to +X
    found |= std::fabs(s.positions[i].x - 1) < 1e-5 && std::fabs(s.positions[i].y - 3) < 1e-5 &&
             std::fabs(s.positions[i].z - 1) < 1e-5;
  }
  EXPECT_TRUE(found) << "corner (1, 1, 0) must land on (1, 3, 1)";
}

TEST(SceneTransform, RotationAppliesXThenYThenZ) {
  Scene base = primitive(R"({"type": "quad", "size": [2, 4]})");
  Scene s = primitive(R"({"type": "quad", "size": [2, 4]})", R"(, "transform": {"rotate_deg": [90, 90, 0]})");
  for (std::size_t i = 0; i < s.positions.size(); ++i) {
    Vec3 p = base.positions[i];  // Rx(90): (x, 0, y); then Ry(90): (y, 0, -x)
    EXPECT_VEC3_NEAR(s.positions[i], p.y, 0, -p.x, 1e-5);
  }
  Scene z = primitive(R"({"type": "quad", "size": [2, 4]})", R"(, "transform": {"rotate_deg": [0, 0, 90], "scale": 3})");
  for (std::size_t i = 0; i < z.positions.size(); ++i)
    EXPECT_VEC3_NEAR(z.positions[i], -3 * base.positions[i].y, 3 * base.positions[i].x, 0, 1e-5);
}

TEST(SceneTransform, MatrixIsColumnMajor) {
  Scene base = primitive(R"({"type": "box"})");
  Scene s = primitive(R"({"type": "box"})",
                      R"(, "transform": {"matrix": [2,0,0,0, 0,3,0,0, 0,0,4,0, 1,2,3,1]})");
  for (std::size_t i = 0; i < s.positions.size(); ++i) {
    Vec3 p = base.positions[i];
    EXPECT_VEC3_NEAR(s.positions[i], 2 * p.x + 1, 3 * p.y + 2, 4 * p.z + 3, 1e-6);
  }
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "box"}, "transform": {"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "scale": 2}}]})",
                  "\"scale\"", "cannot be combined");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "box"}, "transform": {"matrix": [1,0,0,1, 0,1,0,0, 0,0,1,0, 0,0,0,1]}}]})",
                  "[1,0,0,1", "affine");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "box"}, "transform": {"matrix": [1,2,3]}}]})", "[1,2,3]",
                  "array of 16 numbers");
}

TEST(SceneTransform, NormalsUseInverseTransposeUnderNonUniformScale) {
  Scene s = primitive(R"({"type": "sphere", "radius": 1})", R"(, "transform": {"scale": [2, 1, 1]})");
  ASSERT_GT(s.triangle_count(), 0u);
  for (std::size_t i = 0; i < s.positions.size(); ++i) {
    Vec3 q{s.positions[i].x / 2, s.positions[i].y, s.positions[i].z};  // on the unit sphere
    Vec3 n{q.x / 2, q.y, q.z};                                         // S^-T q
    double len = length(n);
    EXPECT_VEC3_NEAR(s.normals[i], n.x / len, n.y / len, n.z / len, 1e-5);
  }
  expect_normals_follow_faces(s);
}

TEST(SceneTransform, MirroringKeepsFrontFacesOutward) {
  Scene s = primitive(R"({"type": "torus"})", R"(, "transform": {"scale": [-1, 1, 2]})");
  expect_closed(s);
  EXPECT_GT(signed_volume(s), 0);
  expect_normals_follow_faces(s);
}

// --- primitives ----------------------------------------------------------------------------------

TEST(ScenePrimitives, PlaneAndQuadFaceTheirAxes) {
  Scene plane = primitive(R"({"type": "plane", "size": [4, 2], "segments": [3, 2]})");
  ASSERT_EQ(plane.triangle_count(), 12u);
  double area = 0;
  for (std::size_t t = 0; t < plane.triangle_count(); ++t) {
    Vec3 n = face_normal(plane, t);
    EXPECT_GT(n.y, 0);
    EXPECT_EQ(n.x, 0);
    EXPECT_EQ(n.z, 0);
    area += length(n) / 2;
  }
  EXPECT_NEAR(area, 8, 1e-5);
  for (const Vec3& p : plane.positions) {
    EXPECT_LE(std::fabs(p.x), 2.0f);
    EXPECT_LE(std::fabs(p.z), 1.0f);
    EXPECT_EQ(p.y, 0.0f);
  }
  expect_normals_follow_faces(plane);
  EXPECT_EQ(primitive(R"({"type": "plane"})").triangle_count(), 2u);

  Scene quad = primitive(R"({"type": "quad", "size": [2, 3], "segments": 2})");
  ASSERT_EQ(quad.triangle_count(), 8u);
  for (std::size_t t = 0; t < quad.triangle_count(); ++t) EXPECT_GT(face_normal(quad, t).z, 0);
  expect_normals_follow_faces(quad);
}

TEST(ScenePrimitives, BoxIsClosedAndOutward) {
  Scene s = primitive(R"({"type": "box", "size": [1, 2, 3]})");
  EXPECT_EQ(s.triangle_count(), 12u);
  expect_closed(s);
  EXPECT_NEAR(signed_volume(s), 6.0, 1e-5);
  expect_normals_follow_faces(s);
}

TEST(ScenePrimitives, SphereIsClosedAndOutward) {
  Scene s = primitive(R"({"type": "sphere", "radius": 2, "segments": 24, "rings": 12})");
  EXPECT_EQ(s.triangle_count(), 2u * 24 * 11);
  expect_closed(s);
  const double exact = 4.0 / 3.0 * M_PI * 8;
  EXPECT_GT(signed_volume(s), 0.95 * exact);
  EXPECT_LT(signed_volume(s), exact);
  for (std::size_t i = 0; i < s.positions.size(); ++i)  // analytic normals: radial
    EXPECT_VEC3_NEAR(s.normals[i], s.positions[i].x / 2, s.positions[i].y / 2, s.positions[i].z / 2, 1e-5);
  expect_normals_follow_faces(s);
  EXPECT_EQ(primitive(R"({"type": "sphere"})").triangle_count(), 2u * 32 * 15);
}

TEST(ScenePrimitives, TorusIsClosedAndOutward) {
  Scene s = primitive(R"({"type": "torus", "major_radius": 2, "minor_radius": 0.5, "segments": 32, "rings": 16})");
  EXPECT_EQ(s.triangle_count(), 2u * 32 * 16);
  expect_closed(s);
  const double exact = 2 * M_PI * M_PI * 2 * 0.25;
  EXPECT_GT(signed_volume(s), 0.95 * exact);
  EXPECT_LT(signed_volume(s), 1.0 * exact);
  expect_normals_follow_faces(s);
  for (const Vec3& p : s.positions) EXPECT_LE(std::fabs(p.y), 0.5f + 1e-6f);  // lies in XZ
  EXPECT_EQ(primitive(R"({"type": "torus"})").triangle_count(), 2u * 48 * 24);
}

TEST(ScenePrimitives, BadParameters) {
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "cone"}}]})", "\"cone\"", "plane, quad, box, sphere or torus");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "sphere", "radius": 0}}]})", "0}", "radius must be > 0");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "sphere", "segments": 2}}]})", "2}", "[3, 4096]");
  EXPECT_WARNING_AT(R"({"objects": [{"primitive": {"type": "box", "radius": 1}}]})", "\"radius\"",
                    "unknown key 'radius' in object 0 primitive (box) is ignored; expected one of: type, size");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"tpye": "box"}}]})", "\"tpye\"", "did you mean 'type'");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "torus", "minor_radius": 0.6}}]})", "0.6", "less than major_radius");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "plane", "segments": [4096, 4096]}}]})", "[4096", "limit");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "box"}, "mesh": "x.obj"}]})", "\"primitive\"", "both");
  EXPECT_ERROR_AT(R"({"objects": [{"name": "nothing"}]})", "{\"name\"", "needs a 'mesh'");
}

// --- mesh import ---------------------------------------------------------------------------------

TEST(SceneMesh, ObjKeepsFaceOrderAndPerFaceMaterials) {
  Scene s = parse(R"({"objects": [{"mesh": "two_materials.obj"}]})");
  ASSERT_EQ(s.triangle_count(), 4u);  // tri, tri, quad
  ASSERT_EQ(s.materials.size(), 2u);
  const Material& red = s.materials[s.triangle_material[0]];
  const Material& blue = s.materials[s.triangle_material[1]];
  EXPECT_EQ(red.name, "red_half");
  EXPECT_VEC3_NEAR(red.color, 1, 0, 0, 0);
  EXPECT_FLOAT_EQ(red.alpha, 0.5f);
  EXPECT_FLOAT_EQ(red.specular, 0.5f);
  EXPECT_FLOAT_EQ(red.shininess, 20.0f);
  EXPECT_EQ(blue.name, "blue_quarter");
  EXPECT_VEC3_NEAR(blue.color, 0, 0, 1, 0);
  EXPECT_FLOAT_EQ(blue.alpha, 0.25f);  // from Tr
  EXPECT_EQ(s.triangle_material[2], s.triangle_material[0]);
  EXPECT_EQ(s.triangle_material[3], s.triangle_material[0]);
  EXPECT_VEC3_NEAR(s.positions[0], 0, 0, 0, 0);  // file order: f 1 2 3, f 1 3 4, f 2 5 6 3
  EXPECT_VEC3_NEAR(s.positions[1], 1, 0, 0, 0);
  EXPECT_VEC3_NEAR(s.positions[2], 1, 1, 0, 0);
  EXPECT_VEC3_NEAR(s.positions[5], 0, 1, 0, 0);
  for (std::size_t t = 2; t < 4; ++t)
    for (int k = 0; k < 3; ++k) EXPECT_GE(s.positions[3 * t + k].x, 1.0f);
  for (const Vec3& n : s.normals) EXPECT_VEC3_NEAR(n, 0, 0, 1, 1e-6);  // generated
  expect_normals_follow_faces(s);
}

TEST(SceneMesh, ObjectMaterialOverridesOnlyGivenKeys) {
  Scene s = parse(R"({"objects": [{"mesh": "two_materials.obj", "material": {"model": "unlit"}}]})");
  ASSERT_EQ(s.materials.size(), 2u);
  const Material& red = s.materials[s.triangle_material[0]];
  const Material& blue = s.materials[s.triangle_material[1]];
  EXPECT_EQ(red.model, ShadingModel::Unlit);
  EXPECT_EQ(blue.model, ShadingModel::Unlit);
  EXPECT_VEC3_NEAR(red.color, 1, 0, 0, 0);
  EXPECT_FLOAT_EQ(red.alpha, 0.5f);
  EXPECT_VEC3_NEAR(blue.color, 0, 0, 1, 0);
  EXPECT_FLOAT_EQ(blue.alpha, 0.25f);

  s = parse(R"({"objects": [{"mesh": "two_materials.obj", "material": {"alpha": 0.9, "reflectivity": 0.2}}]})");
  ASSERT_EQ(s.materials.size(), 2u);
  for (const Material& m : s.materials) {
    EXPECT_FLOAT_EQ(m.alpha, 0.9f);
    EXPECT_FLOAT_EQ(m.reflectivity, 0.2f);
    EXPECT_EQ(m.model, ShadingModel::Phong);
  }
  EXPECT_VEC3_NEAR(s.materials[s.triangle_material[1]].color, 0, 0, 1, 0);
}

TEST(SceneMesh, GltfMaterialsAlphaModesAndNodeTransforms) {
  Scene s = parse(R"({"objects": [{"mesh": "three_materials.gltf"}]})");
  ASSERT_EQ(s.triangle_count(), 3u);
  ASSERT_EQ(s.materials.size(), 3u);
  const Material& opaque = s.materials[s.triangle_material[0]];
  const Material& blend = s.materials[s.triangle_material[1]];
  const Material& mask = s.materials[s.triangle_material[2]];
  EXPECT_EQ(opaque.name, "opaque_red");
  EXPECT_VEC3_NEAR(opaque.color, 1, 0, 0, 0);
  EXPECT_EQ(opaque.alpha, 1.0f);  // OPAQUE ignores the factor's alpha
  EXPECT_EQ(blend.name, "blend_green");
  EXPECT_VEC3_NEAR(blend.color, 0, 1, 0, 0);
  EXPECT_FLOAT_EQ(blend.alpha, 0.4f);
  EXPECT_VEC3_NEAR(mask.color, 0, 0, 1, 0);
  EXPECT_EQ(mask.alpha, 0.0f);  // MASK: 0.2 below the cutoff 0.5
  // Node "parent" translates by (0, 0, 1); its child adds (5, 0, 0).
  EXPECT_VEC3_NEAR(s.positions[0], 0, 0, 1, 0);
  EXPECT_VEC3_NEAR(s.positions[1], 1, 0, 1, 0);
  EXPECT_VEC3_NEAR(s.positions[4], 1, 0, 1, 0);
  EXPECT_VEC3_NEAR(s.positions[6], 5, 0, 1, 0);
  EXPECT_VEC3_NEAR(s.positions[8], 5, 1, 1, 0);
  for (const Vec3& n : s.normals) EXPECT_VEC3_NEAR(n, 0, 0, 1, 1e-6);
}

TEST(SceneMesh, LoadSceneResolvesPathsRelativeToTheFile) {
  Scene s = load_scene(kData + "/obj_scene.json");
  EXPECT_EQ(s.source, kData + "/obj_scene.json");
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].name, "two_materials.obj");
  EXPECT_EQ(s.objects[1].name, "again");
  EXPECT_EQ(s.objects[1].first_triangle, 4u);
  EXPECT_EQ(s.triangle_count(), 8u);
  EXPECT_EQ(s.materials.size(), 4u);  // unlit pair, phong pair
  EXPECT_VEC3_NEAR(s.positions[12], 0, 0, -1, 0);
  try {
    load_scene(kData + "/no_such_scene.json");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_scene.json"), std::string::npos);
  }
}

// --- errors --------------------------------------------------------------------------------------

TEST(SceneErrors, SyntaxErrorHasLineAndColumn) {
  const std::string text = "{\n  \"camera\": {\n    \"eye\": [0, 0, 5]\n    \"near\": 1\n  }\n}\n";
  const std::string msg = error_of(text);
  EXPECT_EQ(msg.rfind("test.json:4:10:", 0), 0u) << msg;  // nlohmann: after reading the bad token
  EXPECT_NE(msg.find("syntax error"), std::string::npos) << msg;
  EXPECT_EQ(error_of("").rfind("test.json:1:1:", 0), 0u);
}

TEST(SceneErrors, WrongType) {
  const std::string text = "{\"objects\": [\n  {\"primitive\": {\"type\": \"box\"},\n   \"material\": {\"alpha\": \"0.5\"}}]}";
  EXPECT_ERROR_AT(text, "\"0.5\"", "alpha must be a number, got string");
  EXPECT_ERROR_AT(text, "\"0.5\"", "/objects/0/material/alpha");
  EXPECT_ERROR_AT(R"({"camera": {"eye": [0, 0]}})", "[0, 0]", "array of 3 numbers");
  EXPECT_ERROR_AT(R"({"objects": {}})", "{}", "objects must be an array");
  EXPECT_ERROR_AT(R"([1, 2])", "[1", "must be an object");
}

TEST(SceneErrors, OutOfRangeValues) {
  const std::string text = "{\"objects\": [\n  {\"primitive\": {\"type\": \"box\"},\n   \"material\": {\"alpha\": 1.5}}]}";
  EXPECT_ERROR_AT(text, "1.5", "alpha must be in [0, 1], got 1.5");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "box"}, "material": {"alpha": -0.1}}]})", "-0.1", "alpha");
  EXPECT_ERROR_AT(R"({"camera": {"near": 0}})", "0}", "near must be > 0");
  EXPECT_ERROR_AT(R"({"camera": {"near": 2, "far": 1}})", "1}", "far must be greater than near");
  EXPECT_ERROR_AT(R"({"camera": {"fov_y_deg": 180}})", "180", "(0, 180)");
  EXPECT_ERROR_AT(R"({"camera": {"fov_y_deg": 0}})", "0}", "(0, 180)");
  EXPECT_ERROR_AT(R"({"camera": {"up": [0, 0, 0]}})", "[0, 0, 0]", "zero vector");
  EXPECT_ERROR_AT(R"({"camera": {"eye": [1, 1, 1], "target": [1, 1, 1]}})", "[1, 1, 1]}", "must differ");
  EXPECT_ERROR_AT(R"({"camera": {"up": [0, 0, 3]}})", "[0, 0, 3]", "parallel");
  EXPECT_ERROR_AT(R"({"image": {"width": 0}})", "0}", "[1, 8192]");
  EXPECT_ERROR_AT(R"({"image": {"height": 8193}})", "8193", "[1, 8192]");
  EXPECT_ERROR_AT(R"({"image": {"width": 10.5}})", "10.5", "integer");
  EXPECT_ERROR_AT(R"({"image": {"background": [0, 0, 0, 2]}})", "2]", "background alpha");
  EXPECT_ERROR_AT(R"({"objects": [{"primitive": {"type": "box"}, "transform": {"scale": [1, 0, 1]}}]})", "[1, 0, 1]",
                  "must not be zero");
  EXPECT_ERROR_AT(R"({"camera": {"far": 1e400}})", "1e400", "too large");
  EXPECT_ERROR_AT(R"({"camera": {"far": 1e39}})", "1e39", "too large for a float");
}

TEST(SceneErrors, UnknownAndDuplicateKeys) {
  const std::string text = "{\"objects\": [{\"primitive\": {\"type\": \"box\"}},\n {\"primitive\": {\"type\": \"box\"}},\n"
                           "  {\"primitive\": {\"type\": \"box\"}}, {\"primitive\": {\"type\": \"box\"},\n"
                           "   \"trasnform\": {}}]}";
  EXPECT_WARNING_AT(text, "\"trasnform\"", "unknown key 'trasnform' in object 3 is ignored; did you mean 'transform'?");
  EXPECT_WARNING_AT(text, "\"trasnform\"", "/objects/3/trasnform");
  EXPECT_WARNING_AT(R"({"camera": {"zzz": 1}})", "\"zzz\"", "expected one of: eye, target, up");
  EXPECT_ERROR_AT(R"({"camera": {}, "camera": {}})", "\"camera\": {}}", "duplicate key 'camera'");
}

TEST(SceneErrors, ReservedKeys) {
  EXPECT_ERROR_AT(R"({"mirrors": [{"object": "nope"}]})", "\"nope\"", "no object named 'nope'");
  EXPECT_ERROR_AT(R"({"environment": {}})", "{}", "exactly one of latlong, cube, cross, sphere or dynamic");
  EXPECT_ERROR_AT(R"({"environment": {"latlong": "nowhere.exr"}})", "\"nowhere.exr\"", "nowhere.exr");
}

TEST(SceneErrors, MissingMeshFileNamesTheFile) {
  const std::string text = "{\n  \"objects\": [\n    {\"mesh\": \"meshes/missing.obj\"}\n  ]\n}";
  EXPECT_ERROR_AT(text, "\"meshes/missing.obj\"", "missing.obj' not found");
  EXPECT_ERROR_AT(text, "\"meshes/missing.obj\"", "/objects/0/mesh");
}

TEST(SceneErrors, BrokenMeshFilesNameTheFile) {
  EXPECT_ERROR_AT(R"({"objects": [{"mesh": "bad_mtllib.obj"}]})", "\"bad_mtllib.obj\"", "bad_mtllib.obj:2: material library");
  EXPECT_ERROR_AT(R"({"objects": [{"mesh": "obj_scene.json"}]})", "\"obj_scene.json\"", "obj_scene.json");
}

// --- position index ------------------------------------------------------------------------------

TEST(JsonPositions, PointersAndPositions) {
  const std::string text = "{\"a\": [1, {\"b/c\": \"x\\\"y\"}],\n // comment\n \"d~\": /* c */ true}";
  JsonPositions pos(text);
  EXPECT_EQ(pos.value("/a").column, 7);
  EXPECT_EQ(pos.value("/a/0").column, 8);
  EXPECT_EQ(pos.value("/a/1").column, 11);
  EXPECT_EQ(pos.key("/a/1/b~1c").column, 12);
  EXPECT_EQ(pos.value("/a/1/b~1c").column, 19);
  EXPECT_EQ(pos.value("/d~0").line, 3);
  EXPECT_EQ(pos.value("/d~0").column, 16);
  EXPECT_EQ(pos.key("/d~0").column, 2);
  EXPECT_EQ(pos.value("/a/1/missing").column, 11);  // nearest ancestor
  EXPECT_TRUE(pos.duplicate().empty());
  EXPECT_EQ(json_pointer_child("/x", "a/b~"), "/x/a~1b~0");
}

// --- the built-in scene --------------------------------------------------------------------------

TEST(SceneDefault, LoadsWithTransparentObjects) {
  Scene s = default_scene();
  EXPECT_EQ(s.source, "<default scene>");
  EXPECT_GT(s.triangle_count(), 0u);
  EXPECT_EQ(s.width, 1024);
  EXPECT_EQ(s.height, 768);
  EXPECT_EQ(s.lights.size(), 2u);
  EXPECT_GE(s.objects.size(), 5u);
  int transparent = 0;
  for (const Material& m : s.materials) transparent += m.alpha < 1;
  EXPECT_GE(transparent, 4);
  EXPECT_EQ(s.positions.size(), 3u * s.triangle_count());
  EXPECT_EQ(s.normals.size(), s.positions.size());
  for (uint32_t m : s.triangle_material) EXPECT_LT(m, s.materials.size());
}
