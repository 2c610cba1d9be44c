// strata — the vocabulary of the API: the methods and the options of a frame, its image and its
// statistics, and the devices. Plain data only; strata/renderer.hpp renders with it.
//
// Each option enum has its names, the spellings of the command line (`strata render --method
// dual-peel`): to_string gives an enumerator's name, parse_* the enumerator of a name and throws
// strata::Error (ErrorKind::BadInput) listing the known names for any other text.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace strata {

// The largest image side strata renders (width and height each in 1..max_image_side).
inline constexpr int max_image_side = 8192;

// The rendering methods (docs/methods.md); names as methods() lists them.
enum class Method {
  opaque,        // "opaque"
  abuffer,       // "abuffer": exact
  peel,          // "peel"
  peel_classic,  // "peel-classic"
  dual_peel,     // "dual-peel"
  wboit,         // "wboit"
  kbuffer,       // "kbuffer"
  stipple,       // "stipple"
  sorted,        // "sorted"
  convex,        // "convex"
  bsp,           // "bsp"
  wavg,          // "wavg": weighted average (Bavoil & Myers 2008)
  mboit,         // "mboit": moment-based OIT (Münstermann, Krumpen, Klein & Peters 2018)
};
std::string to_string(Method method);
Method parse_method(const std::string& name);

// The stipple method's threshold patterns: a 2×2 checker (3 levels of opacity), 4×4 and 8×8
// ordered dither (17 and 65 levels), a hash of the pixel and the triangle ("random").
enum class StipplePattern { checker, bayer4, bayer8, random };
std::string to_string(StipplePattern pattern);
StipplePattern parse_stipple_pattern(const std::string& name);

// The moments mboit keeps per pixel besides the zeroth (the total absorbance): "4" and "8"
// power moments of the warped depth, "trig3" three trigonometric (complex) moments.
enum class MomentSet { power4, power8, trig3 };
std::string to_string(MomentSet moments);
MomentSet parse_moment_set(const std::string& name);

// How a frame is made: "raster", by the chosen method; "raytrace", the ray-traced reference.
enum class ReflectionMode { raster, raytrace };
std::string to_string(ReflectionMode mode);
ReflectionMode parse_reflection_mode(const std::string& name);

// The parameterization reflective materials sample a scene's environment map in: "as-loaded"
// (the map as the scene gives it; parse_envmap_kind also takes ""), or converted to "latlong",
// "cube" or "sphere" (EnvironmentMap::Kind, strata/scene.hpp).
enum class EnvmapKind { as_loaded, latlong, cube, sphere };
std::string to_string(EnvmapKind kind);
EnvmapKind parse_envmap_kind(const std::string& name);

struct DeviceInfo {
  int platform_index = -1;
  int device_index = -1;
  std::string platform;
  std::string name;
  std::string version;  // device OpenCL version
  std::string driver;   // e.g. the PoCL version
  std::string type;     // "cpu", "gpu", "accelerator", "other"
  uint32_t compute_units = 0;
  uint64_t global_memory = 0;
  uint64_t max_allocation = 0;  // the largest single buffer (CL_DEVICE_MAX_MEM_ALLOC_SIZE)
  uint32_t native_float_width = 0;  // CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT
  // The lanes the exact method's kernel composites a tile row in (Context): 16 on devices with
  // 16-wide native float vectors (512-bit units), 8 otherwise; every width gives the same bits.
  int row_width = 0;
  // Fragments the exact method holds back per lane so that one arriving late still goes in front
  // (0, 1 or 2): 2 where the row's state fits the registers (16 lanes: 32 512-bit registers), 1 on
  // 256-bit units (16 registers; measured: a second one spills). Any count gives the same bits.
  int held_back = 0;
};

struct MethodInfo {
  Method method = Method::opaque;
  std::string name;
  std::string summary;
};

