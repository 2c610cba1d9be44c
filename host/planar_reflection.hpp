// strata — stencil-masked planar reflections (kernels/planar_reflection.cl).
#pragma once

#include <glm/glm.hpp>

#include "pipeline.hpp"
#include "strata/renderer.hpp"

namespace strata::detail {

// After an opaque frame rendered with nearest keys (view-projection `vp`), each of the scene's
// mirrors in turn: its visible pixels become a stencil mask, the scene is rendered again through
// M(n, p) — winding flipped, the reflector left out, everything behind the mirror plane clipped,
// shaded from the mirrored eye (the same as mirrored lights) — where the mask is set (everywhere
// with `stencil` false), and the reflection is blended over the reflector by its reflectivity.
// A mirror whose plane has the eye behind it (or in it) is skipped: it shows its own colour.
void planar_reflections(Pipeline& p, const glm::mat4& vp, int width, int height, bool stencil, FrameStats& s);

}  // namespace strata::detail
