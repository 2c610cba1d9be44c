// JSON scene files: parsing, validation with source positions, assembly into a Scene.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>

#include "json_positions.hpp"
#include "mesh_data.hpp"
#include "strata/error.hpp"
#include "strata/environment.hpp"
#include "strata/scene.hpp"
#include "shared.h"

namespace strata {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Keys = std::initializer_list<std::string_view>;

// A scene's triangles, over all objects (about 76 bytes each on the host): a bound on what one
// file can make the loader allocate; primitives are capped at 2^24 each as well.
constexpr uint64_t kMaxSceneTriangles = uint64_t(1) << 24;
// A scene file's text; real scenes are a few kilobytes (meshes and images are separate files).
constexpr std::size_t kMaxSceneBytes = std::size_t(16) << 20;

struct Node {
  const json& j;
  std::string ptr;
};

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string describe(const json& j) {
  if (j.is_object() || j.is_array()) return std::string(j.is_object() ? "an object" : "an array");
  std::string v = j.dump();
  if (v.size() > 40) v = v.substr(0, 37) + "...";
  return std::string(j.type_name()) + " " + v;
}

std::string fmt(double v) {
  std::ostringstream s;
  s << std::setprecision(12) << v;
  return s.str();
}

Vec3 to_vec(glm::vec3 v) { return {v.x, v.y, v.z}; }
glm::vec3 to_glm(Vec3 v) { return {v.x, v.y, v.z}; }

bool same(const Material& a, const Material& b) {
  return a.name == b.name && a.model == b.model && a.color.x == b.color.x && a.color.y == b.color.y &&
         a.color.z == b.color.z && a.alpha == b.alpha && a.ambient == b.ambient && a.diffuse == b.diffuse &&
         a.specular == b.specular && a.shininess == b.shininess && a.reflectivity == b.reflectivity &&
         a.texture == b.texture && a.alpha_cutoff == b.alpha_cutoff && a.transmittance.x == b.transmittance.x &&
         a.transmittance.y == b.transmittance.y && a.transmittance.z == b.transmittance.z &&
         a.roughness == b.roughness && a.f0.x == b.f0.x && a.f0.y == b.f0.y && a.f0.z == b.f0.z;
}

bool same(const Texture& a, const Texture& b) {
  return a.name == b.name && a.width == b.width && a.height == b.height && a.srgb == b.srgb && a.wrap_s == b.wrap_s &&
         a.wrap_t == b.wrap_t && a.rgba == b.rgba;
}

// Only the keys an object's "material" names; applied over each face material of its mesh.
struct MaterialOverride {
  std::optional<std::string> name;
  std::optional<ShadingModel> model;
  std::optional<Vec3> color, transmittance;
  std::optional<float> alpha, ambient, diffuse, specular, shininess, reflectivity, alpha_cutoff;
  std::optional<Texture> texture;  // replaces the face materials' texture (Assembly::append)
  std::optional<float> roughness;
  std::optional<Vec3> f0;

  Material apply(Material m) const {
    if (name) m.name = *name;
    if (model) m.model = *model;
    if (color) m.color = *color;
    if (alpha) m.alpha = *alpha;
    if (ambient) m.ambient = *ambient;
    if (diffuse) m.diffuse = *diffuse;
    if (specular) m.specular = *specular;
    if (shininess) m.shininess = *shininess;
    if (reflectivity) m.reflectivity = *reflectivity;
    if (alpha_cutoff) m.alpha_cutoff = *alpha_cutoff;
    if (transmittance) m.transmittance = *transmittance;
    if (roughness) m.roughness = *roughness;
    if (f0) m.f0 = *f0;
    return m;
  }
};

// A scene being put together from meshes: per scene material, the reflectivity it takes when
// the scene has an environment (a glTF material's metallic/roughness), or -1.
struct Assembly {
  Scene& s;
  std::vector<float> environment_reflectivity;
  std::vector<float> environment_roughness;  // -1: none
  std::vector<Vec3> environment_f0;          // x −1: none

  // Appends `mesh` as one object placed by `xf`, with `over` applied to its face materials;
  // identical materials and textures are stored once. `out_of_range(t, k)` is called (and must
  // throw) when `xf` takes vertex k of the mesh's triangle t beyond the float range.
  void append(const MeshData& mesh, const glm::mat4& xf, const MaterialOverride& over, Object obj,
              const std::function<void(std::size_t, int)>& out_of_range);
};

void Assembly::append(const MeshData& mesh, const glm::mat4& xf, const MaterialOverride& over, Object obj,
                      const std::function<void(std::size_t, int)>& out_of_range) {
  const glm::mat3 nxf = glm::transpose(glm::inverse(glm::mat3(xf)));
  const bool mirrored = glm::determinant(glm::mat3(xf)) < 0;  // swap two vertices: front stays outside
  std::vector<int64_t> remap(mesh.materials.size(), -1);
  std::vector<int32_t> texture_remap(mesh.textures.size(), -1);
  obj.first_triangle = s.triangle_count();
  obj.triangle_count = static_cast<uint32_t>(mesh.triangle_count());
  // texture coordinates: 3 per triangle once any mesh has them, (0, 0) for those that have none
  const bool with_uvs = !mesh.uvs.empty() || !s.uvs.empty();
  if (with_uvs) s.uvs.resize(s.positions.size());
  s.positions.reserve(s.positions.size() + mesh.positions.size());
  s.normals.reserve(s.normals.size() + mesh.normals.size());
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t src = mesh.triangle_material[t];
    if (remap[src] < 0) {
      Material m = mesh.materials[src];
      if (m.name.empty()) m.name = obj.name;
      m = over.apply(m);
      if (over.texture) {  // the object's own texture, stored once
        auto found = std::find_if(s.textures.begin(), s.textures.end(),
                                  [&](const Texture& o) { return same(o, *over.texture); });
        m.texture = int32_t(found - s.textures.begin());
        if (found == s.textures.end()) s.textures.push_back(*over.texture);
      } else if (m.texture >= 0) {
        int32_t& to = texture_remap[std::size_t(m.texture)];
        if (to < 0) {
          const Texture& tex = mesh.textures[std::size_t(m.texture)];
          auto found = std::find_if(s.textures.begin(), s.textures.end(), [&](const Texture& o) { return same(o, tex); });
          to = int32_t(found - s.textures.begin());
          if (found == s.textures.end()) s.textures.push_back(tex);
        }
        m.texture = to;
      }
      const float er = over.reflectivity || src >= mesh.environment_reflectivity.size() ? -1.0f : mesh.environment_reflectivity[src];
      const float eg = over.roughness || src >= mesh.environment_roughness.size() ? -1.0f : mesh.environment_roughness[src];
      const Vec3 ef = over.f0 || src >= mesh.environment_f0.size() ? Vec3{-1, -1, -1} : mesh.environment_f0[src];
      auto same_f0 = [&](const Vec3& a) { return a.x == ef.x && a.y == ef.y && a.z == ef.z; };
      std::size_t i = 0;
      while (i < s.materials.size() && !(same(s.materials[i], m) && environment_reflectivity[i] == er &&
                                         environment_roughness[i] == eg && same_f0(environment_f0[i])))
        ++i;
      remap[src] = int64_t(i);
      if (i == s.materials.size()) {
        s.materials.push_back(m);
        environment_reflectivity.push_back(er);
        environment_roughness.push_back(eg);
        environment_f0.push_back(ef);
      }
    }
    s.triangle_material.push_back(static_cast<uint32_t>(remap[src]));
    static constexpr int kOrder[2][3] = {{0, 1, 2}, {0, 2, 1}};
    for (int k : kOrder[mirrored]) {
      const std::size_t v = 3 * t + std::size_t(k);
      const Vec3 p = mesh.positions[v], nn = mesh.normals[v];
      const glm::vec3 world(xf * glm::vec4(p.x, p.y, p.z, 1));
      if (!std::isfinite(world.x) || !std::isfinite(world.y) || !std::isfinite(world.z)) out_of_range(t, k);
      s.positions.push_back(to_vec(world));
      glm::vec3 tn = nxf * to_glm(nn);
      float len = glm::length(tn);
      s.normals.push_back(to_vec(len > 0 && std::isfinite(len) ? tn / len : to_glm(nn)));
      if (with_uvs) s.uvs.push_back(mesh.uvs.empty() ? Vec2{} : mesh.uvs[v]);
    }
  }
  s.objects.push_back(obj);
}

