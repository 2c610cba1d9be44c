// strata — the float64 exact composite and image error measures.
#include "strata/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "strata/error.hpp"

namespace strata {

Image composite_exact(const Fragments& f, const Vec4& bg) {
  Image out;
  out.width = f.width;
  out.height = f.height;
  size_t pixels = size_t(f.width) * size_t(f.height);
  if (f.count.size() != pixels || f.offset.size() != pixels || f.rgba.size() != f.key.size() * 4)
    throw Error("composite_exact: inconsistent fragment buffers");
  out.rgba.resize(pixels * 4);
  std::vector<uint32_t> order;
  for (size_t p = 0; p < pixels; ++p) {
    order.resize(f.count[p]);
    std::iota(order.begin(), order.end(), f.offset[p]);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return f.key[a] < f.key[b]; });
    double c[4] = {0, 0, 0, 0}, T = 1.0;
    for (uint32_t i : order) {
      const float* s = &f.rgba[size_t(i) * 4];
      for (int k = 0; k < 4; ++k) c[k] += T * double(s[k]);
      T *= 1.0 - double(s[3]);
    }
    const double b[4] = {double(bg.x) * bg.w, double(bg.y) * bg.w, double(bg.z) * bg.w, double(bg.w)};
    for (int k = 0; k < 4; ++k) out.rgba[p * 4 + size_t(k)] = float(c[k] + T * b[k]);
  }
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
