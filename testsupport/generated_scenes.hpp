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

// A procedural `size`×`size` sRGB texture (value noise in three octaves over a grid of darker
// lines; opaque), the same for the same arguments.
Texture pattern_texture(int size, uint32_t seed);

// The scene with every material textured by pattern_texture(size) (replacing any texture), and
// texture coordinates projected per triangle along its normal's dominant axis, `repeats` tiles
// across the scene's bounds: the textured variant of an untextured benchmark scene, with the same
// triangles and materials otherwise.
void texture_everything(Scene& scene, int size = 512, float repeats = 4.0f);

// Alpha-tested foliage and a textured glass: `cards` unlit cards with a leaf-and-lattice cut-out
// texture (alpha test at 0.5) at several depths in front of a textured Phong floor and wall, and
// a textured glass sphere (alpha 0.3) between them. Seen from (0, 1.2, 5).
Scene foliage_scene(int cards, int width, int height);

}  // namespace strata::bench
