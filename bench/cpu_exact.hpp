// strata-bench — the plain single-threaded C++ baseline of the exact method: rasterize every
// triangle (testsupport/reference_raster, the scalar reference of the rasterization contract), sort
// each pixel's fragments by the key (depth, key id) and composite them front to back
// (strata::composite_exact, float64).
#pragma once

#include "strata/renderer.hpp"
#include "strata/scene.hpp"

namespace strata::bench {

// Unlit scenes only: each fragment's colour is its material's colour and alpha (premultiplied),
// the same colour strata's unlit shading gives. Throws strata::Error for a Phong material.
// `ms` receives the wall time of rasterization, sorting and compositing (the whole frame).
Image cpu_exact(const Scene& scene, const Camera& camera, int width, int height, double* ms);

}  // namespace strata::bench
