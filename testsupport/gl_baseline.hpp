// OpenGL-on-CPU baseline: Mesa llvmpipe, headless through EGL on the surfaceless platform
// (EGL_MESA_platform_surfaceless), desktop OpenGL 3.3 core profile rendering into FBOs.
//
// This is what a user would pick instead of strata to render the same triangles on a CPU, so the
// benchmarks can compare against it. Inputs are the triangles strata renders: world-space positions
// (3 vertices per triangle, float xyz), a column-major 4x4 view-projection matrix with OpenGL
// conventions (clip z in [-w, w]), and the image size. Outputs use strata's orientation: row 0 is
// the TOP row (GL's row 0 is the bottom; every read-back is flipped).
//
// create() forces the software rasterizer by setting LIBGL_ALWAYS_SOFTWARE=1 and
// GALLIUM_DRIVER=llvmpipe before eglInitialize (a value the user already set is left alone) and
// refuses any renderer whose GL_RENDERER does not contain "llvmpipe". llvmpipe's thread count is
// its own default (LP_NUM_THREADS, else the number of CPUs).
//
// Every EGL/GL failure is reported as std::runtime_error naming the call and the error code.
// A Baseline is bound to the thread that uses it: each call makes its context current.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace strata::gl {

struct PeelResult {
  int layers = 0;          // peel passes that produced at least one fragment (last repeat)
  std::vector<double> ms;  // per repeat: total ms of all passes, glFinish-bounded (warm-up excluded)
  std::vector<float> rgba; // final image, premultiplied RGBA float, w*h*4, row 0 = top
};

class Baseline {
public:
  // Sets up EGL (surfaceless) + a GL 3.3 core context on llvmpipe. Returns std::nullopt and, when
  // why_not is non-null, an explanation when EGL, the surfaceless platform, a core context or
  // llvmpipe is unavailable.
  static std::optional<Baseline> create(std::string* why_not = nullptr);

  Baseline(Baseline&&) noexcept;
  Baseline& operator=(Baseline&&) noexcept;
  Baseline(const Baseline&) = delete;
  Baseline& operator=(const Baseline&) = delete;
  ~Baseline();

  const std::string& renderer() const; // GL_RENDERER, contains "llvmpipe"
  const std::string& version() const;  // GL_VERSION
  const std::string& vendor() const;   // GL_VENDOR

  // Per-pixel index of the nearest triangle (depth test GL_LESS, no culling; with equal depths the
  // earlier triangle wins), 0xFFFFFFFF where no triangle covers the pixel centre. w*h entries,
  // row 0 = top. Drawn into an R32UI attachment with gl_PrimitiveID+1, depth DEPTH_COMPONENT32F.
  std::vector<uint32_t> nearest_ids(const std::vector<float>& positions, const float mvp[16], int w,
                                    int h);

  // Median ms of one front-most-layer render (clear + draw of all triangles, per-vertex colour,
  // depth test GL_LESS, RGBA8 + DEPTH_COMPONENT32F FBO), each bounded by glFinish. The vertex
  // buffer is uploaded once before timing; one warm-up render is excluded. ms_each (optional)
  // receives every repeat's ms.
  double time_single_layer(const std::vector<float>& positions, const float mvp[16], int w, int h,
                           int repeats, std::vector<double>* ms_each = nullptr);

  // Classic depth peeling (Everitt 2001). Each pass renders all triangles with depth test GL_LESS
  // into a fresh depth texture and discards, in the fragment shader, fragments whose depth is <= the
  // previous pass's depth at that pixel (strict, depth-only peel: fragments at exactly the depth of
  // the previous layer are lost, as in the classic algorithm). The pass's colour (premultiplied) is
  // then composited front-to-back under the accumulation target (RGBA32F):
  //   C += (1-A)*a*c,  A += (1-A)*a.
  // Stops when a pass produces no fragment (GL_ANY_SAMPLES_PASSED occlusion query) or after
  // max_layers passes (0 = until done). colors_rgba: one straight-alpha float4 per triangle.
  // repeats timed runs after one untimed warm-up.
  PeelResult depth_peel(const std::vector<float>& positions, const std::vector<float>& colors_rgba,
                        const float mvp[16], int w, int h, int max_layers, int repeats);

  struct Impl;

private:
  explicit Baseline(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

} // namespace strata::gl
