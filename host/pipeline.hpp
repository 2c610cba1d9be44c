// strata — one frame's stages on the device: setup, binning, per-tile rasterization.
// Each stage has one kernel file in kernels/; this class owns their buffers and launches.
#pragma once

#include <utility>

#include <glm/glm.hpp>

#include "runtime.hpp"
#include "strata/scene.hpp"
#include "shared.h"

namespace strata::detail {

// The view-projection of docs/rasterization.md §1: computed in double, rounded to float.
glm::mat4 view_projection(const Camera& camera, int width, int height);

// A material as the kernels see it.
StMaterial device_material(const Material& m);

// Throws BadInput, before any device work, for an environment request (RenderOptions::envmap,
// envmap_size) that use_environment would refuse.
void check_environment_request(const Environment& env, EnvmapKind kind, int size);

// The parameters of one raster_layer pass (the background is filled in by raster_layer).
inline StLayerParams layer_params(uint32_t peel, uint32_t stipple, uint32_t resolve, bool keys, bool stencil = false) {
  StLayerParams lp{};
  lp.peel = peel;
  lp.stipple = stipple;
  lp.resolve = resolve;
  lp.write_keys = keys ? 1u : 0u;
  lp.use_stencil = stencil ? 1u : 0u;
  return lp;
}

// An opaque pass: the nearest fragment, shaded.
inline StLayerParams opaque_layer(bool keys = false, bool stencil = false) {
  return layer_params(ST_PEEL_NONE, ST_STIPPLE_NONE, ST_RESOLVE_OPAQUE, keys, stencil);
}

class Pipeline {
 public:
  // Validates the scene (strata::validate: BadInput naming the field) before any device work,
  // then uploads it.
  Pipeline(Runtime& rt, Scene scene);

  // Stages shared by every method. Results stay in device buffers named below.
  struct Geometry {
    int width = 0, height = 0;
    uint32_t tiles_x = 0, tiles_y = 0, tiles = 0;
    uint32_t setup_triangles = 0;
    uint64_t bin_entries = 0;
    uint32_t counters[ST_STAT_COUNT] = {};
  };
  Geometry setup_and_bin(const glm::mat4& view_projection, int width, int height, const StSetupParams& sp = {});

  struct Coverage {
    uint64_t fragments = 0;
    uint32_t max_depth_complexity = 0;
    uint64_t covered_pixels = 0;
  };
  struct LayerResult {
    Coverage coverage;             // of all fragments the pass rasterized
    uint64_t won = 0;              // pixels that got a fragment in this pass (raster_exact: tiles
                                   // left to the fragment lists)
    uint64_t flagged_fragments = 0;  // fragments of the tiles with a nonzero ST_TS_WON
    float max_transmittance = 0;   // left where a fragment won (under-compositing)
  };

  // One layer per pixel (kernels/raster.cl raster_layer): opaque, one peel pass, stipple.
  // Writes "image" (opaque: colour; under: the accumulator) and, when asked, "nearest_key".
  // `out` and `keys` name the image and key buffers (a reflected pass renders beside the main
  // image); `stencil` the mask buffer when params.use_stencil.
  LayerResult raster_layer(const Geometry& g, const StLayerParams& params, const std::string& stage,
                           const std::string& out = "image", const std::string& keys = "nearest_key",
                           const std::string& stencil = "mirror.stencil");
  void peel_init(const Geometry& g);     // accumulator 0, transmittance 1, no previous layer
  void finish_under(const Geometry& g);  // image = accumulator + transmittance · background

  // Single-pass approximations (kernels/oit.cl), straight to "image".
  LayerResult raster_wboit(const Geometry& g);
  LayerResult raster_kbuffer(const Geometry& g, uint32_t k_slots);
  // Dual depth peeling: state init, one pass (front and back layer), and the final blend.
  void dual_init(const Geometry& g);
  LayerResult raster_dual_peel(const Geometry& g);
  void finish_dual(const Geometry& g);

