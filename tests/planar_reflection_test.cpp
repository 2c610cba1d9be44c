// Planar mirrors: the reflection matrix M(n, p), the stencil mask, the classic failure without
// it, and the rasterized reflection against a ray-traced one of the same scene and shading.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <random>

#include "raytrace.hpp"
#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "strata/reflection.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

glm::dmat4 M(Vec3 n, Vec3 p) { return glm::make_mat4(reflection_matrix(n, p).data()); }

TEST(ReflectionMatrix, IsAnInvolutionWithDeterminantMinusOneFixingThePlane) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2, 2);
  for (int i = 0; i < 100; ++i) {
    Vec3 n{u(rng), u(rng), u(rng)}, p{u(rng), u(rng), u(rng)};
    glm::dmat4 m = M(n, p), mm = m * m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(mm[c][r], c == r ? 1.0 : 0.0, 1e-12);
    EXPECT_NEAR(glm::determinant(m), -1.0, 1e-12);
    glm::dvec3 nn = glm::normalize(glm::dvec3(n.x, n.y, n.z)), pp(p.x, p.y, p.z);
    // a point of the plane stays; any point maps across it along n, at the same distance
    glm::dvec3 t = glm::normalize(glm::cross(nn, glm::dvec3(0.3, 0.7, 0.1)));
    glm::dvec3 on = pp + 1.7 * t, x(u(rng), u(rng), u(rng));
    glm::dvec3 on_m = glm::dvec3(m * glm::dvec4(on, 1)), x_m = glm::dvec3(m * glm::dvec4(x, 1));
    EXPECT_NEAR(glm::length(on_m - on), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(glm::cross(x_m - x, nn)), 0.0, 1e-12) << "moves along the normal";
    EXPECT_NEAR(glm::dot((x + x_m) * 0.5 - pp, nn), 0.0, 1e-12) << "the midpoint is on the plane";
  }
}

TEST(ReflectionMatrix, TheSeedsExampleAndAKnownPoint) {
  glm::dmat4 m = M({0, 1, 0}, {0, 0, 0});
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_EQ(m[c][r], c == r ? (r == 1 ? -1.0 : 1.0) : 0.0);
  glm::dvec4 q = M({0, 0, 2}, {0, 0, 1}) * glm::dvec4(1, 2, 3, 1);  // plane z = 1
  EXPECT_DOUBLE_EQ(q.x, 1);
  EXPECT_DOUBLE_EQ(q.y, 2);
  EXPECT_DOUBLE_EQ(q.z, -1);
}

using test::mirror_scene;

struct MirrorRun {
  Image with, without;
  std::vector<bool> mask;  // pixels whose nearest surface is the mirror
};

MirrorRun run(const Scene& s, bool stencil) {
  Renderer r(test::context(), s);
  RenderOptions off;
  off.mirrors = false;
  off.read_nearest_keys = true;
  Frame plain = r.render(off);
  RenderOptions on;
  on.stencil = stencil;
  Frame mirrored = r.render(on);
  const Object& obj = s.objects[s.mirrors[0].object];
  MirrorRun out{mirrored.image, plain.image, {}};
  for (uint64_t k : plain.nearest_key) {
    uint32_t prim = k == ~0ull ? ~0u : plain.primitive_of_key[uint32_t(k)];  // the key holds the key id
    out.mask.push_back(k != ~0ull && prim >= obj.first_triangle && prim < obj.first_triangle + obj.triangle_count);
  }
  return out;
}

size_t changed(const MirrorRun& m, bool inside) {
  size_t n = 0;
  for (size_t p = 0; p < m.mask.size(); ++p) {
    if (m.mask[p] != inside) continue;
    for (int k = 0; k < 4; ++k)
      if (m.with.rgba[4 * p + k] != m.without.rgba[4 * p + k]) {
        ++n;
        break;
      }
  }
  return n;
}

TEST(PlanarReflection, NoReflectedPixelOutsideTheStencilMask) {
  MirrorRun m = run(mirror_scene(), true);
  EXPECT_EQ(changed(m, false), 0u);
  size_t mask = size_t(std::count(m.mask.begin(), m.mask.end(), true));
  EXPECT_GT(changed(m, true), mask / 2) << "the mirror shows its reflection (" << mask << " mask pixels)";
}

TEST(PlanarReflection, WithoutTheStencilReflectionsAppearOutsideTheMirror) {
  MirrorRun m = run(mirror_scene(), false);
  size_t outside = changed(m, false);
  RecordProperty("pixels_outside_mirror_without_stencil", std::to_string(outside));
  EXPECT_GT(outside, 200u) << "the unmasked failure case: reflected geometry beyond the mirror's edges";
}

