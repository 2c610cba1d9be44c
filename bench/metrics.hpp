// strata-bench — error measures of an image against its reference, and the error heat map.
#pragma once

#include "strata/reference.hpp"
#include "strata/renderer.hpp"

namespace strata::bench {

// The Gaussian window of the SSIM (Wang, Bovik, Sheikh, Simoncelli 2004): 11×11, σ = 1.5.
inline constexpr int kSsimRadius = 5;
inline constexpr double kSsimSigma = 1.5;
// Its constants C1 = (K1·L)², C2 = (K2·L)² for the dynamic range L = 1.
inline constexpr double kSsimK1 = 0.01, kSsimK2 = 0.03;
// PSNR of identical images: the RMSE is floored at 2⁻²⁴ (float's resolution at 1), so every
// reported PSNR is finite; 20·log10(2²⁴) = 144.5 dB.
inline constexpr double kRmseFloor = 1.0 / 16777216.0;

// Windowed SSIM, the mean over pixels and over the R, G, B channels of the premultiplied image
// (what shows over black), each value clamped to [0, 1] and sRGB-encoded, as displayed. Windows
// are truncated at the image border (the Gaussian weights of the pixels inside, renormalized).
// 1 for identical images. Throws strata::Error if the sizes differ.
double ssim(const Image& test, const Image& reference);

struct Error4 {
  double rmse = 0, psnr_db = 0, max_abs = 0, over_1_255 = 0, ssim = 1;
};
// strata::image_error plus the SSIM, with the PSNR made finite as above.
Error4 measure(const Image& test, const Image& reference);

// The largest channel difference per pixel as a colour ramp (black 0, through blue, red and
// yellow, to white at `full_scale`), returned as linear RGBA so that write_image's sRGB PNG shows
// the ramp's display values.
Image heat_map(const Image& test, const Image& reference, double full_scale);

}  // namespace strata::bench
