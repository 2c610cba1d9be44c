// strata benchmarks — generated scenes with controlled depth complexity, shared by every bench
// program so that their numbers describe the same triangles.
#pragma once

#include "strata/scene.hpp"

namespace strata::bench {

// `quads` large overlapping quads (1.5–3 units across, tilted) and `small` small triangles
// (~18 pixels each at 1024x768), seen from (0, 0, 6); eight materials, unlit or Phong, opaque
// or with alphas from 0.2 to 0.7. Same arguments, same triangles (fixed seed).
Scene quads_and_small(int quads, int small, int width, int height, bool phong, bool transparent = false);

// `count` unlit transparent quads (alphas 0.3–0.6) that all pass through the vertical line x = z = 0,
// each turned about it by a different angle (a half-open book seen from the front): every pair
// intersects, so no order of whole quads is right on both sides of a crossing. Seen from (0, 0.4, 6).
Scene interpenetrating_quads(int count, int width, int height);

// `groups` depths, each holding `per_group` unlit transparent quads (alpha 0.5) in one plane,
// shifted against each other so that they overlap partly: coplanar fragments that only the
// (depth, key id) key orders. Seen from (0.3, 0.2, 6).
Scene coplanar_quads(int groups, int per_group, int width, int height);

// Camera `frame` of `frames` on a circle around `base.target` at `base.eye`'s distance and
// height, starting at `base.eye` and turning by `degrees` in total.
Camera orbit_camera(const Camera& base, int frame, int frames, float degrees);

}  // namespace strata::bench
