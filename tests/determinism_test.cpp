// Determinism: the same scene and options give bit-identical output on every run, with any
// number of PoCL threads and at either kernel row width (STRATA_VECTOR_WIDTH 8 or 16), for every
// method, anti-aliased (RenderOptions::samples) too.
//
// PoCL reads POCL_MAX_PTHREAD_COUNT once, when the platform starts, so each thread count needs its
// own process. The parent test re-executes this test binary (/proc/self/exe) with the variable
// set and only DeterminismChild.DISABLED_RenderEveryCase selected; the child renders every case
// twice (run to run within one process), writes the first frame's bits to a file, and the parent
// compares the files of 1, 2 and again 2 threads bit by bit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "generated_scenes.hpp"
#include "strata/renderer.hpp"
#include "strata/scene.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace strata;

namespace {

constexpr const char* kOutputVariable = "STRATA_DETERMINISM_OUT";

struct Case {
  std::string name;
  const Scene* scene;
  RenderOptions options;
  bool fragments = false;  // the per-pixel fragment lists instead of the image
};

// One frame's bits: the image's floats (or the fragment lists' counts, keys, colours and
// transmittances).
std::vector<char> bits(Renderer& r, const Case& c) {
  std::vector<char> out;
  auto put = [&](const void* p, std::size_t n) {
    out.insert(out.end(), static_cast<const char*>(p), static_cast<const char*>(p) + n);
  };
  if (c.fragments) {
    Fragments f = r.fragments(c.options);
    put(f.count.data(), f.count.size() * sizeof(uint32_t));
    put(f.key.data(), f.key.size() * sizeof(uint64_t));
    put(f.rgba.data(), f.rgba.size() * sizeof(float));
    put(f.transmittance.data(), f.transmittance.size() * sizeof(float));
  } else {
    Frame f = r.render(c.options);
    put(f.image.rgba.data(), f.image.rgba.size() * sizeof(float));
  }
  return out;
}

// name → bits, as the child wrote them; "compute_units" holds the device's count as text.
std::map<std::string, std::vector<char>> read_results(const std::string& file) {
  std::map<std::string, std::vector<char>> m;
  std::ifstream in(file, std::ios::binary);
  std::string name;
  while (std::getline(in, name)) {
    uint64_t n = 0;
    in.read(reinterpret_cast<char*>(&n), sizeof n);
    std::vector<char> b(n);
    in.read(b.data(), std::streamsize(n));
    if (!in) break;
    m[name] = std::move(b);
  }
  return m;
}

std::string self_path() {
  std::error_code ec;
  return fs::read_symlink("/proc/self/exe", ec).string();
}

}  // namespace

