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

namespace {

// A smooth hash noise in [0, 1) on a periodic lattice of `cells` per side.
float lattice(uint32_t x, uint32_t y, uint32_t seed) {
  uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ seed * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return float(h & 0xFFFFFFu) / 16777216.0f;
}

float value_noise(float u, float v, uint32_t cells, uint32_t seed) {
  float x = u * float(cells), y = v * float(cells);
  uint32_t x0 = uint32_t(x), y0 = uint32_t(y);
  float fx = x - float(x0), fy = y - float(y0);
  fx = fx * fx * (3 - 2 * fx);
  fy = fy * fy * (3 - 2 * fy);
  auto at = [&](uint32_t i, uint32_t j) { return lattice(i % cells, j % cells, seed); };
  float a = at(x0, y0) + fx * (at(x0 + 1, y0) - at(x0, y0));
  float b = at(x0, y0 + 1) + fx * (at(x0 + 1, y0 + 1) - at(x0, y0 + 1));
  return a + fy * (b - a);
}

uint8_t byte(float v) { return uint8_t(std::lround(std::fmin(std::fmax(v, 0.0f), 1.0f) * 255.0f)); }

}  // namespace

Texture pattern_texture(int size, uint32_t seed) {
  Texture t;
  t.name = "pattern-" + std::to_string(size) + "-" + std::to_string(seed);
  t.width = t.height = size;
  t.rgba.resize(size_t(size) * size_t(size) * 4);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      float u = (float(x) + 0.5f) / float(size), v = (float(y) + 0.5f) / float(size);
      float n = 0.5f * value_noise(u, v, 8, seed) + 0.3f * value_noise(u, v, 32, seed + 1) +
                0.2f * value_noise(u, v, 128, seed + 2);
      bool line = (x % 64) < 3 || (y % 64) < 3;
      float k = line ? 0.35f : 1.0f;
      uint8_t* p = &t.rgba[(size_t(y) * size_t(size) + size_t(x)) * 4];
      p[0] = byte(k * (0.35f + 0.65f * n));
      p[1] = byte(k * (0.25f + 0.6f * n * n));
      p[2] = byte(k * (0.2f + 0.4f * (1 - n)));
      p[3] = 255;
    }
  return t;
}

void texture_everything(Scene& s, int size, float repeats) {
  s.textures = {pattern_texture(size, 1)};
  for (Material& m : s.materials) m.texture = 0;
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (const Vec3& p : s.positions) {
    lo = glm::min(lo, glm::vec3(p.x, p.y, p.z));
    hi = glm::max(hi, glm::vec3(p.x, p.y, p.z));
  }
  float extent = std::fmax(std::fmax(hi.x - lo.x, hi.y - lo.y), std::fmax(hi.z - lo.z, 1e-6f));
  s.uvs.resize(s.positions.size());
  for (uint32_t t = 0; t < s.triangle_count(); ++t) {
    const Vec3* p = &s.positions[3 * size_t(t)];
    glm::vec3 a(p[0].x, p[0].y, p[0].z), b(p[1].x, p[1].y, p[1].z), c(p[2].x, p[2].y, p[2].z);
    glm::vec3 n = glm::abs(glm::cross(b - a, c - a));
    int axis = n.x >= n.y && n.x >= n.z ? 0 : n.y >= n.z ? 1 : 2;  // project along it
    for (int k = 0; k < 3; ++k) {
      glm::vec3 q = (glm::vec3(p[k].x, p[k].y, p[k].z) - lo) / extent * repeats;
      s.uvs[3 * size_t(t) + size_t(k)] = axis == 0 ? Vec2{q.z, q.y} : axis == 1 ? Vec2{q.x, q.z} : Vec2{q.x, q.y};
    }
  }
}

namespace {

// Leaves on a lattice: opaque where a leaf (an ellipse per cell, turned by the cell's hash) or a
// lattice bar is, cut out elsewhere; green, darker along the leaves' midribs.
Texture foliage_texture(int size) {
  Texture t;
  t.name = "foliage-" + std::to_string(size);
  t.width = t.height = size;
  t.wrap_s = t.wrap_t = TextureWrap::Repeat;
  t.rgba.resize(size_t(size) * size_t(size) * 4);
  const int cells = 8;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      float u = (float(x) + 0.5f) / float(size) * cells, v = (float(y) + 0.5f) / float(size) * cells;
      uint32_t cx = uint32_t(u), cy = uint32_t(v);
      float ang = 6.2831853f * lattice(cx, cy, 7);
      float dx = u - float(cx) - 0.5f, dy = v - float(cy) - 0.5f;
      float a = dx * std::cos(ang) + dy * std::sin(ang), b = -dx * std::sin(ang) + dy * std::cos(ang);
      bool leaf = (a * a) / 0.16f + (b * b) / 0.03f < 1.0f;
      bool bar = std::fabs(u - std::round(u)) < 0.04f || std::fabs(v - std::round(v)) < 0.04f;
      float n = lattice(uint32_t(x), uint32_t(y), 3);
      uint8_t* p = &t.rgba[(size_t(y) * size_t(size) + size_t(x)) * 4];
      float rib = std::fabs(b) < 0.02f ? 0.6f : 1.0f;
      p[0] = byte(bar ? 0.35f : rib * (0.15f + 0.1f * n));
      p[1] = byte(bar ? 0.25f : rib * (0.45f + 0.25f * n));
      p[2] = byte(bar ? 0.15f : rib * 0.1f);
      p[3] = leaf || bar ? 255 : 0;
    }
  return t;
}

