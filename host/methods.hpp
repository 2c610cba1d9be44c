// strata — the rendering methods: each is one function over the pipeline's stages.
#pragma once

#include "bsp_tree.hpp"
#include "pipeline.hpp"
#include "strata/types.hpp"

namespace strata::detail {

// The `bsp` method's static data: the tree of the scene's triangles and, on the device, how each
// source triangle's fragments are told apart by its pieces (BspTree::source_root, decisions), so
// that fragments of the original triangles are classified into pieces instead of rasterizing
// re-snapped pieces.
struct BspState {
  BspTree tree;
  cl::Buffer root;        // per source triangle: its piece, or ST_BSP_DECISION | its first decision
  cl::Buffer decisions;   // StBspDecision
  cl::Buffer candidates;  // the decisions' candidate triangles
};
std::unique_ptr<BspState> make_bsp_state(Pipeline& p);

// Runs `options.method` on geometry already set up and binned; leaves the premultiplied image in
// the "image" buffer and fills the method's statistics (passes, layers, fragments, memory).
// `bsp` is needed by the `bsp` method only.
void run_method(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& options, FrameStats& stats,
                const BspState* bsp = nullptr);

// Whether the method needs the BSP tree.
bool uses_bsp(Method method);

// Throws strata::Error for an unknown method, an option the method does not take, or a scene the
// method refuses (the painter's methods: triangles but no objects); `mirrors`: the frame renders
// mirrors (the tolerance then also bounds their reflections, under any method).
void check_method_options(const RenderOptions& options, const Scene& scene, bool mirrors = false);

}  // namespace strata::detail
