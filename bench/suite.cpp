#include "suite.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "generated_scenes.hpp"
#include "mesh_scenes.hpp"
#include "strata/environment.hpp"
#include "strata/error.hpp"

namespace strata::bench {
namespace fs = std::filesystem;

// The real meshes, as Debian installs them (docs/benchmark.md lists packages and licences); the
// bunny's and Suzanne's paths are mesh_scenes.hpp's.
static const char* kCornellObj = "/usr/share/doc/python3-tinyobjloader/examples/cornell_box.obj";

bool SceneSpec::reflection() const {
  return family == "planar-mirror" || family == "cube-envmap" || family == "sphere-envmap" ||
         family == "dynamic-envmap" || family == "glass-and-mirrors" || family == "facing-mirrors" ||
         family == "glass-envmap" || family == "tinted-glass";  // example scenes the ray tracer measures
}

bool SceneSpec::unlit() const {
  return !reflection() && family != "bunny" && family != "demo" && family != "foliage" && !textured;
}

std::string SceneSpec::key() const {
  std::string k = family;
  if (family == "quads" || family == "orbit") k += "-" + std::to_string(quads) + "-" + std::to_string(small);
  if (family == "interpenetrating" || family == "bunny-grid") k += "-" + std::to_string(quads);
  if (family == "coplanar") k += "-" + std::to_string(quads) + "x" + std::to_string(small);
  if (views > 1) k += "-" + std::to_string(views) + "views";
  if (reflection_depth >= 0) k += "-depth" + std::to_string(reflection_depth);
  if (textured) k += "-textured";
  if (object_scale != 1.0f) {
    char b[32];
    std::snprintf(b, sizeof b, "-scale%g", double(object_scale));
    k += b;
  }
  return k + "@" + std::to_string(width) + "x" + std::to_string(height);
}

std::string SceneSpec::instance_key() const {
  return env_kind.empty() ? key() : key() + "+" + env_kind + std::to_string(env_size);
}

std::string RunSpec::label() const {
  std::string l = method;
  if (layers > 0) l += " " + std::to_string(layers);
  if (!pattern.empty()) l += " " + pattern;
  if (!moments.empty()) l += " " + moments;
  if (tolerance > 0) {
    char b[32];
    std::snprintf(b, sizeof b, " tol %g", double(tolerance));
    l += b;
  }
  if (!stencil) l += " no-stencil";
  if (!envmap.empty()) l += " " + envmap;
  if (!scene.env_kind.empty()) l += " " + scene.env_kind + " " + std::to_string(scene.env_size);
  if (row_width) l += " w" + std::to_string(row_width);
  return l;
}

std::string RunSpec::id() const { return group + "/" + scene.instance_key() + "/" + label(); }

double RunSpec::x() const {
  if (group == "resolution") return double(scene.width) * double(scene.height);
  if (group == "triangles") return 2.0 * scene.quads + scene.small;
  if (group == "depth") return scene.quads;
  if (group == "envmap-resolution") return scene.env_size;
  if (group == "object-size") return scene.object_scale;
  if (group == "mirror-cost") return scene.reflection_depth;
  return layers;
}

RenderOptions RunSpec::options() const {
  RenderOptions o;
  o.method = parse_method(method);
  o.width = scene.width;
  o.height = scene.height;
  o.layers = layers;
  o.tolerance = tolerance;
  if (!pattern.empty()) o.pattern = parse_stipple_pattern(pattern);
  if (!moments.empty()) o.moments = parse_moment_set(moments);
  o.stencil = stencil;
  o.envmap = parse_envmap_kind(envmap);
  if (scene.reflection_depth >= 0) o.reflection_depth = scene.reflection_depth;
  return o;
}

namespace {

struct Builder {
  std::vector<RunSpec> runs;
  int repeats = 5;           // strata methods
  int baseline_repeats = 3;  // llvmpipe and the single-threaded C++ (seconds per frame)

  void add(const std::string& group, const SceneSpec& s, const std::string& method, int layers = 0,
           const std::string& pattern = "", float tolerance = 0, bool stencil = true, const std::string& envmap = "") {
    RunSpec r;
    r.group = group;
    r.scene = s;
    r.method = method;
    r.layers = layers;
    r.pattern = pattern;
    r.tolerance = tolerance;
    r.stencil = stencil;
    r.envmap = envmap;
    r.repeats = r.baseline() ? baseline_repeats : repeats;
    runs.push_back(r);
  }