struct RenderOptions {
  // One of methods() (docs/methods.md). sorted and convex blend objects in the painter's order
  // (by the distance of each object's centre from the eye): they refuse a scene that has
  // triangles but no objects (BadInput naming the method), and draw triangles that belong to no
  // object behind every object, in an unspecified order among themselves.
  Method method = Method::opaque;
  int width = 0;   // 0: the scene's image size
  int height = 0;
  // peel, peel-classic: at most this many passes, one layer each (0: until a pass finds no
  // fragment). dual-peel: at most this many layers, peeled two a pass in ⌈layers/2⌉ passes (0:
  // until a pass finds none). kbuffer: K, the fragments kept per pixel (0: the default, 4; at
  // most 8). Negative values, and a nonzero value for any other method, are refused (BadInput).
  int layers = 0;
  // peel, peel-classic: also stop once every pixel's remaining transmittance is below this.
  // Scenes with mirrors, every method: render no reflection whose weight (the product of the
  // reflectivities on its path) is below this. 0: off.
  float tolerance = 0.0f;
  // stipple: the threshold pattern (StipplePattern).
  StipplePattern pattern = StipplePattern::bayer4;
  // mboit: the moments kept per pixel (MomentSet); the moment bias β that keeps their matrix
  // positive definite in float32 (0: the set's default, 5e-7 for 4 power moments, 1e-6 for 8
  // and for trig3; at most 1); the overestimation η in [0, 1], the share of a fragment's own
  // absorbance taken to lie in front of it (the paper's 0.25).
  MomentSet moments = MomentSet::power4;
  float mboit_bias = 0.0f;
  float mboit_overestimation = 0.25f;
  // abuffer, sorted, convex, bsp: the most device memory the fragment storage may take (0: no
  // limit). Storage is the largest tile's fragments for each tile composited at once (up to 64);
  // a budget lowers that count. abuffer stores fragments only for tiles of more than 256
  // triangles (none otherwise); if one such tile alone exceeds the budget, abuffer peels until
  // done (the same result, in O(pixels) memory). The painter's methods fail. Every method: the
  // scene's textures with their mip levels (FrameStats::texture_bytes) must fit in it too, or
  // the frame is refused (OutOfResources) before any work.
  uint64_t memory_budget = 0;
  // The scene's planar mirrors, under every method: each mirror's reflection is rendered with
  // the frame's own method through the mirror's reflection matrix, over the tiles the mirror
  // covers, and its fragments take k·reflection + (1 − k)·their own colour, composited with
  // their own alpha like any other fragment (docs/reflections.md); mirrors seen in mirrors too,
  // up to `reflection_depth` levels. false renders mirrors as plain surfaces. `stencil` false
  // (the opaque method only, one bounce) renders each reflection unmasked instead, to show
  // what the mask is for (the reflection then also appears outside the mirror).
  bool mirrors = true;
  bool stencil = true;
  // raster: the methods above; raytrace: the ray-traced reference of the same scene and shading
  // (Embree; every hit along a ray composited front to back in the key's order, mirrors and
  // reflective materials traced exactly, up to `reflection_depth` bounces).
  ReflectionMode reflections = ReflectionMode::raster;
  // Scenes with an environment: the parameterization the reflective materials sample, converted
  // on the device (as_loaded: the scene's own). Any value but as_loaded needs an environment.
  EnvmapKind envmap = EnvmapKind::as_loaded;
  // The width of the map the reflective materials sample: a cube map's face size, a lat-long's
  // width (its height is half), a sphere map's side; the map is resampled to it on the device
  // once per value (0: as loaded, or for a conversion a cube face a quarter of a lat-long's
  // width). The ray-traced reference always samples the map as loaded.
  int envmap_size = 0;
  // Scenes whose environment has a box: look the map up box-projected (parallax-corrected, from
  // the capture point towards where the reflected ray leaves the box); false looks it up by the
  // reflection direction alone, as if the environment were infinitely far. The ray tracer always
  // honours the box.
  bool envmap_box = true;
  // Reflections per path, in the raster (mirror levels: a mirror seen in a mirror is level 2) and
  // the ray tracer alike; 0 renders mirrors as plain surfaces. At most 16 in the raster, 64 in
  // the ray tracer.
  int reflection_depth = 4;
  // The ray tracer's importance-sampled GGX rays at the first rough hit of each primary ray (a
  // rough material or a rough mirror; every later rough hit along those paths takes one), and the
  // seed of their per-pixel rotations: the reference's noise falls as 1/sqrt(samples).
  int raytrace_samples = 256;
  uint64_t raytrace_seed = 0;
  bool read_nearest_keys = false;  // opaque: also return each pixel's nearest key
  // When set, this column-major OpenGL clip matrix (clip z in [-w, w]) replaces the scene
  // camera's view-projection; shading still uses the camera's eye.
  bool use_view_projection = false;
  float view_projection[16] = {};
  // false leaves the image in device memory only (Frame::image gets its size and no texels;
  // Renderer::device_image() in strata/opencl.hpp hands it out as a cl_mem).
  bool read_back = true;
  // Anti-aliasing: 1, 2, 4, 8 or 16 sample positions a pixel (sample_positions,
  // strata/renderer.hpp: the standard Direct3D/Vulkan patterns), anything else refused (BadInput).
  // Coverage and depth are per sample and each sample is composited on its own (the exact methods
  // stay exact per sample); the samples' premultiplied RGBA is averaged in sample order (a box
  // filter). With more than one sample, read_nearest_keys is refused (the keys are per sample).
  //  - multisample (sample_shading false, the default): each fragment is shaded once, at its
  //    pixel's centre. abuffer, wboit and wavg do it in one pass (kernels/methods/abuffer.cl
  //    raster_exact_ms, wboit.cl raster_wboit_ms); the other methods, a frame that renders mirror
  //    reflections (read per sample), and an abuffer frame whose crowded tiles exceed
  //    memory_budget, render the frame once per sample position, shading at the centre.
  //  - sample_shading true: every sample is shaded at its own position, the frame rendered once
  //    per sample position with the view-projection offset by that sub-pixel amount (mirrors'
  //    reflected views included).
  int samples = 1;
  bool sample_shading = false;
  // Renderer::fragments of a multisample frame (samples > 1, sample_shading false): the sample
  // (0 … samples − 1) whose fragments are listed — coverage and depth at that sample position,
  // the colour shaded at the pixel's centre, as abuffer composites it. Ignored by render().
  int sample = -1;
};

