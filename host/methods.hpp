// strata — the rendering methods: each is one function over the pipeline's stages.
#pragma once

#include "bsp_tree.hpp"
#include "pipeline.hpp"
#include "strata/renderer.hpp"

namespace strata::detail {

// Runs `options.method` on geometry already set up and binned; leaves the premultiplied image in
// the "image" buffer and fills the method's statistics (passes, layers, fragments, memory).
// `bsp` (the `bsp` method only) is the tree whose pieces `p` holds.
void run_method(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& options, FrameStats& stats,
                const BspTree* bsp = nullptr);

// Whether the method renders the BSP tree's pieces instead of the scene's triangles.
bool uses_bsp(const std::string& method);

// Throws strata::Error for an unknown method or an option the method does not take.
void check_method_options(const RenderOptions& options);

}  // namespace strata::detail
