// strata tests — the `strata` command line as a user runs it: a child process per invocation,
// stdout and stderr captured separately, files written under a per-test temporary directory.
//
// Contract (docs/cli.md): exit code 0 on success; for any bad input a non-zero
// exit code and exactly one line on stderr naming the problem; the stats JSON keys; PNG is 8-bit
// sRGB, EXR float linear; output bit-identical for any number of PoCL threads.
#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "asset_writer.hpp"
#include "strata/renderer.hpp"
#include "strata/version.hpp"

#ifndef STRATA_CLI_PATH
#error "STRATA_CLI_PATH must name the strata executable (tests/CMakeLists.txt)"
#endif

namespace fs = std::filesystem;

namespace {

struct RunResult {
  int exit_code = -1;  // the child's exit status; 128 + signal if it was killed
  std::string out;
  std::string err;
};

// Runs the CLI with `args`; `env` entries NAME=VALUE are added to (or replace those in) the
// parent's environment; `cwd`, if given, is the child's working folder; with `stderr_fd` >= 0
// the child's stderr is that descriptor (a terminal) instead of a pipe, and `err` stays empty.
// Gives up and kills the child after two minutes.
RunResult run_cli(const std::vector<std::string>& args, const std::vector<std::string>& env = {},
                  const std::string& cwd = "", int stderr_fd = -1) {
  std::vector<std::string> argv_s = {STRATA_CLI_PATH};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::vector<std::string> env_s;
  for (char** e = environ; *e; ++e) {
    std::string entry = *e;
    std::string name = entry.substr(0, entry.find('='));
    bool replaced = std::any_of(env.begin(), env.end(), [&](const std::string& x) { return x.rfind(name + "=", 0) == 0; });
    if (!replaced) env_s.push_back(entry);
  }
  env_s.insert(env_s.end(), env.begin(), env.end());
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);

  RunResult r;
  int out_pipe[2], err_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0 || pipe2(err_pipe, O_CLOEXEC) != 0) {
    ADD_FAILURE() << "pipe2: " << std::strerror(errno);
    return r;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, out_pipe[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, stderr_fd >= 0 ? stderr_fd : err_pipe[1], STDERR_FILENO);
  if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa, cwd.c_str());
  pid_t pid = -1;
  int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  close(out_pipe[1]);
  close(err_pipe[1]);
  if (rc != 0) {
    close(out_pipe[0]);
    close(err_pipe[0]);
    ADD_FAILURE() << "posix_spawn " << argv[0] << ": " << std::strerror(rc);
    return r;
  }

  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* sinks[2] = {&r.out, &r.err};
  int open_fds = 2;
  bool timed_out = false;
  while (open_fds > 0) {
    int n = poll(fds, 2, 120000);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      timed_out = true;
      kill(pid, SIGKILL);
      break;
    }
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      ssize_t got = read(fds[i].fd, buf, sizeof buf);
      if (got > 0) {
        sinks[i]->append(buf, size_t(got));
      } else if (got == 0 || errno != EINTR) {
        close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  for (auto& f : fds)
    if (f.fd >= 0) close(f.fd);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  EXPECT_FALSE(timed_out) << "strata did not finish within 120 s";
  return r;
}

std::string describe(const RunResult& r) {
  return "exit code " + std::to_string(r.exit_code) + "\n--- stdout ---\n" + r.out + "--- stderr ---\n" + r.err;
}

size_t line_count(const std::string& s) { return size_t(std::count(s.begin(), s.end(), '\n')); }

// A float image as the file holds it (no colour conversion), for bit-exact comparisons.
struct RawImage {
  OIIO::ImageSpec spec;
  std::vector<float> pixels;
};

