// strata tests — every method's image on every example scene and every generated bench scene,
// pinned against stored references (tests/data/pinned/).
//
// A reference is one OpenEXR file per scene with a channel set per method (half floats), and a
// line per (scene, method) in hashes.txt: the FNV-1a hash of the image's float bits, or "error"
// when the method refuses the scene. The test passes when every image is within 2^-10 of its
// reference in every channel, relative above 1 (the bound the exact methods keep against
// float64; a half float stores a value to 2^-11 of its magnitude, so storage adds at most half of
// it; environments are brighter than 1) and every refusal still
// refuses. With STRATA_PINNED_EXACT=1 the hashes must match too: same bits, for a change that
// must not alter any image (a refactoring). STRATA_PINNED_UPDATE=1 writes the references anew;
// a change that alters an image on purpose updates them in the same commit and says why.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "generated_scenes.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace strata {
namespace {

constexpr int kWidth = 120, kHeight = 90;
constexpr float kTolerance = 1.0f / 1024.0f;

const fs::path kPinnedDir = fs::path(STRATA_TEST_DATA_DIR) / "pinned";

bool env_set(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && std::string(v) != "0";
}

struct PinnedScene {
  std::string name;
  Scene scene;
};

std::vector<PinnedScene> pinned_scenes() {
  std::vector<PinnedScene> v;
  v.push_back({"default", default_scene()});
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(STRATA_SOURCE_DIR) / "scene" / "examples"))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) v.push_back({f.stem().string(), load_scene(f.string())});
  v.push_back({"quads-64-0", bench::quads_and_small(64, 0, kWidth, kHeight, false, true)});
  v.push_back({"quads-16-400-phong", bench::quads_and_small(16, 400, kWidth, kHeight, true, true)});
  v.push_back({"interpenetrating-8", bench::interpenetrating_quads(8, kWidth, kHeight)});
  v.push_back({"coplanar-3x4", bench::coplanar_quads(3, 4, kWidth, kHeight)});
  return v;
}

uint64_t fnv1a(const std::vector<float>& v) {
  uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  for (size_t i = 0; i < v.size() * sizeof(float); ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

std::map<std::string, std::string> read_hashes() {
  std::map<std::string, std::string> m;
  std::ifstream in(kPinnedDir / "hashes.txt");
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string scene, method, hash;
    ls >> scene >> method >> hash;
    m[scene + " " + method] = hash;
  }
  return m;
}

// Every method's image of one scene (empty where the method refused it), by method name.
struct SceneImages {
  std::vector<std::string> methods;
  std::map<std::string, Image> images;
  std::map<std::string, std::string> errors;
};

SceneImages render_all(const Scene& scene) {
  SceneImages r;
  Renderer renderer(test::context(), scene);
  for (const MethodInfo& m : methods()) {
    r.methods.push_back(m.name);
    try {
      r.images[m.name] = renderer.render(test::sized(m.name, kWidth, kHeight)).image;
    } catch (const Error& e) {
      r.errors[m.name] = e.what();
    }
  }
  return r;
}

void write_reference(const fs::path& path, const SceneImages& r) {
  std::vector<std::string> names;
  for (const auto& [method, img] : r.images)
    for (const char* c : {"R", "G", "B", "A"}) names.push_back(method + "." + c);
  if (names.empty()) return;
  OIIO::ImageSpec spec(kWidth, kHeight, int(names.size()), OIIO::TypeDesc::HALF);
  spec.channelnames = names;
  spec.alpha_channel = -1;
  spec.attribute("compression", "zip");
  std::vector<float> pixels(size_t(kWidth) * kHeight * names.size());
  size_t c0 = 0;
  for (const auto& [method, img] : r.images) {
    for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p)
      for (size_t c = 0; c < 4; ++c) pixels[p * names.size() + c0 + c] = img.rgba[p * 4 + c];
    c0 += 4;
  }
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out && out->open(path.string(), spec)) << path << ": " << OIIO::geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << path << ": " << out->geterror();
  out->close();
}

