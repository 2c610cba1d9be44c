// strata — fragments as OpenEXR deep images and depth-layer figures.
#include "strata/deep_image.hpp"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepScanLineInputFile.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStandardAttributes.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <numeric>
#include <system_error>
#include <vector>

#include "strata/image_io.hpp"

namespace strata {

namespace {

constexpr std::array<const char*, 5> kChannels = {"R", "G", "B", "A", "Z"};

float depth_of(uint64_t key) { return std::bit_cast<float>(uint32_t(key >> 32)); }

void check_fragments(const Fragments& f, const std::string& what) {
  const size_t pixels = size_t(std::max(f.width, 0)) * size_t(std::max(f.height, 0));
  bool ok = f.width >= 0 && f.height >= 0 && f.count.size() == pixels && f.offset.size() == pixels &&
            f.rgba.size() == f.key.size() * 4;
  for (size_t p = 0; ok && p < pixels; ++p) ok = uint64_t(f.offset[p]) + f.count[p] <= f.key.size();
  if (!ok) throw Error(what + ": inconsistent fragment buffers");
}

// Every pixel's fragment indices in key order: pixel p's are order[start[p] .. start[p + 1]).
// Ties (equal keys, which only one triangle could produce) keep stored order.
struct SortedFragments {
  std::vector<uint32_t> order;
  std::vector<size_t> start;
  uint32_t max_count = 0;
};

SortedFragments sort_fragments(const Fragments& f) {
  SortedFragments s;
  const size_t pixels = f.count.size();
  s.start.resize(pixels + 1, 0);
  for (size_t p = 0; p < pixels; ++p) {
    s.start[p + 1] = s.start[p] + f.count[p];
    s.max_count = std::max(s.max_count, f.count[p]);
  }
  s.order.resize(s.start[pixels]);
  for (size_t p = 0; p < pixels; ++p) {
    auto first = s.order.begin() + std::ptrdiff_t(s.start[p]);
    auto last = s.order.begin() + std::ptrdiff_t(s.start[p + 1]);
    std::iota(first, last, f.offset[p]);
    std::stable_sort(first, last, [&](uint32_t a, uint32_t b) { return f.key[a] < f.key[b]; });
  }
  return s;
}

DeepState state_of(const Fragments& f, const SortedFragments& s) {
  for (size_t p = 0; p + 1 < s.start.size(); ++p)
    for (size_t i = s.start[p] + 1; i < s.start[p + 1]; ++i)
      if (!(depth_of(f.key[s.order[i - 1]]) < depth_of(f.key[s.order[i]]))) return DeepState::Messy;
  return DeepState::Tidy;
}

}  // namespace

DeepState deep_state(const Fragments& f) {
  check_fragments(f, "deep_state");
  return state_of(f, sort_fragments(f));
}

void write_deep_exr(const Fragments& f, const std::string& path) {
  check_fragments(f, path);
  if (f.width <= 0 || f.height <= 0) throw Error(path + ": cannot write an empty image");
  const SortedFragments s = sort_fragments(f);
  const size_t pixels = f.count.size(), samples = s.order.size();

  // One array per channel (R, G, B, A, Z) in sorted order; pixel p's samples start at s.start[p].
  std::array<std::vector<float>, 5> data;
  for (auto& d : data) d.resize(std::max<size_t>(samples, 1));
  for (size_t i = 0; i < samples; ++i) {
    const uint32_t j = s.order[i];
    for (size_t c = 0; c < 4; ++c) data[c][i] = f.rgba[size_t(j) * 4 + c];
    data[4][i] = depth_of(f.key[j]);
  }
  std::array<std::vector<float*>, 5> pointers;
  for (size_t c = 0; c < 5; ++c) {
    pointers[c].resize(pixels);
    for (size_t p = 0; p < pixels; ++p) pointers[c][p] = data[c].data() + s.start[p];
  }
  std::vector<unsigned int> counts(f.count.begin(), f.count.end());

  // The deep state. Samples are point samples (no ZBack channel, so ZBack = Z) in key order,
  // hence Z never decreases within a pixel. OpenEXR calls a pixel SORTED only if Z strictly
  // increases (for equal Z it requires ZBack[i] < ZBack[j], impossible for two points at the same
  // depth), and NON_OVERLAPPING forbids coincident point samples; so a pixel with coplanar
  // fragments of different primitives at bit-identical depth is, by the letter of the spec,
  // neither: MESSY. Claiming SORTED or TIDY there would be false, and a tool trusting TIDY could
  // skip work that the spec says such pixels need. Every other image is TIDY (strictly increasing
  // point depths are sorted and never overlap), which is what rendered frames almost always are.
  // In either case the stored order is strata's key order (the key id breaks depth ties), so
  // compositing in stored order (OpenImageIO's flatten does) gives strata's composite; only a tool
  // that first tidies a MESSY image merges coincident samples, as OpenEXR's model prescribes.
  const DeepState state = state_of(f, s);

  try {
    Imf::Header header(f.width, f.height);
    header.setType(Imf::DEEPSCANLINE);
    header.compression() = Imf::ZIPS_COMPRESSION;
    for (const char* name : kChannels) header.channels().insert(name, Imf::Channel(Imf::FLOAT));
    Imf::addDeepImageState(header, Imf::DeepImageState(int(state)));

    Imf::DeepFrameBuffer fb;
    const size_t w = size_t(f.width);
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT, reinterpret_cast<char*>(counts.data()), sizeof(unsigned int),
                                         sizeof(unsigned int) * w));
    for (size_t c = 0; c < 5; ++c)
      fb.insert(kChannels[c], Imf::DeepSlice(Imf::FLOAT, reinterpret_cast<char*>(pointers[c].data()), sizeof(float*),
                                             sizeof(float*) * w, sizeof(float)));