RawImage read_raw(const std::string& path) {
  RawImage img;
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    ADD_FAILURE() << path << ": " << OIIO::geterror();
    return img;
  }
  img.spec = in->spec();
  img.pixels.resize(size_t(img.spec.width) * img.spec.height * img.spec.nchannels);
  EXPECT_TRUE(in->read_image(0, 0, 0, img.spec.nchannels, OIIO::TypeDesc::FLOAT, img.pixels.data())) << in->geterror();
  return img;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("strata_cli_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    if (!HasFailure()) fs::remove_all(dir_, ec);  // keep the files of a failed test for a look
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write_file(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }

  // A bad input: non-zero exit code and exactly one non-empty line on stderr containing `needle`.
  void expect_one_line_error(const std::vector<std::string>& args, const std::string& needle) {
    RunResult r = run_cli(args);
    std::string cmd = "strata";
    for (const auto& a : args) cmd += " " + a;
    EXPECT_NE(r.exit_code, 0) << cmd << "\n" << describe(r);
    EXPECT_EQ(line_count(r.err), 1u) << cmd << ": expected exactly one line on stderr\n" << describe(r);
    EXPECT_GT(r.err.size(), 1u) << cmd;
    EXPECT_NE(r.err.find(needle), std::string::npos) << cmd << ": stderr should name '" << needle << "'\n" << describe(r);
  }

  fs::path dir_;
};