// The child's work; does nothing unless the parent below started it.
TEST(DeterminismChild, DISABLED_RenderEveryCase) {
  const char* out_path = std::getenv(kOutputVariable);
  if (!out_path) GTEST_SKIP() << "run by Determinism.EveryMethodAcrossRunsAndPoclThreadCounts";
  const std::string ex = STRATA_SOURCE_DIR "/scene/examples/";
  const Scene demo = default_scene(), mirror = load_scene(ex + "planar-mirror.json"),
              sphere_env = load_scene(ex + "sphere-envmap.json"), dynamic_env = load_scene(ex + "dynamic-envmap.json"),
              glass_mirrors = load_scene(ex + "glass-and-mirrors.json"), tinted = load_scene(ex + "tinted-glass.json"),
              glossy = load_scene(ex + "glossy.json");
  RenderOptions small;
  small.width = 160;  // 10 × 8 tiles: enough for two threads to interleave
  small.height = 120;
  // textures: alpha-tested cards, textured Phong surfaces and a textured glass (the sampler's
  // lanes at either row width)
  const Scene foliage = bench::foliage_scene(12, 160, 120);
  Scene rough_mirror = mirror;
  rough_mirror.mirrors[0].roughness = 0.4f;
  std::vector<Case> cases;
  for (const MethodInfo& m : methods()) {
    RenderOptions o = small;
    o.method = strata::parse_method(m.name);
    o.mirrors = false;
    cases.push_back({"demo/" + m.name, &demo, o});
    cases.push_back({"foliage/" + m.name, &foliage, o});
    o.mirrors = true;  // reflections and transparency in one frame, under every method
    cases.push_back({"glass-and-mirrors/" + m.name, &glass_mirrors, o});
    cases.push_back({"tinted-glass/" + m.name, &tinted, o});  // coloured transmission: the tint variant
  }
  RenderOptions o = small;
  o.method = strata::Method::stipple;
  o.pattern = strata::StipplePattern::random;
  cases.push_back({"demo/stipple-random", &demo, o});
  o = small;
  o.method = strata::Method::peel;
  o.layers = 3;
  cases.push_back({"demo/peel-3-layers", &demo, o});
  for (MomentSet m : {MomentSet::power8, MomentSet::trig3}) {  // mboit's other moment sets (4 is above)
    o = small;
    o.method = strata::Method::mboit;
    o.moments = m;
    o.mirrors = false;
    cases.push_back({"demo/mboit-" + to_string(m), &demo, o});
    cases.push_back({"foliage/mboit-" + to_string(m), &foliage, o});
  }
  cases.push_back({"demo/fragments", &demo, small, true});
  cases.push_back({"tinted-glass/fragments", &tinted, small, true});
  o = small;
  cases.push_back({"mirror/opaque-stencil", &mirror, o});
  o.stencil = false;
  cases.push_back({"mirror/opaque-no-stencil", &mirror, o});
  o = small;
  o.reflections = strata::ReflectionMode::raytrace;
  cases.push_back({"mirror/raytrace", &mirror, o});
  o = small;
  o.envmap = strata::EnvmapKind::cube;
  cases.push_back({"sphere-envmap/opaque-cube", &sphere_env, o});
  o.envmap = strata::EnvmapKind::sphere;  // the silhouette reflects directions near −z: the rim lookup
  cases.push_back({"sphere-envmap/opaque-sphere", &sphere_env, o});
  o = small;
  cases.push_back({"dynamic-envmap/opaque", &dynamic_env, o});
  // glossy reflection: the prefiltered chain and the split-sum table (lat-long and cube), and the
  // ray tracer's importance-sampled GGX
  cases.push_back({"glossy/opaque", &glossy, o});
  o.envmap = strata::EnvmapKind::cube;
  cases.push_back({"glossy/opaque-cube", &glossy, o});
  o = small;
  o.reflections = strata::ReflectionMode::raytrace;
  cases.push_back({"glossy/raytrace", &glossy, o});
  // a rough mirror: the reflected view everywhere, its nearest depths, the mip pyramid and the
  // lobe filter; and the ray tracer's lobe samples at the mirror
  o = small;
  o.method = Method::abuffer;
  cases.push_back({"rough-mirror/abuffer", &rough_mirror, o});
  o.reflections = strata::ReflectionMode::raytrace;
  cases.push_back({"rough-mirror/raytrace", &rough_mirror, o});
  // anti-aliasing: the sample frames and their resolve (the sum in sample order)
  for (const char* m : {"abuffer", "wboit", "opaque"}) {
    o = small;
    o.method = strata::parse_method(m);
    o.samples = 4;
    cases.push_back({std::string("glass-and-mirrors/") + m + "-4-samples", &glass_mirrors, o});
  }
  o = small;
  o.samples = 2;
  cases.push_back({"sphere-envmap/opaque-2-samples", &sphere_env, o});
  // abuffer's one multisample pass (textures, Phong, the tint variant; tinted-glass's spheres
  // crowd tiles past 256 triangles: their fragment lists per sample), and sample shading
  for (const Scene* sc : {&foliage, &tinted}) {
    o = small;
    o.method = Method::abuffer;
    o.samples = 4;
    cases.push_back({std::string(sc == &foliage ? "foliage" : "tinted-glass") + "/abuffer-4-multisample", sc, o});
  }
  o = small;
  o.method = Method::abuffer;
  o.mirrors = false;
  o.samples = 8;
  cases.push_back({"demo/abuffer-8-multisample", &demo, o});
  o.sample_shading = true;
  o.samples = 2;
  cases.push_back({"demo/abuffer-2-sample-shading", &demo, o});
  o = small;
  o.method = Method::wboit;
  o.mirrors = false;
  o.samples = 4;
  cases.push_back({"foliage/wboit-4-multisample", &foliage, o});
  o.method = Method::wavg;
  cases.push_back({"tinted-glass/wavg-4-multisample", &tinted, o});
  o = small;
  o.samples = 4;
  o.sample = 2;  // a multisample frame's fragments at one sample
  cases.push_back({"foliage/fragments-sample-2-of-4", &foliage, o, true});

  std::ofstream out(out_path, std::ios::binary);
  auto write = [&](const std::string& name, const std::vector<char>& b) {
    out << name << '\n';
    uint64_t n = b.size();
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    out.write(b.data(), std::streamsize(n));
  };
  const std::string units = std::to_string(test::context().device().compute_units);
  write("compute_units", std::vector<char>(units.begin(), units.end()));
  const std::string width = std::to_string(test::context().device().row_width);
  write("row_width", std::vector<char>(width.begin(), width.end()));
  std::map<const Scene*, std::unique_ptr<Renderer>> renderers;
  for (const Case& c : cases) {
    auto& r = renderers[c.scene];
    if (!r) r = std::make_unique<Renderer>(test::context(), *c.scene);
    std::vector<char> first = bits(*r, c), second = bits(*r, c);
    ASSERT_FALSE(first.empty()) << c.name;
    EXPECT_EQ(first, second) << c.name << ": two frames in one process differ";
    write(c.name, first);
  }
  ASSERT_TRUE(out.good());
}