    Imf::DeepScanLineOutputFile file(path.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(f.height);
  } catch (const std::exception& e) {
    throw Error(path + ": cannot write deep EXR (" + e.what() + ")");
  }
}

Fragments read_deep_exr(const std::string& path) {
  Fragments f;
  try {
    Imf::DeepScanLineInputFile file(path.c_str());
    const Imf::Header& header = file.header();
    for (const char* name : kChannels)
      if (!header.channels().findChannel(name))
        throw Error(path + ": deep EXR has no channel '" + name + "' (needs R, G, B, A and Z)");
    const Imath::Box2i dw = header.dataWindow();
    const int64_t w64 = int64_t(dw.max.x) - dw.min.x + 1, h64 = int64_t(dw.max.y) - dw.min.y + 1;
    if (w64 <= 0 || h64 <= 0 || w64 > (1 << 20) || h64 > (1 << 20))
      throw Error(path + ": unsupported data window");
    f.width = int(w64);
    f.height = int(h64);
    const size_t w = size_t(w64), pixels = size_t(w64) * size_t(h64);

    // Pointer bases are shifted so that the data window's origin lands on element 0.
    const std::ptrdiff_t origin = std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(w);
    // One frame buffer, set once: the per-pixel sample pointers are filled in after the counts
    // are read (OpenEXR forgets the counts when the frame buffer is set again).
    std::vector<unsigned int> counts(pixels);
    std::array<std::vector<float>, 5> data;
    std::array<std::vector<float*>, 5> pointers;
    Imf::DeepFrameBuffer fb;
    fb.insertSampleCountSlice(Imf::Slice(Imf::UINT,
                                         reinterpret_cast<char*>(counts.data()) - origin * std::ptrdiff_t(sizeof(unsigned int)),
                                         sizeof(unsigned int), sizeof(unsigned int) * w));
    for (size_t c = 0; c < 5; ++c) {
      pointers[c].resize(pixels, nullptr);
      fb.insert(kChannels[c], Imf::DeepSlice(Imf::FLOAT,
                                             reinterpret_cast<char*>(pointers[c].data()) -
                                                 origin * std::ptrdiff_t(sizeof(float*)),
                                             sizeof(float*), sizeof(float*) * w, sizeof(float)));
    }
    file.setFrameBuffer(fb);
    file.readPixelSampleCounts(dw.min.y, dw.max.y);

    f.count.assign(counts.begin(), counts.end());
    f.offset.resize(pixels);
    uint64_t total = 0;
    for (size_t p = 0; p < pixels; ++p) {
      if (total + counts[p] > UINT32_MAX) throw Error(path + ": too many samples");
      f.offset[p] = uint32_t(total);
      total += counts[p];
    }
    for (size_t c = 0; c < 5; ++c) {
      data[c].resize(std::max<uint64_t>(total, 1));
      for (size_t p = 0; p < pixels; ++p) pointers[c][p] = data[c].data() + f.offset[p];
    }
    file.readPixels(dw.min.y, dw.max.y);

    f.key.resize(total);
    f.rgba.resize(total * 4);
    for (size_t p = 0; p < pixels; ++p)
      for (uint32_t i = 0; i < counts[p]; ++i) {
        const size_t j = size_t(f.offset[p]) + i;
        f.key[j] = uint64_t(std::bit_cast<uint32_t>(data[4][j])) << 32 | i;
        for (size_t c = 0; c < 4; ++c) f.rgba[j * 4 + c] = data[c][j];
      }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read deep EXR (" + e.what() + ")");
  }

  f.stats.width = f.width;
  f.stats.height = f.height;
  f.stats.fragments = f.key.size();
  uint64_t covered = 0;
  for (uint32_t n : f.count) {
    f.stats.max_depth_complexity = std::max(f.stats.max_depth_complexity, n);
    covered += n > 0;
  }
  f.stats.mean_depth_complexity = covered ? double(f.key.size()) / double(covered) : 0.0;
  return f;
}

std::optional<DeepState> read_deep_exr_state(const std::string& path) {
  try {
    Imf::DeepScanLineInputFile file(path.c_str());
    if (!Imf::hasDeepImageState(file.header())) return std::nullopt;
    const int s = int(Imf::deepImageState(file.header()));
    if (s < 0 || s > 3) throw Error(path + ": invalid deepImageState " + std::to_string(s));
    return DeepState(s);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read deep EXR (" + e.what() + ")");
  }
}

int write_layer_images(const Fragments& f, const std::string& dir, int max_layers) {
  if (max_layers < 0) throw Error(dir + ": the number of layers must be ≥ 0, got " + std::to_string(max_layers));
  check_fragments(f, dir);
  const SortedFragments s = sort_fragments(f);
  const int layers = max_layers == 0 ? int(s.max_count) : int(std::min<uint32_t>(uint32_t(max_layers), s.max_count));

  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw Error(dir + ": cannot create directory (" + (ec ? ec.message() : std::string("not a directory")) + ")");

  const size_t pixels = f.count.size();
  Image img;
  img.width = f.width;
  img.height = f.height;
  for (int k = 0; k < layers; ++k) {
    img.rgba.assign(pixels * 4, 0.0f);
    for (size_t p = 0; p < pixels; ++p)
      if (f.count[p] > uint32_t(k)) {
        const uint32_t j = s.order[s.start[p] + size_t(k)];
        std::copy_n(&f.rgba[size_t(j) * 4], 4, &img.rgba[p * 4]);
      }
    char name[32];
    std::snprintf(name, sizeof name, "layer-%03d.exr", k + 1);
    write_image(img, (std::filesystem::path(dir) / name).string());
  }
  return layers;
}

}  // namespace strata
