// strata — dynamic cube maps: the classic "place a viewer in the scene, generate the environment
// texture from six view directions, apply it to an object at the viewer's position".
#pragma once

#include <glm/glm.hpp>

#include "methods/method.hpp"
#include "pipeline.hpp"
#include "strata/scene.hpp"

namespace strata::detail {

// The scene seen from `centre` in the six cube directions (90° views, faces of size × size
// pixels, rendered with `options.method` — transparent objects appear in the map as in the
// frame — shaded from `centre`, mirrors as plain surfaces), leaving source triangles
// [skip_first, skip_first + skip_count) out, as a cube EnvironmentMap in OpenGL's face order and
// orientation. `bsp` is needed by the bsp method only.
EnvironmentMap render_cube_map(Pipeline& p, const glm::vec3& centre, int size, uint32_t skip_first, uint32_t skip_count,
                               const RenderOptions& options, RenderingMethod& method);

}  // namespace strata::detail
