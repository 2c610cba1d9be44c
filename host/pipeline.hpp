// strata — the stages every method shares, for one view of a frame: setup and binning
// (kernels/setup.cl, binning.cl), the per-tile kernels' common arguments, the one-layer pass
// (kernels/layer.cl: opaque, stipple, a peel pass), the frame's shared buffers and the view
// state (a reflected view, a dynamic cube map's face). The methods (host/methods/) run their own
// passes on top of it.
#pragma once

#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "device_scene.hpp"
#include "strata/renderer.hpp"
#include "runtime.hpp"
#include "shared.h"

namespace strata::detail {

class FragmentLists;

// The view-projection of docs/rasterization.md §1: computed in double, rounded to float.
glm::mat4 view_projection(const Camera& camera, int width, int height);

// Launch shapes: elementwise kernels in groups of 64; per-tile (or per-chunk) kernels one
// work-item a group.
constexpr size_t kLocal1D = 64;
constexpr size_t kLocalTile = 1;
// Blocks of row-width triangles or vertices (setup.cl) per work-group: 64 (512 triangles) made
// work-groups long enough that PoCL's per-group cost did not show (bunny x16 setup.count 48 → 35
// ms against 8, before the vertex table; with it, 8, 16 and 64 measure alike).
constexpr size_t kLocalSetup = 64;

// The parameters of one raster_layer pass: which fragments compete for a pixel (all, those
// behind the previous layer, those a stipple pattern lets through) and what happens to the
// winner (written opaque, or under-composited); `keys`: also write each pixel's nearest key.
inline StLayerParams layer_params(uint32_t peel, uint32_t stipple, uint32_t resolve, bool keys) {
  StLayerParams lp{};
  lp.peel = peel;
  lp.stipple = stipple;
  lp.resolve = resolve;
  lp.write_keys = keys ? 1u : 0u;
  return lp;
}

class Pipeline {
 public:
  // Validates the scene (strata::validate: BadInput naming the field) before any device work,
  // then uploads it (DeviceScene).
  Pipeline(Runtime& rt, Scene scene);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  Runtime& runtime() { return rt_; }
  DeviceScene& device_scene() { return scene_; }
  const DeviceScene& device_scene() const { return scene_; }
  const Scene& scene() const { return scene_.scene(); }

  // One view's setup and binning; the results stay in the pipeline's buffers for the passes.
  struct Geometry {
    int width = 0, height = 0;
    uint32_t tiles_x = 0, tiles_y = 0, tiles = 0;
    uint32_t setup_triangles = 0;
    uint64_t bin_entries = 0;
    uint32_t counters[ST_STAT_COUNT] = {};
    size_t pixels() const { return size_t(width) * size_t(height); }
  };
  Geometry setup_and_bin(const glm::mat4& view_projection, int width, int height, const StSetupParams& sp = {});
  // The last setup_and_bin's output: the setup records (StSetupTri, key-id order; their planes,
  // StTriPlanes, in the shading arguments), each tile's
  // bin entries (setup indices) and each tile's first entry (tiles + 1).
  cl::Buffer& setup_records() { return triangles_.get(rt_); }
  cl::Buffer& bins() { return bin_entries_.get(rt_); }
  cl::Buffer& tile_start() { return tile_start_.get(rt_); }
  // Per key id: the first setup record (triangles + 1 entries; setup.cl), and the ST_FLAG_* of its
  // triangle in this view (the painter's order tells faces apart by it).
  cl::Buffer& setup_offsets() { return setup_offsets_.get(rt_); }
  cl::Buffer& key_flags() { return key_flags_.get(rt_); }

  // What the per-tile passes report (ST_TILE_STATS per tile, summed on the host).
  struct Coverage {
    uint64_t fragments = 0;
    uint32_t max_depth_complexity = 0;
    uint64_t covered_pixels = 0;
  };
  struct TileResults {
    Coverage coverage;               // of all fragments the pass rasterized
    uint64_t won = 0;                // ST_TS_WON summed: pixels that got a fragment (a layer pass),
                                     // tiles left to the fragment lists (the exact pass)
    uint64_t flagged_fragments = 0;  // fragments of the tiles with a nonzero ST_TS_WON
    float max_transmittance = 0;     // left where a fragment won (under-compositing)
  };
  // Reads the tile statistics the last per-tile pass wrote (waits for it).
  TileResults tile_results(const Geometry& g);