TEST(PinnedImages, EveryMethodOnEveryExampleAndBenchScene) {
  const bool update = env_set("STRATA_PINNED_UPDATE"), exact = env_set("STRATA_PINNED_EXACT");
  const auto hashes = read_hashes();
  std::ostringstream new_hashes;
  new_hashes << "# scene method fnv1a-of-the-float-bits|error (tests/pinned_images_test.cpp; " << kWidth << "x"
             << kHeight << ")\n";
  int compared = 0, bit_identical = 0;
  for (const PinnedScene& ps : pinned_scenes()) {
    SCOPED_TRACE(ps.name);
    SceneImages r = render_all(ps.scene);
    const fs::path ref_path = kPinnedDir / (ps.name + ".exr");
    for (const std::string& m : r.methods) {
      auto it = r.images.find(m);
      std::string hash = "error";
      if (it != r.images.end()) {
        std::ostringstream h;
        h << std::hex << fnv1a(it->second.rgba);
        hash = h.str();
        for (float x : it->second.rgba) ASSERT_TRUE(std::isfinite(x)) << ps.name << " " << m << ": a non-finite value";
      }
      new_hashes << ps.name << " " << m << " " << hash << "\n";
    }
    if (update) {
      write_reference(ref_path, r);
      continue;
    }
    ASSERT_TRUE(fs::exists(ref_path)) << ref_path << " is missing (STRATA_PINNED_UPDATE=1 writes it)";
    auto in = OIIO::ImageInput::open(ref_path.string());
    ASSERT_TRUE(in) << ref_path << ": " << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    ASSERT_EQ(spec.width, kWidth);
    ASSERT_EQ(spec.height, kHeight);
    std::vector<float> ref(size_t(spec.width) * spec.height * spec.nchannels);
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, ref.data())) << in->geterror();
    std::map<std::string, int> first_channel;
    for (int c = 0; c < spec.nchannels; ++c) {
      const std::string& n = spec.channelnames[c];
      if (n.size() > 2 && n.substr(n.size() - 2) == ".R") first_channel[n.substr(0, n.size() - 2)] = c;
    }
    for (const std::string& m : r.methods) {
      SCOPED_TRACE(m);
      auto h = hashes.find(ps.name + " " + m);
      ASSERT_NE(h, hashes.end()) << "no pinned result for " << ps.name << " " << m;
      auto img = r.images.find(m);
      if (h->second == "error") {
        EXPECT_EQ(img, r.images.end()) << "the method refused this scene when the reference was made";
        continue;
      }
      ASSERT_NE(img, r.images.end()) << "refused: " << r.errors[m];
      ASSERT_TRUE(first_channel.count(m)) << ref_path << " has no channels " << m << ".RGBA";
      const int c0 = first_channel[m];
      float worst = 0;
      size_t worst_pixel = 0;
      for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p)
        for (int c = 0; c < 4; ++c) {
          const float want = ref[p * spec.nchannels + c0 + c];
          const float d = std::fabs(img->second.rgba[p * 4 + c] - want) / std::max(1.0f, std::fabs(want));
          if (d > worst) worst = d, worst_pixel = p;
        }
      EXPECT_LE(worst, kTolerance) << "largest difference (relative above 1) at pixel (" << worst_pixel % kWidth << ", "
                                   << worst_pixel / kWidth << ")";
      std::ostringstream hs;
      hs << std::hex << fnv1a(img->second.rgba);
      const bool same = hs.str() == h->second;
      bit_identical += same;
      ++compared;
      if (exact) {
        EXPECT_TRUE(same) << "bits differ from the pinned image (STRATA_PINNED_EXACT=1)";
      }
    }
  }
  if (update) {
    std::ofstream(kPinnedDir / "hashes.txt") << new_hashes.str();
    GTEST_SKIP() << "references written to " << kPinnedDir;
  }
  RecordProperty("bit_identical", bit_identical);
  RecordProperty("compared", compared);
  std::printf("pinned images: %d compared, %d bit-identical to their references\n", compared, bit_identical);
  EXPECT_GT(compared, 100) << "too few images pinned for the test to mean anything";
}

}  // namespace
}  // namespace strata