TEST(Determinism, EveryMethodAcrossRunsAndPoclThreadCounts) {
  const std::string exe = self_path();
  ASSERT_FALSE(exe.empty());
  const fs::path dir = fs::temp_directory_path() / ("strata-determinism-" + std::to_string(getpid()));
  fs::create_directories(dir);
  struct Run {
    int threads;
    int row_width;  // STRATA_VECTOR_WIDTH: the kernels' row width, which changes no bit either
    std::string file;
  };
  std::vector<Run> runs = {{1, 16, (dir / "t1.bin").string()},
                           {2, 16, (dir / "t2.bin").string()},
                           {2, 16, (dir / "t2b.bin").string()},
                           {2, 8, (dir / "t2w8.bin").string()},
                           {1, 8, (dir / "t1w8.bin").string()}};
  std::vector<std::map<std::string, std::vector<char>>> results;
  for (const Run& run : runs) {
    const std::string log = run.file + ".log";
    const std::string cmd = "POCL_MAX_PTHREAD_COUNT=" + std::to_string(run.threads) +
                            " STRATA_VECTOR_WIDTH=" + std::to_string(run.row_width) + " " + kOutputVariable + "='" +
                            run.file + "' '" + exe +
                            "' --gtest_filter=DeterminismChild.DISABLED_RenderEveryCase --gtest_also_run_disabled_tests >'" +
                            log + "' 2>&1";
    const int status = std::system(cmd.c_str());
    std::ifstream l(log);
    const std::string child_log((std::istreambuf_iterator<char>(l)), std::istreambuf_iterator<char>());
    ASSERT_EQ(status, 0) << "child with " << run.threads << " PoCL threads failed:\n" << child_log;
    results.push_back(read_results(run.file));
    const auto& units = results.back()["compute_units"];
    // PoCL 3.1's name for the variable (renamed in 4.0): without its effect the comparison
    // would compare a thread count with itself.
    ASSERT_EQ(std::string(units.begin(), units.end()), std::to_string(run.threads))
        << "POCL_MAX_PTHREAD_COUNT=" << run.threads << " did not reach PoCL";
    const auto& width = results.back()["row_width"];
    ASSERT_EQ(std::string(width.begin(), width.end()), std::to_string(run.row_width))
        << "STRATA_VECTOR_WIDTH=" << run.row_width << " did not reach the kernels";
  }
  ASSERT_GE(results[0].size(), methods().size() + 1);
  for (const MethodInfo& m : methods()) EXPECT_TRUE(results[0].count("demo/" + m.name)) << m.name;
  for (std::size_t i = 1; i < results.size(); ++i) {
    ASSERT_EQ(results[i].size(), results[0].size());
    for (const auto& [name, b] : results[0]) {
      if (name == "compute_units" || name == "row_width") continue;
      const std::vector<char>& other = results[i][name];
      ASSERT_EQ(other.size(), b.size()) << name;
      std::size_t differing = 0, first = 0;
      for (std::size_t k = b.size(); k-- > 0;)
        if (b[k] != other[k]) ++differing, first = k;
      EXPECT_EQ(differing, 0u) << name << ": " << runs[0].threads << " vs " << runs[i].threads << " PoCL threads, row width "
                               << runs[0].row_width << " vs " << runs[i].row_width << " (run " << i
                               << "): " << differing << " bytes differ, the first at byte " << first;
    }
  }
  fs::remove_all(dir);
}
