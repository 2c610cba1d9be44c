// Phong and unlit shading on the device against the analytic value at each pixel: the surface
// point is the pixel ray's exact intersection with the plane, and the illumination model of
// kernels/shade.cl is evaluated in double on the host.
//
// Tolerance 2e-4 absolute: the device interpolates the position with perspective-correct float
// barycentrics (relative error ~1e-6 on a 10-unit quad) and raises R·V to the shininess by
// square-and-multiply for a whole shininess (relative error under n·2^-24) or by pow_unit's
// series otherwise (~2e-7); 2e-4 covers both with margin while a wrong term (a missing ambient,
// an unnormalised vector, a wrong reflection, a power off by one) is off by 1e-2 or more.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "test_support.hpp"

namespace strata {
namespace {

constexpr double kTolerance = 2e-4;

Scene quad_scene(bool facing_camera) {
  Scene s;
  s.width = 96;
  s.height = 64;
  s.camera.eye = {0.4f, -0.3f, 5.0f};
  s.camera.target = {0.1f, 0.2f, 0.0f};
  s.camera.fov_y_deg = 50;
  s.camera.near = 0.5f;
  s.camera.far = 20;
  Material m;
  m.model = ShadingModel::Phong;
  m.color = {0.8f, 0.4f, 0.2f};
  m.ambient = 0.1f;
  m.diffuse = 0.7f;
  m.specular = 0.5f;
  m.shininess = 10.0f;
  s.materials.push_back(m);
  // a 20 x 20 quad in the plane z = 0; facing +z (the camera) or −z (seen from behind)
  Vec3 a{-10, -10, 0}, b{10, -10, 0}, c{10, 10, 0}, d{-10, 10, 0};
  Vec3 n = facing_camera ? Vec3{0, 0, 1} : Vec3{0, 0, -1};
  if (facing_camera) s.positions = {a, b, c, a, c, d};
  else s.positions = {a, c, b, a, d, c};
  s.normals.assign(6, n);
  s.triangle_material = {0, 0};
  s.objects.push_back({"quad", 0, 2});
  return s;
}

glm::dvec3 d3(Vec3 v) { return {v.x, v.y, v.z}; }

// The point where pixel (x, y)'s centre ray meets z = 0.
glm::dvec3 surface_point(const Scene& s, int x, int y) {
  glm::dmat4 vp = glm::perspective(glm::radians(double(s.camera.fov_y_deg)), double(s.width) / s.height,
                                   double(s.camera.near), double(s.camera.far)) *
                  glm::lookAt(d3(s.camera.eye), d3(s.camera.target), d3(s.camera.up));
  glm::dvec4 ndc(2.0 * (x + 0.5) / s.width - 1.0, 1.0 - 2.0 * (y + 0.5) / s.height, 1.0, 1.0);
  glm::dvec4 far = glm::inverse(vp) * ndc;
  glm::dvec3 eye = d3(s.camera.eye), dir = glm::dvec3(far) / far.w - eye;
  return eye + dir * (-eye.z / dir.z);
}

// The model of kernels/shade.cl in double, for a surface normal facing the viewer.
glm::dvec3 phong(const Scene& s, glm::dvec3 P, glm::dvec3 N) {
  const Material& m = s.materials[0];
  glm::dvec3 base = d3(m.color), V = glm::normalize(d3(s.camera.eye) - P);
  glm::dvec3 c = double(m.ambient) * base;
  for (const Light& l : s.lights) {
    glm::dvec3 L = l.type == LightType::Point ? glm::normalize(d3(l.position) - P) : -glm::normalize(d3(l.direction));
    double ndl = glm::dot(N, L);
    if (ndl <= 0) continue;
    glm::dvec3 R = 2.0 * ndl * N - L;
    double rv = glm::dot(R, V);
    double spec = rv > 0 ? double(m.specular) * std::pow(rv, double(m.shininess)) : 0.0;
    c += (double(m.diffuse) * ndl * base + spec) * d3(l.color);
  }
  return c;
}

double max_error(const Scene& s, const RenderOptions& o = {}) {
  Renderer r(test::context(), s);
  Frame f = r.render(o);
  double worst = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      glm::dvec3 want = phong(s, surface_point(s, x, y), {0, 0, 1});
      const float* got = &f.image.rgba[(size_t(y) * s.width + x) * 4];
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(got[k]) - want[k]));
      EXPECT_EQ(got[3], 1.0f);
    }
  ::testing::Test::RecordProperty("max_abs_error", std::to_string(worst));
  return worst;
}

TEST(Shading, PhongDirectionalLightMatchesAnalyticValue) {
  Scene s = quad_scene(true);
  s.lights.push_back({LightType::Directional, {-0.3f, 0.2f, -1.0f}, {}, {1.0f, 0.9f, 0.8f}});
  EXPECT_LE(max_error(s), kTolerance);
}

