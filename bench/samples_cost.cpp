// strata-bench samples: the frame time of the demo scene against the anti-aliasing sample count,
// per method, multisample (shaded once per pixel, the default) and with sample shading, as ratios
// to one sample within one run, and each image's error against the 16× supersampled exact
// reference (strata::exact_reference with sample shading, computed after the timed rounds).
//
// The machine is shared and its load moves, so the configurations are interleaved: each round
// renders one frame of every (method, samples) in turn, after one untimed warm-up frame of each,
// and a round's ratio N samples / 1 sample compares frames rendered moments apart. Reported: the
// medians and min–max of the frame times over the rounds, and of the rounds' ratios.
#include "samples_cost.hpp"

#include <cstdio>
#include <fstream>
#include <map>
#include <tuple>

#include <nlohmann/json.hpp>

#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "strata/renderer.hpp"
#include "strata/scene.hpp"

namespace strata::bench {

int samples_cost_main(const SamplesCostOptions& o) {
  if (o.rounds < 1) throw Error("samples: --rounds must be at least 1");
  if (o.samples.empty() || o.samples.front() != 1)
    throw Error("samples: the sample counts must start with 1 (the ratios' base)");
  for (int n : o.samples) (void)sample_positions(n);  // refuses counts the renderer refuses
  Context ctx;
  Scene scene = default_scene();
  Renderer r(ctx, scene);
  // a configuration: method, sample count, sample shading (one sample: multisample only)
  struct Config {
    std::string method;
    int samples;
    bool sample_shading;
    bool operator<(const Config& c) const {
      return std::tie(method, samples, sample_shading) < std::tie(c.method, c.samples, c.sample_shading);
    }
  };
  std::vector<Config> configs;
  for (const std::string& m : o.methods)
    for (bool ss : {false, true})
      for (int n : o.samples)
        if (!(ss && n == 1)) configs.push_back({m, n, ss});
  auto options = [&](const Config& c) {
    RenderOptions opt;
    opt.method = parse_method(c.method);
    opt.width = o.width;
    opt.height = o.height;
    opt.samples = c.samples;
    opt.sample_shading = c.sample_shading;
    opt.read_back = false;  // the frame in device memory: the frame time, no copy
    return opt;
  };
  std::map<Config, std::vector<double>> ms;
  std::map<Config, bool> one_pass;
  int width = 0, height = 0;
  for (const Config& c : configs) {
    FrameStats s = r.render(options(c)).stats;  // warm-up: the program build, buffers grown
    width = s.width, height = s.height;
    one_pass[c] = s.multisample_pass;
  }
  for (int round = 0; round < o.rounds; ++round)
    for (const Config& c : configs) ms[c].push_back(r.render(options(c)).stats.frame_ms);

  // accuracy, outside the timing: each image against the 16× supersampled exact reference (every
  // sample shaded at its own position: the image's ground truth)
  RenderOptions ro = options({o.methods.front(), 16, true});
  const Image reference = exact_reference(r, ro);
  std::map<Config, ImageError> error;
  for (const Config& c : configs) {
    RenderOptions opt = options(c);
    opt.read_back = true;
    error[c] = image_error(r.render(opt).image, reference);
  }

  nlohmann::json runs = nlohmann::json::array();
  std::printf("strata-bench samples: demo scene %dx%d on %s, %d rounds (medians, min-max)\n", width, height,
              ctx.device().name.c_str(), o.rounds);
  std::printf("  %-10s %7s %-15s %26s %24s %12s\n", "method", "samples", "shading", "frame ms",
              "ratio to 1 sample", "RMSE vs 16");
  for (const Config& c : configs) {
    const std::vector<double>& t = ms[c];
    const std::vector<double>& base = ms[{c.method, 1, false}];
    std::vector<double> ratios;
    for (size_t i = 0; i < t.size(); ++i) ratios.push_back(t[i] / base[i]);
    TimeSummary ts = summarize(t), rs = summarize(ratios);
    const ImageError& e = error[c];
    const char* shading = c.samples == 1 ? "-" : c.sample_shading ? "per sample" : one_pass[c] ? "once, one pass"
                                                                                                 : "once a pixel";
    std::printf("  %-10s %7d %-15s %9.2f (%7.2f-%7.2f) %8.2fx (%5.2f-%5.2f) %12.5f\n", c.method.c_str(), c.samples,
                shading, ts.median, ts.min, ts.max, rs.median, rs.min, rs.max, e.rmse);
    runs.push_back({{"method", c.method},
                    {"samples", c.samples},
                    {"sample_shading", c.sample_shading},
                    {"multisample_pass", one_pass[c]},
                    {"ms", {{"median", ts.median}, {"min", ts.min}, {"max", ts.max}}},
                    {"ms_all", t},
                    {"ratio_to_1", {{"median", rs.median}, {"min", rs.min}, {"max", rs.max}}},
                    {"error_vs_16_samples", {{"rmse", e.rmse}, {"max_abs", e.max_abs}, {"over_1_255", e.over_1_255}}}});
  }
  if (!o.out.empty()) {
    std::ofstream f(o.out);
    nlohmann::json j = {{"scene", "demo"},      {"width", width},   {"height", height},
                        {"device", ctx.device().name}, {"rounds", o.rounds}, {"runs", runs}};
    f << j.dump(2) << "\n";
    if (!f) throw Error(o.out + ": cannot write the file");
  }
  return 0;
}

}  // namespace strata::bench