struct StageTiming {
  std::string name;  // the kernel launch's name, e.g. "raster.nearest"
  double ms = 0;     // device time summed over the frame's launches of this stage
  int launches = 0;
};

struct FrameStats {
  std::string method;  // to_string(RenderOptions::method); "raytrace" for the ray tracer's frames
  std::string device;
  int width = 0;
  int height = 0;
  // RenderOptions::samples. With more than one rendered once per sample position, every count
  // below is summed over the sample renders (setup_triangles, clipped, culled, degenerate, nan,
  // bin_entries, fragments, passes, layers, reflection_passes: the work done), the maxima are over
  // them (max_depth_complexity, reflection_levels, tile_slots, fragment_bytes),
  // mean_depth_complexity is over every sample's covered pixels, and `triangles` is the scene's.
  // A one-pass multisample frame (multisample_pass) counts as one render: a fragment is a
  // triangle's pixel with a covered sample, shaded once (a tile of more than 256 triangles,
  // composited from fragment lists per sample: its fragments at the last sample).
  // multisample_fallback: one such tile exceeded memory_budget, and the frame was rendered once
  // per sample (its time includes the pass given up).
  int samples = 1;
  bool multisample_pass = false;
  bool multisample_fallback = false;
  uint32_t triangles = 0;        // source triangles
  uint32_t setup_triangles = 0;  // after clipping and rejection
  uint32_t clipped = 0;          // source triangles that needed clipping
  uint32_t culled = 0;           // source triangles entirely outside a clip plane
  uint32_t degenerate = 0;       // zero-area setup triangles
  uint32_t nan = 0;              // source triangles with non-finite coordinates (dropped; validate
                                 // accepts such vertices, scene.hpp)
  uint64_t bin_entries = 0;      // (tile, triangle) pairs
  uint64_t fragments = 0;        // covered pixels summed over all triangles
  uint32_t max_depth_complexity = 0;
  double mean_depth_complexity = 0;  // over pixels with at least one fragment
  uint32_t passes = 0;               // rasterization passes over the scene's triangles
  uint32_t layers = 0;               // layers composited (peeling: passes that found a fragment)
  uint32_t reflection_passes = 0;    // mirror views rendered (their passes are in `passes`)
  uint32_t reflection_levels = 0;    // the deepest mirror level rendered (0: none)
  uint32_t tile_slots = 0;           // fragment-buffer methods: tiles filled and composited at once
  uint64_t fragment_bytes = 0;       // device memory of the fragment storage (slots × largest tile)
  // bsp: the tree (built once per scene, outside the frame time) and its pieces
  double bsp_build_ms = 0;
  uint32_t bsp_nodes = 0;
  uint32_t bsp_splits = 0;
  uint32_t bsp_depth = 0;
  uint32_t bsp_pieces = 0;
  double frame_ms = 0;               // wall time of the frame (camera to image in device memory)
  std::vector<StageTiming> stages;
  double readback_ms = 0;     // copying the image (and keys) to the host, outside frame_ms
  uint64_t device_bytes = 0;  // peak device memory held by strata's buffers (scene included)
  uint64_t texture_bytes = 0; // of which the scene's textures, every mip level (docs/textures.md)
  // One-time work this frame did (all zero/false at steady state): kernel program builds during
  // the call; scene data written to the device since this Renderer's previous frame (the first
  // frame counts the Renderer's initial upload, later ones what scene edits rewrote); the host
  // time spent ranking the triangles for their key ids since then (the first frame counts the
  // Renderer's ranking, later ones the re-rankings of set_object_transform and set_material,
  // O(n log n) each); the bsp tree built; a dynamic environment's cube map rendered.
  uint32_t program_builds = 0;
  uint64_t scene_upload_bytes = 0;
  double key_rank_ms = 0;
  bool bsp_built = false;
  bool environment_rendered = false;
};

