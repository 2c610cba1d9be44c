// strata tests — one OpenCL context per test process and small scene builders.
#pragma once

#include <glm/glm.hpp>

#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "strata/error.hpp"

#include "strata/renderer.hpp"
#include "strata/scene.hpp"

namespace strata::test {

// Built once per process: the program build is the slow part of a test's start.
inline Context& context() {
  static Context ctx;
  return ctx;
}

// A scene of bare triangles with one unlit material (colour and alpha as given).
inline Scene triangle_scene(const std::vector<Vec3>& positions, int width, int height, Vec3 color = {1, 1, 1},
                            float alpha = 1.0f) {
  Scene s;
  s.width = width;
  s.height = height;
  s.positions = positions;
  s.normals.assign(positions.size(), Vec3{0, 0, 1});
  Material m;
  m.model = ShadingModel::Unlit;
  m.color = color;
  m.alpha = alpha;
  s.materials.push_back(m);
  s.triangle_material.assign(positions.size() / 3, 0);
  s.objects.push_back({"triangles", 0, uint32_t(positions.size() / 3)});
  return s;
}

// Replaces the scene's materials with one random unlit material per `per` consecutive triangles:
// colour uniform in [0, 1)³, alpha in [alpha_lo, alpha_lo + alpha_span), drawn in that order.
inline void random_unlit_materials(Scene& s, std::mt19937& rng, float alpha_lo, float alpha_span,
                                   uint32_t per = 1) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  s.materials.clear();
  for (uint32_t t = 0; t < s.triangle_count(); t += per) {
    Material m;
    m.model = ShadingModel::Unlit;
    m.color = {u(rng), u(rng), u(rng)};
    m.alpha = alpha_lo + alpha_span * u(rng);
    s.materials.push_back(m);
    for (uint32_t k = t; k < t + per && k < s.triangle_count(); ++k)
      s.triangle_material[k] = uint32_t(s.materials.size() - 1);
  }
}

// `method` (its name, as parse_method takes it) at width × height.
inline RenderOptions sized(const std::string& method, int width, int height) {
  RenderOptions o;
  o.method = parse_method(method);
  o.width = width;
  o.height = height;
  return o;
}

// Whether two images are the same size and the same bits.
inline bool same_bits(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height && a.rgba.size() == b.rgba.size() &&
         std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0;
}

inline RenderOptions with_matrix(const glm::mat4& m) {
  RenderOptions o;
  o.use_view_projection = true;
  for (int i = 0; i < 16; ++i) o.view_projection[i] = m[i / 4][i % 4];
  return o;
}

// Random triangles in a box in front of the camera of `camera_for_random()`: sizes from tiny to
// large, many intersecting, some crossing the near plane, some behind the camera.
inline std::vector<Vec3> random_triangles(uint32_t seed, int count, float spread = 4.0f, float size = 1.5f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> c(-spread, spread), d(-size, size), z(-spread, spread * 0.5f);
  std::vector<Vec3> p;
  for (int t = 0; t < count; ++t) {
    Vec3 o{c(rng), c(rng) * 0.75f, z(rng)};
    float s = (t % 7 == 0) ? 3.0f : (t % 3 == 0 ? 0.05f : 1.0f);
    for (int k = 0; k < 3; ++k) p.push_back({o.x + s * d(rng), o.y + s * d(rng), o.z + s * d(rng)});
  }
  return p;
}

inline Camera camera_for_random() {
  Camera c;
  c.eye = {0.3f, 0.7f, 5.0f};
  c.target = {0, 0, 0};
  c.up = {0, 1, 0};
  c.fov_y_deg = 50;
  c.near = 0.5f;
  c.far = 30;
  return c;
}

