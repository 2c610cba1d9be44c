// strata — the host-side half of Renderer::set_object_transform: the checks and the placed
// vertices, normals and mirrors, with no device work (the Renderer writes the result; the
// code-built-scene fuzzer, fuzz/scene_api_fuzz.cpp, runs it without a device).
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "strata/scene.hpp"

namespace strata::detail {

struct PlacedObject {
  std::vector<Vec3> positions, normals;            // the object's 3 per triangle, placed
  std::vector<std::pair<uint32_t, Mirror>> mirrors;  // mirror index → its plane, placed
};

// Object `object` of `scene` placed by the column-major affine `column_major`, applied to its
// vertices and normals as `original_positions` / `original_normals` give them (the scene's
// lists as first given) and to the planes of `original_mirrors` whose reflector it is.
// Throws BadInput ("set_object_transform: ...") for an object out of range, a non-finite,
// non-affine or singular matrix, a finite vertex, normal or mirror point taken beyond the float
// range, or a dynamic environment's capture point (the object's centre) moved out of its box:
// what validate() would refuse in the placed scene.
PlacedObject place_object(const Scene& scene, const std::vector<Vec3>& original_positions,
                          const std::vector<Vec3>& original_normals, const std::vector<Mirror>& original_mirrors,
                          uint32_t object, const std::array<float, 16>& column_major);

}  // namespace strata::detail
