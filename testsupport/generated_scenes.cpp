#include "generated_scenes.hpp"

#include <cmath>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <random>
#include <string>

namespace strata::bench {
namespace {

void add_triangle(Scene& s, glm::vec3 a, glm::vec3 b, glm::vec3 c, uint32_t material) {
  glm::vec3 n = glm::normalize(glm::cross(b - a, c - a));
  for (glm::vec3 p : {a, b, c}) {
    s.positions.push_back({p.x, p.y, p.z});
    s.normals.push_back({n.x, n.y, n.z});
  }
  s.triangle_material.push_back(material);
}

void add_quads(Scene& s, int count, std::mt19937& rng) {
  std::uniform_real_distribution<float> c(-1.5f, 1.5f), z(-2.0f, 1.0f), size(1.5f, 3.0f), tilt(-0.6f, 0.6f);
  for (int q = 0; q < count; ++q) {
    glm::vec3 o(c(rng), c(rng) * 0.75f, z(rng));
    float hw = size(rng) * 0.5f, hh = size(rng) * 0.5f;
    glm::mat3 r = glm::mat3(glm::rotate(glm::mat4(1), tilt(rng), glm::vec3(1, 0, 0)) *
                            glm::rotate(glm::mat4(1), tilt(rng), glm::vec3(0, 1, 0)));
    glm::vec3 p[4] = {o + r * glm::vec3(-hw, -hh, 0), o + r * glm::vec3(hw, -hh, 0), o + r * glm::vec3(hw, hh, 0),
                      o + r * glm::vec3(-hw, hh, 0)};
    uint32_t m = uint32_t(q) % uint32_t(s.materials.size());
    add_triangle(s, p[0], p[1], p[2], m);
    add_triangle(s, p[0], p[2], p[3], m);
  }
}

void add_small(Scene& s, int count, std::mt19937& rng) {
  std::uniform_real_distribution<float> c(-3.0f, 3.0f), z(-2.0f, 2.0f), d(-0.05f, 0.05f);
  for (int t = 0; t < count; ++t) {
    glm::vec3 o(c(rng), c(rng) * 0.75f, z(rng));
    add_triangle(s, o + glm::vec3(d(rng), d(rng), d(rng)), o + glm::vec3(d(rng), d(rng), d(rng)),
                 o + glm::vec3(d(rng), d(rng), d(rng)), uint32_t(t) % uint32_t(s.materials.size()));
  }
}

void add_quad(Scene& s, glm::vec3 centre, glm::vec3 right, glm::vec3 up, uint32_t material) {
  glm::vec3 p[4] = {centre - right - up, centre + right - up, centre + right + up, centre - right + up};
  add_triangle(s, p[0], p[1], p[2], material);
  add_triangle(s, p[0], p[2], p[3], material);
}

Scene unlit_base(int width, int height, Vec3 eye) {
  Scene s;
  s.width = width;
  s.height = height;
  s.camera.eye = eye;
  s.camera.target = {0, 0, 0};
  s.camera.near = 0.5f;
  s.camera.far = 20;
  return s;
}

}  // namespace

Scene interpenetrating_quads(int count, int width, int height) {
  Scene s = unlit_base(width, height, {0, 0.4f, 6});
  s.source = std::to_string(count) + " interpenetrating quads";
  for (int i = 0; i < count; ++i) {
    Material m;
    m.model = ShadingModel::Unlit;
    float t = count > 1 ? float(i) / float(count - 1) : 0.0f;
    m.color = {0.9f - 0.7f * t, 0.3f + 0.5f * std::sin(3.0f * t), 0.2f + 0.7f * t};
    m.alpha = 0.3f + 0.3f * float(i % 4) / 3.0f;
    s.materials.push_back(m);
    // Angles spread over 150 degrees about the y axis, so no two quads are parallel.
    float a = glm::radians(-75.0f + 150.0f * t);
    glm::vec3 right(1.6f * std::cos(a), 0, 1.6f * std::sin(a));
    add_quad(s, glm::vec3(0, 0, 0), right, glm::vec3(0, 1.3f, 0), uint32_t(i));
  }
  s.objects.push_back({"generated", 0, s.triangle_count()});
  return s;
}

Scene coplanar_quads(int groups, int per_group, int width, int height) {
  Scene s = unlit_base(width, height, {0.3f, 0.2f, 6});
  s.source = std::to_string(groups) + "x" + std::to_string(per_group) + " coplanar quads";
  std::mt19937 rng(20241214);
  std::uniform_real_distribution<float> shift(-0.8f, 0.8f), hue(0.1f, 0.9f);
  for (int g = 0; g < groups; ++g) {
    float z = -1.5f + 3.0f * (groups > 1 ? float(g) / float(groups - 1) : 0.5f);
    for (int q = 0; q < per_group; ++q) {
      Material m;
      m.model = ShadingModel::Unlit;
      m.color = {hue(rng), hue(rng), hue(rng)};
      m.alpha = 0.5f;
      s.materials.push_back(m);
      glm::vec3 c(shift(rng), shift(rng) * 0.75f, z);
      add_quad(s, c, glm::vec3(1.1f, 0, 0), glm::vec3(0, 0.9f, 0), uint32_t(s.materials.size() - 1));
    }
  }
  s.objects.push_back({"generated", 0, s.triangle_count()});
  return s;
}

Camera orbit_camera(const Camera& base, int frame, int frames, float degrees) {
  Camera c = base;
  glm::vec3 t(base.target.x, base.target.y, base.target.z), e(base.eye.x, base.eye.y, base.eye.z);
  glm::vec3 d = e - t;
  float a = frames > 1 ? glm::radians(degrees) * float(frame) / float(frames - 1) : 0.0f;
  glm::vec3 r(d.x * std::cos(a) + d.z * std::sin(a), d.y, -d.x * std::sin(a) + d.z * std::cos(a));
  c.eye = {t.x + r.x, t.y + r.y, t.z + r.z};
  return c;
}

Scene quads_and_small(int quads, int small, int width, int height, bool phong, bool transparent) {
  Scene s;
  s.source = std::to_string(quads) + " quads + " + std::to_string(small) + " small triangles";
  s.width = width;
  s.height = height;
  s.camera.eye = {0, 0, 6};
  s.camera.target = {0, 0, 0};
  s.camera.near = 0.5f;
  s.camera.far = 20;
  s.lights.push_back({LightType::Directional, {-0.3f, -0.5f, -1.0f}, {}, {1, 1, 1}});
  for (int i = 0; i < 8; ++i) {
    Material m;
    m.model = phong ? ShadingModel::Phong : ShadingModel::Unlit;
    m.color = {0.2f + 0.1f * float(i), 0.9f - 0.1f * float(i), 0.5f};
    m.specular = phong ? 0.4f : 0.0f;
    m.alpha = transparent ? 0.2f + 0.5f * float(i) / 7.0f : 1.0f;
    s.materials.push_back(m);
  }
  std::mt19937 rng(20241213);
  add_quads(s, quads, rng);
  add_small(s, small, rng);
  s.objects.push_back({"generated", 0, s.triangle_count()});
  return s;
}

}  // namespace strata::bench