// The --camera choice among a file's cameras: an index or a node's name.
std::size_t select_camera(const std::vector<MeshCamera>& cameras, const std::string& want, const std::string& file) {
  std::string list;
  for (std::size_t i = 0; i < cameras.size(); ++i)
    list += (i ? ", " : "") + std::to_string(i) + " '" + cameras[i].name + "'";
  for (std::size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].name == want) return i;
  if (!want.empty() && std::all_of(want.begin(), want.end(), [](unsigned char c) { return std::isdigit(c); }) &&
      want.size() < 9 && std::stoul(want) < cameras.size())
    return std::stoul(want);
  throw Error(file + ": camera '" + want + "' not found; " +
              (cameras.empty() ? std::string("the scene has no cameras from a glTF or mesh file")
                               : "its cameras are " + list));
}

// A view of the whole scene when the file has no camera: from +Z (the front view of glTF, whose
// +Y is up), looking at the centre of the bounding box, at the distance where the bounding
// sphere just fits the narrower of the two fields of view (45° vertically).
Camera framed_camera(const Scene& s) {
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const Vec3& p : s.positions) {
    lo = glm::min(lo, to_glm(p));
    hi = glm::max(hi, to_glm(p));
  }
  Camera c;
  if (s.positions.empty()) return c;
  const glm::vec3 centre = 0.5f * (lo + hi);
  float r = 0.5f * glm::length(hi - lo);
  if (!(r > 0) || !std::isfinite(r)) r = 1;
  const float half_v = glm::radians(c.fov_y_deg) / 2;
  const float half_h = std::atan(std::tan(half_v) * float(s.width) / float(s.height));
  const float d = r / std::sin(std::min(half_v, half_h));
  c.target = to_vec(centre);
  c.eye = to_vec(centre + glm::vec3(0, 0, d));
  c.up = {0, 1, 0};
  c.near = std::max((d - r) * 0.5f, d * 1e-4f);
  c.far = (d + r) * 1.5f;
  return c;
}

// Whether any triangle can show: a non-zero area and a material that is not fully transparent
// (a clear tinted glass of alpha 0 still filters what is behind it) nor cut away entirely by
// its alpha test.
bool has_drawable_triangle(const Scene& s) {
  for (uint32_t t = 0; t < s.triangle_count(); ++t) {
    const Material& m = s.materials[s.triangle_material[t]];
    if (!(m.alpha > 0 || m.tinted()) || (m.alpha_cutoff >= 0 && m.alpha < m.alpha_cutoff)) continue;
    const glm::dvec3 a = glm::dvec3(to_glm(s.positions[3 * t])), b = glm::dvec3(to_glm(s.positions[3 * t + 1])),
                     c = glm::dvec3(to_glm(s.positions[3 * t + 2]));
    const double area = glm::length(glm::cross(b - a, c - a));
    if (area > 0 && std::isfinite(area)) return true;
  }
  return false;
}

// An equirectangular map file as a scene's environment (the JSON "latlong" key, --environment).
Environment latlong_environment(const std::string& file) {
  Environment e;
  e.source = file;
  e.map = load_latlong_map(file);
  e.present = true;
  return e;
}

// What every load ends with: the option's environment, the reflection of metallic/roughness
// materials under an environment, the empty-scene check.
void finish(Assembly& a, const LoadOptions& options) {
  Scene& s = a.s;
  if (!options.environment.empty()) s.environment = latlong_environment(options.environment);
  if (s.environment.present)
    for (std::size_t i = 0; i < s.materials.size(); ++i) {
      if (a.environment_reflectivity[i] >= 0) s.materials[i].reflectivity = a.environment_reflectivity[i];
      if (a.environment_roughness[i] >= 0) s.materials[i].roughness = a.environment_roughness[i];
      if (a.environment_f0[i].x >= 0) s.materials[i].f0 = a.environment_f0[i];
    }
  if (!options.allow_empty && !has_drawable_triangle(s))
    throw Error(s.source + ": the scene has nothing to draw (" + std::to_string(s.triangle_count()) +
                " triangles, none with a non-zero area and a visible material); allow an empty scene with "
                "--allow-empty (LoadOptions::allow_empty)");
}

// Whether the options give the image size (LoadOptions::width, height), and that size applied.
bool sized(const LoadOptions& o) { return o.width > 0 && o.height > 0; }
void apply_size(Scene& s, const LoadOptions& o) {
  if (!sized(o)) return;
  s.width = std::clamp(o.width, 1, int(ST_MAX_IMAGE_SIDE));
  s.height = std::clamp(o.height, 1, int(ST_MAX_IMAGE_SIDE));
}

// The camera, lights and image size from a mesh file's cameras and lights, where the JSON scene
// (when there is one) does not give its own.
void view_from_file(Scene& s, const std::vector<MeshCamera>& cameras, const std::vector<Light>& lights,
                    const std::string& file, const LoadOptions& options, bool json_camera, bool json_lights,
                    bool json_image) {
  const MeshCamera* chosen = nullptr;
  if (!options.camera.empty()) chosen = &cameras[select_camera(cameras, options.camera, file)];
  else if (!json_camera && !cameras.empty()) chosen = &cameras[0];
  if (chosen) {
    s.camera = chosen->camera;
    if (!json_image && !sized(options) && chosen->aspect > 0 && std::isfinite(chosen->aspect))
      s.width = std::clamp(int(std::lround(double(s.height) * chosen->aspect)), 1, int(ST_MAX_IMAGE_SIDE));
  } else if (!json_camera) {
    s.camera = framed_camera(s);
  }
  if (!json_lights) {
    s.lights = lights;
    if (s.lights.empty()) {  // as a JSON scene without "lights": a headlight along the view
      Light head;
      head.direction = to_vec(glm::normalize(to_glm(s.camera.target) - to_glm(s.camera.eye)));
      s.lights.push_back(head);
    }
  }
}