  // The exact method with no fragment storage (raster.cl raster_exact), straight to "image";
  // `won` counts the tiles of more triangles than it sorts, which it leaves unwritten.
  LayerResult raster_exact(const Geometry& g);
  // Fragment buffer, count pass: "pixel_count" and the fragments' start per tile (host copy).
  // With `only_flagged`, only the tiles raster_exact left to the lists (the others count 0 and
  // keep raster_exact's statistics); the coverage returned is still the whole frame's.
  Coverage count_fragments(const Geometry& g, std::vector<uint32_t>& tile_frag_start, bool only_flagged = false);
  // Fill pass of the whole frame, for reading back: "pixel_offset", "frag_key", "frag_color".
  void fill_fragments(const Geometry& g, uint32_t frag_count);
  // The fragment-buffer methods in one kernel (raster.cl raster_composite): `slots` work-items
  // each composite tiles into "image", with a scratch of `capacity` fragments each: each
  // pixel's fragments filled into the scratch and sorted — by the depth key; or by a draw
  // order, table[2·key id + back_facing]; or with `pieces` (the BSP tree's device data),
  // table[the fragment's piece].
  struct Pieces {
    const cl::Buffer* root;                 // per source triangle: a piece or its first decision
    const cl::Buffer* decisions;            // StBspDecision
    const cl::Buffer* candidates;           // scene triangles, as the decisions list them
    const std::vector<uint8_t>* eye_front;  // per BSP node, this view: the eye on its front side
  };
  // With `only_flagged`, only the tiles raster_exact left to the lists.
  void fill_and_composite(const Geometry& g, uint32_t slots, uint32_t capacity, const std::vector<uint64_t>* order,
                          const Pieces* pieces, bool only_flagged = false);

  // Exclusive scan of n uints from `in` into `out` (n + 1 entries); returns the total, read
  // back (a wait for the queue), or 0 without `read_total`.
  uint64_t scan(const std::string& stage, cl::Buffer& in, uint32_t n, cl::Buffer& out, bool read_total = true);

  Runtime& runtime() { return rt_; }
  // The arguments every per-tile kernel starts with (raster.cl: tris, bins, tile_start,
  // tiles_x, width, height, SHADE_INPUT_ARGS); returns the next argument's index
  // (kTileArgCount). Public for the benchmark's kernels (bench/kernel_shapes.cpp).
  static constexpr cl_uint kTileArgCount = 16;
  cl_uint set_tile_args(cl::Kernel& k, const Geometry& g);

  // A read-only device copy of static per-scene data (counted in scene_bytes).
  template <typename T>
  cl::Buffer upload_static(const std::vector<T>& v, const char* what);
  const Scene& scene() const { return scene_; }
  void set_camera(const Camera& c) { scene_.camera = c; }
  // Scene changes between frames, written in place into the uploaded buffers (the scene's copy
  // follows). update_object replaces object `object`'s vertices (3 per triangle, its triangle
  // count unchanged) and its centre. Both it and update_material rank the triangles again (the
  // key ids are a function of positions, normals and materials).
  void update_object(uint32_t object, const std::vector<Vec3>& positions, const std::vector<Vec3>& normals);
  void update_material(uint32_t index, const Material& m);
  void update_light(uint32_t index, const Light& l);
  void set_mirror(uint32_t index, const Mirror& m) { scene_.mirrors.at(index) = m; }
  // The environment map the shading samples, converted to `kind` (RenderOptions::envmap) at
  // `size` (RenderOptions::envmap_size; 0: the default size) and, with `box` and a scene box,
  // looked up box-projected; uploaded once per (kind, size, box). Checks check_environment_request.
  void use_environment(EnvmapKind kind, int size = 0, bool box = true);
  // A dynamic environment's cube map, once rendered (dynamic_cube_map.cpp); it is uploaded anew.
  // An empty map (to be rendered again) means no environment until then.
  void set_environment_map(EnvironmentMap map) {
    scene_.environment.map = std::move(map);
    env_uploaded_ = false;
    if (scene_.environment.map.rgba.empty()) env_kind_ = ST_ENV_NONE;
  }
  // The environment the shading samples now (after use_environment), for kernels beyond shading.
  struct EnvironmentView {
    const cl::Buffer* buffer;
    uint32_t kind;  // ST_ENV_NONE, or the kind with ST_ENV_BOX for a box-projected lookup
    int width, height;
    float intensity;
  };
  EnvironmentView environment_view() const {
    return {&env_, env_kind_, env_width_, env_height_, scene_.environment.intensity};
  }
  // What one view's passes see beyond the camera's (a reflected view, a dynamic cube map's face),
  // set for a scope by ViewScope and restored when it ends, also on an exception.
  struct ViewState {
    bool has_eye = false;
    glm::vec3 eye{0.0f};                       // shading and the painter's and bsp's order
    bool transparent_background = false;       // composite over (0, 0, 0, 0): a reflection
    const cl::Buffer* tile_mask = nullptr;     // bin only the tiles whose byte is set
    const cl::Buffer* mirror_weight = nullptr; // per mirror: its reflection's weight (shared.h)
    const cl::Buffer* mirror_images = nullptr; // per mirror: its reflection image
  };
  class ViewScope {
   public:
    ViewScope(Pipeline& p, const ViewState& v) : p_(p), saved_(p.view_) { p.view_ = v; }
    ~ViewScope() { p_.view_ = saved_; }
    ViewScope(const ViewScope&) = delete;
    ViewScope& operator=(const ViewScope&) = delete;

