// strata — environment maps on the device: the host side of kernels/envmap.cl (upload, the
// resampling kernel, the test entry points) and the image-to-map assembly of the loaders.
#pragma once

#include <array>
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "runtime.hpp"
#include "strata/environment.hpp"
#include "strata/types.hpp"

namespace strata::detail {

class Runtime;


// Largest accepted side (lat-long/sphere image side, cube face side).
inline constexpr int kMaxEnvironmentSide = 16384;

// Assembly from decoded images (premultiplied linear RGBA, row 0 on top); `what` (normally the
// file name) starts every error message.
EnvironmentMap latlong_from_image(Image image, const std::string& what);
// The texels outside a sphere map's unit disc become its rim colour (environment_map.cpp).
EnvironmentMap sphere_from_image(Image image, const std::string& what);
EnvironmentMap cube_from_faces(const std::array<Image, 6>& faces, const std::array<std::string, 6>& what);
EnvironmentMap cube_from_cross(const Image& cross, const std::string& what);

// The map as kernels/envmap.cl reads it: the texels, and for lat-long maps the two pole texels
// (mean of the top row, then of the bottom row) after them. Upload this for env_sample().
std::vector<float> device_texels(const EnvironmentMap& map);

// Runs envmap_resample: a `kind` map of width × height (cube: face size width) from `source`.
EnvironmentMap convert_environment(Runtime& rt, const EnvironmentMap& source, EnvironmentMap::Kind kind, int width,
                                   int height);

// envmap_sample: the bilinear samples of `map` in `directions`.
std::vector<Vec4> sample_environment(Runtime& rt, const EnvironmentMap& map, const std::vector<Vec3>& directions);

// --- parallax correction (box projection, kernels/envmap.cl env_box_direction) -------------------

struct EnvironmentBox {
  Vec3 min, max;  // the room the map shows
  Vec3 capture;   // where the map was captured
};

// The capture point of `env` (Environment::capture): as set, else `dynamic_centre` for a dynamic
// map, else the box's centre.
Vec3 capture_point(const Environment& env, const Vec3& dynamic_centre);

// The scene's box with its capture point. Throws strata::Error starting with `what` unless the
// box is finite with min < max on every axis and the capture point lies strictly inside it.
EnvironmentBox environment_box(const Environment& env, const Vec3& dynamic_centre, const std::string& what);

// The box record kernels read after the texels for ST_ENV_BOX lookups (3 float4).
std::vector<float> box_record(const EnvironmentBox& box);

// env_box_direction in double: the direction from the capture point to where the ray p + t·r
// (t ≥ 0) leaves the box; r itself if the ray is never inside the box.
glm::dvec3 box_direction(const EnvironmentBox& box, const glm::dvec3& p, const glm::dvec3& r);

// envmap_sample_box: per query, the box-projected sample of `map` for the ray from points[i]
// along dirs[i]; `looked_up`, if given, receives the directions the device looked up.
std::vector<Vec4> sample_environment_box(Runtime& rt, const EnvironmentMap& map, const EnvironmentBox& box,
                                         const std::vector<Vec3>& points, const std::vector<Vec3>& dirs,
                                         std::vector<Vec3>* looked_up = nullptr);

// A map uploaded to the device once and sampled many times (the ray tracer's reflected misses,
// every frame): only the query directions travel per call.
class DeviceEnvironment {
 public:
  DeviceEnvironment(Runtime& rt, const EnvironmentMap& map);
  std::vector<Vec4> sample(const std::vector<Vec3>& directions);

 private:
  Runtime& rt_;
  cl::Buffer texels_;
  EnvironmentMap::Kind kind_;
  int width_, height_;
};

// envmap_address: per direction, lat-long (s, t, x, y) with (x, y) the continuous texel position
// (texel centres at integers); cube (face, s, t, 0); sphere (u, v, 1 or 0 at the singular
// direction, 0). `width`, `height` as in EnvironmentMap.
std::vector<Vec4> environment_address(Runtime& rt, EnvironmentMap::Kind kind, int width, int height,
                                      const std::vector<Vec3>& directions);

// envmap_direction: the unit direction (x, y, z) and validity (w: 1, or 0 outside a sphere map's
// disc) of lat-long (s, t), cube (face, s, t) or sphere (u, v) coordinates.
std::vector<Vec4> environment_direction(Runtime& rt, EnvironmentMap::Kind kind, const std::vector<Vec4>& coords);

}  // namespace strata::detail
