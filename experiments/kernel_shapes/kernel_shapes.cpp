// strata-kernel-shapes — the raster inner loop (per-pixel fragment count and nearest depth over
// the tile bins, no shading) in several kernel shapes, on the same input, in one program.
//
//   strata-kernel-shapes [--repeat R] [--size WxH] [--composite]
//
// --composite times the exact method's tile kernel instead (composite_experiment below).
//
// strata's own setup and binning produce the input ("setup.triangles", "bin.entries",
// "bin.tile_start"); the shapes in shapes/*.cl beside this file are built from the source tree at run time.
// Every shape must reproduce, bit for bit, the library's raster_count counts and the depth bits
// of the opaque raster_layer's keys, and shape (c); otherwise the program stops with status 1. Times are
// device times from profiling events: the checked first launch is the warm-up and is excluded;
// then R rounds, each launching every shape once (interleaved, so outside load hits all alike),
// give the median, min and max. Thread count: set POCL_MAX_PTHREAD_COUNT in the environment (docs/kernel-shapes.md).
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "generated_scenes.hpp"
#include "fragment_lists.hpp"
#include "pipeline.hpp"
#include "runtime.hpp"
#include "strata/renderer.hpp"

#ifndef STRATA_SOURCE_DIR
#error "STRATA_SOURCE_DIR must name the source tree (experiments/kernel_shapes/CMakeLists.txt sets it)"
#endif

