// strata — anti-aliasing for every method (RenderOptions::samples): the sample patterns, the
// per-sample view-projection, the resolve (kernels/resolve.cl) and the statistics' merge.
// Renderer::render runs the frame's method once per sample through these; docs/rasterization.md §8.
#pragma once

#include <glm/glm.hpp>

#include "pipeline.hpp"
#include "strata/renderer.hpp"

namespace strata::detail {

// Throws BadInput unless `samples` is 1, 2, 4, 8 or 16 (`what` names the option).
void check_samples(int samples, const std::string& what);

// `vp` offset so that pixel centres sample the image at `position` (strata::sample_view_projection).
glm::mat4 sample_view_projection(const glm::mat4& vp, int width, int height, SamplePosition position);

// After sample `index` of `count` (> 1) has been rendered into p.image(g): index 0 copies it into
// the pipeline's sample sum, later ones add it, in sample order; the last writes
// (sum + image) · (1 / count) back into the image, the resolved frame.
void accumulate_sample(Pipeline& p, const Pipeline::Geometry& g, int index, int count);

// Adds one sample's statistics and geometry to the frame's (FrameStats::samples says how);
// `covered` carries the covered pixels summed so far (for mean_depth_complexity).
void merge_sample(FrameStats& frame, Pipeline::Geometry& frame_geometry, double& covered, const FrameStats& sample,
                  const Pipeline::Geometry& sample_geometry, bool first);

}  // namespace strata::detail
