#include "cpu_exact.hpp"

#include <chrono>

#include <glm/gtc/type_ptr.hpp>

#include "reference_raster.hpp"
#include "strata/error.hpp"
#include "strata/reference.hpp"

namespace strata::bench {

Image cpu_exact(const Scene& scene, const Camera& camera, int width, int height, double* ms) {
  for (const Material& m : scene.materials)
    if (m.model != ShadingModel::Unlit)
      throw Error(scene.source + ": cpu-exact needs unlit materials, '" + m.name + "' is Phong");
  std::array<float, 16> vp = view_projection(camera, width, height);
  glm::mat4 m = glm::make_mat4(vp.data());
  const std::vector<uint32_t> ids = key_ids(scene);  // per scene, like strata's upload: not timed
  auto t0 = std::chrono::steady_clock::now();
  std::vector<ref::RefFragment> frags = ref::rasterize(scene.positions, m, width, height);
  Fragments f;
  f.width = width;
  f.height = height;
  const size_t pixels = size_t(width) * size_t(height);
  f.count.assign(pixels, 0);
  f.offset.assign(pixels, 0);
  for (const auto& r : frags) ++f.count[size_t(r.y) * size_t(width) + size_t(r.x)];
  uint32_t run = 0;
  for (size_t p = 0; p < pixels; ++p) {
    f.offset[p] = run;
    run += f.count[p];
  }
  f.key.resize(frags.size());
  f.rgba.resize(frags.size() * 4);
  std::vector<uint32_t> fill(f.offset);
  for (const auto& r : frags) {
    uint32_t i = fill[size_t(r.y) * size_t(width) + size_t(r.x)]++;
    f.key[i] = ref::fragment_key(r, &ids);
    const Material& mat = scene.materials[scene.triangle_material[r.prim]];
    f.rgba[size_t(i) * 4 + 0] = mat.color.x * mat.alpha;
    f.rgba[size_t(i) * 4 + 1] = mat.color.y * mat.alpha;
    f.rgba[size_t(i) * 4 + 2] = mat.color.z * mat.alpha;
    f.rgba[size_t(i) * 4 + 3] = mat.alpha;
  }
  Image out = composite_exact(f, scene.background);
  if (ms) *ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace strata::bench
