// strata — command-line front end: render, methods, devices.
#include <CLI/CLI.hpp>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unistd.h>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>

#include "strata/deep_image.hpp"
#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "strata/renderer.hpp"
#include "strata/scene.hpp"
#include "strata/version.hpp"

namespace {

// How much the CLI says besides errors: -q nothing but errors; -v also progress (on a terminal)
// and a kernel build failure's log.
enum class Verbosity { Quiet, Normal, Verbose };
Verbosity verbosity = Verbosity::Normal;

// Progress of long work with -v: one line on stderr, redrawn in place and erased when done. Only
// when stderr is a terminal, never in logs, pipes or tests.
class Progress {
 public:
  Progress() : on_(verbosity == Verbosity::Verbose && ::isatty(STDERR_FILENO) == 1) {
    const char* term = std::getenv("TERM");
    if (term && std::string(term) == "dumb") on_ = false;
  }
  ~Progress() { clear(); }
  void show(const std::string& what) {
    if (!on_) return;
    std::fprintf(stderr, "\r\033[Kstrata: %s", what.c_str());
    std::fflush(stderr);
    shown_ = true;
  }
  void clear() {
    if (!shown_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    shown_ = false;
  }

 private:
  bool on_ = false, shown_ = false;
};

// The image formats OpenImageIO can write here, by their usual extension (".exr, .tif, ...").
std::string writable_formats() {
  std::string formats, extensions;
  OIIO::getattribute("output_format_list", formats);
  OIIO::getattribute("extension_list", extensions);  // "openexr:exr,sxr;tiff:tif,tiff;..."
  std::string out;
  std::stringstream fs(formats);
  for (std::string f; std::getline(fs, f, ',');) {
    if (f == "null" || f == "term") continue;  // not image files
    std::stringstream es(extensions);
    for (std::string entry; std::getline(es, entry, ';');) {
      size_t colon = entry.find(':');
      if (colon == std::string::npos || entry.substr(0, colon) != f) continue;
      std::string first = entry.substr(colon + 1, entry.find(',', colon) - colon - 1);
      out += (out.empty() ? "." : ", .") + first;
    }
  }
  return out.empty() ? ".exr, .png" : out;
}

using Summary = strata::TimeSummary;
using strata::summarize;

void parse_size(const std::string& s, int& w, int& h) {
  std::smatch m;
  static const std::regex re(R"(^(\d{1,5})[xX](\d{1,5})$)");
  if (!std::regex_match(s, m, re)) throw strata::Error("--size '" + s + "': expected WxH, e.g. 1024x768");
  w = std::stoi(m[1]);
  h = std::stoi(m[2]);
  if (w < 1 || h < 1 || w > strata::max_image_side || h > strata::max_image_side)
    throw strata::Error("--size '" + s + "': width and height must be 1.." + std::to_string(strata::max_image_side));
}

// Whether the frame shows reflections (mirrors, or environment-mapped materials), whose
// reference is the ray tracer rather than the exact composite.
bool reflects(const strata::Scene& scene, const strata::RenderOptions& opt) {
  bool env_mapped = scene.environment.present &&
                    std::any_of(scene.materials.begin(), scene.materials.end(),
                                [](const strata::Material& m) { return m.reflectivity > 0; });
  return (!scene.mirrors.empty() && opt.mirrors) || env_mapped;
}

// The file's folder exists and is writable (the file itself is not created).
void check_writable(const std::string& path) {
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw strata::Error(path + ": folder " + dir.string() + " does not exist");
  if (::access(dir.c_str(), W_OK) != 0) throw strata::Error(path + ": folder " + dir.string() + " is not writable");
}

nlohmann::json stats_json(const strata::FrameStats& s, const std::vector<double>& frame_ms, const strata::Context& ctx,
                          const strata::Renderer& r, double warmup_ms, const std::string& scene) {
  nlohmann::json j;
  Summary ms = summarize(frame_ms);
  j["scene"] = scene;
  j["method"] = s.method;
  j["device"] = s.device;
  j["driver"] = ctx.device().driver;
  j["width"] = s.width;
  j["height"] = s.height;
  j["samples"] = s.samples;
  j["multisample_pass"] = s.multisample_pass;
  j["multisample_fallback"] = s.multisample_fallback;
  j["triangles"] = s.triangles;
  j["setup_triangles"] = s.setup_triangles;
  j["clipped"] = s.clipped;
  j["culled"] = s.culled;
  j["degenerate"] = s.degenerate;
  j["nan"] = s.nan;
  j["bin_entries"] = s.bin_entries;
  j["fragments"] = s.fragments;
  j["max_depth_complexity"] = s.max_depth_complexity;
  j["mean_depth_complexity"] = s.mean_depth_complexity;
  j["passes"] = s.passes;
  j["layers"] = s.layers;
  j["reflection_passes"] = s.reflection_passes;
  j["reflection_levels"] = s.reflection_levels;
  j["tile_slots"] = s.tile_slots;
  j["fragment_bytes"] = s.fragment_bytes;
  j["bytes_per_fragment"] = s.fragments ? double(s.fragment_bytes) / double(s.fragments) : 0.0;
  if (s.method == "bsp")
    j["bsp"] = {{"build_ms", s.bsp_build_ms}, {"nodes", s.bsp_nodes}, {"splits", s.bsp_splits},
                {"depth", s.bsp_depth}, {"pieces", s.bsp_pieces}};
  j["repeats"] = frame_ms.size();
  j["ms"] = {{"median", ms.median}, {"min", ms.min}, {"max", ms.max}};
  j["ms_all"] = frame_ms;
  j["fragments_per_second"] = ms.median > 0 ? double(s.fragments) / (ms.median * 1e-3) : 0.0;
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& st : s.stages) stages[st.name] = {{"ms", st.ms}, {"launches", st.launches}};
  j["stages_last_frame"] = stages;
  j["one_time"] = {{"program_build_ms", ctx.program_build_ms()},
                   {"scene_upload_ms", r.upload_ms()},
                   {"warmup_frame_ms", warmup_ms}};
  // what the last timed frame redid (zero at steady state: the timed frames reuse everything)
  j["last_frame_one_time_work"] = {{"program_builds", s.program_builds},
                                   {"scene_upload_bytes", s.scene_upload_bytes},
                                   {"key_rank_ms", s.key_rank_ms},
                                   {"bsp_built", s.bsp_built},
                                   {"environment_rendered", s.environment_rendered}};
  j["readback_ms"] = s.readback_ms;
  j["device_bytes"] = s.device_bytes;
  j["texture_bytes"] = s.texture_bytes;
  return j;
}

// Where `render` writes the image when no -o is given.
constexpr const char* kDefaultOutput = "strata.png";

struct RenderArgs {
  std::string scene, size, out, stats, device, budget, deep, layers_out;
  // the library's names (strata/types.hpp), parsed by run_render
  std::string method = "abuffer";  // a transparency compositor's default: its exact method
  std::string pattern = strata::to_string(strata::RenderOptions{}.pattern);
  std::string moments = strata::to_string(strata::RenderOptions{}.moments);
  std::string reflections = strata::to_string(strata::RenderOptions{}.reflections);
  std::string envmap;  // as loaded
  strata::LoadOptions load;  // --camera, --environment, --allow-empty
  strata::RenderOptions options;
  int repeat = 1;
  bool reference = true;
  bool no_image = false;
};

// `parse` of a flag's value; its error names the flag.
template <typename Parse>
auto parse_flag(const char* flag, const std::string& value, Parse parse) {
  try {
    return parse(value);
  } catch (const strata::Error& e) {
    throw strata::Error(std::string(flag) + ": " + e.what(), e.kind());
  }
}

// "512M", "2G", "65536": bytes.
uint64_t parse_bytes(const std::string& s) {
  std::smatch m;
  static const std::regex re(R"(^(\d{1,15})([kKmMgG]?)$)");
  if (!std::regex_match(s, m, re)) throw strata::Error("--memory-budget '" + s + "': expected bytes, e.g. 512M or 2G");
  uint64_t v = std::stoull(m[1]);
  switch (m[2].str().empty() ? ' ' : char(std::tolower(m[2].str()[0]))) {
    case 'k': return v << 10;
    case 'm': return v << 20;
    case 'g': return v << 30;
    default: return v;
  }
}

int run_render(RenderArgs a) {
  if (a.out == "-")
    throw strata::Error("-o -: writing the image to standard output is not supported; give a file, e.g. -o out.png");
  if (!a.out.empty() && a.no_image) throw strata::Error("-o and --no-image exclude each other");
  const bool default_output = a.out.empty() && !a.no_image;
  if (default_output) a.out = kDefaultOutput;
  const bool quiet = verbosity == Verbosity::Quiet;
  const std::string& out = a.out;
  const std::string& stats_path = a.stats;
  const int repeat = a.repeat;
  // --size before loading: a camera framed on a mesh file fits the image it is rendered to
  if (!a.size.empty()) parse_size(a.size, a.load.width, a.load.height);
  // the demo scene is default_scene(), loaded with the options (it takes --environment too)
  strata::Scene scene = a.scene.empty()
                            ? strata::parse_scene(strata::default_scene_json(), "<default scene>", "", a.load)
                            : strata::load_scene(a.scene, a.load);
  strata::RenderOptions opt = a.options;
  opt.method = parse_flag("--method", a.method, strata::parse_method);
  opt.pattern = parse_flag("--pattern", a.pattern, strata::parse_stipple_pattern);
  opt.moments = parse_flag("--moments", a.moments, strata::parse_moment_set);
  opt.reflections = parse_flag("--reflections", a.reflections, strata::parse_reflection_mode);
  opt.envmap = parse_flag("--envmap", a.envmap, strata::parse_envmap_kind);
  if (!a.size.empty()) parse_size(a.size, opt.width, opt.height);
  if (!a.budget.empty()) opt.memory_budget = parse_bytes(a.budget);
  if (repeat < 1) throw strata::Error("--repeat must be at least 1");
  {
    const int n = opt.samples;
    if (n != 1 && n != 2 && n != 4 && n != 8 && n != 16)
      throw strata::Error("--samples " + std::to_string(n) + ": expected 1, 2, 4, 8 or 16");
    if (n > 1 && (!a.deep.empty() || !a.layers_out.empty()))
      throw strata::Error(std::string(a.deep.empty() ? "--layers-out" : "--deep") +
                          " writes one sample position's fragments: use it with --samples 1");
  }
  // fail before rendering if an output can't be written, without creating anything
  if (!out.empty()) {
    check_writable(out);
    strata::check_image_format(out);
  }
  if (!stats_path.empty()) check_writable(stats_path);
  if (!a.deep.empty()) check_writable(a.deep);

  Progress progress;
  progress.show("opening the device and uploading the scene");
  strata::Context ctx(a.device);
  strata::Renderer renderer(ctx, scene);
  progress.show("building the kernels and rendering the warm-up frame");
  strata::Frame warm = renderer.render(opt);  // untimed: first launches pay one-time costs
  std::vector<double> times;
  strata::Frame f;
  for (int i = 0; i < repeat; ++i) {
    if (repeat > 1) progress.show("frame " + std::to_string(i + 1) + " of " + std::to_string(repeat));
    f = renderer.render(opt);
    times.push_back(f.stats.frame_ms);
  }
  progress.clear();
  // -q: nothing on stdout (the summary and the "wrote" lines); errors still on stderr
  auto say = [quiet](const char* fmt, auto... args) {
    if (!quiet) std::printf(fmt, args...);
  };
  Summary ms = summarize(times);
  const auto& s = f.stats;
  say("strata render: %s, method %s, %dx%d on %s (%s)\n", scene.source.c_str(), s.method.c_str(), s.width,
              s.height, s.device.c_str(), ctx.device().driver.c_str());
  if (s.samples > 1 && s.multisample_pass)
    say("  %d samples per pixel, multisample: one pass, shaded once per pixel (a fragment is a triangle's pixel%s)\n",
        s.samples, s.fragment_bytes > 0 ? "; tiles of more than 256 triangles count their last sample's" : "");
  else if (s.samples > 1)
    say("  %d samples per pixel, one render each%s (the counts below are summed over them)\n", s.samples,
        s.multisample_fallback ? " (a crowded tile exceeded the memory budget: the one-pass multisample raster gave up)" : "");
  say("  triangles %u -> %u after setup (clipped %u, culled %u, degenerate %u, nan %u), %llu bin entries\n",
              s.triangles, s.setup_triangles, s.clipped, s.culled, s.degenerate, s.nan,
              static_cast<unsigned long long>(s.bin_entries));
  say("  fragments %llu, depth complexity max %u mean %.2f, passes %u, layers %u, device memory %.1f MB\n",
              static_cast<unsigned long long>(s.fragments), s.max_depth_complexity, s.mean_depth_complexity, s.passes,
              s.layers, double(s.device_bytes) / 1e6);
  say("  frame ms: median %.3f, min %.3f, max %.3f over %d repeats (%.1f M fragments/s)\n", ms.median, ms.min,
              ms.max, repeat, ms.median > 0 ? double(s.fragments) / (ms.median * 1e3) : 0.0);
  if (s.texture_bytes > 0)
    say("  textures %.1f MB with their mip levels and texture coordinates (in the device memory above)\n",
        double(s.texture_bytes) / 1e6);
  if (s.method == "bsp")
    say("  bsp tree (built once, %.1f ms): %u nodes, %u splits, depth %u, %u pieces\n", s.bsp_build_ms,
                s.bsp_nodes, s.bsp_splits, s.bsp_depth, s.bsp_pieces);
  say("  stages (last frame):");
  for (const auto& st : s.stages) say(" %s %.3f ms;", st.name.c_str(), st.ms);
  say("\n  one-time: program build %.0f ms, scene upload %.1f ms, warm-up frame %.1f ms; read-back %.1f ms\n",
              ctx.program_build_ms(), renderer.upload_ms(), warm.stats.frame_ms, s.readback_ms);
  nlohmann::json error_json;
  strata::Fragments fragments;  // every fragment of the frame, when something below needs them
  bool reflecting = reflects(scene, opt);
  bool traced = opt.reflections == strata::ReflectionMode::raytrace;
  bool need_fragments = (a.reference && !traced && !reflecting && opt.samples == 1) || !a.deep.empty() ||
                        !a.layers_out.empty();
  if (need_fragments) {
    progress.show("reading every fragment back");
    fragments = renderer.fragments(opt);
  }
  // Accuracy against the reference: the ray-traced image for a scene with mirrors rendered by
  // rasterization, otherwise every fragment composited in key order in float64. A ray-traced
  // frame is itself the reference.
  bool mirrored = reflecting && !traced;
  if (a.reference && !traced) {
    strata::Image ref;
    std::string what;
    progress.show(mirrored ? "ray-traced reference" : "exact reference (float64 composite)");
    if (mirrored) {
      strata::RenderOptions ro = opt;
      ro.reflections = strata::ReflectionMode::raytrace;
      ref = renderer.render(ro).image;
      what = "ray-traced reference (" + std::to_string(ro.reflection_depth) + " bounces" +
             (opt.samples > 1 ? ", " + std::to_string(opt.samples) + " samples)" : std::string(")"));
    } else if (opt.samples > 1) {  // the same sample positions, each exact, averaged
      ref = strata::exact_reference(renderer, opt);
      what = "exact composite (float64, key order, " + std::to_string(opt.samples) + " samples)";
    } else {
      ref = strata::composite_exact(fragments, scene.background);
      what = "exact composite (float64, key order)";
    }
    progress.clear();
    strata::ImageError e = strata::image_error(f.image, ref);
    say("  accuracy against the %s: RMSE %.5f, PSNR %.2f dB, max abs %.4f, %.2f%% of pixels off by more than "
                "1/255\n",
                what.c_str(), e.rmse, e.psnr_db, e.max_abs, 100.0 * e.over_1_255);
    error_json = {{"reference", what},
                  {"rmse", e.rmse},
                  {"psnr_db", std::isfinite(e.psnr_db) ? nlohmann::json(e.psnr_db) : nlohmann::json("inf")},
                  {"max_abs", e.max_abs},
                  {"fraction_over_1_255", e.over_1_255}};
  }
  if (!a.deep.empty()) {
    strata::write_deep_exr(fragments, a.deep);
    say("  wrote %s (deep: every fragment, sorted by depth)\n", a.deep.c_str());
  }
  if (!a.layers_out.empty()) {
    int n = strata::write_layer_images(fragments, a.layers_out, opt.layers);
    say("  wrote %d depth layers to %s/\n", n, a.layers_out.c_str());
  }
  if (!out.empty()) {
    if (default_output && !quiet) std::fprintf(stderr, "strata: no -o given: writing %s\n", kDefaultOutput);
    strata::write_image(f.image, out);
    say("  wrote %s\n", out.c_str());
  }
  if (!stats_path.empty()) {
    std::ofstream js(stats_path);
    if (!js) throw strata::Error(stats_path + ": cannot open for writing");
    nlohmann::json j = stats_json(s, times, ctx, renderer, warm.stats.frame_ms, scene.source);
    if (!error_json.is_null()) j["error"] = error_json;
    js << j.dump(2) << "\n";
    say("  wrote %s\n", stats_path.c_str());
  }
  return 0;
}

// The subcommand named on the command line (the first word that is neither an option nor the
// value of the global --device), or "" when there is none.
std::string named_command(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--") return i + 1 < argc ? argv[i + 1] : "";
    if (a == "--device") {
      ++i;
      continue;
    }
    if (!a.empty() && a[0] == '-') continue;
    return a;
  }
  return "";
}