  // mboit with each moment set: beside wboit, wavg and kbuffer on every transparency chart.
  void mboit(const std::string& group, const SceneSpec& s, const std::vector<const char*>& sets) {
    for (const char* m : sets) {
      add(group, s, "mboit");
      runs.back().moments = m;
    }
  }

  // Every transparency method with the parameters that trace its error curve.
  void all_methods(const SceneSpec& s, bool baselines) {
    add("methods", s, "abuffer");
    add("methods", s, "peel");
    for (int n : {1, 2, 4, 8, 16}) add("methods", s, "peel", n);
    add("methods", s, "peel", 0, "", 0.01f);
    add("methods", s, "peel-classic");
    add("methods", s, "dual-peel");
    for (int n : {4, 8}) add("methods", s, "dual-peel", n);
    for (int k : {1, 2, 4, 8}) add("methods", s, "kbuffer", k);
    add("methods", s, "wboit");
    add("methods", s, "wavg");
    mboit("methods", s, {"4", "8", "trig3"});
    for (const char* p : {"checker", "bayer4", "bayer8", "random"}) add("methods", s, "stipple", 0, p);
    add("methods", s, "sorted");
    add("methods", s, "convex");
    add("methods", s, "bsp");
    if (baselines) add_baselines(s);
  }

  // One point of each method.
  void some_methods(const SceneSpec& s, bool baselines, bool bsp = true) {
    add("methods", s, "abuffer");
    add("methods", s, "peel");
    add("methods", s, "peel", 4);
    add("methods", s, "peel-classic");
    add("methods", s, "dual-peel");
    add("methods", s, "kbuffer", 4);
    add("methods", s, "wboit");
    add("methods", s, "wavg");
    mboit("methods", s, {"4", "8"});
    add("methods", s, "stipple", 0, "bayer4");
    add("methods", s, "sorted");
    if (bsp) add("methods", s, "bsp");
    if (baselines) add_baselines(s);
  }

