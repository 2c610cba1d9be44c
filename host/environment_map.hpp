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

// --- glossy reflection (kernels/glossy.cl, docs/environment-maps.md "Glossy prefiltering") -------

// The chain: the map itself (roughness 0) and kGlossyLevels − 1 GGX-prefiltered levels, level j
// at roughness j/(kGlossyLevels − 1), each from kPrefilterSamples importance-sampled half vectors
// reading the source's box-filtered mip chain (no fireflies).
inline constexpr int kGlossyLevels = 9;
inline constexpr int kPrefilterSamples = 128;
// The split-sum table: kSplitSumSide² nodes over (n·v, roughness) at (i/(n − 1), j/(n − 1)),
// each the Hammersley estimate of (A, B) from kSplitSumSamples half vectors, in double (row 0,
// roughness 0, Schlick's exact (1 − (1 − n·v)⁵, (1 − n·v)⁵)).
inline constexpr int kSplitSumSide = 32;
inline constexpr int kSplitSumSamples = 4096;

// The GGX terms strata uses (α = roughness²): the height-correlated Smith masking-shadowing
// G2 = 1/(1 + Λ(n·v) + Λ(n·l)) and Schlick's Fresnel. Shared by the table and the ray tracer.
double ggx_smith_g2(double nv, double nl, double alpha);
// The base-2 radical inverse of i (van der Corput) in [0, 1): the Hammersley points' second
// coordinate, for the prefiltering and the ray tracer's GGX samples alike.
double radical_inverse(uint32_t i);
// (A, B) of the split sum at (n·v, roughness): ∫ F·D·G/(4 (n·v)(n·l)) (n·l) dl = F0·A + B, as
// the Hammersley estimate over `samples` GGX half vectors.
glm::dvec2 split_sum(double nv, double roughness, int samples = kSplitSumSamples);
// The table the shading reads: kSplitSumSide² (A, B) pairs, row j (roughness j/(n − 1)) after
// row j − 1, column i at n·v = i/(n − 1). Computed once.
const std::vector<float>& split_sum_table();

// The size of level `level` (≥ 1) of `map`'s chain: a cube face of min(side, max(128 >> level, 8))
// texels, a lat-long (sphere) map as wide as 4 (2) of those faces.
void glossy_level_size(const EnvironmentMap& map, int level, int& width, int& height);
// GGX prefiltering of `map` at `roughness` into a map of its kind of width × height (cube:
// face width), on the device (envmap_prefilter).
EnvironmentMap prefilter_environment(Runtime& rt, const EnvironmentMap& map, float roughness, int width, int height,
                                     int samples = kPrefilterSamples);
// The chain's levels 1 .. kGlossyLevels − 1 at their sizes (glossy_level_size).
std::vector<EnvironmentMap> prefiltered_levels(Runtime& rt, const EnvironmentMap& map);
// The glossy block the shading reads after the texels (and box record) with ST_ENV_GLOSSY.
std::vector<float> glossy_block(Runtime& rt, const EnvironmentMap& map);
// Test entry points: glossy samples at `roughness` (envmap_glossy_sample over the map with its
// block) and the device's split-sum lookups at (n·v, roughness) pairs.
std::vector<Vec4> sample_glossy(Runtime& rt, const EnvironmentMap& map, float roughness,
                                const std::vector<Vec3>& directions);
std::vector<Vec2> lookup_split_sum(Runtime& rt, const std::vector<Vec2>& nv_roughness);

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
