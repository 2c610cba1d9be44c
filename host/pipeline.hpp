// strata — one frame's stages on the device: setup, binning, per-tile rasterization.
// Each stage has one kernel file in kernels/; this class owns their buffers and launches.
#pragma once

#include <glm/glm.hpp>

#include "runtime.hpp"
#include "strata/scene.hpp"
#include "strata/shared.h"

namespace strata::detail {

// The view-projection of docs/rasterization.md §1: computed in double, rounded to float.
glm::mat4 view_projection(const Camera& camera, int width, int height);

class Pipeline {
 public:
  Pipeline(Runtime& rt, Scene scene);

  // Stages shared by every method. Results stay in device buffers named below.
  struct Geometry {
    int width = 0, height = 0;
    uint32_t tiles_x = 0, tiles_y = 0, tiles = 0;
    uint32_t setup_triangles = 0;
    uint64_t bin_entries = 0;
    uint32_t counters[ST_STAT_COUNT] = {};
  };
  Geometry setup_and_bin(const glm::mat4& view_projection, int width, int height);

  // Opaque method: nearest fragment, shaded. Writes "image" (float4) and, when asked,
  // "nearest_key" (8 bytes a pixel of memory traffic that most frames don't need).
  struct Coverage {
    uint64_t fragments = 0;
    uint32_t max_depth_complexity = 0;
    uint64_t covered_pixels = 0;
  };
  Coverage raster_nearest(const Geometry& g, bool write_keys);

  // Fragment buffer: count pass, scan, fill. Buffers "pixel_count", "pixel_offset",
  // "frag_key", "frag_color".
  Coverage raster_fragments(const Geometry& g);

  // Exclusive scan of n uints from `in` into `out` (n + 1 entries); returns the total.
  uint64_t scan(const std::string& stage, cl::Buffer& in, uint32_t n, cl::Buffer& out);

  Runtime& runtime() { return rt_; }
  const Scene& scene() const { return scene_; }
  double upload_ms() const { return upload_ms_; }
  size_t scene_bytes() const { return scene_bytes_; }

 private:
  void set_shade_args(cl::Kernel& k, cl_uint first);
  Coverage coverage_stats(uint32_t tiles);

  Runtime& rt_;
  Scene scene_;  // owned: frames outlive the caller's scene
  cl::Buffer positions_, normals_, tri_material_, materials_, lights_;
  uint32_t triangles_ = 0;
  uint32_t light_count_ = 0;
  double upload_ms_ = 0;
  size_t scene_bytes_ = 0;
};

}  // namespace strata::detail
