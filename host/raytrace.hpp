// strata — the ray-traced reference for reflections (`--reflections raytrace`).
//
// The same scene, camera and shading as the rasterizer, but with exact mirror reflection: one
// primary ray per pixel centre (the rasterizer's camera, docs/rasterization.md §1), an Embree
// BVH over the scene's triangles, kernels/shade.cl's illumination model evaluated in double, and
// recursive reflection at planar mirrors (Scene::mirrors) and at reflective materials
// (Material::reflectivity > 0, the curved reflectors environment maps approximate). It sees what
// the raster techniques cannot: self-reflection, mirrors in mirrors, the true parallax of
// reflections. Every raster technique's reflection error is measured against it.
//
// Semantics (docs/reflections.md for the planar mirror's):
// - A primary ray starts on the near plane and ends on the far plane (what the rasterizer's
//   clipping keeps); reflected rays are unbounded.
// - At a hit: the source triangle's barycentrics (recomputed in double for the triangle Embree
//   found) interpolate position and normal; the normal is normalised and flipped when the
//   triangle is seen from its back (dot(Ng, dir) > 0, Ng = (p1 − p0) × (p2 − p0)); then Phong or
//   unlit exactly as shade.cl, in double with std::pow (shade.cl uses native_powr: expect
//   differences of a few float ulps, well below 1/255), with the view vector towards the ray's
//   origin (for a reflected ray that is the mirrored eye, as in the raster's reflected pass).
// - A hit on a mirror's object from the mirror's front (the side its normal points to):
//   k · trace(reflection about the mirror plane's normal) + (1 − k) · local, k the mirror's
//   reflectivity. From behind (the ray travelling along the normal) a mirror is its own local
//   colour, as the rasterizer skips the reflected pass of a mirror whose plane has the eye
//   behind it. Otherwise, a material with
//   reflectivity r > 0: r · trace(reflection about the shading normal) + (1 − r) · local.
//   Reflected rays start at the hit point offset along the geometric normal to the side the ray
//   came from (no self-intersection); after `max_depth` reflections a hit is its local colour.
// - A reflected ray that hits nothing sees the environment if the scene has one (with a box:
//   box-projected from the reflected ray's origin, environment_map.hpp box_direction; a map's
//   alpha is ignored), else the premultiplied background (rgb·a, a), as the rasterized mirror
//   does: a path of weight w ending in the background adds w·(rgb·a) to the colour and makes
//   the pixel's alpha 1 − w·(1 − a) (docs/reflections.md, "The background in reflections"). A
//   primary ray that hits nothing gives the premultiplied background; a hit is otherwise opaque.
// - Every surface is opaque: material alpha is ignored (the reference is for reflections, not
//   transparency), like the raster `opaque` method.
#pragma once

#include <functional>
#include <memory>

#include "strata/renderer.hpp"
#include "strata/scene.hpp"

namespace strata::detail {

struct RaytraceOptions {
  int max_depth = 4;  // reflections per path (0: local shading only)
  int threads = 0;    // render threads over rows; 0: std::thread::hardware_concurrency()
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

  // One ray per pixel centre through `camera` for a width × height image (linear premultiplied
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
