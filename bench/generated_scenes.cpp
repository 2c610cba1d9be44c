#include "generated_scenes.hpp"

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

}  // namespace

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
