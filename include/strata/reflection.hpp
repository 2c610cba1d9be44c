// strata — planar reflection geometry.
#pragma once

#include <array>

#include "strata/scene.hpp"

namespace strata {

// The planar reflection matrix M(n, p) for the plane through p with unit normal n, column-major
// (element [c·4 + r] is row r): x ↦ x − 2 (n·x − n·p) n. An involution (M·M = I) with
// determinant −1 that fixes every point of the plane. n need not be normalized; it is.
std::array<double, 16> reflection_matrix(const Vec3& normal, const Vec3& point);

}  // namespace strata