  void add_baselines(const SceneSpec& s, const std::string& group = "methods") {
    add(group, s, "llvmpipe-peel", 8);
    add(group, s, "llvmpipe-peel", 0);
    add(group, s, "cpu-exact");
  }
};

SceneSpec quads(int q, int small, int w, int h) {
  SceneSpec s;
  s.family = "quads";
  s.quads = q;
  s.small = small;
  s.width = w;
  s.height = h;
  return s;
}

SceneSpec named(const std::string& family, int w, int h) {
  SceneSpec s;
  s.family = family;
  s.width = w;
  s.height = h;
  return s;
}

void reflections(Builder& b, int w, int h) {
  SceneSpec mirror = named("planar-mirror", w, h);
  b.add("methods", mirror, "opaque");
  b.add("methods", mirror, "opaque", 0, "", 0, false);
  for (const char* family : {"cube-envmap", "sphere-envmap"})
    for (const char* e : {"latlong", "cube", "sphere"}) b.add("methods", named(family, w, h), "opaque", 0, "", 0, true, e);
  b.add("methods", named("dynamic-envmap", w, h), "opaque");
  // reflections and transparency in one frame, every method against the ray tracer
  // and coloured transmission (tinted glass: the kernels' tint variant), every method against it
  for (const char* family : {"glass-and-mirrors", "facing-mirrors", "glass-envmap", "tinted-glass"})
    b.some_methods(named(family, w, h), false);
  // what mirrors cost: the same frame with mirrors off (depth 0), one level, and the default
  for (int depth : {0, 1, 4}) {
    SceneSpec s = named("glass-and-mirrors", w, h);
    s.reflection_depth = depth;
    b.add("mirror-cost", s, "abuffer");
  }
}

// Real meshes against the strongest peers, the same triangles for all (unlit, alpha 0.35): the
// bunny (70K triangles) and 16 bunnies (1.1M), strata's exact and one-pass methods against Embree
// all-hits and llvmpipe's per-pixel linked list and WBOIT.
void meshes(Builder& b, int w, int h) {
  for (int copies : {1, 16}) {
    SceneSpec s = named("bunny-grid", w, h);
    s.quads = copies;
    for (const char* m : {"abuffer", "wboit", "embree-allhits", "llvmpipe-linked-list", "llvmpipe-wboit"})
      b.add("meshes", s, m);
  }
}

// What texturing costs: the demo and the bunny untextured and with every material textured
// (the same triangles), and the alpha-tested foliage with its textured glass under every method.
void textures(Builder& b, int w, int h) {
  for (const char* family : {"demo", "bunny"})
    for (bool textured : {false, true}) {
      SceneSpec s = named(family, w, h);
      s.textured = textured;
      for (const char* m : {"abuffer", "wboit"}) b.add("texture-cost", s, m);
    }
  b.some_methods(named("foliage", w, h), false, false);
}

// The kernels at both row widths in one run (strata::Context's row_width: 8 lanes for 256-bit
// vector units, 16 for 512-bit ones; either runs on any CPU, the other one emulated by the
// compiler), so every machine reports both: the quads scenes, the demo and the bunny under
// abuffer and wboit.
void row_widths(Builder& b, int w, int h) {
  SceneSpec bunny = named("bunny-grid", w, h);
  bunny.quads = 1;
  for (const SceneSpec& s : {quads(64, 0, w, h), quads(64, 4000, w, h), named("demo", w, h), bunny})
    for (int width : {8, 16})
      for (const char* m : {"abuffer", "wboit"}) {
        b.add("row-width", s, m);
        b.runs.back().row_width = width;
        b.runs.back().repeats = std::max(b.repeats, 11);  // headline figures: medians of 11
      }
}

void envmap_resolution(Builder& b, int w, int h, const std::vector<int>& latlong, const std::vector<int>& cube,
                       const std::vector<int>& sphere) {
  auto sweep = [&](const char* kind, const std::vector<int>& sizes) {
    for (int n : sizes) {
      // A lone sphere: convex, so the map is all it reflects (no self-reflection in the way).
      SceneSpec s = named("sphere-envmap", w, h);
      s.env_kind = kind;
      s.env_size = n;
      b.add("envmap-resolution", s, "opaque");
    }
  };
  sweep("latlong", latlong);
  sweep("cube", cube);
  sweep("sphere", sphere);
}

void object_size(Builder& b, int w, int h, const std::vector<float>& scales) {
  for (float k : scales) {
    SceneSpec s = named("dynamic-envmap", w, h);
    s.object_scale = k;
    b.add("object-size", s, "opaque");
  }
}

std::vector<RunSpec> smoke() {
  Builder b;
  b.repeats = 2;
  b.baseline_repeats = 2;
  SceneSpec s = quads(8, 50, 160, 120);
  for (auto [m, n] : {std::pair{"abuffer", 0}, std::pair{"peel", 2}, std::pair{"kbuffer", 2}, std::pair{"wboit", 0}})
    b.add("methods", s, m, n);
  b.add_baselines(s);
  for (int w : {80, 160}) b.add("resolution", quads(8, 50, w, w * 3 / 4), "abuffer");
  SceneSpec mirror = named("planar-mirror", 160, 120);
  b.add("methods", mirror, "opaque");
  b.add("methods", mirror, "opaque", 0, "", 0, false);
  envmap_resolution(b, 160, 120, {}, {16}, {});
  object_size(b, 160, 120, {0.5f});
  return b.runs;
}

std::vector<RunSpec> quick() {
  Builder b;
  b.repeats = 5;
  b.baseline_repeats = 3;
  b.all_methods(quads(64, 0, 1024, 768), true);
  b.all_methods(quads(64, 4000, 1024, 768), true);
  SceneSpec inter = named("interpenetrating", 800, 600);
  inter.quads = 12;
  b.some_methods(inter, true);
  SceneSpec cop = named("coplanar", 800, 600);
  cop.quads = 4;
  cop.small = 6;
  b.some_methods(cop, true);
  SceneSpec orbit = quads(16, 0, 640, 480);
  orbit.family = "orbit";
  orbit.views = 6;
  b.some_methods(orbit, false);
  b.some_methods(named("bunny", 800, 600), false, false);
  b.some_methods(named("suzanne", 800, 600), true);
  b.some_methods(named("cornell", 800, 600), true);
  reflections(b, 800, 600);
  textures(b, 800, 600);
  meshes(b, 1024, 768);
  row_widths(b, 1024, 768);
  for (int w : {256, 512, 1024, 2048}) {
    SceneSpec s = quads(64, 0, w, w * 3 / 4);
    for (auto [m, n] : {std::pair{"abuffer", 0}, std::pair{"peel", 8}, std::pair{"kbuffer", 4}, std::pair{"wboit", 0},
                        std::pair{"llvmpipe-peel", 8}})
      b.add("resolution", s, m, n);
  }
  for (int n : {1000, 4000, 16000, 64000}) {
    SceneSpec s = quads(0, n, 1024, 768);
    for (auto [m, k] : {std::pair{"abuffer", 0}, std::pair{"kbuffer", 4}, std::pair{"wboit", 0}})
      b.add("triangles", s, m, k);
  }
  for (int q : {8, 16, 32, 64, 128}) {
    SceneSpec s = quads(q, 0, 1024, 768);
    for (auto [m, k] : {std::pair{"abuffer", 0}, std::pair{"peel", 0}, std::pair{"kbuffer", 4}, std::pair{"wboit", 0},
                        std::pair{"llvmpipe-peel", 0}})
      b.add("depth", s, m, k);
  }
  envmap_resolution(b, 400, 300, {64, 128, 256, 512, 1024}, {16, 32, 64, 128, 256}, {64, 128, 256, 512});
  object_size(b, 400, 300, {0.25f, 0.5f, 1.0f, 1.5f, 2.0f});
  return b.runs;
}

std::vector<RunSpec> full() {
  Builder b;
  b.repeats = 11;
  b.baseline_repeats = 5;
  b.all_methods(quads(64, 0, 1024, 768), true);
  b.all_methods(quads(64, 4000, 1024, 768), true);
  SceneSpec inter = named("interpenetrating", 1024, 768);
  inter.quads = 16;
  b.all_methods(inter, true);
  SceneSpec cop = named("coplanar", 1024, 768);
  cop.quads = 6;
  cop.small = 8;
  b.all_methods(cop, true);
  SceneSpec orbit = quads(32, 1000, 1024, 768);
  orbit.family = "orbit";
  orbit.views = 12;
  b.some_methods(orbit, true);
  b.some_methods(named("bunny", 1024, 768), false, false);
  b.all_methods(named("suzanne", 1024, 768), true);
  b.all_methods(named("cornell", 1024, 768), true);
  reflections(b, 800, 600);
  textures(b, 1024, 768);
  meshes(b, 1024, 768);
  row_widths(b, 1024, 768);
  for (int w : {128, 256, 512, 1024, 2048, 4096}) {
    SceneSpec s = quads(64, 0, w, w * 3 / 4);
    for (auto [m, n] : {std::pair{"abuffer", 0}, std::pair{"peel", 0}, std::pair{"peel", 8}, std::pair{"kbuffer", 4},
                        std::pair{"wboit", 0}, std::pair{"llvmpipe-peel", 8}, std::pair{"llvmpipe-peel", 0}})
      b.add("resolution", s, m, n);
  }
  for (int n : {500, 1000, 2000, 4000, 8000, 16000, 32000, 64000, 128000}) {
    SceneSpec s = quads(0, n, 1024, 768);
    for (auto [m, k] : {std::pair{"abuffer", 0}, std::pair{"peel", 8}, std::pair{"kbuffer", 4}, std::pair{"wboit", 0},
                        std::pair{"llvmpipe-peel", 8}})
      b.add("triangles", s, m, k);
  }
  for (int q : {4, 8, 16, 32, 64, 128, 256}) {
    SceneSpec s = quads(q, 0, 1024, 768);
    for (auto [m, k] : {std::pair{"abuffer", 0}, std::pair{"peel", 0}, std::pair{"dual-peel", 0},
                        std::pair{"kbuffer", 4}, std::pair{"wboit", 0}, std::pair{"llvmpipe-peel", 0}})
      b.add("depth", s, m, k);
  }
  envmap_resolution(b, 800, 600, {32, 64, 128, 256, 512, 1024}, {8, 16, 32, 64, 128, 256, 512},
                    {32, 64, 128, 256, 512, 1024});
  object_size(b, 800, 600, {0.125f, 0.25f, 0.5f, 0.75f, 1.0f, 1.5f, 2.0f, 2.5f});
  return b.runs;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot read the file");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void require_file(const std::string& path, const char* package) {
  if (!fs::exists(path))
    throw Error(path + ": not found (Debian package " + package + ", installed by scripts/setup)");
}

// A mesh object in a scene text: the loader reads the OBJ (and its MTL) itself.
Scene mesh_scene(const std::string& obj, const nlohmann::json& camera, const nlohmann::json& material,
                 const nlohmann::json& lights, const SceneSpec& spec) {
  nlohmann::json j = {{"camera", camera},
                      {"image", {{"width", spec.width}, {"height", spec.height}, {"background", {0, 0, 0, 0}}}},
                      {"objects", nlohmann::json::array({{{"name", spec.family}, {"mesh", obj}, {"material", material}}})}};
  if (!lights.is_null()) j["lights"] = lights;
  return parse_scene(j.dump(2), "<" + spec.family + " benchmark scene>", fs::path(obj).parent_path().string());
}

}  // namespace

const std::vector<std::string>& suite_names() {
  static const std::vector<std::string> names = {"smoke", "quick", "full"};
  return names;
}

std::vector<RunSpec> suite(const std::string& name, int repeats_override) {
  std::vector<RunSpec> runs;
  if (name == "smoke") runs = smoke();
  else if (name == "quick") runs = quick();
  else if (name == "full") runs = full();
  else throw Error("unknown suite '" + name + "' (known: smoke, quick, full)");
  if (repeats_override > 0)
    for (RunSpec& r : runs) r.repeats = repeats_override;
  // A run is described once: a duplicate id is a mistake in the table above.
  std::vector<std::string> ids;
  for (const RunSpec& r : runs) ids.push_back(r.id());
  std::sort(ids.begin(), ids.end());
  auto dup = std::adjacent_find(ids.begin(), ids.end());
  if (dup != ids.end()) throw Error("suite '" + name + "' describes run '" + *dup + "' twice");
  return runs;
}

std::vector<size_t> shard_indices(size_t runs, int k, int n) {
  if (n < 1 || k < 1 || k > n)
    throw Error("--shard " + std::to_string(k) + "/" + std::to_string(n) + ": need 1 <= K <= N");
  std::vector<size_t> out;
  for (size_t i = 0; i < runs; ++i)
    if (int(i % size_t(n)) == k - 1) out.push_back(i);
  return out;
}

Scene make_family(const SceneSpec& spec, const std::string& examples_dir, const std::string& scratch_dir);

Scene make_scene(const SceneSpec& spec, const std::string& examples_dir, const std::string& scratch_dir) {
  Scene s = make_family(spec, examples_dir, scratch_dir);
  if (spec.textured) texture_everything(s);
  return s;
}

Scene make_family(const SceneSpec& spec, const std::string& examples_dir, const std::string& scratch_dir) {
  const int w = spec.width, h = spec.height;
  if (spec.family == "demo") {
    Scene s = default_scene();
    s.width = w;
    s.height = h;
    return s;
  }
  if (spec.family == "foliage") return foliage_scene(12, w, h);
  if (spec.family == "bunny-grid") return bunny_grid(spec.quads, w, h);
  if (spec.family == "quads" || spec.family == "orbit") return quads_and_small(spec.quads, spec.small, w, h, false, true);
  if (spec.family == "interpenetrating") return interpenetrating_quads(spec.quads, w, h);
  if (spec.family == "coplanar") return coplanar_quads(spec.quads, spec.small, w, h);
  if (spec.family == "bunny") {
    require_file(kBunnyObj, "glmark2-data");
    return mesh_scene(kBunnyObj, {{"eye", {0.4, 0.5, 3.0}}, {"target", {0, 0, 0}}, {"fov_y_deg", 45}, {"near", 0.5}, {"far", 10}},
                      {{"color", {0.85, 0.65, 0.45}}, {"alpha", 0.4}, {"specular", 0.3}, {"shininess", 40}},
                      nlohmann::json::array({{{"type", "directional"}, {"direction", {-0.3, -0.6, -1}}}}), spec);
  }
  if (spec.family == "suzanne") {
    // The package ships monkey.obj without the monkey.mtl it names; strata's loader rejects a
    // missing material library, so the bench loads a copy without the material lines.
    require_file(kSuzanneObj, "python-kivy-examples");
    std::istringstream in(read_text(kSuzanneObj));
    fs::create_directories(scratch_dir);
    // absolute: the scene text names the mesh, resolved against its own (other) base folder
    std::string copy = fs::absolute(fs::path(scratch_dir) / "suzanne.obj").string();
    std::ofstream out(copy);
    for (std::string line; std::getline(in, line);)
      if (line.rfind("mtllib", 0) != 0 && line.rfind("usemtl", 0) != 0) out << line << "\n";
    out.close();
    if (!out) throw Error(copy + ": cannot write the file");
    return mesh_scene(copy, {{"eye", {0.6, 0.4, 3.6}}, {"target", {0, 0, 0}}, {"fov_y_deg", 45}, {"near", 0.5}, {"far", 10}},
                      {{"model", "unlit"}, {"color", {0.9, 0.55, 0.2}}, {"alpha", 0.45}}, nullptr, spec);
  }
  if (spec.family == "cornell") {
    require_file(kCornellObj, "python3-tinyobjloader");
    // The classic Cornell box camera, looking into the open side; the MTL's colours, unlit.
    return mesh_scene(kCornellObj,
                      {{"eye", {278, 273, -800}}, {"target", {278, 273, 0}}, {"fov_y_deg", 39.3}, {"near", 10}, {"far", 3000}},
                      {{"model", "unlit"}, {"alpha", 0.5}}, nullptr, spec);
  }
  if (spec.reflection()) {
    std::string path = (fs::path(examples_dir) / (spec.family + ".json")).string();
    Scene s;
    if (spec.object_scale != 1.0f) {
      // The reflective ball, scaled about its base on the floor.
      nlohmann::json j = nlohmann::json::parse(read_text(path), nullptr, true, true);
      bool found = false;
      for (auto& o : j.at("objects"))
        if (o.value("name", "") == "chrome ball") {
          auto t = o.value("transform", nlohmann::json::object());
          std::vector<double> tr = t.value("translate", std::vector<double>{0, 0, 0});
          t["translate"] = {tr[0], tr[1] * spec.object_scale, tr[2]};
          t["scale"] = spec.object_scale;
          o["transform"] = t;
          found = true;
        }
      if (!found) throw Error(path + ": no object named 'chrome ball' to scale");
      s = parse_scene(j.dump(2), path, fs::path(path).parent_path().string());
    } else {
      s = load_scene(path);
    }
    if (w > 0) s.width = w;
    if (h > 0) s.height = h;
    return s;
  }
  throw Error("unknown scene family '" + spec.family + "'");
}

void resample_environment(Context& ctx, Scene& scene, const SceneSpec& spec) {
  if (spec.env_kind.empty()) return;
  if (!scene.environment.present || scene.environment.dynamic)
    throw Error(spec.key() + ": the scene has no static environment map to resample");
  EnvironmentMap::Kind kind = spec.env_kind == "latlong" ? EnvironmentMap::LatLong
                              : spec.env_kind == "cube"  ? EnvironmentMap::Cube
                              : spec.env_kind == "sphere" ? EnvironmentMap::Sphere
                                                          : throw Error("unknown environment map kind '" + spec.env_kind + "'");
  int h = kind == EnvironmentMap::LatLong ? std::max(1, spec.env_size / 2) : spec.env_size;
  scene.environment.map = convert_environment(ctx, scene.environment.map, kind, spec.env_size, h);
}

Camera view_camera(const SceneSpec& spec, const Camera& base, int view) {
  if (spec.family == "orbit") return orbit_camera(base, view, spec.views, 90.0f);
  return base;
}

}  // namespace strata::bench