namespace {

using strata::detail::cl_check;
using strata::detail::Pipeline;
using strata::detail::Runtime;

// --- the shapes ---------------------------------------------------------------------------------

enum class Map { Pixel, Tile, Row };  // work-item per pixel (16×16 groups), per tile, per tile row

struct Shape {
  const char* key;
  const char* file;  // in experiments/kernel_shapes/shapes/
  const char* kernel;
  Map map;
  size_t local;  // work-group size (Pixel: always 16×16)
  const char* what;
};

const Shape kShapes[] = {
    {"c", "tile.cl", "tile_v16", Map::Tile, 1, "per tile, rows int16/float16 (strata)"},
    {"a", "pixel.cl", "pixel_branch", Map::Pixel, 256, "per pixel, 64-bit edges, branches"},
    {"b", "pixel.cl", "pixel_select", Map::Pixel, 256, "per pixel, 64-bit edges, select"},
    {"b32", "pixel.cl", "pixel_select32", Map::Pixel, 256, "per pixel, tile setup + 32-bit, select"},
    {"c/l8", "tile.cl", "tile_v16", Map::Tile, 8, "(c) in groups of 8 tiles"},
    {"d/l16", "row.cl", "row_v16", Map::Row, 16, "per tile row, int16/float16, groups of 16"},
    {"d/l1", "row.cl", "row_v16", Map::Row, 1, "per tile row, int16/float16, groups of 1"},
    {"e", "tile.cl", "tile_v8", Map::Tile, 1, "per tile, rows as two int8/float8"},
    {"f", "tile.cl", "tile_scalar", Map::Tile, 1, "per tile, scalar loops over the bounding box"},
};

using Stats = strata::TimeSummary;
using strata::summarize;

double event_ms(const cl::Event& ev) {
  cl_ulong a = 0, b = 0;
  cl_check(ev.getProfilingInfo(CL_PROFILING_COMMAND_START, &a), "clGetEventProfilingInfo");
  cl_check(ev.getProfilingInfo(CL_PROFILING_COMMAND_END, &b), "clGetEventProfilingInfo");
  return double(b - a) * 1e-6;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw strata::Error("cannot read " + path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// Programs of experiments/kernel_shapes/shapes/, built once each.
class Shapes {
 public:
  explicit Shapes(Runtime& rt) : rt_(rt) {}
  cl::Kernel kernel(const Shape& s) {
    auto it = programs_.find(s.file);
    if (it == programs_.end()) {
      std::string root = STRATA_SOURCE_DIR;
      std::string opts = "-cl-std=CL1.2 -I " + root + "/kernels -I " + root + "/experiments/kernel_shapes/shapes";
      cl_int err = CL_SUCCESS;
      cl::Program p(rt_.context(), read_text(root + "/experiments/kernel_shapes/shapes/" + s.file), false, &err);
      cl_check(err, "clCreateProgramWithSource");
      auto t0 = std::chrono::steady_clock::now();
      err = p.build({rt_.device()}, opts.c_str());
      double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (err != CL_SUCCESS) {
        std::string log;
        p.getBuildInfo(rt_.device(), CL_PROGRAM_BUILD_LOG, &log);
        throw strata::Error(std::string("building experiments/kernel_shapes/shapes/") + s.file + " failed:\n" + log);
      }
      std::printf("built shapes/%s in %.0f ms\n", s.file, ms);
      it = programs_.emplace(s.file, p).first;
    }
    cl_int err = CL_SUCCESS;
    cl::Kernel k(it->second, s.kernel, &err);
    cl_check(err, "clCreateKernel");
    return k;
  }

 private:
  Runtime& rt_;
  std::map<std::string, cl::Program> programs_;
};

struct Result {
  std::vector<uint32_t> count;
  std::vector<float> depth;
};

// First difference between two results, or "".
std::string compare(const Result& got, const Result& want, int w) {
  for (size_t p = 0; p < want.count.size(); ++p) {
    if (got.count[p] != want.count[p] || std::memcmp(&got.depth[p], &want.depth[p], sizeof(float)) != 0) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "pixel (%zu, %zu): count %u depth %.9g, want count %u depth %.9g", p % size_t(w),
                    p / size_t(w), got.count[p], double(got.depth[p]), want.count[p], double(want.depth[p]));
      return buf;
    }
  }
  return "";
}

// The library's passes the experiments compare with (host/fragment_lists.hpp, host/methods/).
Pipeline::Coverage count_fragments(Pipeline& p, const Pipeline::Geometry& g, std::vector<uint32_t>& starts) {
  return p.fragment_lists().count(g, starts);
}
void opaque_layer(Pipeline& p, const Pipeline::Geometry& g, bool keys) {
  Pipeline::LayerTargets to;
  to.image = &p.image(g);
  if (keys) to.keys = &p.nearest_keys(g);
  p.raster_layer(g, strata::detail::layer_params(ST_PEEL_NONE, ST_STIPPLE_NONE, ST_RESOLVE_OPAQUE, keys), "raster.layer",
                 to);
}
Pipeline::TileResults raster_exact(Pipeline& p, const Pipeline::Geometry& g) {
  return p.tile_pass("raster_exact", "raster.exact", g, p.background(), p.image(g));
}
cl::Buffer scratch(Runtime& rt, size_t bytes) {
  cl_int err = CL_SUCCESS;
  cl::Buffer b(rt.context(), CL_MEM_READ_WRITE, bytes, nullptr, &err);
  cl_check(err, "clCreateBuffer(experiment scratch)");
  return b;
}

// The library's answer: raster_count's "pixel_count" and the depth bits of the opaque layer's keys.
Result library_reference(Pipeline& p, const Pipeline::Geometry& g) {
  Runtime& rt = p.runtime();
  size_t pixels = size_t(g.width) * size_t(g.height);
  std::vector<uint32_t> starts;
  count_fragments(p, g, starts);
  opaque_layer(p, g, true);
  rt.take_stage_times();
  Result r{std::vector<uint32_t>(pixels), std::vector<float>(pixels)};
  std::vector<uint64_t> keys(pixels);
  cl_check(rt.queue().enqueueReadBuffer(p.fragment_lists().pixel_counts(), CL_TRUE, 0, pixels * 4, r.count.data()),
           "clEnqueueReadBuffer(pixel_count)");
  cl_check(rt.queue().enqueueReadBuffer(p.nearest_keys(), CL_TRUE, 0, pixels * 8, keys.data()),
           "clEnqueueReadBuffer(nearest_key)");
  for (size_t i = 0; i < pixels; ++i) {
    uint32_t bits = keys[i] == ~uint64_t(0) ? 0x40000000u : uint32_t(keys[i] >> 32);  // none: 2.0f
    std::memcpy(&r.depth[i], &bits, sizeof bits);
  }
  return r;
}

// CPU time (seconds) of the whole machine and of this process (PoCL's threads included): their
// difference over the timed rounds is what other processes took from the two cores.
struct CpuTimes {
  double machine = 0, self = 0;
  std::chrono::steady_clock::time_point at = std::chrono::steady_clock::now();
};
CpuTimes cpu_times() {
  CpuTimes t;
  const double tick = double(sysconf(_SC_CLK_TCK));
  std::ifstream st("/proc/stat");
  std::string cpu;
  st >> cpu;
  for (int i = 0; i < 8; ++i) {  // user nice system idle iowait irq softirq steal
    double v = 0;
    st >> v;
    if (i != 3 && i != 4) t.machine += v / tick;
  }
  std::ifstream self("/proc/self/stat");
  std::string line;
  std::getline(self, line);
  std::istringstream rest(line.substr(line.rfind(')') + 2));
  std::string field;
  for (int i = 3; i <= 15 && rest >> field; ++i)  // fields 14 and 15: utime, stime
    if (i >= 14) t.self += std::stod(field) / tick;
  return t;
}
double other_cores(const CpuTimes& a, const CpuTimes& b) {
  double wall = std::chrono::duration<double>(b.at - a.at).count();
  return wall > 0 ? std::max(0.0, (b.machine - a.machine) - (b.self - a.self)) / wall : 0;
}

void print_row(const char* key, const char* what, const Stats& s, double edge_tests, double fragments) {
  std::printf("  %-6s %-44s %8.3f %8.3f %8.3f %9.2f %9.0f\n", key, what, s.median, s.min, s.max,
              edge_tests / (s.median * 1e6), fragments / (s.median * 1e3));
}

// The exact method's tile kernel (kernels/methods/abuffer.cl raster_exact: each tile's triangles sorted and
// composited in registers, a pixel sorted on its own only where they cross; no count pass, no
// fragment storage) against the fragment lists (shapes/composite.cl: every pixel's
// fragments filled into lists and insertion-sorted, after the count pass that sizes them). Both images must be bit-identical; rounds alternate the two. Besides device time, the
// process's CPU time around each launch: what the kernel costs, less disturbed by other load.
int composite_experiment(Runtime& rt, Shapes& shapes, int w, int h, int repeat) {
  const Shape lists{"lists", "composite.cl", "composite_lists", Map::Tile, 1, ""};
  for (int small : {0, 4000}) {
    strata::Scene scene = strata::bench::quads_and_small(64, small, w, h, false, true);
    std::string name = scene.source;
    const strata::Vec4 bg = scene.background;
    glm::mat4 vp = strata::detail::view_projection(scene.camera, w, h);
    Pipeline p(rt, std::move(scene));
    Pipeline::Geometry g = p.setup_and_bin(vp, w, h);
    std::vector<uint32_t> starts;
    Pipeline::Coverage cov = count_fragments(p, g, starts);
    uint32_t capacity = 1;
    for (uint32_t t = 0; t < g.tiles; ++t) capacity = std::max(capacity, starts[t + 1] - starts[t]);
    const uint32_t slots = std::min<uint32_t>(64, g.tiles);
    size_t pixels = size_t(w) * size_t(h);
    cl::Kernel old_kernel = shapes.kernel(lists);
    cl_uint arg = p.set_tile_args(old_kernel, g);
    cl::Buffer frag_key = scratch(rt, size_t(slots) * capacity * 8), frag_color = scratch(rt, size_t(slots) * capacity * 16);
    strata::detail::set_args_from(old_kernel, arg, p.fragment_lists().pixel_counts(), g.tiles, slots, capacity, frag_key,
                                  frag_color, cl_float4{{bg.x * bg.w, bg.y * bg.w, bg.z * bg.w, bg.w}}, p.image(g));
    auto run_old = [&] {
      cl::Event ev;
      cl_check(rt.queue().enqueueNDRangeKernel(old_kernel, cl::NullRange, cl::NDRange(slots), cl::NDRange(1), nullptr,
                                               &ev),
               "clEnqueueNDRangeKernel(composite_lists)");
      cl_check(rt.queue().finish(), "clFinish");
      return event_ms(ev);
    };
    auto image = [&] {
      std::vector<float> img(pixels * 4);
      cl_check(rt.queue().enqueueReadBuffer(p.image(), CL_TRUE, 0, img.size() * 4, img.data()),
               "clEnqueueReadBuffer(image)");
      return img;
    };
    rt.take_stage_times();
    if (raster_exact(p, g).won != 0) {  // warm-up of each, checked
      std::fprintf(stderr, "strata-kernel-shapes: %s has tiles of more than 256 triangles, which raster_exact "
                           "leaves to the fragment lists\n", name.c_str());
      return 1;
    }
    std::vector<float> new_img = image();
    run_old();
    std::vector<float> old_img = image();
    if (std::memcmp(new_img.data(), old_img.data(), new_img.size() * 4) != 0) {
      std::fprintf(stderr, "strata-kernel-shapes: MISMATCH: raster_exact and composite_lists differ on %s\n",
                   name.c_str());
      return 1;
    }
    auto process_ms = [] {
      timespec t{};
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
      return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
    };
    std::vector<double> new_ms, old_ms, count_ms, new_cpu, old_cpu, count_cpu;
    auto cpu_ms = [&](auto&& run, std::vector<double>& out) {
      cl_check(rt.queue().finish(), "clFinish");
      double a = process_ms();
      run();
      cl_check(rt.queue().finish(), "clFinish");
      out.push_back(process_ms() - a);
    };
    rt.take_stage_times();
    CpuTimes before = cpu_times();
    for (int r = 0; r < repeat; ++r) {
      cpu_ms([&] { count_fragments(p, g, starts); }, count_cpu);
      cpu_ms([&] { raster_exact(p, g); }, new_cpu);
      for (auto& st : rt.take_stage_times()) {
        if (st.name == "raster.count") count_ms.push_back(st.ms);
        if (st.name == "raster.exact") new_ms.push_back(st.ms);
      }
      cpu_ms([&] { old_ms.push_back(run_old()); }, old_cpu);
    }
    std::printf("\n%s, transparent: %llu fragments, max %u per pixel; other processes meanwhile: %.2f cores\n",
                name.c_str(), (unsigned long long)cov.fragments, cov.max_depth_complexity,
                other_cores(before, cpu_times()));
    std::printf("  %-52s %8s %8s %8s %9s %9s\n", "exact method, tile kernel", "med ms", "min", "max", "M frag/s",
                "CPU ms");
    struct Row {
      const char* what;
      std::vector<double>*ms, *cpu;
    };
    for (Row row : {Row{"raster_exact: tile's triangles sorted, registers", &new_ms, &new_cpu},
                    Row{"composite_lists: per-pixel lists, insertion sort", &old_ms, &old_cpu},
                    Row{"(its count pass: raster_count, scan, read-back)", &count_ms, &count_cpu}}) {
      Stats st = summarize(*row.ms);
      std::printf("  %-52s %8.3f %8.3f %8.3f %9.0f %9.1f\n", row.what, st.median, st.min, st.max,
                  double(cov.fragments) / (st.median * 1e3), summarize(*row.cpu).median);
    }
    std::printf("  images bit-identical\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 15, w = 1024, h = 768;
  bool composite = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--size" && i + 1 < argc && std::sscanf(argv[++i], "%dx%d", &w, &h) == 2) {}
    else if (a == "--composite") composite = true;
    else {
      std::fprintf(stderr, "usage: strata-kernel-shapes [--repeat R] [--size WxH] [--composite]\n");
      return 2;
    }
  }
  try {
    const char* threads = std::getenv("POCL_MAX_PTHREAD_COUNT");
    Runtime rt("");
    cl_uint units = 0;
    cl_check(rt.device().getInfo(CL_DEVICE_MAX_COMPUTE_UNITS, &units), "clGetDeviceInfo");
    std::printf("strata-kernel-shapes: %dx%d, %d repeats after 1 warm-up; %s (%s); POCL_MAX_PTHREAD_COUNT=%s, "
                "%u compute units\n",
                w, h, repeat, rt.info().name.c_str(), rt.info().driver.c_str(), threads ? threads : "(unset)", units);
    Shapes shapes(rt);
    if (composite) return composite_experiment(rt, shapes, w, h, repeat);
    struct Case {
      int quads, small;
    };
    for (Case sc : {Case{64, 0}, Case{0, 4000}, Case{64, 4000}}) {
      strata::Scene scene = strata::bench::quads_and_small(sc.quads, sc.small, w, h, false);
      std::string name = scene.source;
      glm::mat4 vp = strata::detail::view_projection(scene.camera, w, h);
      Pipeline p(rt, std::move(scene));
      Pipeline::Geometry g = p.setup_and_bin(vp, w, h);
      rt.take_stage_times();
      Result ref = library_reference(p, g);
      uint64_t fragments = 0;
      uint32_t max_depth = 0;
      for (uint32_t c : ref.count) {
        fragments += c;
        max_depth = std::max(max_depth, c);
      }
      // Work measure shared by every shape: each bin entry is a triangle against 256 pixels × 3 edges.
      double edge_tests = double(g.bin_entries) * ST_TILE * ST_TILE * 3;
      std::printf("\n%s: %u setup triangles, %llu bin entries, %llu fragments, max %u per pixel\n", name.c_str(),
                  g.setup_triangles, (unsigned long long)g.bin_entries, (unsigned long long)fragments, max_depth);

      // Check every shape on its first (warm-up) launch, outputs poisoned before.
      size_t pixels = size_t(w) * size_t(h);
      cl::Buffer out_count = scratch(rt, pixels * 4), out_depth = scratch(rt, pixels * 4);
      struct Launch {
        cl::Kernel kernel;
        cl::NDRange global, local;
        cl::Event run(Runtime& r) {
          cl::Event ev;
          cl_check(r.queue().enqueueNDRangeKernel(kernel, cl::NullRange, global, local, nullptr, &ev),
                   "clEnqueueNDRangeKernel");
          return ev;
        }
      };
      std::vector<Launch> launches;
      Result shape_c;
      for (const Shape& s : kShapes) {
        Launch l{shapes.kernel(s), {}, {}};
        strata::detail::set_args(l.kernel, p.setup_records(), p.bins(), p.tile_start(), g.tiles_x, w, h, out_count,
                                 out_depth);
        size_t n = s.map == Map::Row ? size_t(g.tiles) * ST_TILE : g.tiles;
        if (s.map != Map::Pixel && n % s.local)
          throw strata::Error(std::string("shape ") + s.key + ": local size must divide the work-items");
        l.global = s.map == Map::Pixel ? cl::NDRange(g.tiles_x * ST_TILE, g.tiles_y * ST_TILE) : cl::NDRange(n);
        l.local = s.map == Map::Pixel ? cl::NDRange(ST_TILE, ST_TILE) : cl::NDRange(s.local);
        cl_check(rt.queue().enqueueFillBuffer(out_count, uint32_t(0xDEADBEEF), 0, pixels * 4), "clEnqueueFillBuffer");
        cl_check(rt.queue().enqueueFillBuffer(out_depth, uint32_t(0xDEADBEEF), 0, pixels * 4), "clEnqueueFillBuffer");
        l.run(rt);
        Result got{std::vector<uint32_t>(pixels), std::vector<float>(pixels)};
        cl_check(rt.queue().enqueueReadBuffer(out_count, CL_TRUE, 0, pixels * 4, got.count.data()), "clEnqueueReadBuffer");
        cl_check(rt.queue().enqueueReadBuffer(out_depth, CL_TRUE, 0, pixels * 4, got.depth.data()), "clEnqueueReadBuffer");
        std::string diff = compare(got, ref, w);
        if (diff.empty() && !shape_c.count.empty()) diff = compare(got, shape_c, w);
        if (!diff.empty()) {
          std::fprintf(stderr, "strata-kernel-shapes: MISMATCH: shape %s (%s) on %s: %s\n", s.key, s.kernel,
                       name.c_str(), diff.c_str());
          return 1;
        }
        if (shape_c.count.empty()) shape_c = std::move(got);
        launches.push_back(l);
      }

      // Timed rounds: every shape once a round, then the library's two raster kernels, so load
      // from elsewhere on the machine falls on all of them alike.
      std::vector<std::vector<double>> ms(launches.size());
      std::vector<double> lib_count, lib_nearest;
      auto stage_ms = [&](const char* stage) {
        for (auto& st : rt.take_stage_times())
          if (st.name == stage) return st.ms;
        throw strata::Error(std::string("internal: no stage ") + stage);
      };
      CpuTimes before = cpu_times();
      for (int r = 0; r < repeat; ++r) {
        std::vector<cl::Event> evs;
        for (Launch& l : launches) evs.push_back(l.run(rt));
        cl_check(rt.queue().finish(), "clFinish");
        for (size_t i = 0; i < evs.size(); ++i) ms[i].push_back(event_ms(evs[i]));
        std::vector<uint32_t> starts;
        count_fragments(p, g, starts);
        lib_count.push_back(stage_ms("raster.count"));
        opaque_layer(p, g, false);
        lib_nearest.push_back(stage_ms("raster.layer"));
      }
      std::printf("  other processes meanwhile: %.2f cores busy on average\n", other_cores(before, cpu_times()));
      std::printf("  %-6s %-44s %8s %8s %8s %9s %9s\n", "shape", "", "med ms", "min", "max", "G edge/s", "M frag/s");
      print_row("lib", "library raster_count (count only)", summarize(lib_count), edge_tests, double(fragments));
      print_row("lib", "library raster_layer, opaque (+ shading)", summarize(lib_nearest), edge_tests, double(fragments));
      for (size_t i = 0; i < launches.size(); ++i)
        print_row(kShapes[i].key, kShapes[i].what, summarize(ms[i]), edge_tests, double(fragments));
      std::fflush(stdout);
      std::printf("  all shapes bit-identical to the library's counts and depths\n");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata-kernel-shapes: %s\n", e.what());
    return 1;
  }
  return 0;
}
