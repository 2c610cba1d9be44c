// strata — the rendering methods: each is one function over the pipeline's stages.
#pragma once

#include "pipeline.hpp"
#include "strata/renderer.hpp"

namespace strata::detail {

// Runs `options.method` on geometry already set up and binned; leaves the premultiplied image in
// the "image" buffer and fills the method's statistics (passes, layers, fragments, memory).
void run_method(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& options, FrameStats& stats);

// Throws strata::Error for an unknown method or an option the method does not take.
void check_method_options(const RenderOptions& options);

}  // namespace strata::detail