// --- a ray-traced reference of the same scene and shading (kernels/shade.cl's model) -----------

struct Hit {
  double t = 1e300;
  uint32_t prim = ~0u;
  double u = 0, v = 0;
};

Hit trace(const Scene& s, glm::dvec3 o, glm::dvec3 d, uint32_t skip_first, uint32_t skip_count) {
  Hit best;
  for (uint32_t t = 0; t < s.triangle_count(); ++t) {
    if (t - skip_first < skip_count) continue;
    auto P = [&](int k) {
      const Vec3& v = s.positions[3 * size_t(t) + size_t(k)];
      return glm::dvec3(v.x, v.y, v.z);
    };
    glm::dvec3 e1 = P(1) - P(0), e2 = P(2) - P(0), pv = glm::cross(d, e2);
    double det = glm::dot(e1, pv);
    if (std::abs(det) < 1e-14) continue;
    glm::dvec3 tv = o - P(0);
    double u = glm::dot(tv, pv) / det;
    if (u < 0 || u > 1) continue;
    glm::dvec3 qv = glm::cross(tv, e1);
    double v = glm::dot(d, qv) / det;
    if (v < 0 || u + v > 1) continue;
    double tt = glm::dot(e2, qv) / det;
    if (tt > 1e-9 && tt < best.t) best = {tt, t, u, v};
  }
  return best;
}

glm::dvec3 shade(const Scene& s, const Hit& h, glm::dvec3 eye, glm::dvec3 dir) {
  const Material& m = s.materials[s.triangle_material[h.prim]];
  auto attr = [&](const std::vector<Vec3>& a) {
    glm::dvec3 a0(a[3 * h.prim].x, a[3 * h.prim].y, a[3 * h.prim].z), a1(a[3 * h.prim + 1].x, a[3 * h.prim + 1].y, a[3 * h.prim + 1].z),
        a2(a[3 * h.prim + 2].x, a[3 * h.prim + 2].y, a[3 * h.prim + 2].z);
    return a0 + h.u * (a1 - a0) + h.v * (a2 - a0);
  };
  glm::dvec3 P = attr(s.positions), N = glm::normalize(attr(s.normals));
  glm::dvec3 g = glm::cross(glm::dvec3(s.positions[3 * h.prim + 1].x, s.positions[3 * h.prim + 1].y, s.positions[3 * h.prim + 1].z) -
                                glm::dvec3(s.positions[3 * h.prim].x, s.positions[3 * h.prim].y, s.positions[3 * h.prim].z),
                            glm::dvec3(s.positions[3 * h.prim + 2].x, s.positions[3 * h.prim + 2].y, s.positions[3 * h.prim + 2].z) -
                                glm::dvec3(s.positions[3 * h.prim].x, s.positions[3 * h.prim].y, s.positions[3 * h.prim].z));
  if (glm::dot(g, dir) > 0) N = -N;  // two-sided: seen from its back
  glm::dvec3 base(m.color.x, m.color.y, m.color.z), V = glm::normalize(eye - P), c = double(m.ambient) * base;
  for (const Light& l : s.lights) {
    glm::dvec3 L = l.type == LightType::Point ? glm::normalize(glm::dvec3(l.position.x, l.position.y, l.position.z) - P)
                                              : -glm::normalize(glm::dvec3(l.direction.x, l.direction.y, l.direction.z));
    double ndl = glm::dot(N, L);
    if (ndl <= 0) continue;
    glm::dvec3 R = 2.0 * ndl * N - L;
    double rv = glm::dot(R, V), spec = (m.specular > 0 && rv > 0) ? m.specular * std::pow(rv, double(m.shininess)) : 0;
    c += (double(m.diffuse) * ndl * base + spec) * glm::dvec3(l.color.x, l.color.y, l.color.z);
  }
  return c;
}