class Reader {
 public:
  Reader(const std::string& origin, const std::string& base_dir, const JsonPositions& pos, const LoadOptions& options)
      : origin_(origin), base_dir_(base_dir), pos_(pos), options_(options) {}

  Scene scene(const json& root);

 private:
  std::string located(const std::string& ptr, const std::string& what, bool at_key) const {
    JsonPos p = at_key ? pos_.key(ptr) : pos_.value(ptr);
    std::string msg = origin_ + ":" + std::to_string(p.line) + ":" + std::to_string(p.column) + ": " + what +
                      " (at " + (ptr.empty() ? std::string("the top level") : ptr) + ")";
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    return msg;
  }

  [[noreturn]] void fail(const std::string& ptr, const std::string& what, bool at_key = false) const {
    throw Error(located(ptr, what, at_key));
  }

  // Unknown keys do not stop the load (a newer file on an older strata still renders) but are
  // never silent: one line on stderr each, with the nearest known key.
  void warn(const std::string& ptr, const std::string& what, bool at_key = false) const {
    std::string line = located(ptr, "warning: " + what, at_key) + "\n";
    std::fputs(line.c_str(), stderr);
  }

  std::optional<Node> member(const Node& obj, std::string_view key) const {
    auto it = obj.j.find(key);
    if (it == obj.j.end()) return std::nullopt;
    return Node{*it, json_pointer_child(obj.ptr, key)};
  }

  void object(const Node& n, const std::string& what, Keys allowed) const {
    if (!n.j.is_object()) fail(n.ptr, what + " must be an object, got " + describe(n.j));
    for (const auto& [key, value] : n.j.items()) {
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      // the nearest known key: one the unknown key abbreviates, else one within two edits
      std::string best;
      std::size_t best_d = 3;
      for (std::string_view k : allowed)
        if (key.size() >= 2 && k.size() > key.size() && k.substr(0, key.size()) == key) {
          best = k;
          break;
        }
      for (std::string_view k : allowed) {
        std::size_t d = edit_distance(key, k);
        if (best.empty() && d < best_d && d < k.size()) best_d = d, best = k;
      }
      std::string hint;
      if (!best.empty()) {
        hint = "; did you mean '" + best + "'?";
      } else {
        for (std::string_view k : allowed) hint += (hint.empty() ? "; expected one of: " : ", ") + std::string(k);
      }
      warn(json_pointer_child(n.ptr, key), "unknown key '" + key + "' in " + what + " is ignored" + hint, true);
    }
  }

  double number(const Node& n, const std::string& what) const {
    if (!n.j.is_number()) fail(n.ptr, what + " must be a number, got " + describe(n.j));
    double v = n.j.get<double>();
    if (!std::isfinite(v)) fail(n.ptr, what + " must be finite");
    return v;
  }

  float number_in(const Node& n, const std::string& what, double lo, double hi, bool lo_open = false,
                  bool hi_open = false) const {
    double v = number(n, what);
    if (v < lo || v > hi || (lo_open && v == lo) || (hi_open && v == hi)) {
      std::string range = std::isinf(hi) ? (lo_open ? "> " : ">= ") + fmt(lo)
                                         : std::string(lo_open ? "(" : "[") + fmt(lo) + ", " + fmt(hi) + (hi_open ? ")" : "]");
      fail(n.ptr, what + " must be " + (std::isinf(hi) ? "" : "in ") + range + ", got " + n.j.dump());
    }
    if (std::fabs(v) > 3.0e38) fail(n.ptr, what + " is too large for a float, got " + n.j.dump());
    const float f = static_cast<float>(v);
    if ((lo_open && f <= lo) || (hi_open && f >= hi))
      fail(n.ptr, what + " rounds to " + fmt(f) + " as a float, outside its range, got " + n.j.dump());
    return f;
  }

  int integer_in(const Node& n, const std::string& what, int lo, int hi) const {
    double v = number(n, what);
    if (v != std::floor(v)) fail(n.ptr, what + " must be an integer, got " + n.j.dump());
    if (v < lo || v > hi)
      fail(n.ptr, what + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + n.j.dump());
    return static_cast<int>(v);
  }

  std::string string(const Node& n, const std::string& what) const {
    if (!n.j.is_string()) fail(n.ptr, what + " must be a string, got " + describe(n.j));
    return n.j.get<std::string>();
  }

  // An array of `count` numbers (or of `alt_count` when that is non-zero).
  std::vector<float> numbers(const Node& n, const std::string& what, std::size_t count, std::size_t alt_count,
                             double lo, double hi) const {
    std::string shape = std::to_string(count) + (alt_count ? " or " + std::to_string(alt_count) : "") + " numbers";
    if (!n.j.is_array() || (n.j.size() != count && (alt_count == 0 || n.j.size() != alt_count)))
      fail(n.ptr, what + " must be an array of " + shape + ", got " +
                      (n.j.is_array() ? "an array of " + std::to_string(n.j.size()) : describe(n.j)));
    std::vector<float> v;
    for (std::size_t i = 0; i < n.j.size(); ++i)
      v.push_back(number_in(Node{n.j[i], json_pointer_child(n.ptr, i)}, what + "[" + std::to_string(i) + "]", lo, hi));
    return v;
  }

  Vec3 vec3(const Node& n, const std::string& what, double lo = -INFINITY, double hi = INFINITY) const {
    auto v = numbers(n, what, 3, 0, lo, hi);
    return {v[0], v[1], v[2]};
  }

  // A number applies to every component.
  std::vector<float> number_or_array(const Node& n, const std::string& what, std::size_t count, double lo,
                                     bool lo_open) const {
    if (n.j.is_number()) return std::vector<float>(count, number_in(n, what, lo, INFINITY, lo_open));
    if (!n.j.is_array() || n.j.size() != count)
      fail(n.ptr, what + " must be a number or an array of " + std::to_string(count) + " numbers, got " +
                      (n.j.is_array() ? "an array of " + std::to_string(n.j.size()) : describe(n.j)));
    std::vector<float> v;
    for (std::size_t i = 0; i < count; ++i)
      v.push_back(number_in(Node{n.j[i], json_pointer_child(n.ptr, i)}, what + "[" + std::to_string(i) + "]", lo,
                            INFINITY, lo_open));
    return v;
  }

