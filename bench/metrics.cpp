#include "metrics.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "strata/error.hpp"

namespace strata::bench {
namespace {

double srgb_encode(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

double srgb_decode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

// Separable Gaussian blur with the window truncated (and renormalized) at the borders.
std::vector<double> blur(const std::vector<double>& in, int w, int h, const std::vector<double>& g) {
  const int r = kSsimRadius;
  std::vector<double> tmp(in.size()), out(in.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0, ws = 0;
      for (int k = -r; k <= r; ++k) {
        int xx = x + k;
        if (xx < 0 || xx >= w) continue;
        s += g[size_t(k + r)] * in[size_t(y) * size_t(w) + size_t(xx)];
        ws += g[size_t(k + r)];
      }
      tmp[size_t(y) * size_t(w) + size_t(x)] = s / ws;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0, ws = 0;
      for (int k = -r; k <= r; ++k) {
        int yy = y + k;
        if (yy < 0 || yy >= h) continue;
        s += g[size_t(k + r)] * tmp[size_t(yy) * size_t(w) + size_t(x)];
        ws += g[size_t(k + r)];
      }
      out[size_t(y) * size_t(w) + size_t(x)] = s / ws;
    }
  return out;
}

void check_sizes(const Image& a, const Image& b, const char* what) {
  if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size() ||
      a.rgba.size() != size_t(a.width) * size_t(a.height) * 4)
    throw Error(std::string(what) + ": images differ in size (" + std::to_string(a.width) + "x" +
                std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
}

}  // namespace

double ssim(const Image& test, const Image& reference) {
  check_sizes(test, reference, "ssim");
  const int w = test.width, h = test.height;
  const size_t n = size_t(w) * size_t(h);
  if (n == 0) return 1.0;
  std::vector<double> g(2 * kSsimRadius + 1);
  for (int k = -kSsimRadius; k <= kSsimRadius; ++k) g[size_t(k + kSsimRadius)] = std::exp(-k * k / (2 * kSsimSigma * kSsimSigma));
  const double c1 = kSsimK1 * kSsimK1, c2 = kSsimK2 * kSsimK2;
  double total = 0;
  std::vector<double> a(n), b(n), aa(n), bb(n), ab(n);
  for (int c = 0; c < 3; ++c) {
    for (size_t p = 0; p < n; ++p) {
      a[p] = srgb_encode(test.rgba[p * 4 + size_t(c)]);
      b[p] = srgb_encode(reference.rgba[p * 4 + size_t(c)]);
      aa[p] = a[p] * a[p];
      bb[p] = b[p] * b[p];
      ab[p] = a[p] * b[p];
    }
    auto ma = blur(a, w, h, g), mb = blur(b, w, h, g), maa = blur(aa, w, h, g), mbb = blur(bb, w, h, g),
         mab = blur(ab, w, h, g);
    double sum = 0;
    for (size_t p = 0; p < n; ++p) {
      double va = std::max(0.0, maa[p] - ma[p] * ma[p]), vb = std::max(0.0, mbb[p] - mb[p] * mb[p]);
      double cov = mab[p] - ma[p] * mb[p];
      sum += ((2 * ma[p] * mb[p] + c1) * (2 * cov + c2)) / ((ma[p] * ma[p] + mb[p] * mb[p] + c1) * (va + vb + c2));
    }
    total += sum / double(n);
  }
  return total / 3.0;
}

Error4 measure(const Image& test, const Image& reference) {
  ImageError e = image_error(test, reference);
  Error4 r;
  r.rmse = e.rmse;
  r.max_abs = e.max_abs;
  r.over_1_255 = e.over_1_255;
  r.psnr_db = 20.0 * std::log10(1.0 / std::max(e.rmse, kRmseFloor));
  r.ssim = ssim(test, reference);
  return r;
}

Image heat_map(const Image& test, const Image& reference, double full_scale) {
  check_sizes(test, reference, "heat_map");
  // Display values of the ramp's stops.
  static const double stops[5][3] = {{0, 0, 0}, {0.1, 0.2, 0.9}, {0.9, 0.1, 0.1}, {1, 0.9, 0.1}, {1, 1, 1}};
  Image out;
  out.width = test.width;
  out.height = test.height;
  out.rgba.resize(test.rgba.size());
  for (size_t p = 0; p < test.rgba.size() / 4; ++p) {
    double d = 0;
    for (size_t k = 0; k < 4; ++k) {
      double v = std::abs(double(test.rgba[p * 4 + k]) - double(reference.rgba[p * 4 + k]));
      d = std::max(d, std::isfinite(v) ? v : full_scale);
    }
    double t = std::clamp(d / full_scale, 0.0, 1.0) * 4.0;
    int i = std::min(3, int(t));
    double f = t - i;
    for (size_t k = 0; k < 3; ++k)
      out.rgba[p * 4 + k] = float(srgb_decode(stops[i][k] + f * (stops[i + 1][k] - stops[i][k])));
    out.rgba[p * 4 + 3] = 1.0f;
  }
  return out;
}

}  // namespace strata::bench