TEST(PlanarReflection, RasterMatchesRayTracedMirror) {
  Scene s = mirror_scene(160, 120);
  Renderer r(test::context(), s);
  Frame f = r.render({});
  const Mirror& mr = s.mirrors[0];
  const Object& obj = s.objects[mr.object];
  glm::dmat4 vp = glm::perspective(glm::radians(double(s.camera.fov_y_deg)), double(s.width) / s.height,
                                   double(s.camera.near), double(s.camera.far)) *
                  glm::lookAt(glm::dvec3(s.camera.eye.x, s.camera.eye.y, s.camera.eye.z),
                              glm::dvec3(s.camera.target.x, s.camera.target.y, s.camera.target.z),
                              glm::dvec3(s.camera.up.x, s.camera.up.y, s.camera.up.z));
  glm::dmat4 inv = glm::inverse(vp);
  glm::dvec3 eye(s.camera.eye.x, s.camera.eye.y, s.camera.eye.z), n(mr.normal.x, mr.normal.y, mr.normal.z);
  glm::dvec3 bg(s.background.x, s.background.y, s.background.z);
  Image traced{s.width, s.height, std::vector<float>(size_t(s.width) * s.height * 4, 1.0f)};
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      glm::dvec4 far = inv * glm::dvec4(2.0 * (x + 0.5) / s.width - 1.0, 1.0 - 2.0 * (y + 0.5) / s.height, 1.0, 1.0);
      glm::dvec3 d = glm::normalize(glm::dvec3(far) / far.w - eye);
      Hit h = trace(s, eye, d, 0, 0);
      glm::dvec3 c = bg;
      if (h.prim != ~0u) {
        c = shade(s, h, eye, d);
        if (h.prim >= obj.first_triangle && h.prim < obj.first_triangle + obj.triangle_count) {
          glm::dvec3 q = eye + h.t * d, rd = d - 2.0 * glm::dot(d, n) * n;  // the law of reflection
          Hit h2 = trace(s, q, rd, obj.first_triangle, obj.triangle_count);
          glm::dvec3 refl = h2.prim != ~0u ? shade(s, h2, q, rd) : bg;
          c = double(mr.reflectivity) * refl + (1.0 - double(mr.reflectivity)) * c;
        }
      }
      for (int k = 0; k < 3; ++k) traced.rgba[(size_t(y) * s.width + x) * 4 + size_t(k)] = float(c[k]);
    }
  ImageError e = image_error(f.image, traced);
  RecordProperty("raster_vs_raytrace_rmse", std::to_string(e.rmse));
  RecordProperty("raster_vs_raytrace_over_1_255", std::to_string(e.over_1_255));
  // Both sample pixel centres with the same shading model; they can differ only where a pixel
  // centre lies within rounding of a silhouette (coverage), and by float against double and
  // native_powr's few ulps elsewhere (measured: RMSE 8e-6, no pixel off by 1/255). A wrong
  // winding in the reflected pass alone gives RMSE 0.036 and 4.4% of pixels.
  EXPECT_LE(e.over_1_255, 0.001);
  EXPECT_LE(e.rmse, 1e-3);
}

TEST(PlanarReflection, MirrorKeysAreChecked) {
  std::string base = R"({"objects":[{"name":"m","primitive":{"type":"plane","size":[2,2]}},
                                    {"name":"ball","primitive":{"type":"sphere","radius":0.5}}], "mirrors":)";
  EXPECT_NO_THROW(parse_scene(base + R"([{"object":"m"}]})", "ok.json", "."));
  auto message = [&](const std::string& mirrors) {
    try {
      parse_scene(base + mirrors + "}", "bad.json", ".");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message(R"([{"object":"nope"}])").find("no object named 'nope'"), std::string::npos);
  EXPECT_NE(message(R"([{"object":"ball"}])").find("not planar"), std::string::npos);
  EXPECT_NE(message(R"([{"object":"m","reflectivity":2}])").find("bad.json:"), std::string::npos);
  Scene s = parse_scene(base + R"([{"object":0,"reflectivity":0.4}]})", "ok.json", ".");
  ASSERT_EQ(s.mirrors.size(), 1u);
  EXPECT_FLOAT_EQ(s.mirrors[0].reflectivity, 0.4f);
  EXPECT_NEAR(std::abs(s.mirrors[0].normal.y), 1.0f, 1e-6f);
}