  std::vector<int> counts(const Node& n, const std::string& what, std::size_t count, int lo, int hi) const {
    if (n.j.is_number()) return std::vector<int>(count, integer_in(n, what, lo, hi));
    if (!n.j.is_array() || n.j.size() != count)
      fail(n.ptr, what + " must be an integer or an array of " + std::to_string(count) + " integers, got " +
                      (n.j.is_array() ? "an array of " + std::to_string(n.j.size()) : describe(n.j)));
    std::vector<int> v;
    for (std::size_t i = 0; i < count; ++i)
      v.push_back(integer_in(Node{n.j[i], json_pointer_child(n.ptr, i)}, what + "[" + std::to_string(i) + "]", lo, hi));
    return v;
  }

  void camera(const Node& n, Camera& c) const;
  void image(const Node& n, Scene& s) const;
  Light light(const Node& n, const std::string& what) const;
  glm::mat4 transform(const Node& n, const std::string& what) const;
  MaterialOverride material(const Node& n, const std::string& what) const;
  Texture texture(const Node& n, const std::string& what) const;
  MeshData primitive(const Node& n, const std::string& what) const;
  void add_object(const Node& n, std::size_t index, Assembly& a);
  const MeshData& mesh_file(const Node& n, const std::string& what);
  Mirror mirror(const Node& n, const std::string& what, const Scene& s) const;
  Environment environment(const Node& n) const;

  const std::string& origin_;
  const std::string& base_dir_;
  const JsonPositions& pos_;
  const LoadOptions& options_;
  std::map<std::string, MeshData> meshes_;  // a file used by several objects is read once
  const std::vector<Object>* objects_ = nullptr;  // the scene's objects, for keys that name one
};

void Reader::camera(const Node& n, Camera& c) const {
  object(n, "camera", {"eye", "target", "up", "fov_y_deg", "near", "far"});
  if (auto m = member(n, "eye")) c.eye = vec3(*m, "camera eye");
  if (auto m = member(n, "target")) c.target = vec3(*m, "camera target");
  if (auto m = member(n, "up")) c.up = vec3(*m, "camera up");
  if (auto m = member(n, "fov_y_deg")) c.fov_y_deg = number_in(*m, "fov_y_deg", 0, 180, true, true);
  if (auto m = member(n, "near")) c.near = number_in(*m, "near", 0, INFINITY, true);
  if (auto m = member(n, "far")) c.far = number_in(*m, "far", 0, INFINITY, true);
  auto at = [&](const char* key) { return json_pointer_child(n.ptr, key); };
  if (!(c.far > c.near))
    fail(at(member(n, "far") ? "far" : "near"), "far must be greater than near, got near " + fmt(c.near) + ", far " + fmt(c.far));
  const glm::vec3 up = to_glm(c.up), dir = to_glm(c.target) - to_glm(c.eye);
  if (glm::length(up) == 0.0f) fail(at("up"), "camera up must not be the zero vector");
  if (glm::length(dir) == 0.0f) fail(at(member(n, "target") ? "target" : "eye"), "camera eye and target must differ");
  if (glm::length(glm::cross(glm::normalize(up), glm::normalize(dir))) < 1e-6f)
    fail(at(member(n, "up") ? "up" : "target"), "camera up must not be parallel to the view direction");
}

void Reader::image(const Node& n, Scene& s) const {
  object(n, "image", {"width", "height", "background"});
  if (auto m = member(n, "width")) s.width = integer_in(*m, "image width", 1, ST_MAX_IMAGE_SIDE);
  if (auto m = member(n, "height")) s.height = integer_in(*m, "image height", 1, ST_MAX_IMAGE_SIDE);
  if (auto m = member(n, "background")) {
    auto v = numbers(*m, "background", 4, 3, 0, INFINITY);
    if (v.size() == 4 && v[3] > 1) fail(json_pointer_child(m->ptr, std::size_t{3}), "background alpha must be in [0, 1], got " + fmt(v[3]));
    s.background = {v[0], v[1], v[2], v.size() == 4 ? v[3] : 1.0f};
  }
}

Light Reader::light(const Node& n, const std::string& what) const {
  object(n, what, {"type", "direction", "position", "color", "intensity"});
  Light l;
  if (auto m = member(n, "type")) {
    std::string t = string(*m, what + " type");
    if (t == "point") l.type = LightType::Point;
    else if (t != "directional") fail(m->ptr, what + " type must be \"directional\" or \"point\", got \"" + t + "\"");
  }
  const bool point = l.type == LightType::Point;
  if (auto m = member(n, point ? "direction" : "position"))
    fail(m->ptr, std::string(point ? "'direction' is for directional lights; a point light takes 'position'"
                                   : "'position' is for point lights; a directional light takes 'direction'"), true);
  if (auto m = member(n, "position")) l.position = vec3(*m, what + " position");
  if (auto m = member(n, "direction")) {
    glm::vec3 d = to_glm(vec3(*m, what + " direction"));
    if (glm::length(d) == 0.0f) fail(m->ptr, what + " direction must not be the zero vector");
    l.direction = to_vec(glm::normalize(d));
  }
  if (auto m = member(n, "color")) l.color = vec3(*m, what + " color", 0);
  if (auto m = member(n, "intensity")) {
    float k = number_in(*m, what + " intensity", 0, INFINITY);
    l.color = {l.color.x * k, l.color.y * k, l.color.z * k};
  }
  return l;
}

glm::mat4 Reader::transform(const Node& n, const std::string& what) const {
  object(n, what, {"translate", "rotate_deg", "scale", "matrix"});
  if (auto m = member(n, "matrix")) {
    for (const char* other : {"translate", "rotate_deg", "scale"})
      if (auto o = member(n, other)) fail(o->ptr, "'matrix' cannot be combined with '" + std::string(other) + "' in " + what, true);
    auto v = numbers(*m, what + " matrix", 16, 0, -INFINITY, INFINITY);
    glm::mat4 mat;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) mat[c][r] = v[std::size_t(c * 4 + r)];
    if (v[3] != 0 || v[7] != 0 || v[11] != 0 || v[15] != 1)
      fail(m->ptr, what + " matrix must be affine: elements 3, 7, 11, 15 (the last row) must be 0, 0, 0, 1");
    if (std::fabs(glm::determinant(glm::mat3(mat))) < 1e-12f) fail(m->ptr, what + " matrix is singular");
    return mat;
  }
  glm::vec3 t(0), r(0), s(1);
  if (auto m = member(n, "translate")) t = to_glm(vec3(*m, what + " translate"));
  if (auto m = member(n, "rotate_deg")) r = to_glm(vec3(*m, what + " rotate_deg"));
  if (auto m = member(n, "scale")) {
    auto v = number_or_array(*m, what + " scale", 3, -INFINITY, false);
    s = {v[0], v[1], v[2]};
    if (s.x == 0 || s.y == 0 || s.z == 0) fail(m->ptr, what + " scale must not be zero (negative mirrors)");
  }
  // p' = T * Rz * Ry * Rx * S * p: scale, then rotate about X, Y, Z in that order, then translate.
  glm::mat4 mat = glm::translate(glm::mat4(1), t);
  mat = glm::rotate(mat, glm::radians(r.z), {0, 0, 1});
  mat = glm::rotate(mat, glm::radians(r.y), {0, 1, 0});
  mat = glm::rotate(mat, glm::radians(r.x), {1, 0, 0});
  return glm::scale(mat, s);
}

