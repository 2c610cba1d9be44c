#include "dynamic_cube_map.hpp"

#include <algorithm>
#include <glm/gtc/matrix_transform.hpp>

namespace strata::detail {

EnvironmentMap render_cube_map(Pipeline& p, const glm::vec3& centre, int size, uint32_t skip_first, uint32_t skip_count,
                               const RenderOptions& options, RenderingMethod& method) {
  // Per face (+x, −x, +y, −y, +z, −z): the view axis and the directions of the face's s and t
  // (OpenGL's cube-map table, kernels/envmap.cl env_cube_face_st). A camera looking along the
  // axis with `up` = t's direction has s to its right and t upwards, so its image is the face
  // flipped top to bottom.
  static const glm::dvec3 axis[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  static const glm::dvec3 t_dir[6] = {{0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, -1, 0}, {0, -1, 0}};
  const Camera& cam = p.scene().camera;
  double near = std::min(0.05, double(cam.near)), far = double(cam.far) * 2.0;
  EnvironmentMap map;
  map.kind = EnvironmentMap::Cube;
  map.width = map.height = size;
  map.rgba.resize(size_t(size) * size_t(size) * 6 * 4);
  Runtime& rt = p.runtime();
  Pipeline::ViewState view;
  view.has_eye = true;
  view.eye = centre;
  Pipeline::ViewScope scope(p, view);
  for (int f = 0; f < 6; ++f) {
    glm::dvec3 c(centre);
    glm::dmat4 vp = glm::perspective(glm::radians(90.0), 1.0, near, far) * glm::lookAt(c, c + axis[f], t_dir[f]);
    StSetupParams sp{};
    sp.skip_first = skip_first;
    sp.skip_count = skip_count;
    auto g = p.setup_and_bin(glm::mat4(vp), size, size, sp);
    FrameStats stats;
    method.render(p, g, options, stats);
    std::vector<float> face(size_t(size) * size_t(size) * 4);
    cl_check(rt.queue().enqueueReadBuffer(p.image(g), CL_TRUE, 0, face.size() * sizeof(float), face.data()),
             "clEnqueueReadBuffer(dynamic cube face)");
    size_t row = size_t(size) * 4, base = size_t(f) * size_t(size) * row;
    for (int y = 0; y < size; ++y)
      std::copy_n(&face[size_t(size - 1 - y) * row], row, &map.rgba[base + size_t(y) * row]);
  }
  rt.take_stage_times();
  return map;
}

}  // namespace strata::detail