  // The arguments every per-tile kernel starts with (kernels/tile.cl TILE_ARGS: tris, bins,
  // tile_start, tiles_x, width, height, then SHADE_INPUT_ARGS); returns the next argument's index.
  cl_uint set_tile_args(cl::Kernel& k, const Geometry& g);

  // One per-tile pass that reports tile statistics: kernel `name` with the tile arguments, then
  // `args`, then the tile statistics (every such kernel's last argument), launched as `stage`
  // over the tiles; returns the statistics it wrote.
  template <typename... Args>
  TileResults tile_pass(const char* name, const char* stage, const Geometry& g, const Args&... args) {
    cl::Kernel k = rt_.kernel(name);
    set_args_from(k, set_tile_args(k, g), args..., tile_stats(g));
    rt_.launch(stage, k, g.tiles, kLocalTile);
    return tile_results(g);
  }

  // The frame's shared buffers, sized for `g`: the premultiplied image every method writes, the
  // per-tile statistics, each pixel's nearest key (the opaque pass, when asked).
  cl::Buffer& image(const Geometry& g) { return image_.ensure(rt_, g.pixels() * sizeof(cl_float4)); }
  cl::Buffer& tile_stats(const Geometry& g) {
    return tile_stats_.ensure(rt_, size_t(g.tiles) * ST_TILE_STATS * sizeof(uint32_t));
  }
  cl::Buffer& nearest_keys(const Geometry& g) { return nearest_key_.ensure(rt_, g.pixels() * sizeof(uint64_t)); }
  // Anti-aliasing: the sample images summed so far (multisample.cpp), one more image's memory.
  cl::Buffer& sample_sum(const Geometry& g) { return sample_sum_.ensure(rt_, g.pixels() * sizeof(cl_float4)); }
  // The image (and keys) as the last frame left them.
  cl::Buffer& image() { return image_.get(rt_); }
  cl::Buffer& nearest_keys() { return nearest_key_.get(rt_); }
  // A 16-byte buffer for the arguments a pass does not use.
  cl::Buffer& unused() { return unused_.get(rt_); }
  // The per-pixel fragment lists (count, fill, composite) that abuffer, sorted, convex and bsp share.
  FragmentLists& fragment_lists() { return *fragments_; }

  // The one-layer pass (kernels/layer.cl raster_layer): per pixel the nearest competing fragment,
  // shaded; `targets` are where it writes (null: not written).
  struct LayerTargets {
    cl::Buffer* image = nullptr;          // opaque: the colour; under: the accumulator
    cl::Buffer* transmittance = nullptr;  // under
    cl::Buffer* layer_z = nullptr;        // peeling: the previous layer, then this one
    cl::Buffer* layer_id = nullptr;
    cl::Buffer* keys = nullptr;           // each pixel's nearest key, when params.write_keys
  };
  TileResults raster_layer(const Geometry& g, const StLayerParams& params, const std::string& stage,
                           const LayerTargets& targets);

  // The background the view composites over, premultiplied: the scene's, or (0, 0, 0, 0) for a
  // reflection (ViewState::transparent_background).
  cl_float4 background() const;

  // Exclusive scan of n uints from `in` into `out` (n + 1 entries); returns the total, read
  // back (a wait for the queue), or 0 without `read_total`.
  uint64_t scan(const std::string& stage, cl::Buffer& in, uint32_t n, cl::Buffer& out, bool read_total = true);

  // What one view's passes see beyond the camera's (a reflected view, a dynamic cube map's face),
  // set for a scope by ViewScope and restored when it ends, also on an exception.
  struct ViewState {
    bool has_eye = false;
    glm::vec3 eye{0.0f};                        // shading and the painter's and bsp's order
    bool transparent_background = false;        // composite over (0, 0, 0, 0): a reflection
    const cl::Buffer* tile_mask = nullptr;      // bin only the tiles whose byte is set
    const cl::Buffer* mirror_weight = nullptr;  // per mirror: its reflection's weight (shared.h)
    const cl::Buffer* mirror_images = nullptr;  // per mirror: its reflection image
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

