// strata-raster-bench — the front-most-fragment pass against Mesa llvmpipe's single-layer render,
// and the transparency methods against the peers a user would pick instead of strata (llvmpipe
// depth peeling, Embree all hits, llvmpipe linked lists and WBOIT), on the same triangles, same
// camera, same resolution, timed the same way in the same run (docs/benchmark.md).
//
//   strata-raster-bench [--repeat R] [--size WxH] [--json FILE] [--methods M1,M2,...] [--no-opaque]
//                       [--baselines B1,B2,...] [--no-baseline] [--no-meshes] [--stages]
//                       (--help: every option and its default)
//
// Usage errors (an unknown option, a repeat that is not a number from 1, a bad size, an unknown
// method or baseline) exit with 2 and one line on stderr; failures while running with 1, and so
// does an exact baseline's image that disagrees with strata's abuffer (after the whole run).
// --methods limits the transparency part to the listed methods ("peel-8" is peel --layers 8,
// "kbuffer-4" kbuffer --layers 4); --no-opaque skips the front-most-layer part; --baselines picks
// from llvmpipe-peel, embree, llvmpipe-ll, llvmpipe-wboit (default all), --no-baseline none;
// --no-meshes skips the bunny, the largest mesh and the mesh series; --stages prints each
// transparency method's per-stage device times (medians).
//
// Scenes: 64 large overlapping quads, 4000 small triangles (~18 pixels each), and both together;
// for transparency also the bunny and the bunny x16 (testsupport/mesh_scenes.hpp), and the mesh
// series from Suzanne split once (15,744 triangles) to the bunny x16 (1,114,656).
// strata runs the opaque method with unlit materials (llvmpipe draws flat per-vertex colour) and
// again with Phong shading for reference. Times are medians over R repeats after a warm-up, with
// min and max (the baselines: max(3, R/3) repeats); strata's frame is camera to finished image in
// device memory, llvmpipe's is clear + draw (+ resolve) + glFinish, Embree's rays to finished
// image in host memory (the BVH built once, reported apart).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "embree_allhits.hpp"
#include "generated_scenes.hpp"
#include "gl_baseline.hpp"
#include "mesh_scenes.hpp"
#include "runtime.hpp"
#include "streaming_bound.hpp"
#include "strata/error.hpp"
#include "strata/renderer.hpp"

