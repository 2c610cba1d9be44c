// strata-raster-bench — the front-most-fragment pass against Mesa llvmpipe's single-layer render
// of the same triangles, same camera, same resolution, timed the same way in the same run.
//
//   strata-raster-bench [--repeat R] [--size WxH] [--json FILE] [--methods M1,M2,...] [--no-opaque]
//                       [--no-baseline] [--stages]      (--help: every option and its default)
//
// Usage errors (an unknown option, a repeat that is not a number from 1, a bad size, an unknown
// method) exit with 2 and one line on stderr; failures while running with 1.
// --methods limits the transparency part to the listed methods ("peel-8" is peel --layers 8,
// "kbuffer-4" kbuffer --layers 4); --no-opaque skips the front-most-layer part, --no-baseline
// llvmpipe; --stages prints each transparency method's per-stage device times (medians).
//
// Scenes: 64 large overlapping quads, 4000 small triangles (~18 pixels each), and both together.
// strata runs the opaque method with unlit materials (llvmpipe draws flat per-vertex colour) and
// again with Phong shading for reference. Times are medians over R repeats after a warm-up, with
// min and max; strata's frame is camera to finished image in device memory, llvmpipe's is clear
// + draw + glFinish.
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

#include "generated_scenes.hpp"
#include "gl_baseline.hpp"
#include "runtime.hpp"
#include "streaming_bound.hpp"
#include "strata/error.hpp"
#include "strata/renderer.hpp"

namespace {

using Stats = strata::TimeSummary;
using strata::summarize;

}  // namespace

int main(int argc, char** argv) {
  int repeat = 15, w = 1024, h = 768;
  std::string json_path, methods = "abuffer,peel,peel-8,dual-peel,kbuffer-4,wboit", size = "1024x768";
  bool no_opaque = false, no_baseline = false, stages = false;
  CLI::App app{"strata-raster-bench: the front-most-fragment pass and the transparency methods against Mesa "
               "llvmpipe on the same triangles (docs/benchmark.md)"};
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
  app.add_flag("--no-baseline", no_baseline, "skip Mesa llvmpipe");
  app.add_flag("--stages", stages, "print each transparency method's per-stage device times (medians)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::fprintf(stderr, "strata-raster-bench: %s (see strata-raster-bench --help)\n", e.what());
    return 2;
  }
  std::sscanf(size.c_str(), "%dx%d", &w, &h);
  const bool opaque = !no_opaque, baseline = !no_baseline;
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
    else why = "--no-baseline";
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

    // Transparency: llvmpipe's classic depth peeling (8 passes, and until a pass finds nothing)
    // against strata's exact methods and its 8-pass peel, on the same transparent triangles.
    std::printf("\n%-34s %-16s %9s %9s %9s %7s %14s %9s %8s %8s\n", "transparent scene", "method", "median", "min", "max",
                "passes", "max abs error", "speedup", "of bound", "bound M/s");
    for (Case c : {Case{64, 0}, Case{64, 4000}}) {
      strata::Scene s = strata::bench::quads_and_small(c.quads, c.small, w, h, false, true);
      strata::Renderer r(ctx, s);
      strata::RenderOptions exact_o;
      exact_o.method = strata::Method::abuffer;
      strata::Frame exact = r.render(exact_o);
      struct Baseline {
        int layers;
        double median;
      };
      std::vector<Baseline> gl_runs;
      if (gl) {
        std::vector<float> pos, colors;
        for (auto& v : s.positions) pos.insert(pos.end(), {v.x, v.y, v.z});
        for (uint32_t t = 0; t < s.triangle_count(); ++t) {
          const strata::Material& m = s.materials[s.triangle_material[t]];
          colors.insert(colors.end(), {m.color.x, m.color.y, m.color.z, m.alpha});
        }
        auto mvp = strata::view_projection(s.camera, w, h);
        for (int layers : {8, 0}) {
          auto pr = gl->depth_peel(pos, colors, mvp.data(), w, h, layers, std::max(3, repeat / 3));
          Stats st = summarize(pr.ms);
          gl_runs.push_back({layers, st.median});
          std::printf("%-34s %-16s %9.2f %9.2f %9.2f %7d %14s %9s\n", s.source.c_str(),
                      layers ? "llvmpipe peel 8" : "llvmpipe peel", st.median, st.min, st.max, pr.layers, "-", "1.00x");
          out.push_back({{"scene", s.source}, {"method", layers ? "llvmpipe-peel-8" : "llvmpipe-peel"},
                         {"ms", {{"median", st.median}, {"min", st.min}, {"max", st.max}}}, {"passes", pr.layers}});
        }
      }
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
        double err = 0;
        for (size_t i = 0; i < f.image.rgba.size(); ++i)
          err = std::max(err, double(std::abs(f.image.rgba[i] - exact.image.rgba[i])));
        // the baseline of the same pass budget: 8-pass runs against llvmpipe's 8, the rest against until-done
        double base = 0;
        for (auto& b : gl_runs)
          if ((layers == 8) == (b.layers == 8)) base = b.median;
        std::string label = method + (layers ? " " + std::to_string(layers) : "");
        double fps = double(f.stats.fragments) / (st.median * 1e-3);
        std::printf("%-34s %-16s %9.2f %9.2f %9.2f %7u %14.6f %8.2fx %7.1f%% %8.0f\n", s.source.c_str(), label.c_str(),
                    st.median,
                    st.min, st.max, f.stats.passes, err, base > 0 ? base / st.median : 0.0, 100.0 * fps / method_bound,
                    method_bound * 1e-6);
        out.push_back({{"scene", s.source}, {"method", label}, {"ms", {{"median", st.median}, {"min", st.min}, {"max", st.max}}},
                       {"passes", f.stats.passes}, {"max_abs_error", err}, {"fragments", f.stats.fragments},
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
    }
    if (!json_path.empty()) {
      std::ofstream f(json_path);
      f << out.dump(2) << "\n";
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata-raster-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
