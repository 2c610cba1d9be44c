// strata — the ray-traced reference of every method and effect (`--reflections raytrace`).
//
// The same scene, camera and shading as the rasterizer, with transparency and reflection exact:
// one primary ray per pixel centre (the rasterizer's camera, docs/rasterization.md §1), an Embree
// BVH over the scene's triangles, kernels/shade.cl's illumination model evaluated in double, every
// hit along a ray composited front to back, and recursive reflection at planar mirrors
// (Scene::mirrors) and at reflective materials (Material::reflectivity > 0, the curved reflectors
// environment maps approximate). It sees what the raster techniques cannot: self-reflection, the
// true parallax of reflections. Every raster technique's error is measured against it.
//
// Semantics (docs/reflections.md):
// - A primary ray starts on the near plane and ends on the far plane (what the rasterizer's
//   clipping keeps); reflected rays are unbounded.
// - Every hit along a ray, ordered as the depth key orders fragments: by distance, equal
//   distances (to a relative 10⁻⁷) by the triangles' key ids; composited front to back,
//   acc += T·(α·c, α), T ·= 1 − α, with α the material's alpha; an opaque hit ends the ray.
// - At a hit: the source triangle's barycentrics (recomputed in double for the triangle Embree
//   found) interpolate position and normal; the normal is normalised and flipped when the
//   triangle is seen from its back (dot(Ng, dir) > 0, Ng = (p1 − p0) × (p2 − p0)); then Phong or
//   unlit exactly as shade.cl, in double with std::pow, with the view vector towards the ray's
//   origin (for a reflected ray that is the mirrored eye, as in the raster's reflected views).
// - A hit on a mirror's object from the mirror's front (the side its normal points to) has the
//   straight colour k · R + (1 − k) · local, k the mirror's reflectivity and R the premultiplied
//   colour the reflected ray sees (about the mirror plane's normal); from behind a mirror is its
//   own local colour. A material with reflectivity r > 0 likewise reflects about its shading
//   normal. Reflected rays start at the hit point offset along the geometric normal to the side
//   the ray came from (no self-intersection); after `max_depth` reflections a hit is its local
//   colour, and with a `tolerance` a mirror whose path weight (the product of the mirrors'
//   reflectivities) would fall below it is its local colour too.
// - What a ray leaves (its T) sees the premultiplied background; a reflected ray in a scene with
//   a (static) environment sees the environment instead (box-projected from the reflected ray's
//   origin with a box, environment_map.hpp box_direction; the map's alpha is ignored).
#pragma once

#include <functional>
#include <memory>

#include "strata/types.hpp"
#include "strata/scene.hpp"

namespace strata::detail {

struct RaytraceOptions {
  int max_depth = 4;  // reflections per path (0: local shading only)
  double tolerance = 0;  // a mirror whose path weight falls below this shows its own colour
  int threads = 0;    // render threads over rows; 0: std::thread::hardware_concurrency()
  // where in the pixel the primary ray goes: the offset from its centre in pixels, x right, y
  // down (an anti-aliasing sample position, RenderOptions::samples)
  double sample_x = 0, sample_y = 0;
  // Glossy reflection (a reflective material with roughness > 0): the first rough hit of a
  // primary ray reflects `glossy_samples` importance-sampled GGX directions (Hammersley points,
  // rotated per pixel), every later rough hit along those paths one. `seed` picks the rotations:
  // a fixed seed gives the same image on every run and with any thread count.
  int glossy_samples = 256;
  uint64_t seed = 0;
};

class RayTracer {
 public:
  // Samples of the scene's environment map in the given directions (on the device).
  using EnvironmentSampler = std::function<std::vector<Vec4>(const std::vector<Vec3>&)>;

  // Builds the BVH once (robust, high quality); throws strata::Error on Embree failures or a bad
  // environment box. `env_sampler` samples the scene's environment for every frame (keep the
  // map on the device: a detail::DeviceEnvironment); needed when the scene has one.
  explicit RayTracer(const Scene& scene, EnvironmentSampler env_sampler = {});
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  // One ray per pixel centre (offset by options.sample_x, sample_y) through `camera` for a width × height image (linear premultiplied
  // RGBA, row 0 at the top). The result does not depend on the thread count. Reflected rays that
  // miss see the scene's environment (through `env_sampler` if given, else the constructor's);
  // primary rays that miss see the background, as in the rasterized image.
  Image render(const Camera& camera, int width, int height, const RaytraceOptions& options = {},
               const EnvironmentSampler& env_sampler = {}) const;

  double build_ms() const;  // the BVH build (device, geometry, commit)

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace strata::detail