// The eye below the floor mirror (plane y = 0, normal +y): a mirror reflects on its front only,
// so the reflected pass is skipped and the mirror shows its own shaded colour; the ray tracer
// reflects nothing off its back either.
TEST(PlanarReflection, AMirrorSeenFromBehindShowsItsOwnColour) {
  Scene s = mirror_scene(160, 120);
  s.camera.eye = {2.5f, -2.0f, 4.5f};
  // the box stands on the mirror: lift it off the plane, so that its bottom face and the mirror
  // do not tie in depth (which the rasterizer breaks by key id, the ray tracer otherwise)
  for (const Object& o : s.objects)
    if (o.name == "box")
      for (uint32_t v = 3 * o.first_triangle; v < 3 * (o.first_triangle + o.triangle_count); ++v) s.positions[v].y += 0.02f;
  Renderer r(test::context(), s);
  RenderOptions off;
  off.mirrors = false;
  Frame plain = r.render(off), mirrored = r.render({});
  EXPECT_EQ(image_error(mirrored.image, plain.image).max_abs, 0.0) << "no reflection from behind";
  EXPECT_EQ(mirrored.stats.passes, plain.stats.passes) << "and no reflected pass";
  // the mirror does cover a good part of the view from below
  RenderOptions keys = off;
  keys.read_nearest_keys = true;
  const Object& obj = s.objects[s.mirrors[0].object];
  size_t covered = 0;
  Frame kf = r.render(keys);
  for (uint64_t k : kf.nearest_key) {
    uint32_t prim = k == ~0ull ? ~0u : kf.primitive_of_key[uint32_t(k)];
    covered += prim >= obj.first_triangle && prim - obj.first_triangle < obj.triangle_count;
  }
  EXPECT_GT(covered, size_t(s.width) * s.height / 10);
  // the ray tracer: the same as without any reflection, and as the raster up to silhouettes
  detail::RayTracer rt(s);
  Image four = rt.render(s.camera, s.width, s.height, {.max_depth = 4});
  Image none = rt.render(s.camera, s.width, s.height, {.max_depth = 0});
  EXPECT_EQ(image_error(four, none).max_abs, 0.0);
  ImageError e = image_error(mirrored.image, four);
  RecordProperty("behind_raster_vs_raytrace_over_1_255", std::to_string(e.over_1_255));
  EXPECT_LE(e.over_1_255, 0.001);  // silhouettes only, as Raytrace.MatchesTheRasterizedPlanarMirror
  // a step back in front of the plane, the mirror reflects again
  s.camera.eye.y = 0.05f;
  Renderer front(test::context(), s);
  EXPECT_GT(image_error(front.render({}).image, front.render(off).image).max_abs, 0.05);
}

// A background with alpha a < 1: a mirror reflects it premultiplied, (rgb·a, a), where its
// reflection sees nothing, and keeps its own alpha (a mirror is as opaque as its material):
// inside the mirror the pixel is (k·rgb·a + (1 − k)·own, 1). The ray tracer does the same.
// The scene rasterized (into `raster`) against its ray-traced reference (into `traced`, if given).
ImageError raster_against_raytrace(const Scene& s, Image& raster, Image* traced = nullptr) {
  Renderer r(test::context(), s);
  raster = r.render({}).image;
  RenderOptions rto;
  rto.reflections = ReflectionMode::raytrace;
  Image t = r.render(rto).image;
  ImageError e = image_error(raster, t);
  if (traced) *traced = std::move(t);
  return e;
}

TEST(PlanarReflection, TheBackgroundIsReflectedPremultiplied) {
  Scene s = mirror_scene(160, 120);
  s.background = {0.5f, 0.6f, 0.8f, 0.4f};
  Image raster, traced;
  ImageError e = raster_against_raytrace(s, raster, &traced);
  RecordProperty("alpha_background_rmse", std::to_string(e.rmse));
  EXPECT_LE(e.over_1_255, 0.001);
  EXPECT_LE(e.rmse, 1e-3);
  // the mirror stays opaque where it reflects the sky; the sky around it keeps alpha 0.4
  size_t opaque = 0, sky = 0;
  for (size_t p = 0; p < raster.rgba.size() / 4; ++p) {
    opaque += raster.rgba[4 * p + 3] == 1.0f;
    sky += std::abs(raster.rgba[4 * p + 3] - 0.4f) < 1e-6f;
    EXPECT_NEAR(raster.rgba[4 * p + 3], traced.rgba[4 * p + 3], 1e-6f) << p;
  }
  EXPECT_GT(opaque, 2000u);
  EXPECT_GT(sky, 2000u);
}

// A mirror in a scene with an environment map reflects the environment where its reflected ray
// meets no geometry, as the ray tracer's reflected miss does — not the background.
TEST(PlanarReflection, WhereNothingIsReflectedTheMirrorShowsTheEnvironment) {
  Scene s = mirror_scene(160, 120);
  s.environment.map = test::smooth_latlong(128);
  s.environment.present = true;
  s.environment.intensity = 1.5f;
  Image raster;
  ImageError e = raster_against_raytrace(s, raster);
  RecordProperty("env_mirror_raster_vs_raytrace_rmse", std::to_string(e.rmse));
  RecordProperty("env_mirror_raster_vs_raytrace_over_1_255", std::to_string(e.over_1_255));
  // The same float-against-double and silhouette differences as above, plus the bilinear
  // lookup's float rounding (measured: RMSE 8e-6, no pixel off by 1/255); showing the background
  // there instead, as strata did before, gives RMSE 0.052 with 7.4% of the pixels off.
  EXPECT_LE(e.over_1_255, 0.005);
  EXPECT_LE(e.rmse, 2e-3);

  // and the mirror pixels really reflect sky here: without the environment they differ
  Scene plain = s;
  plain.environment = Environment{};
  Image without = Renderer(test::context(), plain).render({}).image;
  EXPECT_GT(image_error(raster, without).over_1_255, 0.02);
}

}  // namespace
}  // namespace strata