MaterialOverride Reader::material(const Node& n, const std::string& what) const {
  object(n, what, {"name", "model", "color", "alpha", "ambient", "diffuse", "specular", "shininess", "reflectivity",
                   "texture", "alpha_cutoff", "transmittance", "roughness", "f0"});
  MaterialOverride o;
  if (auto m = member(n, "name")) o.name = string(*m, what + " name");
  if (auto m = member(n, "model")) {
    std::string v = string(*m, what + " model");
    if (v == "unlit") o.model = ShadingModel::Unlit;
    else if (v == "phong") o.model = ShadingModel::Phong;
    else fail(m->ptr, what + " model must be \"unlit\" or \"phong\", got \"" + v + "\"");
  }
  if (auto m = member(n, "color")) o.color = vec3(*m, what + " color", 0);
  if (auto m = member(n, "alpha")) o.alpha = number_in(*m, "alpha", 0, 1);
  if (auto m = member(n, "ambient")) o.ambient = number_in(*m, "ambient", 0, INFINITY);
  if (auto m = member(n, "diffuse")) o.diffuse = number_in(*m, "diffuse", 0, INFINITY);
  if (auto m = member(n, "specular")) o.specular = number_in(*m, "specular", 0, INFINITY);
  if (auto m = member(n, "shininess")) o.shininess = number_in(*m, "shininess", 0, INFINITY);
  if (auto m = member(n, "reflectivity")) o.reflectivity = number_in(*m, "reflectivity", 0, 1);
  if (auto m = member(n, "alpha_cutoff")) o.alpha_cutoff = number_in(*m, "alpha_cutoff", 0, 1);
  if (auto m = member(n, "transmittance")) o.transmittance = vec3(*m, what + " transmittance", 0, 1);
  if (auto m = member(n, "texture")) o.texture = texture(*m, what + " texture");
  if (auto m = member(n, "roughness")) o.roughness = number_in(*m, "roughness", 0, 1);
  if (auto m = member(n, "f0")) {  // Schlick's F0: one number for every channel, or [r, g, b]
    if (m->j.is_number()) {
      float v = number_in(*m, "f0", 0, 1);
      o.f0 = Vec3{v, v, v};
    } else {
      o.f0 = vec3(*m, what + " f0", 0, 1);
    }
  }
  return o;
}

// "texture": "file.png", or {"file": "file.png", "wrap": "repeat"|"clamp"|"mirror" or [s, t],
// "srgb": true}: an image relative to the scene file, read as 8-bit RGBA.
Texture Reader::texture(const Node& n, const std::string& what) const {
  TextureWrap ws = TextureWrap::Repeat, wt = TextureWrap::Repeat;
  bool srgb = true;
  if (n.j.is_object()) object(n, what, {"file", "wrap", "srgb"});
  const Node file = [&]() -> Node {
    if (!n.j.is_object()) return n;
    auto f = member(n, "file");
    if (!f) fail(n.ptr, what + " needs a 'file'");
    return *f;
  }();
  if (n.j.is_object()) {
    auto wrap = [&](const Node& w) {
      std::string v = string(w, what + " wrap");
      if (v == "repeat") return TextureWrap::Repeat;
      if (v == "clamp") return TextureWrap::ClampToEdge;
      if (v == "mirror") return TextureWrap::MirroredRepeat;
      fail(w.ptr, what + " wrap must be \"repeat\", \"clamp\" or \"mirror\", got \"" + v + "\"");
    };
    if (auto w = member(n, "wrap")) {
      if (w->j.is_array()) {
        if (w->j.size() != 2) fail(w->ptr, what + " wrap must be one mode or [s, t], got " + describe(w->j));
        ws = wrap(Node{w->j[0], json_pointer_child(w->ptr, 0)});
        wt = wrap(Node{w->j[1], json_pointer_child(w->ptr, 1)});
      } else {
        ws = wt = wrap(*w);
      }
    }
    if (auto b = member(n, "srgb")) {
      if (!b->j.is_boolean()) fail(b->ptr, what + " srgb must be true or false, got " + describe(b->j));
      srgb = b->j.get<bool>();
    }
  }
  const std::string name = string(file, what + " file");
  if (name.empty()) fail(file.ptr, what + " file must not be empty");
  fs::path p(name);
  if (p.is_relative() && !base_dir_.empty()) p = fs::path(base_dir_) / p;
  const std::string resolved = p.lexically_normal().string();
  if (!fs::exists(resolved)) fail(file.ptr, what + " file '" + resolved + "' not found");
  Texture t;
  try {
    t = read_texture(resolved, resolved, nullptr, srgb, what);
  } catch (const Error& e) {
    fail(file.ptr, e.what());
  }
  t.wrap_s = ws;
  t.wrap_t = wt;
  return t;
}