namespace {

using Stats = strata::TimeSummary;
using strata::summarize;

// A baseline's image against strata's: per pixel the largest difference of the four premultiplied
// channels. `tie` (optional): pixels where two fragments lie at exactly equal depth — in the
// baseline's own depth, or in strata's (its fragments' keys), which may round two near depths to
// one — whose order (and so colour) the two may legitimately choose differently. `count` (optional,
// with strata's): each pixel's fragment count, to tell coverage differences from order ones.
struct ImageCheck {
  uint64_t pixels = 0, within_px = 0, tie_pixels = 0, tie_differ = 0, coverage_differ = 0, set_differ = 0,
           explained = 0;  // beyond 1/255 but at equal depth or with other triangles
  double within = 0, within_or_tie = 0, max_abs = 0;
  bool pass() const { return within_or_tie >= 0.999; }
  // The compositing alone: pixels whose triangles are the same as strata's (where known) agree.
  double order_within() const { return pixels ? double(within_px + explained) / double(pixels) : 1.0; }
  bool order_pass() const { return order_within() >= 0.999; }
  nlohmann::json json(bool exact) const {
    nlohmann::json j = {{"tolerance", 1.0 / 255.0},           {"pixels", pixels},
                        {"fraction_within", within},          {"max_abs_error", max_abs},
                        {"equal_depth_pixels", tie_pixels},   {"equal_depth_pixels_differing", tie_differ},
                        {"fraction_within_or_equal_depth", within_or_tie}};
    if (exact) {
      j["pass"] = pass();
      j["differing_pixels_with_other_fragment_count"] = coverage_differ;
      j["differing_pixels_with_other_triangles"] = set_differ;
      j["fraction_within_or_equal_depth_or_other_triangles"] = order_within();
      j["order_pass"] = order_pass();
    }
    return j;
  }
};

struct StrataFragments {
  std::vector<uint8_t> tie;     // two fragments with the same depth bits
  std::vector<uint32_t> count;  // fragments
  std::vector<uint32_t> prims;  // pixel p's triangles, ascending: prims[offset[p] ..]
  std::vector<uint32_t> offset;
};

StrataFragments strata_fragments(strata::Renderer& r, int w, int h) {
  strata::RenderOptions o;
  o.width = w;
  o.height = h;
  strata::Fragments f = r.fragments(o);
  StrataFragments s;
  s.tie.assign(f.count.size(), 0);
  s.count = f.count;
  s.offset = f.offset;
  s.prims.resize(f.key.size());
  for (size_t p = 0; p < f.count.size(); ++p) {
    std::vector<uint32_t> d;
    for (uint32_t i = 0; i < f.count[p]; ++i) {
      d.push_back(uint32_t(f.key[f.offset[p] + i] >> 32));
      s.prims[f.offset[p] + i] = f.primitive_of_key[uint32_t(f.key[f.offset[p] + i])];
    }
    std::sort(d.begin(), d.end());
    s.tie[p] = std::adjacent_find(d.begin(), d.end()) != d.end();
    std::sort(s.prims.begin() + f.offset[p], s.prims.begin() + f.offset[p] + f.count[p]);
  }
  return s;
}

// hits (optional, with count): the baseline's triangles per pixel as EmbreeAllHits::Frame keeps them.
ImageCheck check_image(const std::vector<float>& a, const std::vector<float>& ref, const std::vector<uint8_t>* tie,
                       const StrataFragments* sf = nullptr, const std::vector<uint32_t>* count = nullptr,
                       const strata::bench::EmbreeAllHits::Frame* hits = nullptr) {
  ImageCheck c;
  c.pixels = ref.size() / 4;
  if (a.size() != ref.size()) return c;
  for (size_t p = 0; p < c.pixels; ++p) {
    double d = 0;
    for (size_t k = 0; k < 4; ++k) d = std::max(d, double(std::abs(a[4 * p + k] - ref[4 * p + k])));
    c.max_abs = std::max(c.max_abs, d);
    const bool ok = d <= 1.0 / 255.0, t = tie && ((*tie)[p] || (sf && sf->tie[p]));
    c.within_px += ok;
    c.tie_pixels += t;
    c.tie_differ += t && !ok;
    c.coverage_differ += !ok && sf && count && (*count)[p] != sf->count[p];
    bool other = false;
    if (!ok && sf && hits && !hits->offset.empty())
      other = hits->count[p] != sf->count[p] ||
              !std::equal(hits->prims.begin() + std::ptrdiff_t(hits->offset[p]),
                          hits->prims.begin() + std::ptrdiff_t(hits->offset[p] + hits->count[p]),
                          sf->prims.begin() + sf->offset[p]);
    c.set_differ += other;
    c.explained += !ok && (t || other);
  }
  c.within = c.pixels ? double(c.within_px) / double(c.pixels) : 1.0;
  c.within_or_tie = c.pixels ? double(c.within_px + c.tie_differ) / double(c.pixels) : 1.0;
  return c;
}

// Least-squares slope and intercept of y against x.
std::pair<double, double> fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = double(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double den = n * sxx - sx * sx;
  const double slope = den != 0 ? (n * sxy - sx * sy) / den : 0.0;
  return {slope, n > 0 ? (sy - slope * sx) / n : 0.0};
}

// The mesh scaling series: strata's abuffer and wboit on real meshes from ~16K to ~1.1M
// triangles, with the per-stage breakdown, a least-squares slope of time against triangles and
// the triangle rate of setup + binning (the setup.* and bin.* stages) and of the whole frame.
void run_mesh_series(strata::Context& ctx, int w, int h, int repeat, nlohmann::json& out) {
  std::printf("\nmesh series (unlit, alpha 0.35, %dx%d; ms medians of %d repeats; setup+bin = the setup.* and bin.* "
              "stages)\n",
              w, h, repeat);
  std::printf("%-14s %9s %-8s %9s %9s %9s %11s %12s %12s %12s\n", "mesh", "triangles", "method", "median", "min", "max",
              "setup+bin", "Mtri/s s+b", "Mtri/s e2e", "fragments");
  std::map<std::string, std::vector<double>> tris, med, sb;
  for (const auto& mc : strata::bench::mesh_series()) {
    strata::Scene s = strata::bench::make_mesh_scene(mc, w, h);
    strata::Renderer r(ctx, s);
    for (const char* method : {"abuffer", "wboit"}) {
      strata::RenderOptions o;
      o.method = strata::parse_method(method);
      r.render(o);  // warm-up
      std::vector<double> ms, setup_bin;
      std::map<std::string, std::vector<double>> stage_ms;
      strata::Frame f;
      for (int i = 0; i < repeat; ++i) {
        f = r.render(o);
        ms.push_back(f.stats.frame_ms);
        double sum = 0;
        for (auto& stg : f.stats.stages) {
          stage_ms[stg.name].push_back(stg.ms);
          if (stg.name.rfind("setup.", 0) == 0 || stg.name.rfind("bin.", 0) == 0) sum += stg.ms;
        }
        setup_bin.push_back(sum);
      }
      Stats st = summarize(ms), sbs = summarize(setup_bin);
      const double n = double(s.triangle_count());
      std::printf("%-14s %9u %-8s %9.2f %9.2f %9.2f %11.2f %12.1f %12.1f %12llu\n", s.source.c_str(), s.triangle_count(),
                  method, st.median, st.min, st.max, sbs.median, n / (sbs.median * 1e3), n / (st.median * 1e3),
                  (unsigned long long)f.stats.fragments);
      std::printf("%-14s   stages (median ms):", "");
      nlohmann::json sj = nlohmann::json::object();
      for (auto& [name, v] : stage_ms) {
        std::printf(" %s %.3f", name.c_str(), summarize(v).median);
        sj[name] = summarize(v).median;
      }
      std::printf("\n");
      tris[method].push_back(n);
      med[method].push_back(st.median);
      sb[method].push_back(sbs.median);
      out.push_back({{"mesh_series", s.source}, {"method", method}, {"triangles", s.triangle_count()},
                     {"fragments", f.stats.fragments}, {"max_depth_complexity", f.stats.max_depth_complexity},
                     {"ms", {{"median", st.median}, {"min", st.min}, {"max", st.max}, {"repeats", repeat}}},
                     {"setup_bin_ms", {{"median", sbs.median}, {"min", sbs.min}, {"max", sbs.max}}},
                     {"setup_bin_triangles_per_second", n / (sbs.median * 1e-3)},
                     {"end_to_end_triangles_per_second", n / (st.median * 1e-3)},
                     {"stage_medians_ms", sj}});
    }
  }
  for (const char* method : {"abuffer", "wboit"}) {
    std::vector<double> mtri;
    for (double t : tris[method]) mtri.push_back(t * 1e-6);
    auto [slope, icpt] = fit_line(mtri, med[method]);
    auto [sb_slope, sb_icpt] = fit_line(mtri, sb[method]);
    std::printf("%-8s least squares over the series: frame %.2f ms per million triangles (+ %.2f ms), setup+bin %.2f "
                "ms per million triangles (+ %.2f ms)\n",
                method, slope, icpt, sb_slope, sb_icpt);
    out.push_back({{"mesh_fit", method},
                   {"frame_ms_per_million_triangles", slope}, {"frame_intercept_ms", icpt},
                   {"setup_bin_ms_per_million_triangles", sb_slope}, {"setup_bin_intercept_ms", sb_icpt}});
  }
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 15, w = 1024, h = 768;
  std::string json_path, methods = "abuffer,peel,peel-8,dual-peel,kbuffer-4,wboit", size = "1024x768";
  std::string baselines = "llvmpipe-peel,embree,llvmpipe-ll,llvmpipe-wboit";
  bool no_opaque = false, no_baseline = false, stages = false, no_meshes = false;
  CLI::App app{"strata-raster-bench: the front-most-fragment pass and the transparency methods against Mesa "
               "llvmpipe and Embree on the same triangles (docs/benchmark.md)"};
  app.option_defaults()->always_capture_default();
  app.add_option("--repeat", repeat, "timed repeats after a warm-up")->check(CLI::Range(1, 100000));
  app.add_option("--size", size, "image size WxH")->check(CLI::Validator(
      [](std::string& s) -> std::string {
        int x = 0, y = 0;
        char tail = 0;
        if (std::sscanf(s.c_str(), "%dx%d%c", &x, &y, &tail) != 2 || x < 1 || y < 1 || x > 8192 || y > 8192)
          return "expected WxH with sides in 1..8192, e.g. 1024x768";
        return "";
      },
      "WxH"));
  app.add_option("--json", json_path, "also write the numbers to this JSON file (default: none)");
  app.add_option("--methods", methods,
                 "transparency methods, comma-separated; NAME-N is NAME with --layers N (peel-8, kbuffer-4)");
  app.add_flag("--no-opaque", no_opaque, "skip the front-most-layer part");
  app.add_option("--baselines", baselines,
                 "baselines of the transparency part, comma-separated, from llvmpipe-peel, embree, llvmpipe-ll, "
                 "llvmpipe-wboit (the opaque part's llvmpipe runs with any llvmpipe one)");
  app.add_flag("--no-baseline", no_baseline, "no baselines at all (as --baselines '')");
  app.add_flag("--no-meshes", no_meshes, "skip the mesh scenes (bunny and the largest mesh in the transparency part, "
                                         "and the mesh series)");
  app.add_flag("--stages", stages, "print each transparency method's per-stage device times (medians)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::fprintf(stderr, "strata-raster-bench: %s (see strata-raster-bench --help)\n", e.what());
    return 2;
  }
  std::sscanf(size.c_str(), "%dx%d", &w, &h);
  if (no_baseline) baselines.clear();
  std::vector<std::string> chosen;
  for (size_t b = 0; b < baselines.size();) {
    size_t e = std::min(baselines.find(',', b), baselines.size());
    std::string name = baselines.substr(b, e - b);
    if (name != "llvmpipe-peel" && name != "embree" && name != "llvmpipe-ll" && name != "llvmpipe-wboit") {
      std::fprintf(stderr,
                   "strata-raster-bench: --baselines: unknown baseline '%s' (known: llvmpipe-peel, embree, llvmpipe-ll, "
                   "llvmpipe-wboit)\n",
                   name.c_str());
      return 2;
    }
    chosen.push_back(name);
    b = e + 1;
  }
  auto use = [&](const char* name) { return std::find(chosen.begin(), chosen.end(), name) != chosen.end(); };
  const bool opaque = !no_opaque, meshes = !no_meshes;
  const bool baseline = use("llvmpipe-peel") || use("llvmpipe-ll") || use("llvmpipe-wboit");
  // the transparency methods: "name" or "name-N" for --layers N, each one strata knows
  std::vector<std::pair<std::string, int>> transparent;
  std::string known;
  for (const auto& m : strata::methods()) known += (known.empty() ? "" : ", ") + m.name;
  for (size_t b = 0; b <= methods.size();) {
    size_t e = std::min(methods.find(',', b), methods.size());
    std::string m = methods.substr(b, e - b);
    std::string given = m;
    size_t dash = m.find_last_of('-');
    int layers = 0;
    if (dash != std::string::npos && dash + 1 < m.size() &&
        m.find_first_not_of("0123456789", dash + 1) == std::string::npos) {
      layers = std::atoi(m.c_str() + dash + 1);
      m = m.substr(0, dash);
    }
    bool ok = std::any_of(strata::methods().begin(), strata::methods().end(),
                          [&](const strata::MethodInfo& mi) { return mi.name == m; });
    if (!ok) {
      std::fprintf(stderr, "strata-raster-bench: --methods: unknown method '%s' (known: %s; NAME-N for --layers N)\n",
                   given.c_str(), known.c_str());
      return 2;
    }
    transparent.push_back({m, layers});
    b = e + 1;
  }
  try {
    strata::Context ctx;
    std::string why;
    std::optional<strata::gl::Baseline> gl;
    if (baseline) gl = strata::gl::Baseline::create(&why);
    else why = no_baseline ? "--no-baseline" : "no llvmpipe baseline in --baselines";
    std::string why43;
    const bool gl43 = gl && (use("llvmpipe-ll") || use("llvmpipe-wboit")) && gl->has_gl43(&why43);
    if (gl && !gl43 && (use("llvmpipe-ll") || use("llvmpipe-wboit")))
      std::printf("llvmpipe OpenGL 4.3 unavailable (no linked list, no WBOIT): %s\n", why43.c_str());
    std::printf("strata-raster-bench: %dx%d, %d repeats; strata on %s (%s)", w, h, repeat, ctx.device().name.c_str(),
                ctx.device().driver.c_str());
    if (gl) std::printf("; baseline %s\n", gl->renderer().c_str());
    else std::printf("; baseline unavailable: %s\n", why.c_str());
    std::printf("%-34s %-7s %9s %9s %9s %11s %13s %9s\n", "scene", "shading", "median", "min", "max", "Mfrag/s",
                "llvmpipe med", "ratio");
    nlohmann::json out = nlohmann::json::array();
    struct Case {
      int quads, small;
    };
    for (Case c : {Case{64, 0}, Case{0, 4000}, Case{64, 4000}}) {
      if (!opaque) break;
      double gl_median = 0;
      std::vector<double> gl_ms;
      for (bool phong : {false, true}) {
        strata::Scene s = strata::bench::quads_and_small(c.quads, c.small, w, h, phong);
        if (gl && !phong) {
          std::vector<float> pos;
          for (auto& v : s.positions) pos.insert(pos.end(), {v.x, v.y, v.z});
          auto m = strata::view_projection(s.camera, w, h);
          gl_median = gl->time_single_layer(pos, m.data(), w, h, repeat, &gl_ms);
        }
        strata::Renderer r(ctx, s);
        strata::RenderOptions o;
        o.width = w;
        o.height = h;
        r.render(o);  // warm-up
        std::vector<double> ms;
        strata::FrameStats last;
        for (int i = 0; i < repeat; ++i) {
          auto f = r.render(o);
          ms.push_back(f.stats.frame_ms);
          last = f.stats;
        }
        Stats st = summarize(ms);
        double ratio = gl_median > 0 ? gl_median / st.median : 0;
        std::printf("%-34s %-7s %9.3f %9.3f %9.3f %11.1f %13.3f %8.2fx\n", s.source.c_str(), phong ? "phong" : "unlit",
                    st.median, st.min, st.max, double(last.fragments) / (st.median * 1e3), gl_median, ratio);
        nlohmann::json j = {{"scene", s.source},
                            {"shading", phong ? "phong" : "unlit"},
                            {"triangles", s.triangle_count()},
                            {"fragments", last.fragments},
                            {"max_depth_complexity", last.max_depth_complexity},
                            {"ms", {{"median", st.median}, {"min", st.min}, {"max", st.max}}},
                            {"llvmpipe_single_layer_ms", gl_median},
                            {"llvmpipe_over_strata", ratio}};
        if (!gl_ms.empty()) {
          Stats g = summarize(gl_ms);
          j["llvmpipe_ms"] = {{"median", g.median}, {"min", g.min}, {"max", g.max}};
        }
        for (auto& stg : last.stages) j["stages"][stg.name] = stg.ms;
        out.push_back(j);
      }
    }
    // The streaming bound: presorted layers read once and blended, one work-item per pixel — 16
    // bytes (a premultiplied RGBA float colour) read per fragment, no key, no sorting, no
    // rasterization: the least a compositor of fragments held in memory touches. Measured alone
    // here, and again once after every timed frame of the transparency methods, so that each
    // method's "of bound" compares with the bound under the same load.
    strata::bench::StreamingBoundProbe probe(ctx, w, h, 8);
    auto stream_ms = [&] { return probe.launch_ms(); };
    auto bound_of = [&](const std::vector<double>& ms) { return probe.fragments_per_second(summarize(ms).median); };
    double bound_fps = 0;
    {
      strata::bench::StreamingBound b = strata::bench::measure_streaming_bound(probe, repeat);
      bound_fps = b.fragments_per_second;
      std::printf("\nstreaming bound (8 presorted layers per pixel, 16 B read a fragment, blended): %.3f ms, %.0f M "
                  "fragments/s, %.1f GB/s\n",
                  b.ms.median, bound_fps * 1e-6, bound_fps * 16e-9);
      out.push_back({{"streaming_bound", {{"ms", {{"median", b.ms.median}, {"min", b.ms.min}, {"max", b.ms.max}}},
                                          {"fragments_per_second", bound_fps}}}});
    }

    // Transparency: strata's methods against the peers a user would pick instead, on the same
    // transparent triangles, camera and resolution: llvmpipe's classic depth peeling (8 passes,
    // and until a pass finds nothing), Embree all hits per pixel, llvmpipe per-pixel linked
    // lists and llvmpipe WBOIT. Each baseline's image is checked against strata's abuffer image
    // (the WBOIT one against strata's wboit image too: the like-for-like approximation).
    std::vector<strata::Scene> tscenes;
    tscenes.push_back(strata::bench::quads_and_small(64, 0, w, h, false, true));
    tscenes.push_back(strata::bench::quads_and_small(64, 4000, w, h, false, true));
    if (meshes) {
      auto series = strata::bench::mesh_series();
      tscenes.push_back(strata::bench::make_mesh_scene({"bunny", 1, 0}, w, h));
      tscenes.push_back(strata::bench::make_mesh_scene(series.back(), w, h));
    }
    std::printf("\n%-34s %-16s %9s %9s %9s %7s %14s %9s %8s %8s\n", "transparent scene", "method", "median", "min", "max",
                "passes", "max abs error", "speedup", "of bound", "bound M/s");
    std::vector<std::string> checks_failed;
    for (const strata::Scene& s : tscenes) {
      strata::Renderer r(ctx, s);
      strata::RenderOptions exact_o;
      exact_o.method = strata::Method::abuffer;
      strata::Frame exact = r.render(exact_o);
      const StrataFragments sfrag = strata_fragments(r, w, h);
      strata::RenderOptions wboit_o;
      wboit_o.method = strata::Method::wboit;
      std::vector<float> positions, colors;
      for (auto& v : s.positions) positions.insert(positions.end(), {v.x, v.y, v.z});
      for (uint32_t t = 0; t < s.triangle_count(); ++t) {
        const strata::Material& m = s.materials[s.triangle_material[t]];
        colors.insert(colors.end(), {m.color.x, m.color.y, m.color.z, m.alpha});
      }
      const float bg[4] = {s.background.x * s.background.w, s.background.y * s.background.w,
                           s.background.z * s.background.w, s.background.w};
      auto mvp = strata::view_projection(s.camera, w, h);
      const int gl_repeats = std::max(3, repeat / 3);
      struct Baseline {
        int layers;
        double median;
      };
      std::vector<Baseline> gl_runs;
      std::map<std::string, double> base_median;  // embree, llvmpipe-ll, llvmpipe-wboit
      // one row of a baseline: its times, its image against strata's abuffer (and wboit)
      auto baseline_row = [&](const std::string& key, const std::string& label, const std::vector<double>& ms,
                              int passes, const std::vector<float>& rgba, const std::vector<uint8_t>* tie,
                              const std::vector<uint32_t>* count, const strata::bench::EmbreeAllHits::Frame* hits,
                              bool exact_method, nlohmann::json extra) {
        Stats st = summarize(ms);
        ImageCheck c = check_image(rgba, exact.image.rgba, tie, &sfrag, count, hits);
        std::printf("%-34s %-16s %9.2f %9.2f %9.2f %7d %14.6f %9s\n", s.source.c_str(), label.c_str(), st.median,
                    st.min, st.max, passes, c.max_abs, "-");
        if (tie) {
          std::printf("%-34s   vs strata abuffer: %.4f%% of pixels within 1/255, max error %.6f; %llu pixels with "
                      "two fragments at equal depth (its or strata's), %llu of them differ; %.4f%% within counting those as agreeing%s\n",
                      "", 100.0 * c.within, c.max_abs, (unsigned long long)c.tie_pixels,
                      (unsigned long long)c.tie_differ, 100.0 * c.within_or_tie,
                      exact_method ? (c.pass() ? " (pass: >= 99.9%)" : " (FAIL: < 99.9%)") : "");
        if (count)
          std::printf("%-34s   of the pixels beyond 1/255, %llu have another fragment count than strata's, %llu "
                      "other triangles (coverage: strata snaps vertices to 1/256 pixel, the ray tracer does not)\n",
                      "", (unsigned long long)c.coverage_differ, (unsigned long long)c.set_differ);
        if (count)
          std::printf("%-34s   compositing check (pixels with strata's triangles): %.4f%% within 1/255 or at equal "
                      "depth%s\n",
                      "", 100.0 * c.order_within(), c.order_pass() ? " (pass)" : " (FAIL)");
        } else {
          std::printf("%-34s   vs strata abuffer: %.4f%% of pixels within 1/255, max error %.6f%s\n", "",
                      100.0 * c.within, c.max_abs, exact_method ? "" : " (an approximate method)");
        }
        nlohmann::json j = {{"scene", s.source}, {"method", key}, {"triangles", s.triangle_count()},
                            {"ms", {{"median", st.median}, {"min", st.min}, {"max", st.max}, {"repeats", ms.size()}}},
                            {"passes", passes}, {"max_abs_error", c.max_abs},
                            {"check_vs_abuffer", c.json(exact_method)}};
        if (key == "llvmpipe-wboit") {
          strata::Frame sw = r.render(wboit_o);
          ImageCheck cw = check_image(rgba, sw.image.rgba, nullptr);
          std::printf("%-34s   vs strata wboit:   %.4f%% of pixels within 1/255, max error %.6f\n", "",
                      100.0 * cw.within, cw.max_abs);
          j["check_vs_wboit"] = cw.json(false);
        }
        // the exit status: the compositing must agree; coverage by another fill rule is reported
        if (exact_method && !c.order_pass()) checks_failed.push_back(s.source + ": " + key);
        for (auto& [k, v] : extra.items()) j[k] = v;
        out.push_back(j);
        base_median[key] = st.median;
      };
      if (gl && use("llvmpipe-peel")) {
        for (int layers : {8, 0}) {
          auto pr = gl->depth_peel(positions, colors, mvp.data(), w, h, layers, gl_repeats);
          Stats st = summarize(pr.ms);
          gl_runs.push_back({layers, st.median});
          std::printf("%-34s %-16s %9.2f %9.2f %9.2f %7d %14s %9s\n", s.source.c_str(),
                      layers ? "llvmpipe peel 8" : "llvmpipe peel", st.median, st.min, st.max, pr.layers, "-", "1.00x");
          out.push_back({{"scene", s.source}, {"method", layers ? "llvmpipe-peel-8" : "llvmpipe-peel"},
                         {"ms", {{"median", st.median}, {"min", st.min}, {"max", st.max}}}, {"passes", pr.layers}});
        }
      }
      if (use("embree")) {
        strata::bench::EmbreeAllHits e(s);
        e.render(w, h);  // warm-up
        std::vector<double> ms;
        strata::bench::EmbreeAllHits::Frame f;
        for (int i = 0; i < gl_repeats; ++i) {
          f = e.render(w, h);
          ms.push_back(f.ms);
        }
        strata::bench::EmbreeAllHits::Frame kept = e.render(w, h, true);  // untimed: the triangles per pixel
        baseline_row("embree", "embree all-hits", ms, 0, kept.rgba, &kept.tie, &kept.count, &kept, true,
                     {{"bvh_build_ms", e.build_ms()}, {"threads", e.threads()}, {"fragments", f.hits},
                      {"max_hits_per_pixel", f.max_hits}});
        std::printf("%-34s   embree: BVH build %.2f ms (once, not in the frame), %u threads, %llu hits\n", "",
                    e.build_ms(), e.threads(), (unsigned long long)f.hits);
      }
      if (gl43 && use("llvmpipe-ll")) {
        float bgc[4] = {bg[0], bg[1], bg[2], bg[3]};
        auto lr = gl->linked_list(positions, colors, mvp.data(), w, h, bgc, gl_repeats);
        Stats ap = summarize(lr.append_ms), rs = summarize(lr.resolve_ms);
        baseline_row("llvmpipe-ll", "llvmpipe ll", lr.ms, 2, lr.rgba, &lr.tie, nullptr, nullptr, true,
                     {{"fragments", lr.fragments}, {"max_list", lr.max_list},
                      {"append_ms", {{"median", ap.median}, {"min", ap.min}, {"max", ap.max}}},
                      {"resolve_ms", {{"median", rs.median}, {"min", rs.min}, {"max", rs.max}}}});
        std::printf("%-34s   linked list: append %.2f ms, resolve %.2f ms (medians); %llu nodes, longest list %u\n", "",
                    ap.median, rs.median, (unsigned long long)lr.fragments, lr.max_list);
      }
      if (gl43 && use("llvmpipe-wboit")) {
        float bgc[4] = {bg[0], bg[1], bg[2], bg[3]};
        auto wr = gl->wboit(positions, colors, mvp.data(), w, h, s.camera.near, s.camera.far, bgc, gl_repeats);
        baseline_row("llvmpipe-wboit", "llvmpipe wboit", wr.ms, 2, wr.rgba, nullptr, nullptr, nullptr, false, nlohmann::json::object());
      }
      std::map<std::string, double> strata_median;
      for (auto& [method, layers] : transparent) {
        strata::RenderOptions o;
        o.method = strata::parse_method(method);
        o.layers = layers;
        r.render(o);  // warm-up
        std::vector<double> ms, bound_ms;
        std::map<std::string, std::vector<double>> stage_ms;
        strata::Frame f;
        for (int i = 0; i < repeat; ++i) {
          f = r.render(o);
          ms.push_back(f.stats.frame_ms);
          for (auto& stg : f.stats.stages) stage_ms[stg.name].push_back(stg.ms);
          bound_ms.push_back(stream_ms());
        }
        const double method_bound = bound_of(bound_ms);
        Stats st = summarize(ms);
        if (!layers) strata_median[method] = st.median;
        double err = 0;
        for (size_t i = 0; i < f.image.rgba.size(); ++i)
          err = std::max(err, double(std::abs(f.image.rgba[i] - exact.image.rgba[i])));
        // the baseline of the same pass budget: 8-pass runs against llvmpipe's 8, the rest against until-done
        double base = 0;
        for (auto& b : gl_runs)
          if ((layers == 8) == (b.layers == 8)) base = b.median;
        std::string label = method + (layers ? " " + std::to_string(layers) : "");
        double fps = double(f.stats.fragments) / (st.median * 1e-3);
        char speedup[32] = "-";
        if (base > 0) std::snprintf(speedup, sizeof speedup, "%.2fx", base / st.median);
        std::printf("%-34s %-16s %9.2f %9.2f %9.2f %7u %14.6f %9s %7.1f%% %8.0f\n", s.source.c_str(), label.c_str(),
                    st.median, st.min, st.max, f.stats.passes, err, speedup, 100.0 * fps / method_bound,
                    method_bound * 1e-6);
        out.push_back({{"scene", s.source}, {"method", label}, {"ms", {{"median", st.median}, {"min", st.min}, {"max", st.max}}},
                       {"passes", f.stats.passes}, {"max_abs_error", err}, {"fragments", f.stats.fragments},
                       {"triangles", s.triangle_count()},
                       {"llvmpipe_over_strata", base > 0 ? base / st.median : 0.0},
                       {"fragments_per_second", fps}, {"streaming_bound_fragments_per_second", method_bound},
                       {"fraction_of_streaming_bound", fps / method_bound}});
        for (auto& stg : f.stats.stages) out.back()["stages"][stg.name] = stg.ms;
        if (stages) {
          std::printf("%-34s   stages (median ms):", "");
          for (auto& [name, v] : stage_ms) std::printf(" %s %.3f", name.c_str(), summarize(v).median);
          std::printf("\n");
        }
      }
      // speedups of strata's methods over the baselines of the same kind (baseline median / strata median)
      nlohmann::json sp = nlohmann::json::object();
      for (auto [mine, theirs] : {std::pair{"abuffer", "embree"}, std::pair{"abuffer", "llvmpipe-ll"},
                                  std::pair{"wboit", "llvmpipe-wboit"}}) {
        if (!strata_median.count(mine) || !base_median.count(theirs)) continue;
        double x = base_median[theirs] / strata_median[mine];
        std::printf("%-34s   speedup: strata %s over %s %.2fx\n", s.source.c_str(), mine, theirs, x);
        sp[std::string(mine) + "_over_" + theirs] = x;
      }
      if (!sp.empty()) out.push_back({{"scene", s.source}, {"speedups", sp}});
    }
    if (meshes) run_mesh_series(ctx, w, h, repeat, out);
    if (!checks_failed.empty()) {
      std::fprintf(stderr, "strata-raster-bench: image check failed (< 99.9%% of the pixels with the same triangles "
                           "within 1/255 of strata's abuffer or at equal depth):");
      for (auto& c : checks_failed) std::fprintf(stderr, " [%s]", c.c_str());
      std::fprintf(stderr, "\n");
    }
    if (!json_path.empty()) {
      std::ofstream f(json_path);
      f << out.dump(2) << "\n";
    }
    if (!checks_failed.empty()) return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata-raster-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
