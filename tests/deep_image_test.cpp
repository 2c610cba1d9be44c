// Deep EXR output and depth-layer figures (include/strata/deep_image.hpp): the round trip through
// strata's own reader, flattening by `oiiotool --flatten` (a child process) and by OpenImageIO's
// ImageBufAlgo::flatten against composite_exact over a transparent background, and the layer
// images composited with ImageBufAlgo::over.
#include <gtest/gtest.h>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <unistd.h>

#include "strata/deep_image.hpp"
#include "strata/error.hpp"
#include "strata/reference.hpp"
#include "test_support.hpp"

namespace strata {
namespace {

namespace fs = std::filesystem;

// Overlapping transparent geometry: a tilted quad crossing two others, a sphere (front and back
// surface) in between, and a large back quad; depth complexity up to ~6, many pixels with 1–3.
Scene overlap_scene() {
  return parse_scene(R"({"camera":{"eye":[0.2,0.3,4],"target":[0,0,0],"fov_y_deg":45,"near":0.5,"far":20},
    "image":{"width":96,"height":64},
    "objects":[
      {"primitive":{"type":"quad","size":[3.5,2.5]},"transform":{"translate":[0,0,-1.5]},
       "material":{"model":"unlit","color":[0.9,0.9,0.8],"alpha":0.6}},
      {"primitive":{"type":"quad","size":[1.8,1.4]},"transform":{"translate":[-0.5,0.3,-0.4]},
       "material":{"model":"unlit","color":[0.9,0.1,0.1],"alpha":0.5}},
      {"primitive":{"type":"quad","size":[1.8,1.4]},"transform":{"translate":[0.4,-0.2,0],"rotate_deg":[0,35,10]},
       "material":{"model":"unlit","color":[0.1,0.8,0.2],"alpha":0.4}},
      {"primitive":{"type":"sphere","radius":0.6,"segments":24,"rings":12},"transform":{"translate":[0.1,0.1,0.2]},
       "material":{"model":"phong","color":[0.2,0.3,0.9],"alpha":0.35,"specular":0.4}}]})",
                     "deep-overlap", ".");
}

// Two identical full-screen quads: every pixel has two fragments at bit-identical depth. Their key
// ids put green first (equal positions and normals; green's red channel, 0, sorts before 1.0f).
Scene coplanar_scene() {
  return parse_scene(R"({"camera":{"eye":[0,0,3],"target":[0,0,0],"fov_y_deg":40,"near":0.5,"far":10},
    "image":{"width":32,"height":24}, "lights": [],
    "objects":[{"primitive":{"type":"quad","size":[4,4]},"material":{"model":"unlit","color":[1,0,0],"alpha":0.5}},
               {"primitive":{"type":"quad","size":[4,4]},"material":{"model":"unlit","color":[0,1,0],"alpha":0.5}}]})",
                     "deep-coplanar", ".");
}

Fragments fragments_of(const Scene& s) {
  Renderer r(test::context(), s);
  return r.fragments({});
}

// A fresh scratch directory per test, removed afterwards.
struct ScratchDir {
  fs::path path;
  explicit ScratchDir(const std::string& name) {
    path = fs::temp_directory_path() / ("strata-deep-" + std::to_string(getpid()) + "-" + name);
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const std::string& file) const { return (path / file).string(); }
};