MeshData Reader::primitive(const Node& n, const std::string& what) const {
  if (!n.j.is_object()) fail(n.ptr, what + " must be an object, got " + describe(n.j));
  auto type_node = member(n, "type");
  if (!type_node) {
    for (const auto& [key, value] : n.j.items())  // a misspelt "type" is the likelier mistake
      if (edit_distance(key, "type") <= 2)
        fail(json_pointer_child(n.ptr, key), "unknown key '" + key + "' in " + what + "; did you mean 'type'?", true);
    fail(n.ptr, what + " needs a \"type\": plane, quad, box, sphere or torus");
  }
  const std::string type = string(*type_node, what + " type");
  const std::string in = what + " (" + type + ")";
  constexpr int kMaxSegments = 4096;
  constexpr double kMaxTriangles = 1 << 24;
  auto too_many = [&](const std::optional<Node>& at, double triangles) {
    if (triangles > kMaxTriangles)
      fail(at ? at->ptr : n.ptr, in + " would have " + fmt(triangles) + " triangles; the limit is " + fmt(kMaxTriangles));
  };
  if (type == "plane" || type == "quad") {
    object(n, in, {"type", "size", "segments"});
    std::vector<float> size = type == "plane" ? std::vector<float>{10, 10} : std::vector<float>{1, 1};
    std::vector<int> seg{1, 1};
    if (auto m = member(n, "size")) size = number_or_array(*m, in + " size", 2, 0, true);
    auto sm = member(n, "segments");
    if (sm) seg = counts(*sm, in + " segments", 2, 1, kMaxSegments);
    too_many(sm, 2.0 * seg[0] * seg[1]);
    return type == "plane" ? make_plane(size[0], size[1], seg[0], seg[1]) : make_quad(size[0], size[1], seg[0], seg[1]);
  }
  if (type == "box") {
    object(n, in, {"type", "size"});
    std::vector<float> size{1, 1, 1};
    if (auto m = member(n, "size")) size = number_or_array(*m, in + " size", 3, 0, true);
    return make_box({size[0], size[1], size[2]});
  }
  if (type == "sphere") {
    object(n, in, {"type", "radius", "segments", "rings"});
    float radius = 0.5f;
    int seg = 32, rings = 16;
    if (auto m = member(n, "radius")) radius = number_in(*m, in + " radius", 0, INFINITY, true);
    auto sm = member(n, "segments"), rm = member(n, "rings");
    if (sm) seg = integer_in(*sm, in + " segments", 3, kMaxSegments);
    if (rm) rings = integer_in(*rm, in + " rings", 2, kMaxSegments);
    too_many(sm ? sm : rm, 2.0 * seg * (rings - 1));
    return make_sphere(radius, seg, rings);
  }
  if (type == "torus") {
    object(n, in, {"type", "major_radius", "minor_radius", "segments", "rings"});
    float major = 0.5f, minor = 0.2f;
    int seg = 48, rings = 24;
    auto mm = member(n, "major_radius"), nm = member(n, "minor_radius");
    if (mm) major = number_in(*mm, in + " major_radius", 0, INFINITY, true);
    if (nm) minor = number_in(*nm, in + " minor_radius", 0, INFINITY, true);
    if (!(minor < major))
      fail(nm ? nm->ptr : mm->ptr, in + " minor_radius must be less than major_radius, got " + fmt(minor) + " and " + fmt(major));
    auto sm = member(n, "segments"), rm = member(n, "rings");
    if (sm) seg = integer_in(*sm, in + " segments", 3, kMaxSegments);
    if (rm) rings = integer_in(*rm, in + " rings", 3, kMaxSegments);
    too_many(sm ? sm : rm, 2.0 * seg * rings);
    return make_torus(major, minor, seg, rings);
  }
  fail(type_node->ptr, what + " type must be plane, quad, box, sphere or torus, got \"" + type + "\"");
}

// A mesh file named by `n` (relative to the scene file), read once however many keys name it.
const MeshData& Reader::mesh_file(const Node& n, const std::string& what) {
  const std::string file = string(n, what);
  if (file.empty()) fail(n.ptr, what + " must not be empty");
  fs::path p(file);
  if (p.is_relative() && !base_dir_.empty()) p = fs::path(base_dir_) / p;
  const std::string resolved = p.lexically_normal().string();
  auto it = meshes_.find(resolved);
  if (it == meshes_.end()) {
    try {
      it = meshes_.emplace(resolved, import_mesh(resolved)).first;
    } catch (const Error& e) {
      fail(n.ptr, e.what());
    }
  }
  return it->second;
}

void Reader::add_object(const Node& n, std::size_t index, Assembly& a) {
  Scene& s = a.s;
  const std::string what = "object " + std::to_string(index);
  object(n, what, {"name", "mesh", "primitive", "transform", "material"});
  auto mesh_node = member(n, "mesh"), prim_node = member(n, "primitive");
  if (mesh_node && prim_node) fail(prim_node->ptr, what + " has both 'mesh' and 'primitive'; give one", true);
  if (!mesh_node && !prim_node) fail(n.ptr, what + " needs a 'mesh' (file name) or a 'primitive'");

  Object obj;
  const MeshData* mesh = nullptr;
  MeshData prim;
  if (mesh_node) {
    mesh = &mesh_file(*mesh_node, what + " mesh");
    obj.name = fs::path(mesh_node->j.get<std::string>()).filename().string();
    if (!mesh->cameras.empty() || !mesh->lights.empty())
      warn(mesh_node->ptr, what + " mesh: its file's " + std::to_string(mesh->cameras.size()) + " camera(s) and " +
                               std::to_string(mesh->lights.size()) +
                               " light(s) are not used (an object takes a file's geometry; the top-level 'scene' key "
                               "also takes its cameras and lights)");
  } else {
    prim = primitive(*prim_node, what + " primitive");
    mesh = &prim;
    obj.name = prim_node->j.at("type").get<std::string>();
  }
  if (auto m = member(n, "name")) obj.name = string(*m, what + " name");
  const glm::mat4 xf = [&] {
    auto m = member(n, "transform");
    return m ? transform(*m, what + " transform") : glm::mat4(1);
  }();
  MaterialOverride over;
  if (auto m = member(n, "material")) over = material(*m, what + " material");
  if (uint64_t(s.triangle_count()) + mesh->triangle_count() > kMaxSceneTriangles)
    fail(n.ptr, what + " would bring the scene to " + std::to_string(uint64_t(s.triangle_count()) + mesh->triangle_count()) +
                    " triangles; the limit is " + std::to_string(kMaxSceneTriangles));
  a.append(*mesh, xf, over, obj, [&](std::size_t t, int k) {
    fail(member(n, "transform") ? member(n, "transform")->ptr : n.ptr,
         what + ": the transform takes vertex " + std::to_string(k) + " of triangle " + std::to_string(t) +
             " beyond the float range");
  });
}

