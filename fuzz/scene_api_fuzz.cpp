// libFuzzer target: the code-built path of strata's library boundary — a Scene struct as a host
// application fills it in, and a sequence of edits as a Renderer would receive them, both made
// from the fuzzer's bytes (odd sizes, indices past the end, NaN, infinities, huge and tiny
// numbers, enum values out of range).
//
// What it runs, all on the host, with no OpenCL device (a Renderer's device work is not fuzzed):
//   - strata::validate(scene), which the Renderer constructor runs before any device work;
//   - for an accepted scene, the rest of the constructor's host-side work: the triangles' key
//     ids (strata::key_ids, the constructor's ranking), every object's centre
//     (detail::object_centre) and every material as the kernels see it (detail::device_material);
//   - up to 16 edits through the same code the Renderer's edits run before touching the device:
//     set_camera's detail::check_camera, set_material's detail::check_material, set_light's
//     detail::check_light, and set_object_transform's detail::place_object; an accepted edit is
//     applied to the scene (as the Renderer applies it) and, for geometry and materials, the
//     triangles are ranked again.
//
// The contract under test: validate and every edit check either accept or throw strata::Error of
// kind BadInput with one line that starts with the scene's source ("api:") or the edit's name;
// a scene that validate accepted stays accepted after every edit that was accepted (so a fresh
// Renderer of the edited scene would take it); key ids are a permutation; anything else (another
// exception, a crash, a sanitizer report, a leak) is a bug.
#include <fuzzer/FuzzedDataProvider.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "pipeline.hpp"
#include "scene_edit.hpp"
#include "strata/error.hpp"
#include "strata/scene.hpp"
#include "validate.hpp"

