// strata — anti-aliasing for every method (multisample.hpp).
#include "multisample.hpp"

#include <algorithm>

#include "strata/error.hpp"

namespace strata {

const std::vector<SamplePosition>& sample_positions(int samples) {
  // Direct3D 11's standard multisample patterns (D3D11_STANDARD_MULTISAMPLE_PATTERN), which are
  // also Vulkan's standard sample locations (there in [0, 1) from the pixel's corner: x/16 + 0.5).
  static const std::vector<SamplePosition> one{{0, 0}};
  static const std::vector<SamplePosition> two{{4, 4}, {-4, -4}};
  static const std::vector<SamplePosition> four{{-2, -6}, {6, -2}, {-6, 2}, {2, 6}};
  static const std::vector<SamplePosition> eight{{1, -3}, {-1, 3}, {5, 1},  {-3, -5},
                                                 {-5, 5}, {-7, -1}, {3, 7}, {7, -7}};
  static const std::vector<SamplePosition> sixteen{{1, 1},   {-1, -3}, {-3, 2}, {4, -1}, {-5, -2}, {2, 5},
                                                   {5, 3},   {3, -5},  {-2, 6}, {0, -7}, {-4, -6}, {-6, 4},
                                                   {-8, 0},  {7, -4},  {6, 7},  {-7, -8}};
  switch (samples) {
    case 1: return one;
    case 2: return two;
    case 4: return four;
    case 8: return eight;
    case 16: return sixteen;
    default: detail::check_samples(samples, "sample_positions: samples"); return one;
  }
}

std::array<float, 16> sample_view_projection(const std::array<float, 16>& vp, int width, int height,
                                             SamplePosition position) {
  if (width < 1 || height < 1)
    throw Error("sample_view_projection: image size " + std::to_string(width) + "x" + std::to_string(height) +
                " is not positive");
  glm::mat4 m;
  for (int i = 0; i < 16; ++i) m[i / 4][i % 4] = vp[size_t(i)];
  m = detail::sample_view_projection(m, width, height, position);
  std::array<float, 16> out{};
  for (int i = 0; i < 16; ++i) out[size_t(i)] = m[i / 4][i % 4];
  return out;
}

}  // namespace strata

namespace strata::detail {

void check_samples(int samples, const std::string& what) {
  if (samples != 1 && samples != 2 && samples != 4 && samples != 8 && samples != 16)
    throw Error(what + " must be 1, 2, 4, 8 or 16, got " + std::to_string(samples));
}

glm::mat4 sample_view_projection(const glm::mat4& vp, int width, int height, SamplePosition s) {
  // Pixel centres sample the image at centre + s/16 when the geometry moves by −s/16 pixel:
  // x_px = (ndc.x + 1)·W/2 moves by −s.x/16 for ndc.x − 2·(s.x/16)/W, and y_px = (1 − ndc.y)·H/2
  // (y down) by −s.y/16 for ndc.y + 2·(s.y/16)/H; in clip space c.x += t.x·c.w, c.y += t.y·c.w.
  glm::dmat4 t(1.0);
  t[3][0] = -2.0 * (double(s.x) / 16.0) / double(width);
  t[3][1] = 2.0 * (double(s.y) / 16.0) / double(height);
  return glm::mat4(t * glm::dmat4(vp));
}

void accumulate_sample(Pipeline& p, const Pipeline::Geometry& g, int index, int count) {
  Runtime& rt = p.runtime();
  const cl_uint pixels = cl_uint(g.pixels());
  const cl_uint mode = index == 0 ? 0u : index + 1 < count ? 1u : 2u;
  cl::Kernel k = rt.kernel("samples_accumulate");
  set_args(k, pixels, p.image(g), p.sample_sum(g), mode, cl_float(1.0f / float(count)));
  rt.launch(mode == 2 ? "samples.resolve" : "samples.accumulate", k, pixels, kLocal1D);
}

void merge_sample(FrameStats& f, Pipeline::Geometry& fg, double& covered, const FrameStats& s,
                  const Pipeline::Geometry& sg, bool first) {
  if (first) {
    const int samples = f.samples;
    f = s;
    f.samples = samples;
    fg = sg;
    covered = s.mean_depth_complexity > 0 ? double(s.fragments) / s.mean_depth_complexity : 0.0;
    return;
  }
  // the work: summed
  fg.setup_triangles += sg.setup_triangles;
  fg.bin_entries += sg.bin_entries;
  for (int i = 0; i < ST_STAT_COUNT; ++i) fg.counters[i] += sg.counters[i];
  f.fragments += s.fragments;
  f.passes += s.passes;
  f.layers += s.layers;
  f.reflection_passes += s.reflection_passes;
  // per-pixel and per-buffer sizes: the largest
  f.max_depth_complexity = std::max(f.max_depth_complexity, s.max_depth_complexity);
  f.reflection_levels = std::max(f.reflection_levels, s.reflection_levels);
  f.tile_slots = std::max(f.tile_slots, s.tile_slots);
  f.fragment_bytes = std::max(f.fragment_bytes, s.fragment_bytes);
  covered += s.mean_depth_complexity > 0 ? double(s.fragments) / s.mean_depth_complexity : 0.0;
  f.mean_depth_complexity = covered > 0 ? double(f.fragments) / covered : 0.0;
}

}  // namespace strata::detail
