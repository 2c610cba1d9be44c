// The ray-traced exact compositor baseline: Intel Embree 3 (Debian libembree-dev), one ray per
// pixel centre, every hit along it recorded by an intersection filter and composited front to
// back. What a user with a ray tracer at hand would pick instead of strata's exact methods.
//
// The scene's BVH is built once (create(), timed separately as build_ms); render() then:
//   - casts one ray per pixel centre (i + ½, j + ½), row 0 = top, from the camera through the
//     scene's view-projection inverse (docs/rasterization.md §1, strata::view_projection): the
//     ray runs from the pixel's point on the near plane to its point on the far plane, t in [0, 1]
//     (so only what lies between near and far, as the rasterizer clips);
//   - uses every hardware thread (std::thread), each taking blocks of 8 pixels of a row in turn,
//     traced as one 8-wide packet (rtcIntersect8, RTCRayHit8);
//   - an intersection filter records every candidate (t, primID) in the ray's list and rejects
//     it, so traversal goes on to the next triangle; duplicates of a primitive are dropped;
//   - sorts each pixel's hits by (t, primID) and composites front to back with the triangles'
//     straight-alpha material colours (unlit): C += T·a·c, T *= 1 − a; then C += T·background
//     (premultiplied background).
// The image is premultiplied RGBA float, w·h·4, row 0 = top.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "strata/scene.hpp"

namespace strata::bench {

class EmbreeAllHits {
public:
  // Builds the BVH of scene's triangles (RTC_BUILD_QUALITY_HIGH, robust traversal). Throws
  // std::runtime_error on an Embree error. threads = 0: std::thread::hardware_concurrency().
  explicit EmbreeAllHits(const Scene& scene, unsigned threads = 0);
  ~EmbreeAllHits();
  EmbreeAllHits(const EmbreeAllHits&) = delete;
  EmbreeAllHits& operator=(const EmbreeAllHits&) = delete;

  double build_ms() const;   // rtcCommitScene and the geometry upload, once
  unsigned threads() const;

  struct Frame {
    std::vector<float> rgba;        // premultiplied, w*h*4, row 0 = top
    std::vector<uint8_t> tie;       // per pixel: 1 where two of its hits have exactly equal t
    std::vector<uint32_t> count;    // per pixel: its hits
    std::vector<uint32_t> prims;    // keep_hits: pixel p's triangles (ascending) are
    std::vector<uint64_t> offset;   //   prims[offset[p] .. offset[p] + count[p])
    uint64_t hits = 0;              // fragments: hits summed over all pixels
    uint32_t max_hits = 0;          // the most hits of one pixel
    double ms = 0;                  // wall time of the frame (rays, hits, sort, composite)
  };
  // One frame at w×h with the scene's camera and background; keep_hits also returns each
  // pixel's triangles (for the image check; not done in timed frames).
  Frame render(int w, int h, bool keep_hits = false);

  struct Impl;

private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace strata::bench