  // The planar reflections' buffers (planar_reflection.cpp): per reflection level, the tiles a
  // mirror covers and the mirrors' reflection images; the unmasked path's stencil, image and keys.
  struct ReflectionBuffers {
    std::deque<DeviceBuffer> tile_masks, images;  // by level; deque: references stay valid
    DeviceBuffer stencil{"mirror stencil"}, image{"mirror image"}, keys{"mirror keys"}, mips{"mirror mips"};
    DeviceBuffer& tile_mask(size_t level) { return at(tile_masks, level, "mirror tile mask"); }
    DeviceBuffer& level_images(size_t level) { return at(images, level, "mirror images"); }

   private:
    static DeviceBuffer& at(std::deque<DeviceBuffer>& v, size_t level, const char* what) {
      while (v.size() <= level) v.emplace_back(what);
      return v[level];
    }
  };
  ReflectionBuffers& reflection_buffers() { return reflection_; }

  // Anti-aliasing for every view of the frame being rendered (renderer.cpp, multisample.cpp):
  // `multisample` holds the sample positions of a one-pass multisample frame (abuffer's
  // raster_exact_ms; the setup's boxes then reach half a pixel past the centres), empty for one
  // sample per pass; shade_dx, shade_dy (pixels) move shading off the rasterized point (a
  // per-sample pass under multisample shading: to the pixel's centre). A method that cannot take
  // a multisample view sets `fallback`, and the renderer renders the frame per sample instead.
  // `fragment_sample`: the fragment lists count and fill the coverage and depth of the sample
  // (sample_x, sample_y)/16 pixel off the centres (Renderer::fragments of a multisample frame;
  // abuffer's crowded tiles, whose composite then adds sample sample_index of sample_count into
  // the image, resolving at the last).
  struct Sampling {
    std::vector<SamplePosition> multisample;
    float shade_dx = 0, shade_dy = 0;
    bool fallback = false;
    bool fragment_sample = false;
    int sample_x = 0, sample_y = 0;
    uint32_t sample_index = 0, sample_count = 0;
    bool widened() const { return multisample.size() > 1 || fragment_sample; }  // the setup's margin
  };
  Sampling& sampling() { return sampling_; }
  // Whether the frame's method reads the setup records' barycentric planes besides shading (the
  // BSP tree's straddling fragments): setup writes them only when it or the scene's shading does
  // (DeviceScene::shading_reads_planes). Set per frame by the renderer.
  void set_method_reads_planes(bool reads) { method_reads_planes_ = reads; }
  bool records_have_planes() const { return scene_.shading_reads_planes() || method_reads_planes_; }

 private:
  void set_shade_args(cl::Kernel& k, cl_uint first, const Geometry& g);

  Runtime& rt_;
  DeviceScene scene_;
  ViewState view_;
  glm::mat4 frame_mvp_{1.0f};
  uint32_t frame_counters_[ST_STAT_COUNT] = {};
  cl::Buffer no_mirror_weight_, no_mirror_images_;
  // setup and binning
  DeviceBuffer mvp_{"view-projection"}, setup_vertices_{"setup vertices"}, setup_stats_{"setup counters"}, setup_counts_{"setup counts"},
      setup_offsets_{"setup offsets"}, key_flags_{"setup key flags"}, setup_record_key_{"setup record keys"},
      triangles_{"setup records"}, triangle_planes_{"setup barycentric planes"},
      scan_sums_{"scan block sums"}, bin_work_{"binning work"}, bin_spans_{"binning tile spans"}, bin_touch_{"binning touched tiles"}, bin_work_start_{"binning work starts"},
      bin_bounds_{"binning chunk bounds"}, bin_counts_{"binning counts"}, bin_totals_{"binning totals"},
      tile_start_{"tile starts"}, bin_entries_{"bin entries"};
  // the frame's shared outputs
  DeviceBuffer image_{"image"}, tile_stats_{"tile statistics"}, nearest_key_{"nearest keys"}, unused_{"unused"};
  DeviceBuffer sample_sum_{"sample sum"};
  std::unique_ptr<FragmentLists> fragments_;
  ReflectionBuffers reflection_;
  Sampling sampling_;
  bool method_reads_planes_ = false;

};

}  // namespace strata::detail
