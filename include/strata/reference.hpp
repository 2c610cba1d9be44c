// strata — the exact reference and image error measures.
//
// The exact reference composites every fragment of each pixel in key order (depth, then key id,
// the triangle's canonical rank: docs/rasterization.md §6) with the premultiplied over operator, in float64 on the host: what every
// transparency method approximates, and what the speed/accuracy measurements compare against.
#pragma once

#include "strata/error.hpp"
#include "strata/renderer.hpp"
#include "strata/scene.hpp"
#include "strata/types.hpp"

namespace strata {

// Front to back over the (straight) background: C = Σ T_i·c_i + T·bg, with T the product of
// (1 − α) of the fragments in front. Returns premultiplied linear RGBA.
Image composite_exact(const Fragments& fragments, const Vec4& background);

// The exact reference of an anti-aliased frame (RenderOptions::samples): for each of
// sample_positions(options.samples), in order, every fragment of the frame rendered through
// sample_view_projection(options' clip matrix, position) (renderer.fragments), composited as
// composite_exact does, in float64; the samples' images averaged (a box filter, summed in sample
// order in float64, rounded to float once). The same positions and matrices as
// Renderer::render, so an exact method matches it per sample. With samples 1 it is
// composite_exact(renderer.fragments(options), background). The options' method is not used
// (the fragments are every method's); throws BadInput for a sample count render refuses.
// Measured against with 16 samples, it is the supersampled reference of anti-aliased renders.
Image exact_reference(Renderer& renderer, const RenderOptions& options);

struct ImageError {
  double rmse = 0;           // over all RGBA channels
  double max_abs = 0;        // largest channel difference
  double psnr_db = 0;        // 20·log10(1 / rmse); infinity for identical images
  double over_1_255 = 0;     // fraction of pixels with some channel off by more than 1/255
};

// Differences of two images of the same size (throws strata::Error otherwise).
ImageError image_error(const Image& test, const Image& reference);

}  // namespace strata