TEST(Shading, PhongPointLightMatchesAnalyticValue) {
  Scene s = quad_scene(true);
  s.lights.push_back({LightType::Point, {}, {1.0f, 1.5f, 2.0f}, {0.9f, 0.9f, 1.0f}});
  s.lights.push_back({LightType::Directional, {0.5f, 0.0f, -1.0f}, {}, {0.2f, 0.2f, 0.2f}});
  EXPECT_LE(max_error(s), kTolerance);
}

// The specular power on both of its paths: square-and-multiply for a whole shininess (one, two, an
// odd and an even number of bits, the demo's 48) and the log-and-exp series for a fractional one (and 0),
// under the exact method (shaded ahead, packed) and the opaque one (shaded per row). A shininess
// strictly between 0 and 1 is left out: x^y is then steep at R·V = 0, where the float dot
// product's rounding (~1e-7) alone moves it by more than the tolerance, whatever the power's own
// error (0 gives x^0 = 1, flat, and is kept).
TEST(Shading, SpecularPowerMatchesStdPowForWholeAndFractionalShininess) {
  for (float shininess : {1.0f, 2.0f, 7.0f, 48.0f, 127.0f, 0.0f, 1.5f, 7.3f, 61.25f}) {
    SCOPED_TRACE("shininess " + std::to_string(shininess));
    Scene s = quad_scene(true);
    s.materials[0].shininess = shininess;
    s.lights.push_back({LightType::Point, {}, {0.3f, 0.1f, 2.5f}, {1.0f, 1.0f, 1.0f}});
    EXPECT_LE(max_error(s), kTolerance);
    RenderOptions exact;
    exact.method = Method::abuffer;
    EXPECT_LE(max_error(s, exact), kTolerance);
  }
}

TEST(Shading, BackFacesAreLitWithTheirNormalFlipped) {
  Scene s = quad_scene(false);  // normals point away from the camera
  s.lights.push_back({LightType::Point, {}, {-1.0f, 0.5f, 3.0f}, {1, 1, 1}});
  EXPECT_LE(max_error(s), kTolerance);
}

TEST(Shading, LightBehindTheSurfaceLeavesOnlyAmbient) {
  Scene s = quad_scene(true);
  s.lights.push_back({LightType::Directional, {0.0f, 0.0f, 1.0f}, {}, {1, 1, 1}});  // from behind
  Renderer r(test::context(), s);
  Frame f = r.render({});
  const Material& m = s.materials[0];
  for (size_t p = 0; p < f.image.rgba.size(); p += 4) {
    ASSERT_FLOAT_EQ(f.image.rgba[p + 0], m.ambient * m.color.x);
    ASSERT_FLOAT_EQ(f.image.rgba[p + 1], m.ambient * m.color.y);
    ASSERT_FLOAT_EQ(f.image.rgba[p + 2], m.ambient * m.color.z);
  }
}

TEST(Shading, UnlitIsTheMaterialColourAndFragmentsArePremultiplied) {
  Scene s = quad_scene(true);
  s.materials[0].model = ShadingModel::Unlit;
  s.materials[0].alpha = 0.25f;
  Renderer r(test::context(), s);
  Frame f = r.render({});
  for (size_t p = 0; p < f.image.rgba.size(); p += 4) {
    ASSERT_EQ(f.image.rgba[p + 0], 0.8f);  // opaque method: straight colour, alpha forced to 1
    ASSERT_EQ(f.image.rgba[p + 3], 1.0f);
  }
  Fragments fr = r.fragments({});
  ASSERT_GT(fr.key.size(), 0u);
  for (size_t k = 0; k < fr.key.size(); ++k) {
    ASSERT_EQ(fr.rgba[4 * k + 0], 0.8f * 0.25f);
    ASSERT_EQ(fr.rgba[4 * k + 1], 0.4f * 0.25f);
    ASSERT_EQ(fr.rgba[4 * k + 3], 0.25f);
  }
}

TEST(Shading, BackgroundWhereNothingIsDrawn) {
  Scene s = quad_scene(true);
  s.positions.clear();
  s.normals.clear();
  s.triangle_material.clear();
  s.objects.clear();
  s.background = {0.2f, 0.4f, 0.6f, 0.5f};
  Renderer r(test::context(), s);
  Frame f = r.render({});
  for (size_t p = 0; p < f.image.rgba.size(); p += 4) {  // premultiplied background
    ASSERT_FLOAT_EQ(f.image.rgba[p + 0], 0.1f);
    ASSERT_FLOAT_EQ(f.image.rgba[p + 2], 0.3f);
    ASSERT_FLOAT_EQ(f.image.rgba[p + 3], 0.5f);
  }
  EXPECT_EQ(f.stats.fragments, 0u);
}

}  // namespace
}  // namespace strata
