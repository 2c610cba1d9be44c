// strata benchmarks — generated scenes with controlled depth complexity, shared by every bench
// program so that their numbers describe the same triangles.
#pragma once

#include "strata/scene.hpp"

namespace strata::bench {

// `quads` large overlapping quads (1.5–3 units across, tilted) and `small` small triangles
// (~18 pixels each at 1024x768), seen from (0, 0, 6); eight materials, unlit or Phong, opaque
// or with alphas from 0.2 to 0.7. Same arguments, same triangles (fixed seed).
Scene quads_and_small(int quads, int small, int width, int height, bool phong, bool transparent = false);

}  // namespace strata::bench
