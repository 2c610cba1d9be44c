// Mesh scenes from Debian-packaged models. See mesh_scenes.hpp.
#include "mesh_scenes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "strata/error.hpp"

namespace strata::bench {

const char* const kBunnyObj = "/usr/share/glmark2/models/bunny.obj";
const char* const kSuzanneObj = "/usr/share/kivy-examples/3Drendering/monkey.obj";

namespace {

namespace fs = std::filesystem;

void require_file(const std::string& path, const char* package) {
  if (!fs::exists(path))
    throw Error(path + ": not found (Debian package " + package + ", installed by scripts/setup)");
}

Scene load_mesh(const std::string& obj, const std::string& name, const nlohmann::json& camera, int w, int h) {
  nlohmann::json j = {
      {"camera", camera},
      {"image", {{"width", w}, {"height", h}, {"background", {0, 0, 0, 0}}}},
      {"objects", nlohmann::json::array({{{"name", name},
                                          {"mesh", obj},
                                          {"material", {{"model", "unlit"}, {"color", {0.85, 0.65, 0.45}}, {"alpha", 0.35}}}}})}};
  return parse_scene(j.dump(2), "<" + name + " benchmark scene>", fs::path(obj).parent_path().string());
}

// Eight unlit materials of alpha 0.35 and different colours, triangle t taking material t % 8: with
// one colour every order of the fragments would composite to the same image, and neither the
// exact baselines' order nor WBOIT's error would show.
void colour_triangles(Scene& s) {
  s.materials.clear();
  for (int i = 0; i < 8; ++i) {
    Material m;
    m.name = "mesh " + std::to_string(i);
    m.model = ShadingModel::Unlit;
    m.color = {0.15f + 0.1f * float(i), 0.85f - 0.1f * float(i), 0.3f + 0.6f * float(i % 2)};
    m.alpha = 0.35f;
    s.materials.push_back(m);
  }
  for (uint32_t t = 0; t < s.triangle_count(); ++t) s.triangle_material[t] = t % 8;
}

}  // namespace

Scene bunny_grid(int copies, int width, int height) {
  require_file(kBunnyObj, "glmark2-data");
  const nlohmann::json cam = {{"eye", {0.4, 0.5, 3.0}}, {"target", {0, 0, 0}}, {"fov_y_deg", 45}, {"near", 0.5}, {"far", 10}};
  Scene one = load_mesh(kBunnyObj, "bunny", cam, width, height);
  if (copies <= 1) {
    one.source = "bunny";
    colour_triangles(one);
    return one;
  }
  int rows = 1;
  while (rows * rows * 2 <= copies) rows *= 2;  // 2 -> 2x1, 4 -> 2x2, 8 -> 4x2, 16 -> 4x4
  const int cols = (copies + rows - 1) / rows;
  const float spacing = 1.4f, step_back = 0.5f;
  Scene s = one;
  s.positions.clear();
  s.normals.clear();
  s.triangle_material.clear();
  s.objects.clear();
  const uint32_t n = one.triangle_count();
  float cx = 0.5f * spacing * float(cols - 1), cy = 0.5f * spacing * float(rows - 1);
  float cz = -0.5f * step_back * float(copies - 1);
  for (int k = 0; k < copies; ++k) {
    const Vec3 off{spacing * float(k % cols) - cx, spacing * float(k / cols) - cy, -step_back * float(k) - cz};
    s.objects.push_back({"bunny " + std::to_string(k), s.triangle_count(), n});
    for (uint32_t v = 0; v < 3 * n; ++v) {
      const Vec3& p = one.positions[v];
      s.positions.push_back({p.x + off.x, p.y + off.y, p.z + off.z});
      s.normals.push_back(one.normals[v]);
    }
    s.triangle_material.insert(s.triangle_material.end(), one.triangle_material.begin(), one.triangle_material.end());
  }
  // the grid is (spacing·(cols−1) + 2) wide: the camera backs off by as much as it grows
  const float scale = std::max(spacing * float(cols - 1) + 2.0f, (spacing * float(rows - 1) + 2.0f) * 4.0f / 3.0f) / 2.0f;
  s.camera.eye = {0.4f * scale, 0.5f * scale, 3.0f * scale};
  s.camera.near = 0.5f * scale;
  s.camera.far = 10.0f * scale;
  s.source = "bunny x" + std::to_string(copies);
  colour_triangles(s);
  validate(s);
  return s;
}

Scene suzanne(int subdivisions, int width, int height) {
  require_file(kSuzanneObj, "python-kivy-examples");
  // The package ships monkey.obj without the monkey.mtl it names; strata's loader rejects a
  // missing material library, so load a copy without the material lines (as bench/suite.cpp does).
  std::ifstream in(kSuzanneObj);
  std::stringstream text;
  text << in.rdbuf();
  const fs::path copy = fs::temp_directory_path() / ("strata-suzanne-" + std::to_string(getpid()) + ".obj");
  {
    std::ofstream out(copy);
    std::istringstream lines(text.str());
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("mtllib", 0) != 0 && line.rfind("usemtl", 0) != 0) out << line << "\n";
    if (!out) throw Error(copy.string() + ": cannot write the file");
  }
  const nlohmann::json cam = {{"eye", {0.6, 0.4, 3.6}}, {"target", {0, 0, 0}}, {"fov_y_deg", 45}, {"near", 0.5}, {"far", 10}};
  Scene s;
  try {
    s = load_mesh(fs::absolute(copy).string(), "suzanne", cam, width, height);
  } catch (...) {
    fs::remove(copy);
    throw;
  }
  fs::remove(copy);
  for (int level = 0; level < subdivisions; ++level) {
    std::vector<Vec3> p, nn;
    std::vector<uint32_t> m;
    auto mid = [](const Vec3& a, const Vec3& b) { return Vec3{0.5f * (a.x + b.x), 0.5f * (a.y + b.y), 0.5f * (a.z + b.z)}; };
    for (uint32_t t = 0; t < s.triangle_count(); ++t) {
      const Vec3* v = &s.positions[3 * size_t(t)];
      const Vec3* q = &s.normals[3 * size_t(t)];
      const Vec3 pa = mid(v[0], v[1]), pb = mid(v[1], v[2]), pc = mid(v[2], v[0]);
      const Vec3 na = mid(q[0], q[1]), nb = mid(q[1], q[2]), nc = mid(q[2], q[0]);
      // four triangles, counter-clockwise as the original
      for (auto tri : {std::array<Vec3, 6>{v[0], pa, pc, q[0], na, nc}, std::array<Vec3, 6>{pa, v[1], pb, na, q[1], nb},
                       std::array<Vec3, 6>{pc, pb, v[2], nc, nb, q[2]}, std::array<Vec3, 6>{pa, pb, pc, na, nb, nc}}) {
        p.insert(p.end(), {tri[0], tri[1], tri[2]});
        nn.insert(nn.end(), {tri[3], tri[4], tri[5]});
        m.push_back(s.triangle_material[t]);
      }
    }
    s.positions = std::move(p);
    s.normals = std::move(nn);
    s.triangle_material = std::move(m);
  }
  s.objects = {{"suzanne", 0, s.triangle_count()}};
  s.source = subdivisions ? "suzanne sub" + std::to_string(subdivisions) : "suzanne";
  colour_triangles(s);
  validate(s);
  return s;
}

std::vector<MeshCase> mesh_series() {
  return {{"suzanne sub1", 0, 1}, {"bunny", 1, 0}, {"bunny x2", 2, 0}, {"bunny x4", 4, 0}, {"bunny x8", 8, 0}, {"bunny x16", 16, 0}};
}

Scene make_mesh_scene(const MeshCase& c, int width, int height) {
  return c.copies > 0 ? bunny_grid(c.copies, width, height) : suzanne(c.subdivisions, width, height);
}

}  // namespace strata::bench