// A flat image's R, G, B, A channels (found by name) as float RGBA.
Image rgba_of(const OIIO::ImageBuf& buf) {
  const OIIO::ImageSpec& spec = buf.spec();
  Image img;
  img.width = spec.width;
  img.height = spec.height;
  std::vector<float> all(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
  EXPECT_TRUE(buf.get_pixels(buf.roi(), OIIO::TypeDesc::FLOAT, all.data())) << buf.geterror();
  img.rgba.assign(size_t(spec.width) * size_t(spec.height) * 4, 0.0f);
  const char* names[4] = {"R", "G", "B", "A"};
  for (int c = 0; c < 4; ++c) {
    const int i = spec.channelindex(names[c]);
    EXPECT_GE(i, 0) << "no channel " << names[c];
    if (i < 0) continue;
    for (size_t p = 0; p < img.rgba.size() / 4; ++p) img.rgba[p * 4 + size_t(c)] = all[p * size_t(spec.nchannels) + size_t(i)];
  }
  return img;
}

Image read_flat(const std::string& path) {
  OIIO::ImageBuf buf(path);
  EXPECT_TRUE(buf.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << path << ": " << buf.geterror();
  EXPECT_FALSE(buf.deep()) << path;
  return rgba_of(buf);
}

double max_abs_diff(const Image& a, const Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  if (a.rgba.size() != b.rgba.size()) return INFINITY;
  double worst = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) {
    const double d = std::abs(double(a.rgba[i]) - double(b.rgba[i]));
    worst = std::max(worst, d == d ? d : INFINITY);
  }
  return worst;
}

// Float compositing against composite_exact's float64: each front-to-back step (c += T·s,
// T *= 1 − α, or OIIO's equivalent a + (1 − α_a)·b) rounds values ≤ 1 with relative error ≤ 2^-24
// a few times, and errors of the transmittance carry into later terms; so after n fragments the
// error is ≤ about 4·n·2^-24 (plus one final rounding). That is ~1e-6 for this scene's depth
// complexity, far below one 8-bit step (3.9e-3) and well above what any ordering or Z mistake
// would cause (≥ 1e-3 here).
double float_composite_tolerance(uint32_t max_fragments) { return (4.0 * max_fragments + 1.0) * std::ldexp(1.0, -24); }

std::vector<uint32_t> sorted_indices(const Fragments& f, size_t p) {
  std::vector<uint32_t> o(f.count[p]);
  std::iota(o.begin(), o.end(), f.offset[p]);
  std::sort(o.begin(), o.end(), [&](uint32_t a, uint32_t b) { return f.key[a] < f.key[b]; });
  return o;
}

uint32_t max_count(const Fragments& f) { return f.count.empty() ? 0 : *std::max_element(f.count.begin(), f.count.end()); }

std::string find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (dir.empty()) dir = ".";
    const fs::path candidate = fs::path(dir) / program;
    if (access(candidate.c_str(), X_OK) == 0 && fs::is_regular_file(candidate)) return candidate.string();
  }
  return "";
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Hand-made fragments (no device): stored in primitive order, out of depth order.
Fragments synthetic_fragments() {
  Fragments f;
  f.width = 3;
  f.height = 2;
  auto key = [](float z, uint32_t id) { return uint64_t(std::bit_cast<uint32_t>(z)) << 32 | id; };
  // pixel (0,0): 3 fragments; (1,0): none; (2,0): 1; (0,1): 2 at equal depth; (1,1): 2; (2,1): none
  const std::vector<std::vector<std::pair<uint64_t, Vec4>>> px = {
      {{key(0.7f, 0), {0.1f, 0.2f, 0.3f, 0.5f}}, {key(0.2f, 1), {0.4f, 0.0f, 0.0f, 0.4f}}, {key(0.5f, 2), {0, 0.25f, 0, 0.25f}}},
      {},
      {{key(0.9f, 3), {0.5f, 0.5f, 0.5f, 1.0f}}},
      {{key(0.4f, 4), {0.5f, 0, 0, 0.5f}}, {key(0.4f, 5), {0, 0.5f, 0, 0.5f}}},
      {{key(0.6f, 6), {0, 0, 0.3f, 0.3f}}, {key(0.1f, 7), {0.2f, 0.2f, 0, 0.2f}}},
      {}};
  for (const auto& frags : px) {
    f.offset.push_back(uint32_t(f.key.size()));
    f.count.push_back(uint32_t(frags.size()));
    for (const auto& [k, c] : frags) {
      f.key.push_back(k);
      f.rgba.insert(f.rgba.end(), {c.x, c.y, c.z, c.w});
    }
  }
  return f;
}

