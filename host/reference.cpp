// strata — the float64 exact composite and image error measures.
#include "strata/reference.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "strata/error.hpp"

namespace strata {

namespace {

// composite_exact in float64: `emit(channel index, value)` for every pixel's four channels.
template <typename Emit>
void composite_exact_into(const Fragments& f, const Vec4& bg, Emit emit) {
  size_t pixels = size_t(f.width) * size_t(f.height);
  if (f.count.size() != pixels || f.offset.size() != pixels || f.rgba.size() != f.key.size() * 4 ||
      (!f.transmittance.empty() && f.transmittance.size() != f.key.size() * 3))
    throw Error("composite_exact: inconsistent fragment buffers");
  const bool tint = !f.transmittance.empty();
  std::vector<uint32_t> order;
  for (size_t p = 0; p < pixels; ++p) {
    order.resize(f.count[p]);
    std::iota(order.begin(), order.end(), f.offset[p]);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return f.key[a] < f.key[b]; });
    // per channel: T ·= the fragment's transmittance (1 − α, or its tinted one in r, g, b)
    double c[4] = {0, 0, 0, 0}, T[4] = {1, 1, 1, 1};
    for (uint32_t i : order) {
      const float* s = &f.rgba[size_t(i) * 4];
      for (int k = 0; k < 4; ++k) c[k] += T[k] * double(s[k]);
      for (int k = 0; k < 4; ++k)
        T[k] *= tint && k < 3 ? double(f.transmittance[size_t(i) * 3 + size_t(k)]) : 1.0 - double(s[3]);
    }
    const double b[4] = {double(bg.x) * bg.w, double(bg.y) * bg.w, double(bg.z) * bg.w, double(bg.w)};
    for (int k = 0; k < 4; ++k) emit(p * 4 + size_t(k), c[k] + T[k] * b[k]);
  }
}

}  // namespace

Image composite_exact(const Fragments& f, const Vec4& bg) {
  Image out;
  out.width = f.width;
  out.height = f.height;
  out.rgba.resize(size_t(f.width) * size_t(f.height) * 4);
  composite_exact_into(f, bg, [&](size_t i, double v) { out.rgba[i] = float(v); });
  return out;
}

Image exact_reference(Renderer& renderer, const RenderOptions& options) {
  const std::vector<SamplePosition>& positions = sample_positions(options.samples);
  if (positions.size() == 1) return composite_exact(renderer.fragments(options), renderer.scene().background);
  const Scene& scene = renderer.scene();
  const int w = options.width > 0 ? options.width : scene.width, h = options.height > 0 ? options.height : scene.height;
  std::array<float, 16> vp{};
  if (options.use_view_projection)
    std::copy(options.view_projection, options.view_projection + 16, vp.begin());
  else
    vp = view_projection(scene.camera, w, h);
  std::vector<double> sum;
  RenderOptions o = options;
  if (options.sample_shading) {  // each sample's own frame: the geometry moved by the sample's offset
    o.samples = 1;
    o.use_view_projection = true;
  }
  for (size_t k = 0; k < positions.size(); ++k) {
    if (options.sample_shading) {
      std::array<float, 16> m = sample_view_projection(vp, w, h, positions[k]);
      std::copy(m.begin(), m.end(), o.view_projection);
    } else {  // multisample: coverage and depth at the sample, shaded at the pixel's centre
      o.sample = int(k);
    }
    Fragments f = renderer.fragments(o);
    sum.resize(size_t(f.width) * size_t(f.height) * 4, 0.0);
    composite_exact_into(f, scene.background, [&](size_t i, double v) { sum[i] += v; });
  }
  Image out;
  out.width = w;
  out.height = h;
  out.rgba.resize(sum.size());
  for (size_t i = 0; i < sum.size(); ++i) out.rgba[i] = float(sum[i] / double(positions.size()));
  return out;
}

ImageError image_error(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size())
    throw Error("image_error: images differ in size (" + std::to_string(a.width) + "x" + std::to_string(a.height) +
                " vs " + std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
  ImageError e;
  double sum = 0;
  size_t over = 0, pixels = a.rgba.size() / 4;
  for (size_t p = 0; p < pixels; ++p) {
    double worst = 0;
    for (size_t k = 0; k < 4; ++k) {
      double d = std::abs(double(a.rgba[p * 4 + k]) - double(b.rgba[p * 4 + k]));
      if (!(d == d)) d = std::numeric_limits<double>::infinity();  // NaN counts as the worst error
      sum += d * d;
      worst = std::max(worst, d);
    }
    e.max_abs = std::max(e.max_abs, worst);
    over += worst > 1.0 / 255.0;
  }
  e.rmse = pixels ? std::sqrt(sum / double(pixels * 4)) : 0.0;
  e.psnr_db = e.rmse > 0 ? 20.0 * std::log10(1.0 / e.rmse) : std::numeric_limits<double>::infinity();
  e.over_1_255 = pixels ? double(over) / double(pixels) : 0.0;
  return e;
}

}  // namespace strata