void add_quad(Scene& s, glm::vec3 o, glm::vec3 ex, glm::vec3 ey, float repeats, uint32_t material) {
  glm::vec3 p[4] = {o - ex - ey, o + ex - ey, o + ex + ey, o - ex + ey};
  Vec2 q[4] = {{0, repeats}, {repeats, repeats}, {repeats, 0}, {0, 0}};
  for (int t : {0, 1}) {
    int i[3] = {0, t == 0 ? 1 : 2, t == 0 ? 2 : 3};
    add_triangle(s, p[i[0]], p[i[1]], p[i[2]], material);
    for (int k : i) s.uvs.push_back(q[k]);
  }
}

}  // namespace

Scene foliage_scene(int cards, int width, int height) {
  Scene s;
  s.width = width;
  s.height = height;
  s.camera.eye = {0, 1.2f, 5};
  s.camera.target = {0, 0.9f, 0};
  s.camera.near = 0.1f;
  s.camera.far = 50;
  s.background = {0.55f, 0.7f, 0.9f, 1};
  s.lights.push_back({LightType::Directional, {-0.4f, -1, -0.5f}, {}, {1, 1, 1}});
  s.textures = {pattern_texture(512, 1), foliage_texture(512), pattern_texture(256, 5)};
  Material ground;
  ground.name = "ground";
  ground.texture = 0;
  Material leaves;
  leaves.name = "leaves";
  leaves.model = ShadingModel::Unlit;
  leaves.color = {1, 1, 1};
  leaves.texture = 1;
  leaves.alpha_cutoff = 0.5f;
  Material glass;
  glass.name = "glass";
  glass.color = {0.8f, 0.9f, 1.0f};
  glass.alpha = 0.3f;
  glass.specular = 0.6f;
  glass.shininess = 60;
  glass.texture = 2;
  s.materials = {ground, leaves, glass};
  add_quad(s, {0, 0, 0}, {6, 0, 0}, {0, 0, -6}, 6, 0);      // floor
  add_quad(s, {0, 3, -5}, {6, 0, 0}, {0, 3, 0}, 3, 0);      // wall
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> x(-2.5f, 2.5f), z(-4.0f, 2.0f), turn(-0.5f, 0.5f);
  for (int c = 0; c < cards; ++c) {
    float a = turn(rng);
    add_quad(s, {x(rng), 1.0f, z(rng)}, {std::cos(a), 0, std::sin(a)}, {0, 1.0f, 0}, 2, 1);
  }
  // the glass sphere: latitude-longitude texture coordinates
  const int seg = 48, rings = 24;
  const glm::vec3 centre(0.3f, 0.9f, 0.5f);
  const float r = 0.8f;
  auto at = [&](int i, int j) {
    float th = 3.14159265f * float(j) / rings, ph = 6.2831853f * float(i) / seg;
    return glm::vec3(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph));
  };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < seg; ++i) {
      glm::vec3 n[4] = {at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)};
      Vec2 q[4] = {{float(i) / seg, float(j) / rings}, {float(i) / seg, float(j + 1) / rings},
                   {float(i + 1) / seg, float(j + 1) / rings}, {float(i + 1) / seg, float(j) / rings}};
      for (int t : {0, 1}) {
        int k[3] = {0, t == 0 ? 1 : 2, t == 0 ? 2 : 3};
        if (glm::length(glm::cross(n[k[1]] - n[k[0]], n[k[2]] - n[k[0]])) < 1e-9f) continue;  // at the poles
        for (int v : k) {
          glm::vec3 p = centre + r * n[v];
          s.positions.push_back({p.x, p.y, p.z});
          s.normals.push_back({n[v].x, n[v].y, n[v].z});
          s.uvs.push_back(q[v]);
        }
        s.triangle_material.push_back(2);
      }
    }
  s.objects.push_back({"foliage", 0, s.triangle_count()});
  return s;
}

}  // namespace strata::bench