Scene Reader::scene(const json& root) {
  Scene s;
  s.source = origin_;
  Assembly a{s, {}, {}, {}};
  const Node top{root, ""};
  object(top, "the scene", {"scene", "camera", "image", "lights", "objects", "mirrors", "environment"});

  if (auto m = member(top, "camera")) camera(*m, s.camera);
  if (auto m = member(top, "image")) image(*m, s);
  apply_size(s, options_);
  if (auto m = member(top, "lights")) {
    if (!m->j.is_array()) fail(m->ptr, "lights must be an array, got " + describe(m->j));
    for (std::size_t i = 0; i < m->j.size(); ++i)
      s.lights.push_back(light(Node{m->j[i], json_pointer_child(m->ptr, i)}, "light " + std::to_string(i)));
  }
  // "scene": a glTF (or other mesh) file whose objects come first, with its cameras and lights
  const MeshData* file = nullptr;
  std::string file_name;
  if (auto m = member(top, "scene")) {
    file = &mesh_file(*m, "scene");
    file_name = m->j.get<std::string>();
    if (uint64_t(file->triangle_count()) > kMaxSceneTriangles)
      fail(m->ptr, "scene: the file has " + std::to_string(file->triangle_count()) + " triangles; the limit is " +
                       std::to_string(kMaxSceneTriangles));
    Object obj;
    obj.name = fs::path(file_name).filename().string();
    a.append(*file, glm::mat4(1), {}, obj, [&](std::size_t, int) {});
  }
  if (auto m = member(top, "objects")) {
    if (!m->j.is_array()) fail(m->ptr, "objects must be an array, got " + describe(m->j));
    for (std::size_t i = 0; i < m->j.size(); ++i) add_object(Node{m->j[i], json_pointer_child(m->ptr, i)}, i, a);
  }
  const bool json_camera = member(top, "camera").has_value(), json_lights = member(top, "lights").has_value();
  if (file) {
    try {
      view_from_file(s, file->cameras, file->lights, file_name, options_, json_camera,
                     json_lights, member(top, "image").has_value());
    } catch (const Error& e) {
      fail(member(top, "scene")->ptr, e.what());
    }
  } else {
    if (!options_.camera.empty()) select_camera({}, options_.camera, origin_);  // throws: no file cameras
    if (!json_lights) {  // no "lights" key: a white headlight along the view direction
      Light head;
      head.direction = to_vec(glm::normalize(to_glm(s.camera.target) - to_glm(s.camera.eye)));
      s.lights.push_back(head);
    }
  }
  if (auto m = member(top, "environment")) {
    objects_ = &s.objects;
    s.environment = environment(*m);
  }
  if (auto m = member(top, "mirrors")) {
    if (!m->j.is_array()) fail(m->ptr, "mirrors must be an array, got " + describe(m->j));
    for (std::size_t i = 0; i < m->j.size(); ++i)
      s.mirrors.push_back(mirror(Node{m->j[i], json_pointer_child(m->ptr, i)}, "mirror " + std::to_string(i), s));
  }
  finish(a, options_);
  return s;
}

// {"latlong": file} | {"cube": [six files]} | {"cross": file} | {"sphere": file}, "intensity": k
Environment Reader::environment(const Node& n) const {
  object(n, "environment", {"latlong", "cube", "cross", "sphere", "dynamic", "size", "intensity", "box", "capture"});
  Environment e;
  int kinds = 0;
  if (auto f = member(n, "dynamic")) {
    ++kinds;
    std::string name = string(*f, "environment dynamic");
    auto it = std::find_if(objects_->begin(), objects_->end(), [&](const Object& o) { return o.name == name; });
    if (it == objects_->end()) fail(f->ptr, "environment dynamic: no object named '" + name + "'");
    e.dynamic = true;
    e.dynamic_object = uint32_t(it - objects_->begin());
    e.source = "dynamic cube map from '" + name + "'";
    e.map.kind = EnvironmentMap::Cube;
    if (auto z = member(n, "size")) e.dynamic_size = integer_in(*z, "environment size", 4, 2048);
  } else if (auto z = member(n, "size")) {
    fail(z->ptr, "environment size: only for a dynamic map");
  }
  auto path_of = [&](const Node& f) { return (std::filesystem::path(base_dir_) / string(f, "environment file")).string(); };
  auto load = [&](const Node& where, auto&& loader) {
    try {
      e.map = loader();
    } catch (const Error& err) {
      fail(where.ptr, err.what());
    }
  };
  if (auto f = member(n, "latlong")) {
    ++kinds;
    try {
      Environment loaded = latlong_environment(path_of(*f));
      e.source = loaded.source;
      e.map = std::move(loaded.map);
    } catch (const Error& err) {
      fail(f->ptr, err.what());
    }
  }
  if (auto f = member(n, "cross")) {
    ++kinds;
    e.source = path_of(*f);
    load(*f, [&] { return load_cube_map(e.source); });
  }
  if (auto f = member(n, "sphere")) {
    ++kinds;
    e.source = path_of(*f);
    load(*f, [&] { return load_sphere_map(e.source); });
  }
  if (auto f = member(n, "cube")) {
    ++kinds;
    if (!f->j.is_array() || f->j.size() != 6)
      fail(f->ptr, "environment cube must be an array of six files (+x, -x, +y, -y, +z, -z)");
    std::array<std::string, 6> faces;
    for (std::size_t i = 0; i < 6; ++i) faces[i] = path_of(Node{f->j[i], json_pointer_child(f->ptr, i)});
    e.source = faces[0];
    load(*f, [&] { return load_cube_map(faces); });
  }
  if (kinds != 1) fail(n.ptr, "environment needs exactly one of latlong, cube, cross, sphere or dynamic");
  if (auto k = member(n, "intensity")) e.intensity = number_in(*k, "environment intensity", 0, 1e6);
  if (auto b = member(n, "box")) {  // {"min": [x, y, z], "max": [x, y, z]}: parallax correction
    object(*b, "environment box", {"min", "max"});
    auto lo = member(*b, "min"), hi = member(*b, "max");
    if (!lo || !hi) fail(b->ptr, "environment box needs \"min\" and \"max\" corners");
    e.box = true;
    e.box_min = vec3(*lo, "environment box min");
    e.box_max = vec3(*hi, "environment box max");
    if (!(e.box_min.x < e.box_max.x && e.box_min.y < e.box_max.y && e.box_min.z < e.box_max.z))
      fail(hi->ptr, "environment box max must exceed min on every axis");
  }
  if (auto c = member(n, "capture")) {
    if (!e.box && !e.dynamic) fail(c->ptr, "environment capture: only with a box or a dynamic map");
    e.capture_set = true;
    e.capture = vec3(*c, "environment capture");
    const Vec3 &p = e.capture, &lo = e.box_min, &hi = e.box_max;
    if (e.box && !(p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y && p.z > lo.z && p.z < hi.z))
      fail(c->ptr, "environment capture must lie inside the box");
  }
  e.present = true;
  return e;
}