namespace {

using namespace strata;

// With SCENE_API_FUZZ_STATS set, how far the inputs got, printed at exit (to see that the
// generator reaches accepted scenes and accepted edits, not only refusals).
struct Stats {
  uint64_t scenes = 0, accepted = 0, edits = 0, edits_accepted = 0;
  ~Stats() {
    if (std::getenv("SCENE_API_FUZZ_STATS"))
      std::printf("scene_api_fuzz: %llu scenes, %llu accepted; %llu edits, %llu accepted\n",
                  (unsigned long long)scenes, (unsigned long long)accepted, (unsigned long long)edits,
                  (unsigned long long)edits_accepted);
  }
} stats;

[[noreturn]] void contract_broken(const std::string& what) {
  std::printf("scene_api_fuzz: %s\n", what.c_str());
  std::fflush(stdout);
  std::abort();
}

// A float: mostly `sensible` (or a small step from it), sometimes a value that breaks things.
float number(FuzzedDataProvider& in, float sensible) {
  switch (in.ConsumeIntegralInRange<int>(0, 15)) {
    case 10: return 0.0f;
    case 11: return std::numeric_limits<float>::quiet_NaN();
    case 12: return std::numeric_limits<float>::infinity();
    case 13: return -sensible;
    case 14: return in.ConsumeBool() ? 3e38f : -3e38f;
    case 15: {
      uint32_t bits = in.ConsumeIntegral<uint32_t>();
      float f;
      static_assert(sizeof f == sizeof bits);
      __builtin_memcpy(&f, &bits, sizeof f);
      return f;
    }
    case 9: return sensible + float(in.ConsumeIntegralInRange<int>(-8, 8)) * 0.25f;
    default: return sensible;
  }
}

Vec3 vec(FuzzedDataProvider& in, Vec3 sensible) {
  return {number(in, sensible.x), number(in, sensible.y), number(in, sensible.z)};
}

// An index or count: mostly in [0, n], sometimes just past it, sometimes huge.
uint32_t index(FuzzedDataProvider& in, uint32_t n) {
  switch (in.ConsumeIntegralInRange<int>(0, 7)) {
    case 6: return n + 1;
    case 7: return in.ConsumeBool() ? 0xFFFFFFFFu : 0x80000000u;
    default: return in.ConsumeIntegralInRange<uint32_t>(0, n);
  }
}

Camera camera(FuzzedDataProvider& in) {
  Camera c;
  c.eye = vec(in, {0, 1, 5});
  c.target = vec(in, {0, 0, 0});
  c.up = vec(in, {0, 1, 0});
  c.fov_y_deg = number(in, 45);
  c.near = number(in, 0.1f);
  c.far = number(in, 100);
  return c;
}

Material material(FuzzedDataProvider& in) {
  Material m;
  m.model = ShadingModel(in.ConsumeIntegralInRange<uint32_t>(0, 2));
  m.color = vec(in, {0.8f, 0.4f, 0.2f});
  m.alpha = number(in, 0.5f);
  m.ambient = number(in, 0.1f);
  m.diffuse = number(in, 0.9f);
  m.specular = number(in, 0.2f);
  m.shininess = number(in, 32);
  m.reflectivity = number(in, 0.0f);
  return m;
}

Light light(FuzzedDataProvider& in) {
  Light l;
  l.type = LightType(in.ConsumeIntegralInRange<uint32_t>(0, 2));
  l.direction = vec(in, {0, -1, -1});
  l.position = vec(in, {1, 2, 3});
  l.color = vec(in, {1, 1, 1});
  return l;
}

Scene scene(FuzzedDataProvider& in) {
  Scene s;
  s.source = "api";
  s.width = in.ConsumeIntegralInRange<int>(0, 7) == 0 ? in.ConsumeIntegral<int>() : in.ConsumeIntegralInRange<int>(1, 64);
  s.height = in.ConsumeIntegralInRange<int>(0, 7) == 0 ? in.ConsumeIntegral<int>() : in.ConsumeIntegralInRange<int>(1, 64);
  s.background = {number(in, 0), number(in, 0), number(in, 0), number(in, 1)};
  s.camera = camera(in);
  for (int i = in.ConsumeIntegralInRange<int>(0, 3); i > 0; --i) s.lights.push_back(light(in));
  for (int i = in.ConsumeIntegralInRange<int>(0, 4); i > 0; --i) s.materials.push_back(material(in));
  const uint32_t triangles = in.ConsumeIntegralInRange<uint32_t>(0, 24);
  for (uint32_t t = 0; t < triangles; ++t) {
    s.triangle_material.push_back(in.ConsumeIntegralInRange<int>(0, 15) == 0 ? index(in, uint32_t(s.materials.size()))
                                  : s.materials.empty() ? 0 : in.ConsumeIntegralInRange<uint32_t>(0, uint32_t(s.materials.size() - 1)));
    for (int k = 0; k < 3; ++k) {
      Vec3 p{float(in.ConsumeIntegralInRange<int>(-8, 8)) * 0.5f, float(in.ConsumeIntegralInRange<int>(-8, 8)) * 0.5f,
             float(in.ConsumeIntegralInRange<int>(-8, 8)) * 0.5f};
      s.positions.push_back(in.ConsumeIntegralInRange<int>(0, 31) == 0 ? vec(in, p) : p);
      s.normals.push_back(in.ConsumeIntegralInRange<int>(0, 31) == 0 ? vec(in, {0, 0, 1}) : Vec3{0, 0, 1});
    }
  }
  switch (in.ConsumeIntegralInRange<int>(0, 15)) {  // the arrays' sizes, now and then inconsistent
    case 0: if (!s.positions.empty()) s.positions.pop_back(); break;
    case 1: s.normals.push_back({0, 0, 1}); break;
    default: break;
  }
  for (int i = in.ConsumeIntegralInRange<int>(0, 4); i > 0; --i) {
    Object o;
    o.name = "o" + std::to_string(s.objects.size());
    o.first_triangle = index(in, triangles);
    o.triangle_count = index(in, triangles - std::min(o.first_triangle, triangles));
    s.objects.push_back(o);
  }
  for (int i = in.ConsumeIntegralInRange<int>(0, 2); i > 0; --i) {
    Mirror m;
    m.object = index(in, uint32_t(s.objects.size()) - (s.objects.empty() ? 0 : 1));
    m.point = vec(in, {0, 0, 0});
    m.normal = vec(in, {0, 0, 1});
    m.reflectivity = number(in, 0.8f);
    s.mirrors.push_back(m);
  }
  Environment& e = s.environment;
  e.present = in.ConsumeBool();
  if (e.present) {
    e.intensity = number(in, 1);
    e.dynamic = in.ConsumeBool();
    if (e.dynamic) {
      e.dynamic_object = index(in, uint32_t(s.objects.size()) - (s.objects.empty() ? 0 : 1));
      e.dynamic_size = in.ConsumeIntegralInRange<int>(0, 7) == 0 ? in.ConsumeIntegral<int>() : in.ConsumeIntegralInRange<int>(4, 16);
    }
    if (!e.dynamic || in.ConsumeIntegralInRange<int>(0, 3) == 0) {
      e.map.kind = EnvironmentMap::Kind(in.ConsumeIntegralInRange<int>(0, 3));
      e.map.width = in.ConsumeIntegralInRange<int>(-1, 4);
      e.map.height = e.map.kind == EnvironmentMap::Cube && in.ConsumeBool() ? e.map.width : in.ConsumeIntegralInRange<int>(-1, 4);
      size_t texels = e.map.width > 0 && e.map.height > 0 ? e.map.texel_count() : 0;
      size_t floats = 4 * texels + size_t(in.ConsumeIntegralInRange<int>(0, 15) == 0 ? 1 : 0);
      for (size_t i = 0; i < floats; ++i) e.map.rgba.push_back(i % 97 == 5 ? number(in, 0.5f) : 0.5f);
    }
    e.box = in.ConsumeBool();
    if (e.box) {
      e.box_min = vec(in, {-4, -4, -4});
      e.box_max = vec(in, {4, 4, 4});
    }
    e.capture_set = in.ConsumeIntegralInRange<int>(0, 3) == 0;
    if (e.capture_set) e.capture = vec(in, {0, 0, 0});
  }
  return s;
}

// An error of an edit or of validate: BadInput, one line, starting with `prefix`.
void check_refusal(const Error& e, const std::string& prefix) {
  const std::string msg = e.what();
  if (e.kind() != ErrorKind::BadInput) contract_broken("not BadInput: " + msg);
  if (msg.rfind(prefix, 0) != 0) contract_broken("an error that does not start with '" + prefix + "': " + msg);
  if (msg.find('\n') != std::string::npos) contract_broken("an error of more than one line: " + msg);
}

// The constructor's host-side work after validate: ranking, centres, device materials.
void host_work(const Scene& s) {
  std::vector<uint32_t> ids = key_ids(s);
  if (ids.size() != s.triangle_count()) contract_broken("key_ids: one id per triangle");
  std::vector<bool> seen(ids.size());
  for (uint32_t id : ids) {
    if (id >= ids.size() || seen[id]) contract_broken("key_ids: not a permutation");
    seen[id] = true;
  }
  for (const Object& o : s.objects) (void)detail::object_centre(s, o);
  for (const Material& m : s.materials) (void)detail::device_material(m);
}

void still_valid(const Scene& s, const char* after) {
  try {
    validate(s);
  } catch (const Error& e) {
    contract_broken(std::string("an accepted ") + after + " left a scene validate refuses: " + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  Scene s = scene(in);
  ++stats.scenes;
  try {
    validate(s);
  } catch (const Error& e) {
    check_refusal(e, "api: ");
    return 0;
  }
  ++stats.accepted;
  host_work(s);

  // The edits, as a Renderer receives them (renderer.cpp: the index check, then the pieces).
  const std::vector<Vec3> original_positions = s.positions, original_normals = s.normals;
  const std::vector<Mirror> original_mirrors = s.mirrors;
  for (int edit = 0; edit < 16 && in.remaining_bytes() > 0; ++edit) {
    ++stats.edits;
    switch (in.ConsumeIntegralInRange<int>(0, 3)) {
      case 0: {
        Camera c = camera(in);
        try {
          detail::check_camera(c, "set_camera: camera");
        } catch (const Error& e) {
          check_refusal(e, "set_camera: camera");
          break;
        }
        s.camera = c;
        still_valid(s, "set_camera");
        ++stats.edits_accepted;
        break;
      }
      case 1: {
        uint32_t i = index(in, uint32_t(s.materials.size()));
        Material m = material(in);
        if (i >= s.materials.size()) break;  // the Renderer refuses the index first
        const std::string where = "set_material: materials[" + std::to_string(i) + "]";
        try {
          detail::check_material(m, where);
        } catch (const Error& e) {
          check_refusal(e, where);
          break;
        }
        s.materials[i] = m;
        still_valid(s, "set_material");
        ++stats.edits_accepted;
        host_work(s);
        break;
      }
      case 2: {
        uint32_t i = index(in, uint32_t(s.lights.size()));
        Light l = light(in);
        if (i >= s.lights.size()) break;
        const std::string where = "set_light: lights[" + std::to_string(i) + "]";
        try {
          detail::check_light(l, where);
        } catch (const Error& e) {
          check_refusal(e, where);
          break;
        }
        s.lights[i] = l;
        still_valid(s, "set_light");
        ++stats.edits_accepted;
        break;
      }
      default: {
        uint32_t object = index(in, uint32_t(s.objects.size()));
        std::array<float, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
        for (int k = in.ConsumeIntegralInRange<int>(0, 4); k > 0; --k) {
          size_t at = in.ConsumeIntegralInRange<size_t>(0, 15);
          m[at] = number(in, m[at] + 1.0f);
        }
        detail::PlacedObject placed;
        try {
          placed = detail::place_object(s, original_positions, original_normals, original_mirrors, object, m);
        } catch (const Error& e) {
          check_refusal(e, "set_object_transform: ");
          break;
        }
        const Object& o = s.objects[object];
        if (placed.positions.size() != 3 * size_t(o.triangle_count) || placed.normals.size() != placed.positions.size())
          contract_broken("place_object: not 3 vertices per triangle");
        std::copy(placed.positions.begin(), placed.positions.end(), s.positions.begin() + 3 * std::ptrdiff_t(o.first_triangle));
        std::copy(placed.normals.begin(), placed.normals.end(), s.normals.begin() + 3 * std::ptrdiff_t(o.first_triangle));
        for (const auto& [i, mirror] : placed.mirrors) s.mirrors.at(i) = mirror;
        still_valid(s, "set_object_transform");
        ++stats.edits_accepted;
        host_work(s);
        break;
      }
    }
  }
  return 0;
}
