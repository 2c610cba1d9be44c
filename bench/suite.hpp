// strata-bench — the table of runs: every benchmark run described once by its scene, its
// method and the method's parameters. The suites (smoke, quick, full), the run loop, the
// shards and the tests all read this one table.
#pragma once

#include <string>
#include <vector>

#include "strata/renderer.hpp"
#include "strata/scene.hpp"

namespace strata::bench {

// What a run sweeps, i.e. which chart it feeds (docs/benchmark.md, "Groups").
//   methods            every method and parameter on one scene: error against time, the Pareto frontier
//   resolution         time against image size
//   triangles          time against the number of small triangles
//   depth              time against the number of overlapping quads (depth complexity)
//   envmap-resolution  reflection error against the environment map's size
//   object-size        reflection error against the reflective object's size
struct SceneSpec {
  // "quads" (quads + small triangles), "interpenetrating", "coplanar", "orbit" (quads seen along
  // a camera path), "bunny", "suzanne", "cornell", "bunny-grid" (`quads` unlit bunnies in 8
  // colours, bench::bunny_grid: 1 is the plain bunny, 16 is 1.1M triangles), "demo"
  // (strata::default_scene), "foliage"
  // (alpha-tested cards and a textured glass, bench::foliage_scene), or an example scene: "planar-mirror",
  // "cube-envmap", "sphere-envmap", "dynamic-envmap", "glass-and-mirrors", "facing-mirrors",
  // "glass-envmap".
  std::string family;
  int quads = 0;  // quads: large quads; interpenetrating: quads; coplanar: depths
  int small = 0;  // quads: small triangles; coplanar: quads per depth
  int width = 0;
  int height = 0;
  int views = 1;            // camera positions (orbit: frames along the path)
  float object_scale = 1;   // dynamic-envmap: the reflective ball's scale
  int reflection_depth = -1;  // scenes with mirrors: RenderOptions::reflection_depth (-1: its default)
  bool textured = false;      // every material textured (bench::texture_everything), else as built
  // Reflection scenes with a static map: the map the raster samples, resampled on the device to
  // this parameterization and size ("" and 0: as loaded; the reference always traces the loaded map).
  std::string env_kind;
  int env_size = 0;

  bool reflection() const;  // error against the ray tracer, else against abuffer
  bool unlit() const;       // every material unlit: the GL and CPU baselines draw the same colours
  // Names the geometry, size and views (not the map resampling): runs with one key share the
  // reference images.
  std::string key() const;
  // Names what the renderer is built from: the key plus the map resampling.
  std::string instance_key() const;
};

struct RunSpec {
  std::string group;
  SceneSpec scene;
  // A strata method (strata::methods()), or a baseline: "llvmpipe-peel" (classic depth
  // peeling in OpenGL on Mesa llvmpipe) or "cpu-exact" (single-threaded C++: every fragment
  // rasterized, sorted per pixel by the key, composited).
  std::string method;
  int layers = 0;            // peel, peel-classic, dual-peel, llvmpipe-peel: passes; kbuffer: K
  std::string pattern;       // stipple
  std::string moments;       // mboit: "4", "8" or "trig3" (RenderOptions::moments; "": its default)
  float tolerance = 0;       // peel
  bool stencil = true;       // planar mirrors
  std::string envmap;        // reflection scenes: RenderOptions::envmap
  // The kernels' row width (8 or 16 lanes, strata::Context's row_width); 0: the device's own
  // (DeviceInfo::row_width). The "row-width" group runs its scenes at both, in one run.
  int row_width = 0;
  int repeats = 5;

  bool baseline() const {
    return method == "llvmpipe-peel" || method == "cpu-exact" || method == "embree-allhits" ||
           method == "llvmpipe-linked-list" || method == "llvmpipe-wboit";
  }
  std::string label() const;  // the method with its parameters, e.g. "peel 8", "stipple bayer4", "abuffer w16"
  std::string id() const;     // unique in a suite: "<group>/<scene key>/<label>"
  // The swept value of the run's group (pixels, triangles, quads, map size, object scale; the
  // method group: the layers/K, 0 otherwise).
  double x() const;
  RenderOptions options() const;
};

// The suites: "smoke" (a few seconds, for the test), "quick" (under ~10 minutes on 2 cores),
// "full". Throws strata::Error naming the suite if it is unknown.
std::vector<RunSpec> suite(const std::string& name, int repeats_override = 0);
const std::vector<std::string>& suite_names();

// The runs of shard K of N (1-based): run i belongs to shard (i mod N) + 1, so shards are disjoint,
// cover the suite and keep its order. Throws strata::Error unless 1 <= K <= N.
std::vector<size_t> shard_indices(size_t runs, int k, int n);

// Builds the scene of a spec. Meshes are loaded through strata's scene loader with a JSON text
// that references the installed file; `scratch_dir` receives the cleaned copy of an OBJ whose
// material library is missing (Suzanne). Example scenes are read from `examples_dir`.
// Throws strata::Error naming the file when a mesh or example is missing.
Scene make_scene(const SceneSpec& spec, const std::string& examples_dir, const std::string& scratch_dir);

// Replaces a static environment map by its resampling to spec.env_kind at spec.env_size (a
// lat-long map is env_size × env_size/2), converted on the device; nothing without env_kind.
void resample_environment(Context& ctx, Scene& scene, const SceneSpec& spec);

// The camera of view `view` (the orbit's frames; the scene's own camera otherwise).
Camera view_camera(const SceneSpec& spec, const Camera& base, int view);

}  // namespace strata::bench
