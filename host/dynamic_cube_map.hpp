// strata — dynamic cube maps: the seed's "place a viewer in the scene, generate the environment
// texture from six view directions, apply it to an object at the viewer's position".
#pragma once

#include <glm/glm.hpp>

#include "pipeline.hpp"
#include "strata/scene.hpp"

namespace strata::detail {

// The scene seen from `centre` in the six cube directions (90° views, faces of size × size
// pixels, opaque, shaded from `centre`), leaving source triangles [skip_first, skip_first +
// skip_count) out, as a cube EnvironmentMap in OpenGL's face order and orientation.
EnvironmentMap render_cube_map(Pipeline& p, const glm::vec3& centre, int size, uint32_t skip_first, uint32_t skip_count);

}  // namespace strata::detail
