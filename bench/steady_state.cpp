// strata-bench steady-state: frames rendered through the library API against the CLI's frames.
//
// A host program that renders N frames through one Renderer should, after the first frame, pay
// only the frame itself: no program build, no scene upload, the same frame time as the CLI's
// timed repeats. This measures it on the built-in demo scene, in one run: the CLI as a child
// process (its own warm-up, R timed repeats), then the API with a fixed camera and along an
// orbit, then the CLI again (the machine is shared: two CLI runs bracket the API's).
#include "steady_state.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "generated_scenes.hpp"
#include "strata/error.hpp"
#include "strata/renderer.hpp"
#include "strata/scene.hpp"

namespace strata::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json summary_json(const TimeSummary& t) { return {{"median", t.median}, {"min", t.min}, {"max", t.max}}; }

// The CLI's timed repeats (after its own warm-up frame) of the demo scene, from its stats JSON.
TimeSummary cli_frames(const std::string& cli, const std::string& method, int width, int height, int frames,
                       const fs::path& scratch) {
  fs::path stats = scratch / "cli-stats.json";
  std::string cmd = "'" + cli + "' render --method " + method + " --size " + std::to_string(width) + "x" +
                    std::to_string(height) + " --repeat " + std::to_string(frames) + " --no-image --no-reference --stats '" +
                    stats.string() + "' > /dev/null";
  if (std::system(cmd.c_str()) != 0) throw Error("steady-state: the CLI failed: " + cmd);
  std::ifstream in(stats);
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("ms_all")) throw Error("steady-state: " + stats.string() + ": no ms_all");
  return summarize(j["ms_all"].get<std::vector<double>>());
}

}  // namespace

int steady_state_main(const SteadyStateOptions& o) {
  if (o.cli.empty() || !fs::exists(o.cli)) throw Error("steady-state: no CLI at '" + o.cli + "' (--cli PATH)");
  fs::path scratch = fs::temp_directory_path() / ("strata-steady-" + std::to_string(::getpid()));
  fs::create_directories(scratch);
  TimeSummary cli_before = cli_frames(o.cli, o.method, o.width, o.height, o.frames, scratch);

  Context ctx;
  Scene scene = default_scene();
  Renderer r(ctx, scene);
  RenderOptions opt;
  opt.method = parse_method(o.method);
  opt.width = o.width;
  opt.height = o.height;
  Frame first = r.render(opt);
  std::vector<double> fixed, moving;
  uint64_t later_builds = 0, later_uploads = 0;
  for (int i = 0; i < o.frames; ++i) {
    Frame f = r.render(opt);
    fixed.push_back(f.stats.frame_ms);
    later_builds += f.stats.program_builds;
    later_uploads += f.stats.scene_upload_bytes;
  }
  for (int i = 0; i < o.frames; ++i) {  // 20° about the target: a camera path of a host program
    r.set_camera(orbit_camera(scene.camera, i, o.frames, 20.0f));
    Frame f = r.render(opt);
    moving.push_back(f.stats.frame_ms);
    later_builds += f.stats.program_builds;
    later_uploads += f.stats.scene_upload_bytes;
  }
  TimeSummary cli_after = cli_frames(o.cli, o.method, o.width, o.height, o.frames, scratch);
  fs::remove_all(scratch);

  TimeSummary api_fixed = summarize(fixed), api_orbit = summarize(moving);
  double cli_median = 0.5 * (cli_before.median + cli_after.median);
  std::printf("strata-bench steady-state: demo scene, %s, %dx%d, %d frames each, on %s\n", o.method.c_str(), o.width,
              o.height, o.frames, ctx.device().name.c_str());
  std::printf("  first API frame: %.2f ms, program builds %u, scene bytes uploaded %llu\n", first.stats.frame_ms,
              first.stats.program_builds, static_cast<unsigned long long>(first.stats.scene_upload_bytes));
  std::printf("  later API frames: program builds %llu, scene bytes uploaded %llu (summed over %d frames)\n",
              static_cast<unsigned long long>(later_builds), static_cast<unsigned long long>(later_uploads),
              2 * o.frames);
  auto row = [](const char* what, const TimeSummary& t) {
    std::printf("  %-28s median %8.3f ms  (min %.3f, max %.3f)\n", what, t.median, t.min, t.max);
  };
  row("CLI, before", cli_before);
  row("API, fixed camera", api_fixed);
  row("API, orbit", api_orbit);
  row("CLI, after", cli_after);
  std::printf("  API fixed-camera median / CLI median: %.3f\n", cli_median > 0 ? api_fixed.median / cli_median : 0.0);

  if (!o.out.empty()) {
    json j = {{"scene", "demo"},
              {"method", o.method},
              {"width", o.width},
              {"height", o.height},
              {"frames", o.frames},
              {"device", ctx.device().name},
              {"driver", ctx.device().driver},
              {"first_frame", {{"ms", first.stats.frame_ms},
                               {"program_builds", first.stats.program_builds},
                               {"scene_upload_bytes", first.stats.scene_upload_bytes}}},
              {"later_frames", {{"program_builds", later_builds}, {"scene_upload_bytes", later_uploads}}},
              {"cli_before_ms", summary_json(cli_before)},
              {"api_fixed_ms", summary_json(api_fixed)},
              {"api_orbit_ms", summary_json(api_orbit)},
              {"cli_after_ms", summary_json(cli_after)},
              {"api_fixed_over_cli", cli_median > 0 ? api_fixed.median / cli_median : 0.0}};
    std::ofstream f(o.out);
    if (!(f << j.dump(2) << "\n")) throw Error(o.out + ": cannot write");
    std::printf("  wrote %s\n", o.out.c_str());
  }
  return later_builds == 0 && later_uploads == 0 ? 0 : 1;
}

}  // namespace strata::bench