// The strata::Error message of f(), or "(no error)".
inline std::string error_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// A mirror patch on the ground with a sphere and a box above it, no floor around it (so an
// unmasked reflection has background to show through); `mirrors` false leaves the mirror out.
inline Scene mirror_scene(int w = 160, int h = 120, bool mirrors = true) {
  std::string json = R"({"camera":{"eye":[2.5,2.0,4.5],"target":[0,0.5,0],"fov_y_deg":45,"near":0.3,"far":30},
    "image":{"width":)" + std::to_string(w) + R"(,"height":)" + std::to_string(h) + R"(,"background":[0.5,0.6,0.8,1]},
    "lights":[{"type":"directional","direction":[-0.4,-1,-0.5],"color":[0.9,0.9,0.85]},
              {"type":"point","position":[-2,4,3],"color":[0.5,0.5,0.5]}],
    "objects":[
      {"name":"mirror","primitive":{"type":"plane","size":[3,3]},"material":{"color":[0.2,0.22,0.25],"specular":0.2}},
      {"name":"ball","primitive":{"type":"sphere","radius":0.6,"segments":24,"rings":12},"transform":{"translate":[-0.4,0.8,0.2]},
       "material":{"color":[0.9,0.15,0.1],"specular":0.5,"shininess":30}},
      {"name":"box","primitive":{"type":"box","size":[0.6,1.2,0.6]},"transform":{"translate":[0.8,0.6,-0.5],"rotate_deg":[0,30,0]},
       "material":{"color":[0.15,0.3,0.9],"specular":0.3}}])" +
                     std::string(mirrors ? R"(,"mirrors":[{"object":"mirror","reflectivity":0.7}]})" : "}");
  return parse_scene(json, "mirror", ".");
}

// A w × w/2 lat-long map whose texel (x, y) is texel(x, y, w, h): straight RGBA.
inline EnvironmentMap latlong_map(int w, const std::function<std::array<float, 4>(int, int, int, int)>& texel) {
  EnvironmentMap m;
  m.kind = EnvironmentMap::LatLong;
  m.width = w;
  m.height = w / 2;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      std::array<float, 4> t = texel(x, y, m.width, m.height);
      m.rgba.insert(m.rgba.end(), t.begin(), t.end());
    }
  return m;
}

// A smooth lat-long map: the colour is a function of the direction, so every parameterization
// of it agrees to its resampling error.
inline EnvironmentMap smooth_latlong(int w = 256) {
  return latlong_map(w, [](int x, int y, int width, int height) {
    double s = (x + 0.5) / width, t = (y + 0.5) / height;
    double phi = (s - 0.5) * 2 * M_PI, theta = (0.5 - t) * M_PI;  // longitude, latitude
    return std::array<float, 4>{float(0.5 + 0.4 * std::sin(theta)), float(0.5 + 0.3 * std::cos(phi) * std::cos(theta)),
                                float(0.5 + 0.3 * std::sin(phi) * std::cos(theta)), 1.0f};
  });
}

// Random intersecting triangles (random_triangles), each with its own unlit colour and alpha in
// [alpha_lo, alpha_lo + alpha_span), and `duplicates` exact coplanar copies with other colours
// (equal depths: the key's id decides); seen by camera_for_random() over an opaque background.
inline Scene transparent_triangles(uint32_t seed, int count, int duplicates, int w = 160, int h = 120,
                                   float alpha_lo = 0.2f, float alpha_span = 0.6f) {
  auto pos = random_triangles(seed, count);
  std::mt19937 rng(seed * 7919u);
  for (int d = 0; d < duplicates; ++d) {
    size_t t = size_t(rng() % uint32_t(count));
    for (int k = 0; k < 3; ++k) pos.push_back(pos[3 * t + size_t(k)]);
  }
  Scene s = triangle_scene(pos, w, h);
  s.camera = camera_for_random();
  s.background = {0.1f, 0.2f, 0.3f, 1.0f};
  random_unlit_materials(s, rng, alpha_lo, alpha_span);
  return s;
}

// A 64×32 scene with `tiny` small transparent triangles (a few pixels each) crowded into one
// tile: from x = -3 (the first tile: columns ~5–13, rows ~3–9) or x = `at`, 7.7 pixels a unit
// to the right.
inline Scene crowded_tile(int tiny, std::mt19937& rng, float at = -3.0f) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Vec3> pos;
  for (int t = 0; t < tiny; ++t) {
    Vec3 o{at + 0.4f * u(rng), 1.0f + 0.4f * u(rng), -0.3f + 0.6f * u(rng)};
    pos.insert(pos.end(), {o, {o.x + 0.3f, o.y, o.z + 0.05f}, {o.x, o.y + 0.3f, o.z - 0.05f}});
  }
  Scene s = triangle_scene(pos, 64, 32);
  s.camera.eye = {0, 0, 5};
  s.camera.near = 0.5f;
  s.camera.far = 20;
  s.background = {0.2f, 0.3f, 0.4f, 1};
  random_unlit_materials(s, rng, 0.02f, 0.06f);
  return s;
}

}  // namespace strata::test