TEST_F(Cli, MethodsListsOpaque) {
  RunResult r = run_cli({"methods"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  bool found = false;
  size_t start = 0;
  while (start < r.out.size()) {
    size_t end = r.out.find('\n', start);
    std::string line = r.out.substr(start, end == std::string::npos ? std::string::npos : end - start);
    // "opaque" as the first word, followed by a summary
    if (line.rfind("opaque", 0) == 0 && line.size() > 7 && std::isspace(static_cast<unsigned char>(line[6])))
      found = true;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  EXPECT_TRUE(found) << describe(r);
  EXPECT_TRUE(r.err.empty()) << describe(r);
}

TEST_F(Cli, DevicesListsPocl) {
  RunResult r = run_cli({"devices"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("Portable Computing Language"), std::string::npos) << describe(r);
  // devices are numbered P:D at the start of a line
  EXPECT_TRUE(r.out.size() > 3 && std::isdigit(static_cast<unsigned char>(r.out[0])) && r.out.find(':') < 4)
      << describe(r);
}

TEST_F(Cli, RenderPngAndStats) {
  RunResult r = run_cli({"render", "-o", path("x.png"), "--stats", path("s.json"), "--repeat", "3", "--size", "160x120"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_TRUE(r.err.empty()) << describe(r);

  {
    auto in = OIIO::ImageInput::open(path("x.png"));
    ASSERT_TRUE(in) << OIIO::geterror();
    EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
    EXPECT_EQ(in->spec().nchannels, 4);
  }
  strata::Image img = strata::read_image(path("x.png"));
  EXPECT_EQ(img.width, 160);
  EXPECT_EQ(img.height, 120);
  size_t covered = 0;
  for (size_t i = 3; i < img.rgba.size(); i += 4) covered += img.rgba[i] > 0.0f;
  EXPECT_GT(covered, 0u) << "the demo scene rendered nothing";

  std::ifstream js(path("s.json"));
  ASSERT_TRUE(js) << "no stats file";
  nlohmann::json j = nlohmann::json::parse(js, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << "stats file is not JSON";
  for (const char* key :
       {"method", "width", "height", "triangles", "fragments", "max_depth_complexity", "passes", "ms", "device"})
    ASSERT_TRUE(j.contains(key)) << "stats lack '" << key << "':\n" << j.dump(2);
  EXPECT_EQ(j["method"], "abuffer") << "render's default method is the exact one";
  ASSERT_TRUE(j.contains("error")) << j.dump(2);
  EXPECT_EQ(j["error"]["fraction_over_1_255"], 0.0) << "the default method is exact on the demo scene";
  EXPECT_EQ(j["width"], 160);
  EXPECT_EQ(j["height"], 120);
  EXPECT_GT(j["triangles"].get<double>(), 0);
  EXPECT_GT(j["fragments"].get<double>(), 0);
  EXPECT_GE(j["fragments"].get<double>(), double(covered)) << "every covered pixel has a fragment";
  EXPECT_GE(j["max_depth_complexity"].get<double>(), 1);
  EXPECT_GE(j["passes"].get<double>(), 1);
  ASSERT_TRUE(j["device"].is_string());
  EXPECT_FALSE(j["device"].get<std::string>().empty());
  const auto& ms = j["ms"];
  for (const char* key : {"median", "min", "max"}) ASSERT_TRUE(ms.contains(key) && ms[key].is_number()) << ms.dump();
  double mn = ms["min"], med = ms["median"], mx = ms["max"];
  EXPECT_GT(mn, 0.0);
  EXPECT_LE(mn, med);
  EXPECT_LE(med, mx);
  EXPECT_LT(mx, 60000.0) << "a 160x120 frame took over a minute";
  if (j.contains("repeats")) {
    EXPECT_EQ(j["repeats"], 3);
  }
  if (j.contains("ms_all")) {
    EXPECT_EQ(j["ms_all"].size(), 3u);
  }
}

// --samples 4: the statistics say so, and the default (exact) method matches the exact reference
// at the same four sample positions.
TEST_F(Cli, SamplesFourIsMeasuredAgainstTheReferenceAtFourSamples) {
  RunResult r = run_cli({"render", "--samples", "4", "-o", path("x.png"), "--stats", path("s.json"), "--size", "96x72"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("4 samples per pixel"), std::string::npos) << describe(r);
  std::ifstream js(path("s.json"));
  nlohmann::json j = nlohmann::json::parse(js, nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["samples"], 4);
  ASSERT_TRUE(j.contains("error")) << j.dump(2);
  EXPECT_NE(j["error"]["reference"].get<std::string>().find("4 samples"), std::string::npos) << j.dump(2);
  EXPECT_EQ(j["error"]["fraction_over_1_255"], 0.0) << j.dump(2);
  EXPECT_EQ(j["multisample_pass"], true) << "abuffer's one multisample pass";
  EXPECT_NE(r.out.find("multisample: one pass"), std::string::npos) << describe(r);
  // --sample-shading: a frame per sample position, each sample shaded at its own position
  r = run_cli({"render", "--samples", "4", "--sample-shading", "-o", path("y.png"), "--stats", path("t.json"),
               "--size", "96x72"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("one render each"), std::string::npos) << describe(r);
  std::ifstream jt(path("t.json"));
  nlohmann::json t = nlohmann::json::parse(jt, nullptr, false);
  ASSERT_FALSE(t.is_discarded());
  EXPECT_EQ(t["multisample_pass"], false);
  EXPECT_EQ(t["error"]["fraction_over_1_255"], 0.0) << t.dump(2);
}

// EXR: float channels, linear values — the same frame as the PNG, without the sRGB encoding.
TEST_F(Cli, RenderExrIsFloatLinear) {
  for (const char* name : {"f.exr", "f.png"}) {
    RunResult r = run_cli({"render", "-o", path(name), "--size", "96x72"});
    ASSERT_EQ(r.exit_code, 0) << describe(r);
  }
  RawImage raw = read_raw(path("f.exr"));
  EXPECT_EQ(raw.spec.width, 96);
  EXPECT_EQ(raw.spec.height, 72);
  EXPECT_EQ(raw.spec.nchannels, 4);
  EXPECT_EQ(raw.spec.format, OIIO::TypeDesc::FLOAT) << raw.spec.format.c_str();
  std::string cs = raw.spec.get_string_attribute("oiio:ColorSpace");
  EXPECT_TRUE(cs.empty() || cs == "Linear" || cs == "linear") << "EXR colour space " << cs;

  // read_image decodes the PNG's sRGB: within 8-bit quantization it must match the EXR values as
  // stored. If the EXR held sRGB-encoded values, mid tones would differ by up to ~0.3.
  strata::Image exr = strata::read_image(path("f.exr"));
  strata::Image png = strata::read_image(path("f.png"));
  ASSERT_EQ(exr.rgba.size(), png.rgba.size());
  ASSERT_EQ(exr.rgba.size(), raw.pixels.size());
  EXPECT_EQ(exr.rgba, raw.pixels) << "read_image must return an EXR's values unchanged";
  double worst = 0;
  size_t mid_tones = 0;
  for (size_t i = 0; i < exr.rgba.size(); ++i) {
    float e = std::clamp(exr.rgba[i], 0.0f, 1.0f);
    worst = std::max(worst, double(std::abs(e - png.rgba[i])));
    if (i % 4 != 3 && e > 0.05f && e < 0.6f) ++mid_tones;
  }
  EXPECT_GT(mid_tones, 100u) << "the test needs mid tones to tell linear from sRGB";
  EXPECT_LT(worst, 0.01) << "EXR and PNG of the same frame disagree beyond 8-bit quantization";
}

TEST_F(Cli, DeterministicAcrossPoclThreadCounts) {
  // The variable must reach PoCL (it was renamed in PoCL 4.0): with 1 thread the device has 1
  // compute unit, else the comparison below would compare a thread count with itself.
  RunResult dev = run_cli({"devices"}, {"POCL_MAX_PTHREAD_COUNT=1"});
  ASSERT_EQ(dev.exit_code, 0) << describe(dev);
  EXPECT_NE(dev.out.find(" 1 compute unit"), std::string::npos)
      << "POCL_MAX_PTHREAD_COUNT=1 had no visible effect\n" << describe(dev);

  std::vector<RawImage> images;
  for (const char* threads : {"1", "2"}) {
    std::string out = path(std::string("t") + threads + ".exr");
    RunResult r = run_cli({"render", "--size", "256x192", "-o", out}, {std::string("POCL_MAX_PTHREAD_COUNT=") + threads});
    ASSERT_EQ(r.exit_code, 0) << "POCL_MAX_PTHREAD_COUNT=" << threads << "\n" << describe(r);
    images.push_back(read_raw(out));
  }
  ASSERT_EQ(images[0].spec.width, 256);
  ASSERT_EQ(images[0].spec.height, 192);
  ASSERT_EQ(images[0].spec.format, OIIO::TypeDesc::FLOAT);
  ASSERT_EQ(images[0].pixels.size(), images[1].pixels.size());
  ASSERT_TRUE(std::any_of(images[0].pixels.begin(), images[0].pixels.end(), [](float v) { return v != 0.0f; }));
  size_t differing = 0, first = 0;
  for (size_t i = images[0].pixels.size(); i-- > 0;)
    if (std::memcmp(&images[0].pixels[i], &images[1].pixels[i], sizeof(float)) != 0) {
      ++differing;
      first = i;
    }
  EXPECT_EQ(differing, 0u) << "1 vs 2 PoCL threads: " << differing << " float values differ, the first at pixel "
                           << first / 4 << " channel " << first % 4;
}

TEST_F(Cli, MissingSceneFile) {
  expect_one_line_error({"render", path("no_such_scene.json"), "-o", path("x.png")}, "no_such_scene.json");
}

TEST_F(Cli, SceneSyntaxErrorNamesFileLineColumn) {
  // the stray second comma is line 3, column 22 (1-based)
  std::string scene = write_file("broken.json", "{\n  \"camera\": {\n    \"eye\": [0, 0, 5],,\n  }\n}\n");
  expect_one_line_error({"render", scene, "-o", path("x.png")}, "broken.json:3:22");
}

// --- glTF and OBJ files as scenes ---------------------------------------------------------------------

namespace {

// A unit quad facing +Z at the origin, a sun, and two cameras at (0, 0, 3): "front" looking at
// it (down −Z), "away" turned 180° about Y (looking along +Z, at nothing).
void write_quad_gltf(const std::string& file) {
  strata_test::Gltf g;
  g.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  g.doc["materials"] = {{{"name", "red"}, {"pbrMetallicRoughness", {{"baseColorFactor", {1, 0, 0, 1}}}}}};
  g.node({{"name", "quad"},
          {"mesh", g.mesh({-0.5f, -0.5f, 0, 0.5f, -0.5f, 0, 0.5f, 0.5f, 0, -0.5f, 0.5f, 0}, {}, {0, 1, 2, 0, 2, 3}, 0)}});
  g.doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}, {"zfar", 10}}}}};
  g.node({{"name", "front"}, {"camera", 0}, {"translation", {0, 0, 3}}});
  g.node({{"name", "away"}, {"camera", 0}, {"translation", {0, 0, 3}}, {"rotation", {0, 1, 0, 0}}});
  g.doc["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "directional"}}};
  g.node({{"name", "sun"}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  g.write_gltf(file, "quad.bin");
}

size_t covered_pixels(const std::string& png) {
  strata::Image img = strata::read_image(png);
  size_t covered = 0;
  for (size_t i = 3; i < img.rgba.size(); i += 4) covered += img.rgba[i] > 0.0f;
  return covered;
}

}  // namespace

TEST_F(Cli, GltfRendersFromItsCamera) {
  write_quad_gltf(path("quad.gltf"));
  RunResult r = run_cli({"render", path("quad.gltf"), "--size", "64x48", "-o", path("front.png")});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_TRUE(r.err.empty()) << describe(r);  // no "unknown key" warnings: it is read as glTF
  const size_t front = covered_pixels(path("front.png"));
  // the quad (1 wide at distance 3, 0.8 rad vertically) covers about a third of the rows
  EXPECT_GT(front, 64u * 48u / 20) << "the file's first camera looks at the quad";
  EXPECT_LT(front, 64u * 48u / 2);
  r = run_cli({"render", path("quad.gltf"), "--camera", "away", "--size", "64x48", "-o", path("away.png")});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(covered_pixels(path("away.png")), 0u) << "--camera away looks away from the quad";
  r = run_cli({"render", path("quad.gltf"), "--camera", "0", "--size", "64x48", "-o", path("zero.png")});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(covered_pixels(path("zero.png")), front);
}

TEST_F(Cli, BadCameraListsTheFilesCameras) {
  write_quad_gltf(path("quad.gltf"));
  expect_one_line_error({"render", path("quad.gltf"), "--camera", "top", "-o", path("x.png")},
                        "camera 'top' not found; its cameras are 0 'front', 1 'away'");
  expect_one_line_error({"render", "--camera", "1", "-o", path("x.png")},
                        "<default scene>: camera '1' not found; the scene has no cameras from a glTF or mesh file");
}

TEST_F(Cli, ObjIsASceneFramedOnItsBounds) {
  std::string obj = write_file("tri.obj", "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n");
  RunResult r = run_cli({"render", obj, "--size", "64x48", "-o", path("tri.png")});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_TRUE(r.err.empty()) << describe(r);
  EXPECT_GT(covered_pixels(path("tri.png")), 64u * 48u / 10);
}

TEST_F(Cli, EmptySceneIsAnErrorUnlessAllowed) {
  std::string scene = write_file("typo.json", R"({"objcts": []})");
  RunResult r = run_cli({"render", scene, "-o", path("x.png")});
  EXPECT_EQ(r.exit_code, 1) << describe(r);
  // the warning about the key, then the one-line error
  EXPECT_EQ(line_count(r.err), 2u) << describe(r);
  EXPECT_NE(r.err.find("did you mean 'objects'?"), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("strata: " + scene + ": the scene has nothing to draw"), std::string::npos) << describe(r);
  EXPECT_FALSE(fs::exists(path("x.png")));
  r = run_cli({"render", write_file("empty.json", "{}"), "--allow-empty", "--size", "16x16", "-o", path("y.png")});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(covered_pixels(path("y.png")), 0u);
}

TEST_F(Cli, EnvironmentOption) {
  std::vector<float> sky(8 * 4 * 4, 0.25f);
  strata_test::write_image_file(path("sky.exr"), 8, 4, 4, OIIO::TypeDesc::FLOAT, sky.data());
  RunResult r = run_cli({"render", "--environment", path("sky.exr"), "--size", "32x24", "--no-reference", "-o", path("x.png")});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  expect_one_line_error({"render", "--environment", path("nowhere.exr"), "-o", path("x.png")}, "nowhere.exr");
}

TEST_F(Cli, UnknownMethod) {
  expect_one_line_error({"render", "--method", "no-such-method", "-o", path("x.png")}, "no-such-method");
}

TEST_F(Cli, BadSizeZero) { expect_one_line_error({"render", "--size", "0x10", "-o", path("x.png")}, "0x10"); }
TEST_F(Cli, BadSizeTooLarge) { expect_one_line_error({"render", "--size", "9000x10", "-o", path("x.png")}, "9000"); }
TEST_F(Cli, BadSizeSyntax) { expect_one_line_error({"render", "--size", "abc", "-o", path("x.png")}, "abc"); }
TEST_F(Cli, BadSamplesThree) {
  expect_one_line_error({"render", "--samples", "3", "-o", path("x.png")}, "--samples 3: expected 1, 2, 4, 8 or 16");
}
TEST_F(Cli, BadSamplesWithDeep) {
  expect_one_line_error({"render", "--samples", "4", "--deep", path("d.exr"), "-o", path("x.png")}, "--samples 1");
}
TEST_F(Cli, BadRepeatZero) { expect_one_line_error({"render", "--repeat", "0", "-o", path("x.png")}, "--repeat"); }

// Errors found by the option parser itself obey the same one-line contract.
TEST_F(Cli, BadRepeatNotANumber) {
  expect_one_line_error({"render", "--repeat", "abc", "-o", path("x.png")}, "--repeat");
}
TEST_F(Cli, UnknownFlag) { expect_one_line_error({"render", "--no-such-flag", "-o", path("x.png")}, "--no-such-flag"); }

TEST_F(Cli, UnwritableOutput) {
  expect_one_line_error({"render", "-o", "/nonexistent/dir/x.png", "--size", "32x24"}, "/nonexistent/dir/x.png");
}

TEST_F(Cli, UnknownImageExtension) {
  expect_one_line_error({"render", "-o", path("x.notanimage"), "--size", "32x24"}, "x.notanimage");
}

// --- the conventions a user expects ---------------------------------------------------------------

TEST_F(Cli, VersionPrintsTheVersion) {
  RunResult r = run_cli({"--version"});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out, std::string("strata ") + STRATA_VERSION_STRING + "\n") << describe(r);
  EXPECT_EQ(std::string(strata::version()), STRATA_VERSION_STRING);
  EXPECT_TRUE(r.err.empty()) << describe(r);
}

TEST_F(Cli, NoCommandIsAUsageErrorNamingTheCommands) {
  RunResult r = run_cli({});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_EQ(line_count(r.err), 1u) << describe(r);
  EXPECT_NE(r.err.find("render, methods or devices"), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("strata --help"), std::string::npos) << describe(r);
}

TEST_F(Cli, UnknownCommandIsNamed) {
  RunResult r = run_cli({"frobnicate"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_EQ(line_count(r.err), 1u) << describe(r);
  EXPECT_NE(r.err.find("unknown command 'frobnicate'"), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("strata --help"), std::string::npos) << describe(r);
}

// A bad option of `render` points at the help that lists render's options.
TEST_F(Cli, RenderUsageErrorsPointAtRenderHelp) {
  for (const std::vector<std::string>& args : {std::vector<std::string>{"render", "--bogus"},
                                               {"render", "--repeat", "abc", "-o", path("x.png")},
                                               {"--device", "0:0", "render", "--size"}}) {
    RunResult r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args[1] << "\n" << describe(r);
    EXPECT_EQ(line_count(r.err), 1u) << describe(r);
    EXPECT_NE(r.err.find("(see strata render --help)"), std::string::npos) << describe(r);
  }
  RunResult r = run_cli({"methods", "--bogus"});
  EXPECT_EQ(r.exit_code, 2) << describe(r);
  EXPECT_NE(r.err.find("(see strata methods --help)"), std::string::npos) << describe(r);
}

// Every option's help names its default: the blocks of the help that start with an option
// (continuation lines included), except --help and --version.
void expect_defaults_shown(const std::string& help, const std::string& which) {
  std::vector<std::string> blocks;
  size_t start = 0;
  bool in_options = false;
  while (start < help.size()) {
    size_t end = help.find('\n', start);
    std::string line = help.substr(start, end == std::string::npos ? std::string::npos : end - start);
    start = end == std::string::npos ? help.size() : end + 1;
    size_t first = line.find_first_not_of(' ');
    if (line.rfind("Options:", 0) == 0) in_options = true;
    else if (first == 0) in_options = false;  // "Positionals:", "Subcommands:", ...
    if (!in_options || first == std::string::npos || first == 0) continue;
    if (line[first] == '-') blocks.push_back(line);
    else if (!blocks.empty()) blocks.back().append(1, ' ').append(line, first, std::string::npos);
  }
  EXPECT_GE(blocks.size(), 3u) << which << ":\n" << help;
  for (const std::string& b : blocks) {
    if (b.find("--help") != std::string::npos || b.find("--version") != std::string::npos) continue;
    EXPECT_NE(b.find("default"), std::string::npos) << which << ": no default in\n" << b;
  }
}

TEST_F(Cli, HelpShowsEveryDefault) {
  RunResult top = run_cli({"--help"});
  ASSERT_EQ(top.exit_code, 0) << describe(top);
  expect_defaults_shown(top.out, "strata --help");
  for (const char* s : {"--version", "-q", "-v", "render", "methods", "devices"})
    EXPECT_NE(top.out.find(s), std::string::npos) << s << "\n" << top.out;

  RunResult r = run_cli({"render", "--help"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  expect_defaults_shown(r.out, "strata render --help");
  EXPECT_NE(r.out.find("default: abuffer"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("default: strata.png"), std::string::npos) << r.out;
  // --layers names every method that takes it; -o names formats beyond EXR and PNG
  std::string help = r.out;
  size_t layers = help.find("--layers ");
  ASSERT_NE(layers, std::string::npos) << help;
  std::string layers_help = help.substr(layers, help.find("--tolerance") - layers);
  for (const char* m : {"peel", "peel-classic", "dual-peel", "kbuffer"})
    EXPECT_NE(layers_help.find(m), std::string::npos) << m << " missing from\n" << layers_help;
  for (const char* ext : {".exr", ".png", ".tif", ".jpg"}) EXPECT_NE(help.find(ext), std::string::npos) << ext;
}

TEST_F(Cli, QuietPrintsNothingButWritesTheImage) {
  RunResult r = run_cli({"render", "-q", "--size", "32x24", "-o", path("q.png")});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_TRUE(r.out.empty()) << describe(r);
  EXPECT_TRUE(r.err.empty()) << describe(r);
  EXPECT_TRUE(fs::exists(path("q.png")));
  RunResult both = run_cli({"-q", "-v", "methods"});
  EXPECT_EQ(both.exit_code, 2) << describe(both);
}

// Without -o, render writes strata.png in the working folder and says so on stderr.
TEST_F(Cli, WithoutOutputWritesStrataPng) {
  RunResult r = run_cli({"render", "--size", "32x24"}, {}, dir_.string());
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_TRUE(fs::exists(path("strata.png"))) << describe(r);
  EXPECT_EQ(line_count(r.err), 1u) << describe(r);
  EXPECT_NE(r.err.find("strata.png"), std::string::npos) << describe(r);
  EXPECT_NE(r.out.find("method abuffer"), std::string::npos) << describe(r);

  fs::remove(path("strata.png"));
  RunResult none = run_cli({"render", "--size", "32x24", "--no-image"}, {}, dir_.string());
  EXPECT_EQ(none.exit_code, 0) << describe(none);
  EXPECT_TRUE(none.err.empty()) << describe(none);
  EXPECT_FALSE(fs::exists(path("strata.png")));
}

TEST_F(Cli, AnyFormatOpenImageIOWrites) {
  for (const char* name : {"x.tif", "x.jpg", "x.bmp"}) {
    RunResult r = run_cli({"render", "--size", "32x24", "--no-reference", "-o", path(name)});
    EXPECT_EQ(r.exit_code, 0) << name << "\n" << describe(r);
    strata::Image img = strata::read_image(path(name));
    EXPECT_EQ(img.width, 32) << name;
  }
}

TEST_F(Cli, OutputToStdoutIsRefusedClearly) {
  expect_one_line_error({"render", "--size", "32x24", "-o", "-"}, "-o -: writing the image to standard output");
  expect_one_line_error({"render", "--size", "32x24", "-o", path("x.png"), "--no-image"}, "--no-image");
  EXPECT_FALSE(fs::exists(path("x.png")));
}

// Progress goes to a terminal only: never to a pipe (every other test's stderr is empty), and on
// a terminal as a line redrawn in place and erased at the end.
// The CLI run with its stderr on a pseudo-terminal: what the terminal showed.
std::string run_on_terminal(const std::vector<std::string>& args, RunResult& r) {
  int master = posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
    ADD_FAILURE() << "posix_openpt: " << std::strerror(errno);
    return "";
  }
  int slave = open(ptsname(master), O_RDWR | O_NOCTTY);
  if (slave < 0) {
    ADD_FAILURE() << "open pty: " << std::strerror(errno);
    close(master);
    return "";
  }
  r = run_cli(args, {"TERM=xterm"}, "", slave);
  close(slave);
  std::string tty;
  char buf[4096];
  pollfd pfd{master, POLLIN, 0};
  while (poll(&pfd, 1, 200) > 0) {
    ssize_t got = read(master, buf, sizeof buf);
    if (got <= 0) break;
    tty.append(buf, size_t(got));
  }
  close(master);
  return tty;
}

// Progress is shown with -v, on a terminal only: as a line redrawn in place and erased at the
// end; never to a pipe (even with -v), and not without -v.
TEST_F(Cli, ProgressWithVerboseOnATerminalOnly) {
  RunResult r;
  std::string tty = run_on_terminal({"render", "-v", "--size", "32x24", "--repeat", "3", "-o", path("p.png")}, r);
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(tty.find("frame 3 of 3"), std::string::npos) << tty;
  EXPECT_NE(tty.find("reference"), std::string::npos) << tty;
  EXPECT_EQ(tty.substr(tty.size() >= 4 ? tty.size() - 4 : 0), "\r\033[K") << "the progress line must be erased";

  RunResult piped = run_cli({"render", "-v", "--size", "32x24", "--repeat", "3", "-o", path("p.png")});
  EXPECT_EQ(piped.exit_code, 0) << describe(piped);
  EXPECT_TRUE(piped.err.empty()) << "no progress into a pipe or log\n" << describe(piped);

  for (std::vector<std::string> args : {std::vector<std::string>{"render"}, {"render", "-q"}}) {  // default, -q
    args.insert(args.end(), {"--size", "32x24", "--repeat", "3", "-o", path("p.png")});
    RunResult q;
    std::string none = run_on_terminal(args, q);
    EXPECT_EQ(q.exit_code, 0) << args[1] << "\n" << describe(q);
    EXPECT_TRUE(none.empty()) << args[1] << ": " << none;
  }
}

}  // namespace

namespace {

// With no OpenCL platform at all (the ICD loader pointed at an empty vendor folder), the CLI
// says which package to install, in one line.
TEST(CliNoPlatform, SaysWhichPackageToInstall) {
  fs::path empty = fs::path(::testing::TempDir()) / "strata_no_icd_vendors";
  fs::create_directories(empty);
  const std::string env = "OCL_ICD_VENDORS=" + empty.string();
  for (const std::vector<std::string>& args : {std::vector<std::string>{"devices"}, {"render", "--size", "8x8"}}) {
    RunResult r = run_cli(args, {env});
    EXPECT_EQ(r.exit_code, 1) << args[0];
    EXPECT_EQ(line_count(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("pocl-opencl-icd"), std::string::npos) << r.err;
  }
}

// mboit's moment sets and options from the command line; a set it does not have is one line.
TEST_F(Cli, RenderMboitMomentSets) {
  for (const char* m : {"4", "8", "trig3"}) {
    RunResult r = run_cli({"render", "-q", "--method", "mboit", "--moments", m, "--mboit-overestimation", "0.5",
                           "--size", "64x48", "-o", path(std::string("m") + m + ".exr"), "--stats", path("m.json")});
    ASSERT_EQ(r.exit_code, 0) << m << "\n" << describe(r);
    std::ifstream js(path("m.json"));
    nlohmann::json j = nlohmann::json::parse(js, nullptr, false);
    EXPECT_EQ(j["method"], "mboit") << m;
    EXPECT_EQ(j["passes"], 2) << m;
  }
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--moments", "6"}, {"--mboit-overestimation", "2"}, {"--mboit-bias", "-1"}}) {
    std::vector<std::string> a = {"render", "--method", "mboit", "--size", "32x24", "-o", path("bad.png")};
    a.insert(a.end(), args.begin(), args.end());
    RunResult r = run_cli(a);
    EXPECT_NE(r.exit_code, 0) << args[0] << "\n" << describe(r);
    EXPECT_EQ(line_count(r.err), 1u) << describe(r);
  }
}

}  // namespace