// Linear RGBA, premultiplied alpha, row 0 at the top.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;
};

// A depth key is (depth bits << 32 | key id): the key id is the triangle's canonical rank
// (strata::key_ids, scene.hpp), not its index in Scene's list, so that no exact method depends on
// the list's order. primitive_of_key[id] is the triangle's index (into Scene::positions,
// normals, triangle_material, objects) as the scene was when the frame was rendered: edits that
// move geometry or change materials rank the triangles again.
struct Frame {
  Image image;
  FrameStats stats;
  std::vector<uint64_t> nearest_key;  // per pixel, ~0 where empty (RenderOptions::read_nearest_keys)
  std::vector<uint32_t> primitive_of_key;  // key id → triangle index (with read_nearest_keys)
};

// Per-pixel fragments (the rasterizer's output that the transparency methods consume):
// pixel p = y·width + x holds fragments [offset[p], offset[p] + count[p]) in key-id order, each
// with its key (depth bits << 32 | key id) and premultiplied RGBA; the triangle that made
// fragment i is primitive_of_key[uint32_t(key[i])].
struct Fragments {
  int width = 0;
  int height = 0;
  std::vector<uint32_t> count;
  std::vector<uint32_t> offset;
  std::vector<uint64_t> key;
  std::vector<float> rgba;  // 4 per fragment
  // Per fragment its transmittance per channel (r, g, b): (1 − α)·Material::transmittance. Empty
  // for a scene without a tinted material (and from read_deep_exr): then 1 − α in every channel.
  std::vector<float> transmittance;
  std::vector<uint32_t> primitive_of_key;  // key id → triangle index (empty from read_deep_exr)
  FrameStats stats;         // setup counters and coverage of this frame
};

}  // namespace strata