// A kernel build failure's message is its first line, then the build log: the log only with -v.
std::string error_text(const std::string& what) {
  size_t nl = what.find('\n');
  if (nl == std::string::npos || verbosity == Verbosity::Verbose) return what;
  return what.substr(0, nl) + " (run with -v for the build log)";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"strata " + std::string(strata::version()) +
               ": transparency and reflection on CPUs through OpenCL.\n"
               "Commands: render (the default method abuffer is exact), methods, devices; "
               "`strata COMMAND --help` for each."};
  app.require_subcommand(1);
  app.fallthrough();  // -q, -v and --device also after the command
  app.set_version_flag("--version", std::string("strata ") + strata::version(), "print the version and exit");
  std::string device;
  app.add_option("--device", device,
                 "OpenCL device: P:D (see `strata devices`) or a name substring (default: $STRATA_DEVICE, else "
                 "PoCL's CPU device)");
  bool quiet = false, verbose = false;
  auto* q = app.add_flag("-q,--quiet", quiet, "print nothing but errors: no summary, no notes (default: off)");
  app.add_flag("-v,--verbose", verbose,
               "also show progress on a terminal (stderr) (default: off; STRATA_KERNEL_BUILD_LOG=1 prints the "
               "kernel program's build log)")
      ->excludes(q);

  auto* render = app.add_subcommand("render", "render a scene (the built-in demo scene when none is given)");
  RenderArgs ra;
  const std::string formats = writable_formats();
  render->add_option("scene", ra.scene,
                     "scene file: JSON (docs/scene-format.md), or a glTF (.gltf, .glb), OBJ or other mesh file "
                     "rendered as a scene (default: the built-in demo scene)");
  render->add_option("--camera", ra.load.camera,
                     "glTF and mesh files (also a JSON scene's \"scene\" file): view from this camera, its index or "
                     "node name (default: the JSON scene's camera, else the file's first, else one framed on the "
                     "scene)");
  render->add_option("--environment", ra.load.environment,
                     "give the scene this environment map, an equirectangular .exr or .hdr (as the JSON key "
                     "environment.latlong), replacing its own (default: the scene's)");
  render->add_flag("--allow-empty", ra.load.allow_empty,
                   "render a scene with nothing to draw instead of failing (default: off)");
  render->add_option("--device", device, "OpenCL device, as the global --device (default: as there)");
  render->add_option("--method", ra.method,
                     "method name, one of `strata methods` (default: abuffer, the exact composite)");
  render->add_option("--layers", ra.options.layers,
                     "peel, peel-classic: at most N passes; dual-peel: at most N layers; kbuffer: K, fragments "
                     "kept per pixel, at most 8; also caps --layers-out (default: 0 = until done; kbuffer 4)");
  render->add_option("--tolerance", ra.options.tolerance,
                     "peel, peel-classic: stop once every pixel's remaining transmittance is below T; "
                     "scenes with mirrors: render no reflection whose weight is below T (default: 0 = off)");
  render->add_option("--pattern", ra.pattern,
                     "stipple: checker, bayer4, bayer8 or random (default: bayer4)");
  render->add_option("--moments", ra.moments,
                     "mboit: 4 or 8 power moments of depth, or trig3, 3 trigonometric moments (default: 4)");
  render->add_option("--mboit-bias", ra.options.mboit_bias,
                     "mboit: the moment bias, in [0, 1] (default: 0 = the moment set's: 5e-7 for 4, 1e-6 for 8 "
                     "and trig3)");
  render->add_option("--mboit-overestimation", ra.options.mboit_overestimation,
                     "mboit: the share of a fragment's own absorbance counted in front of it, in [0, 1] "
                     "(default: 0.25)");
  render->add_option("--memory-budget", ra.budget,
                     "abuffer, sorted, convex, bsp: most bytes of fragment storage, e.g. 256M or 2G (default: no "
                     "limit)");
  render->add_option("--deep", ra.deep,
                     "also write every fragment as an OpenEXR deep image, sorted by depth (default: none)");
  render->add_option("--layers-out", ra.layers_out,
                     "also write the depth layers, one EXR each: DIR/layer-001.exr, ... (default: none)");
  render->add_option("--samples", ra.options.samples,
                     "anti-aliasing: sample positions a pixel (the standard D3D/Vulkan patterns), coverage and "
                     "compositing per sample, averaged: 1, 2, 4, 8 or 16 (default: 1)");
  render->add_flag("--sample-shading", ra.options.sample_shading,
                   "with --samples: shade every sample at its own position (the frame rendered once per sample) "
                   "instead of once per pixel at its centre (default: off, multisample)");
  render->add_option("--size", ra.size, "image size WxH, e.g. 1024x768 (default: the scene's image size)");
  render->add_option("-o,--output", ra.out,
                     "output image, format by extension, any OpenImageIO writes: " + formats +
                         "; .exr .hdr .tif: float linear premultiplied, others 8-bit sRGB straight alpha; "
                         "not - (default: " + kDefaultOutput + ")");
  render->add_flag("--no-image", ra.no_image, "render and measure, write no image (default: off)");
  render->add_option("--stats", ra.stats, "write the statistics as JSON to this file (default: none)");
  render->add_option("--repeat", ra.repeat, "timed frames after one untimed warm-up, at least 1 (default: 1)");
  render->add_option("--reflections", ra.reflections,
                     "raster (the method, mirrors included) or raytrace (the ray-traced reference) "
                     "(default: raster)");
  render->add_option("--reflection-depth", ra.options.reflection_depth,
                     "mirror levels in the raster, reflection bounces in the ray tracer (default: 4)");
  render->add_option("--raytrace-samples", ra.options.raytrace_samples,
                     "the ray tracer's GGX rays at a primary ray's first rough hit (default: 256)")
      ->check(CLI::Range(1, 1 << 20));
  render->add_option("--raytrace-seed", ra.options.raytrace_seed,
                     "the seed of the ray tracer's per-pixel sample rotations (default: 0)");
  render->add_option("--envmap", ra.envmap,
                     "scenes with an environment: the map's parameterization for sampling: latlong, cube or sphere "
                     "(default: as loaded)");
  render->add_option("--envmap-size", ra.options.envmap_size,
                     "resample the sampled environment map to this width (cube face, lat-long width, sphere side) "
                     "(default: 0 = as loaded)");
  bool no_envmap_box = false;
  render->add_flag("--no-envmap-box", no_envmap_box,
                   "look environment maps up by direction alone, ignoring the scene's box (shows the parallax error) "
                   "(default: off)");
  bool no_stencil = false;
  render->add_flag("--no-stencil", no_stencil,
                   "mirrors: render the reflection without the stencil mask (shows reflections outside the mirror) "
                   "(default: off)");
  bool no_reference = false;
  render->add_flag("--no-reference", no_reference,
                   "skip the accuracy measurement against the exact reference (a fragment pass and a host sort) "
                   "(default: off)");

  app.add_subcommand("methods", "list the rendering methods");
  app.add_subcommand("devices", "list OpenCL devices");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // one line, like every other error, pointing at the help that lists the option; exit 2
    std::string command = named_command(argc, argv);
    bool known = command == "render" || command == "methods" || command == "devices";
    if (command.empty())
      std::fprintf(stderr, "strata: a command is required: render, methods or devices (see strata --help)\n");
    else if (!known)
      std::fprintf(stderr, "strata: unknown command '%s' (commands: render, methods, devices; see strata --help)\n",
                   command.c_str());
    else
      std::fprintf(stderr, "strata: %s (see strata %s --help)\n", e.what(), command.c_str());
    return 2;
  }
  verbosity = quiet ? Verbosity::Quiet : verbose ? Verbosity::Verbose : Verbosity::Normal;
  try {
    if (render->parsed()) {
      ra.device = device;
      ra.reference = !no_reference;
      ra.options.stencil = !no_stencil;
      ra.options.envmap_box = !no_envmap_box;
      return run_render(ra);
    }
    if (app.got_subcommand("methods")) {
      for (const auto& m : strata::methods()) std::printf("%-14s %s\n", m.name.c_str(), m.summary.c_str());
      return 0;
    }
    if (app.got_subcommand("devices")) {
      for (const auto& d : strata::list_devices())
        std::printf("%d:%d  %s  [%s, %s, %u compute units, %.1f GiB]  %s\n", d.platform_index, d.device_index,
                    d.name.c_str(), d.type.c_str(), d.version.c_str(), d.compute_units,
                    double(d.global_memory) / double(1ull << 30), d.platform.c_str());
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata: %s\n", error_text(e.what()).c_str());
    return 1;
  }
  return 0;
}
