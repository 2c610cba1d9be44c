// strata — planar mirrors under every method (kernels/planar_reflection.cl, docs/reflections.md).
#pragma once

#include <glm/glm.hpp>

#include "methods/method.hpp"
#include "pipeline.hpp"
#include "strata/types.hpp"

namespace strata::detail {

// One frame of `options.method` from clip matrix `vp`, with the scene's planar mirrors: the one
// pass every view runs ("render the scene with this method, under this view transform and clip
// plane, into this tile mask"). A view first renders, for each mirror it sees from the mirror's
// front, that mirror's reflection as a view of its own — the clip matrix times the mirror's
// reflection matrix, winding flipped, the reflector left out, everything behind its plane
// clipped, shaded from the mirrored eye, binned only into the tiles the mirror covers in this
// view, over a transparent background then over the environment (or the background) where it
// sees nothing — recursively up to `options.reflection_depth` levels, leaving out a mirror whose
// path weight (the product of reflectivities) falls below `options.tolerance`; then the view
// itself, in which every mirror fragment takes its reflection (shade.cl mirror_row) and is
// composited by the method like any other fragment. Leaves the image in "image" and the main
// view's statistics in `stats`, with the reflected views' passes added to stats.passes and
// counted in stats.reflection_passes / reflection_levels. Without mirrors (or with
// options.mirrors false) it is the method on one setup.
void render_frame(Pipeline& p, const glm::mat4& vp, int width, int height, const RenderOptions& options,
                  FrameStats& stats, RenderingMethod& method, Pipeline::Geometry& main_geometry);

// The unmasked reflection (`stencil` false; the opaque method, one bounce): after an
// opaque frame rendered with nearest keys, each mirror's reflected pass is rendered everywhere
// and shows wherever it is nearer than the scene's own nearest fragment, beyond the mirror's
// edges; inside the mirror's visible pixels it is blended by the reflectivity.
void unmasked_reflections(Pipeline& p, const glm::mat4& vp, int width, int height, FrameStats& s);

}  // namespace strata::detail