TEST(DeepExr, SyntheticFragmentsAreWrittenSortedByKey) {
  const Fragments f = synthetic_fragments();
  EXPECT_EQ(deep_state(f), DeepState::Messy);  // pixel (0,1) has two samples at depth 0.4
  ScratchDir dir("synthetic");
  const std::string path = dir / "deep.exr";
  write_deep_exr(f, path);
  EXPECT_EQ(read_deep_exr_state(path), DeepState::Messy);
  const Fragments g = read_deep_exr(path);
  ASSERT_EQ(g.count, f.count);
  const std::vector<float> z0 = {0.2f, 0.5f, 0.7f};
  for (uint32_t i = 0; i < 3; ++i) EXPECT_EQ(std::bit_cast<float>(uint32_t(g.key[g.offset[0] + i] >> 32)), z0[i]);
  EXPECT_EQ(g.rgba[0], 0.4f);                                // the nearest (id 1) first
  EXPECT_EQ(g.rgba[size_t(g.offset[3]) * 4 + 0], 0.5f);      // equal depth: id 4 before id 5
  EXPECT_EQ(g.rgba[size_t(g.offset[4]) * 4 + 3], 0.2f);      // (1,1): id 7 (z 0.1) first
  EXPECT_EQ(composite_exact(g, {}).rgba, composite_exact(f, {}).rgba);
  EXPECT_EQ(g.stats.max_depth_complexity, 3u);
  EXPECT_DOUBLE_EQ(g.stats.mean_depth_complexity, 8.0 / 4.0);

  // Without the coincident pair the same data is tidy.
  Fragments t = f;
  t.key[4] = uint64_t(std::bit_cast<uint32_t>(0.45f)) << 32 | 5;
  EXPECT_EQ(deep_state(t), DeepState::Tidy);
  write_deep_exr(t, path);
  EXPECT_EQ(read_deep_exr_state(path), DeepState::Tidy);

  OIIO::ImageBuf src(path);
  ASSERT_TRUE(src.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << src.geterror();
  EXPECT_LE(max_abs_diff(rgba_of(OIIO::ImageBufAlgo::flatten(src)), composite_exact(t, {})), float_composite_tolerance(3));
}

TEST(DeepExr, RoundTripKeepsCountsOrderColoursAndDepths) {
  const Fragments f = fragments_of(overlap_scene());
  ASSERT_GE(max_count(f), 4u) << "the scene should overlap";
  ScratchDir dir("roundtrip");
  const std::string path = dir / "deep.exr";
  write_deep_exr(f, path);

  const Fragments g = read_deep_exr(path);
  ASSERT_EQ(g.width, f.width);
  ASSERT_EQ(g.height, f.height);
  ASSERT_EQ(g.count, f.count);
  ASSERT_EQ(g.key.size(), f.key.size());
  EXPECT_EQ(g.stats.max_depth_complexity, max_count(f));
  EXPECT_EQ(g.stats.fragments, f.key.size());
  for (size_t p = 0; p < f.count.size(); ++p) {
    const std::vector<uint32_t> o = sorted_indices(f, p);
    for (uint32_t i = 0; i < f.count[p]; ++i) {
      const size_t j = size_t(g.offset[p]) + i;
      // depth bits exact; the low 32 bits are the sample index (ids are not stored)
      ASSERT_EQ(g.key[j] >> 32, f.key[o[i]] >> 32) << "pixel " << p << " sample " << i;
      ASSERT_EQ(uint32_t(g.key[j]), i);
      for (size_t c = 0; c < 4; ++c) ASSERT_EQ(g.rgba[j * 4 + c], f.rgba[size_t(o[i]) * 4 + c]) << "pixel " << p;
    }
  }
  // Same fragments in the same order: the same composite, bit for bit.
  EXPECT_EQ(composite_exact(g, {}).rgba, composite_exact(f, {}).rgba);

  // The header's state is the one computed from the data: here depths strictly increase.
  EXPECT_EQ(deep_state(f), DeepState::Tidy);
  EXPECT_EQ(read_deep_exr_state(path), DeepState::Tidy);

  // OpenImageIO reads the same samples (row 0 at the top, Z as stored).
  OIIO::ImageBuf deep(path);
  ASSERT_TRUE(deep.read(0, 0, true)) << deep.geterror();
  ASSERT_TRUE(deep.deep());
  const OIIO::DeepData& dd = *deep.deepdata();
  const int zc = deep.spec().channelindex("Z"), ac = deep.spec().channelindex("A");
  ASSERT_GE(zc, 0);
  ASSERT_GE(ac, 0);
  for (size_t p = 0; p < f.count.size(); ++p) {
    ASSERT_EQ(dd.samples(int64_t(p)), int(f.count[p])) << "pixel " << p;
    const std::vector<uint32_t> o = sorted_indices(f, p);
    for (uint32_t i = 0; i < f.count[p]; ++i) {
      ASSERT_EQ(dd.deep_value(int64_t(p), zc, int(i)), std::bit_cast<float>(uint32_t(f.key[o[i]] >> 32)));
      ASSERT_EQ(dd.deep_value(int64_t(p), ac, int(i)), f.rgba[size_t(o[i]) * 4 + 3]);
    }
  }
}

TEST(DeepExr, OiiotoolFlattenIsTheExactCompositeOverTransparent) {
  const Fragments f = fragments_of(overlap_scene());
  ScratchDir dir("flatten");
  const std::string deep = dir / "deep.exr", flat = dir / "flat.exr", log = dir / "oiiotool.log";
  write_deep_exr(f, deep);
  const Image exact = composite_exact(f, Vec4{0, 0, 0, 0});
  const double tol = float_composite_tolerance(max_count(f));

  // Second, independent path first (always available): OpenImageIO's C++ flatten.
  OIIO::ImageBuf src(deep);
  ASSERT_TRUE(src.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << src.geterror();
  OIIO::ImageBuf flat_api = OIIO::ImageBufAlgo::flatten(src);
  ASSERT_FALSE(flat_api.has_error()) << flat_api.geterror();
  const double api_err = max_abs_diff(rgba_of(flat_api), exact);
  EXPECT_LE(api_err, tol) << "ImageBufAlgo::flatten";
  std::printf("[ deep ] ImageBufAlgo::flatten vs composite_exact: max |diff| %.3g (tolerance %.3g, %u fragments max)\n",
              api_err, tol, max_count(f));

  const std::string oiiotool = find_on_path("oiiotool");
  if (oiiotool.empty()) GTEST_SKIP() << "oiiotool is not on PATH (Debian: openimageio-tools); the C++ flatten passed";
  const std::string cmd = quoted(oiiotool) + " " + quoted(deep) + " --flatten -o " + quoted(flat) + " > " + quoted(log) + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n" << slurp(log);
  const double tool_err = max_abs_diff(read_flat(flat), exact);
  EXPECT_LE(tool_err, tol) << "oiiotool --flatten";
  std::printf("[ deep ] oiiotool --flatten vs composite_exact: max |diff| %.3g\n", tool_err);
}

TEST(DeepExr, CoplanarFragmentsAreMessyButStoredInKeyOrder) {
  const Fragments f = fragments_of(coplanar_scene());
  ASSERT_EQ(max_count(f), 2u);
  EXPECT_EQ(deep_state(f), DeepState::Messy);
  ScratchDir dir("coplanar");
  const std::string path = dir / "deep.exr";
  write_deep_exr(f, path);
  EXPECT_EQ(read_deep_exr_state(path), DeepState::Messy);

  // Stored in key order (green, the smaller key id, before red): flattening in stored order is
  // strata's result, G = 0.5, R = 0.25, A = 0.75, not the reverse.
  OIIO::ImageBuf src(path);
  ASSERT_TRUE(src.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << src.geterror();
  const Image flat = rgba_of(OIIO::ImageBufAlgo::flatten(src));
  const Image exact = composite_exact(f, {});
  EXPECT_LE(max_abs_diff(flat, exact), float_composite_tolerance(2));
  const size_t p = size_t(f.height / 2) * size_t(f.width) + size_t(f.width / 2);
  ASSERT_EQ(f.count[p], 2u);
  EXPECT_FLOAT_EQ(flat.rgba[p * 4 + 1], 0.5f);
  EXPECT_FLOAT_EQ(flat.rgba[p * 4 + 0], 0.25f);
  EXPECT_FLOAT_EQ(flat.rgba[p * 4 + 3], 0.75f);
  const Fragments g = read_deep_exr(path);
  EXPECT_EQ(g.key[g.offset[p]] >> 32, g.key[g.offset[p] + 1] >> 32);  // equal depth, sample order kept
  EXPECT_EQ(g.rgba[size_t(g.offset[p]) * 4 + 1], 0.5f);                // green (premultiplied) first
}

TEST(DeepLayers, OverOfLayersIsTheExactComposite) {
  const Fragments f = fragments_of(overlap_scene());
  const uint32_t n = max_count(f);
  ASSERT_GE(n, 3u);
  EXPECT_EQ(n, f.stats.max_depth_complexity);
  ScratchDir scratch("layers");
  const std::string dir = scratch / "nested/layers";  // created, parents included
  ASSERT_EQ(write_layer_images(f, dir, 0), int(n));
  auto layer_path = [&](uint32_t k) {
    char name[32];
    std::snprintf(name, sizeof name, "layer-%03u.exr", k);
    return (fs::path(dir) / name).string();
  };
  for (uint32_t k = 1; k <= n; ++k) ASSERT_TRUE(fs::exists(layer_path(k))) << layer_path(k);
  EXPECT_FALSE(fs::exists(layer_path(n + 1)));

  // Front to back with OpenImageIO's over: acc = acc over layer k.
  OIIO::ImageBuf acc(layer_path(1));
  ASSERT_TRUE(acc.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << acc.geterror();
  std::vector<Image> layers = {read_flat(layer_path(1))};
  for (uint32_t k = 2; k <= n; ++k) {
    OIIO::ImageBuf layer(layer_path(k));
    ASSERT_TRUE(layer.read(0, 0, true, OIIO::TypeDesc::FLOAT)) << layer.geterror();
    layers.push_back(rgba_of(layer));
    acc = OIIO::ImageBufAlgo::over(acc, layer);
    ASSERT_FALSE(acc.has_error()) << acc.geterror();
  }
  const double err = max_abs_diff(rgba_of(acc), composite_exact(f, {}));
  EXPECT_LE(err, float_composite_tolerance(n));
  std::printf("[ deep ] over of %u layers vs composite_exact: max |diff| %.3g\n", n, err);

  // Layer k holds the k-th fragment in key order; a pixel with 2 fragments is transparent in layer 3.
  size_t two = SIZE_MAX;
  for (size_t p = 0; p < f.count.size() && two == SIZE_MAX; ++p)
    if (f.count[p] == 2) two = p;
  ASSERT_NE(two, SIZE_MAX) << "no pixel with exactly 2 fragments";
  const std::vector<uint32_t> o = sorted_indices(f, two);
  for (size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(layers[0].rgba[two * 4 + c], f.rgba[size_t(o[0]) * 4 + c]);
    EXPECT_EQ(layers[1].rgba[two * 4 + c], f.rgba[size_t(o[1]) * 4 + c]);
    EXPECT_EQ(layers[2].rgba[two * 4 + c], 0.0f);
  }
  for (size_t p = 0; p < f.count.size(); ++p) {
    if (f.count[p] != 0) continue;
    for (const Image& l : layers) ASSERT_EQ(l.rgba[p * 4 + 3], 0.0f) << "empty pixel " << p;
  }

  // A limit writes that many (and 0 still means all).
  EXPECT_EQ(write_layer_images(f, scratch / "two", 2), 2);
  EXPECT_TRUE(fs::exists(scratch / "two/layer-002.exr"));
  EXPECT_FALSE(fs::exists(scratch / "two/layer-003.exr"));
  EXPECT_EQ(write_layer_images(f, scratch / "many", int(n) + 5), int(n));
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "<no strata::Error>";
}

TEST(DeepErrors, NameTheFile) {
  const Fragments f = fragments_of(coplanar_scene());
  const std::string missing_dir = "/nonexistent-strata-dir/sub/deep.exr";
  EXPECT_NE(error_of([&] { write_deep_exr(f, missing_dir); }).find(missing_dir), std::string::npos)
      << error_of([&] { write_deep_exr(f, missing_dir); });
  EXPECT_NE(error_of([&] { read_deep_exr(missing_dir); }).find(missing_dir), std::string::npos);
  EXPECT_NE(error_of([&] { read_deep_exr_state(missing_dir); }).find(missing_dir), std::string::npos);

  ScratchDir scratch("errors");
  // A flat EXR is not a deep image.
  ASSERT_EQ(write_layer_images(f, scratch.path.string(), 1), 1);
  const std::string flat = scratch / "layer-001.exr";
  const std::string msg = error_of([&] { read_deep_exr(flat); });
  EXPECT_NE(msg.find(flat), std::string::npos) << msg;

  // A regular file where the layer directory should be.
  const std::string dir_is_file = flat + "/layers";
  EXPECT_NE(error_of([&] { write_layer_images(f, flat, 0); }).find(flat), std::string::npos);
  EXPECT_NE(error_of([&] { write_layer_images(f, dir_is_file, 0); }).find(dir_is_file), std::string::npos);
  EXPECT_NE(error_of([&] { write_layer_images(f, scratch / "neg", -1); }), "<no strata::Error>");

  Fragments bad = f;
  bad.count[0] += 1000000;
  const std::string bad_path = scratch / "bad.exr";
  EXPECT_NE(error_of([&] { write_deep_exr(bad, bad_path); }).find("inconsistent"), std::string::npos);
  EXPECT_FALSE(fs::exists(bad_path));
  Fragments empty;
  EXPECT_NE(error_of([&] { write_deep_exr(empty, bad_path); }).find(bad_path), std::string::npos);
}

}  // namespace
}  // namespace strata