// {"object": name or index, "reflectivity": k, "point": [..], "normal": [..]}: the plane defaults
// to the object's own (its first triangle's plane; every vertex must lie on it).
Mirror Reader::mirror(const Node& n, const std::string& what, const Scene& s) const {
  object(n, what, {"object", "reflectivity", "roughness", "point", "normal"});
  Mirror mr;
  auto on = member(n, "object");
  if (!on) fail(n.ptr, what + " needs \"object\": the reflector's name or index");
  if (on->j.is_string()) {
    std::string name = on->j.get<std::string>();
    auto it = std::find_if(s.objects.begin(), s.objects.end(), [&](const Object& o) { return o.name == name; });
    if (it == s.objects.end()) fail(on->ptr, what + ": no object named '" + name + "'");
    mr.object = uint32_t(it - s.objects.begin());
  } else {
    mr.object = uint32_t(integer_in(*on, what + " object", 0, int(s.objects.size()) - 1));
  }
  const Object& obj = s.objects[mr.object];
  if (obj.triangle_count == 0) fail(on->ptr, what + ": the object has no triangles");
  if (auto r = member(n, "reflectivity")) mr.reflectivity = number_in(*r, what + " reflectivity", 0, 1);
  if (auto r = member(n, "roughness")) mr.roughness = number_in(*r, what + " roughness", 0, 1);
  // the object's own plane: its first triangle's, checked against every vertex
  glm::dvec3 a = to_glm(s.positions[3 * size_t(obj.first_triangle)]), b = to_glm(s.positions[3 * size_t(obj.first_triangle) + 1]),
             c = to_glm(s.positions[3 * size_t(obj.first_triangle) + 2]);
  glm::dvec3 nrm = glm::cross(b - a, c - a);
  if (glm::length(nrm) == 0) fail(on->ptr, what + ": the object's first triangle is degenerate");
  nrm = glm::normalize(nrm);
  glm::dvec3 point = a;
  if (auto p = member(n, "point")) point = glm::dvec3(to_glm(vec3(*p, what + " point")));
  if (auto nn = member(n, "normal")) {
    glm::dvec3 given = glm::dvec3(to_glm(vec3(*nn, what + " normal")));
    if (glm::length(given) == 0) fail(nn->ptr, what + " normal must not be zero");
    nrm = glm::normalize(given);
  }
  double extent = 0;
  for (uint32_t t = obj.first_triangle; t < obj.first_triangle + obj.triangle_count; ++t)
    for (int k = 0; k < 3; ++k) extent = std::max(extent, glm::length(glm::dvec3(to_glm(s.positions[3 * size_t(t) + size_t(k)])) - point));
  for (uint32_t t = obj.first_triangle; t < obj.first_triangle + obj.triangle_count; ++t)
    for (int k = 0; k < 3; ++k) {
      double d = glm::dot(glm::dvec3(to_glm(s.positions[3 * size_t(t) + size_t(k)])) - point, nrm);
      if (std::abs(d) > 1e-4 * std::max(extent, 1.0))
        fail(on->ptr, what + ": object '" + obj.name + "' is not planar (a vertex is " + std::to_string(d) +
                          " from the mirror plane)");
    }
  mr.point = to_vec(glm::vec3(point));
  mr.normal = to_vec(glm::vec3(nrm));
  return mr;
}

std::string position_prefix(const std::string& origin, std::size_t line, std::size_t column) {
  return origin + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
}

}  // namespace

Scene parse_scene(const std::string& json_text, const std::string& origin, const std::string& base_dir,
                  const LoadOptions& options) {
  if (json_text.size() > kMaxSceneBytes)
    throw Error(origin + ": the scene text has " + std::to_string(json_text.size()) + " bytes, more than the limit of " +
                std::to_string(kMaxSceneBytes) + " (geometry belongs in mesh files)");
  const JsonPositions pos(json_text);  // first: it stops at absurd nesting before anything allocates for it
  if (!pos.limit().empty()) {
    JsonPos p = pos.limit_position();
    throw Error(position_prefix(origin, std::size_t(p.line), std::size_t(p.column)) + pos.limit());
  }
  json root;
  try {
    root = json::parse(json_text, nullptr, true, /*ignore_comments=*/true);
  } catch (const json::parse_error& e) {
    static const std::regex where(R"(line (\d+), column (\d+): (.*))");
    std::smatch m;
    const std::string what = e.what();
    std::string msg;
    if (std::regex_search(what, m, where)) {
      msg = position_prefix(origin, std::stoul(m[1]), std::stoul(m[2])) + m[3].str();
    } else {  // no line/column in the message: derive them from the byte offset
      std::size_t line = 1, col = 1;
      for (std::size_t i = 0; i + 1 < e.byte && i < json_text.size(); ++i) json_text[i] == '\n' ? (++line, col = 1) : ++col;
      msg = position_prefix(origin, line, col) + what.substr(what.find(']') + 2);
    }
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    throw Error(msg);
  } catch (const json::exception& e) {  // number overflow: nlohmann gives no position
    JsonPos p = pos.has_overflow() ? pos.overflow() : JsonPos{};
    throw Error(position_prefix(origin, std::size_t(p.line), std::size_t(p.column)) +
                (pos.has_overflow() ? std::string("number is too large for a double") : std::string(e.what())));
  }
  if (!pos.duplicate().empty()) {
    JsonPos p = pos.key(pos.duplicate());
    const std::string& d = pos.duplicate();
    throw Error(position_prefix(origin, std::size_t(p.line), std::size_t(p.column)) + "duplicate key '" +
                d.substr(d.rfind('/') + 1) + "' (at " + d + ")");
  }
  Scene s = Reader(origin, base_dir, pos, options).scene(root);
  validate(s);  // what a scene built in code must pass too (the Reader above gives file positions)
  return s;
}

namespace {

// A mesh file as a whole scene: its geometry as one object, its cameras (or one framed on it),
// its lights (or a headlight).
Scene mesh_scene(const std::string& path, const LoadOptions& options) {
  Scene s;
  s.source = path;
  Assembly a{s, {}, {}, {}};
  const MeshData mesh = import_mesh(path);
  if (uint64_t(mesh.triangle_count()) > kMaxSceneTriangles)
    throw Error(path + ": the file has " + std::to_string(mesh.triangle_count()) + " triangles; the limit is " +
                std::to_string(kMaxSceneTriangles));
  Object obj;
  obj.name = fs::path(path).filename().string();
  a.append(mesh, glm::mat4(1), {}, obj, [](std::size_t, int) {});
  apply_size(s, options);
  view_from_file(s, mesh.cameras, mesh.lights, path, options, false, false, false);
  finish(a, options);
  validate(s);
  return s;
}

// A JSON scene begins (after white space) with '{', or with a comment; or is named .json.
bool looks_like_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char head[64] = {};
  in.read(head, sizeof head);
  const std::size_t n = std::size_t(in.gcount());
  std::size_t i = n >= 3 && std::memcmp(head, "\xEF\xBB\xBF", 3) == 0 ? 3 : 0;
  while (i < n && std::isspace(static_cast<unsigned char>(head[i]))) ++i;
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".json" || n == 0 || (i < n && (head[i] == '{' || head[i] == '[' || head[i] == '/'));
}

}  // namespace

Scene load_scene(const std::string& path, const LoadOptions& options) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(path + ": cannot read scene file: it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open scene file: " + std::strerror(errno));
  // a glTF by content (whatever its name), or a mesh file that is not JSON: a scene by itself
  if (is_gltf_file(path) || (fs::is_regular_file(path, ec) && !looks_like_json(path))) return mesh_scene(path, options);
  // Bounded read: one byte past the limit is enough to reject the file (which may be a pipe).
  std::string text;
  char chunk[65536];
  while (text.size() <= kMaxSceneBytes && in.read(chunk, sizeof chunk).gcount() > 0) text.append(chunk, std::size_t(in.gcount()));
  if (in.bad()) throw Error(path + ": cannot read scene file: " + std::strerror(errno));
  return parse_scene(text, path, fs::path(path).parent_path().string(), options);
}

Scene default_scene() { return parse_scene(default_scene_json(), "<default scene>", ""); }

}  // namespace strata