   private:
    Pipeline& p_;
    ViewState saved_;
  };
  // The eye the current view is seen from: the camera's, or a reflected view's mirrored eye.
  glm::vec3 view_eye() const;
  // Per source triangle: the index of the mirror it belongs to, or ST_NONE (uploaded).
  const std::vector<uint32_t>& triangle_mirror() const { return tri_mirror_; }
  double upload_ms() const { return upload_ms_; }
  // The key id of each triangle (strata::key_ids of the scene as edited) and its inverse (key id →
  // triangle index), on the host and on the device; rank_ms() is the last ranking's host time.
  const std::vector<uint32_t>& key_ids() const { return key_ids_; }
  const std::vector<uint32_t>& primitive_of_key() const { return primitive_of_key_; }
  cl::Buffer& primitive_of_key_buffer() { return primitive_of_key_buf_; }
  double rank_ms() const { return rank_ms_; }
  // The host time of every ranking since the last call (the first upload's, then edits').
  double take_rank_ms() { return std::exchange(pending_rank_ms_, 0.0); }
  size_t scene_bytes() const { return scene_bytes_; }
  // Each object's centre: the mean of its vertices (the painter's methods sort by it).
  const std::vector<glm::vec3>& object_centres() const { return object_centres_; }

 private:
  void set_shade_args(cl::Kernel& k, cl_uint first, const Geometry& g);
  LayerResult tile_results(uint32_t tiles);
  cl_float4 background() const;
  void rank_triangles();  // key ids of the scene as it is now, uploaded (an edit: what changed)

  Runtime& rt_;
  Scene scene_;  // owned: frames outlive the caller's scene
  cl::Buffer positions_, normals_, tri_material_, materials_, lights_;
  std::vector<uint32_t> key_ids_, primitive_of_key_;
  cl::Buffer key_ids_buf_, primitive_of_key_buf_;
  double rank_ms_ = 0, pending_rank_ms_ = 0;
  uint32_t triangles_ = 0;
  uint32_t light_count_ = 0;
  double upload_ms_ = 0;
  size_t scene_bytes_ = 0;
  std::vector<glm::vec3> object_centres_;
  glm::mat4 frame_mvp_{1.0f};
  std::vector<uint32_t> tri_mirror_;
  cl::Buffer tri_mirror_buf_, no_mirror_weight_, no_mirror_images_;
  ViewState view_;
  cl::Buffer env_;
  uint32_t env_kind_ = ST_ENV_NONE;  // with ST_ENV_BOX for a box-projected lookup
  int env_width_ = 0, env_height_ = 0;
  std::string env_request_;  // the (kind, size, box) the upload was made for
  bool env_uploaded_ = false;
  uint32_t frame_counters_[ST_STAT_COUNT] = {};
};

template <typename T>
cl::Buffer Pipeline::upload_static(const std::vector<T>& v, const char* what) {
  cl_int err = CL_SUCCESS;
  size_t bytes = std::max<size_t>(v.size() * sizeof(T), 16);
  cl::Buffer b(rt_.context(), CL_MEM_READ_ONLY, bytes, nullptr, &err);
  cl_check(err, (std::string("clCreateBuffer(") + what + ")").c_str());
  rt_.write(b, 0, v.size() * sizeof(T), v.data(), what);
  scene_bytes_ += bytes;
  return b;
}

}  // namespace strata::detail
