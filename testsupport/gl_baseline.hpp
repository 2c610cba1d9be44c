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

// The order-independent transparency methods of the GL 4.3 context (linked_list, wboit).
struct OitResult {
  std::vector<double> ms;    // per repeat: geometry pass + resolve pass, glFinish-bounded
  std::vector<float> rgba;   // premultiplied RGBA float, w*h*4, row 0 = top
  std::vector<uint8_t> tie;  // linked_list: per pixel, 1 where two of its fragments have exactly
                             // equal depth (gl_FragCoord.z); empty for wboit
  uint64_t fragments = 0;    // linked_list: nodes appended (counting pass)
  uint32_t max_list = 0;     // linked_list: the longest per-pixel list (counting pass)
  std::vector<double> append_ms, resolve_ms;  // linked_list: the two passes of each timed frame
                                              // (a glFinish between them bounds the first)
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

  // A second context, desktop OpenGL 4.3 core (llvmpipe in Mesa 22.3 offers 4.5), created on
  // first use for the methods below. false (and why_not) when llvmpipe cannot make one.
  bool has_gl43(std::string* why_not = nullptr);

  // Per-pixel linked lists (an A-buffer, Yang et al. 2010): one geometry pass appends a node
  // {straight colour, gl_FragCoord.z, next, gl_PrimitiveID} per fragment to an SSBO (index from
  // an atomic counter; imageAtomicExchange on an r32ui head image links it in front of the
  // pixel's list; no depth test, no culling); then one full-screen pass walks each pixel's list
  // into a local array sorted by (depth, primitive) by insertion and composites front to back,
  // C += T·a·c, T *= 1 − a, then C += T·background. The node buffer and the resolve's array are
  // sized by an untimed counting pass (the same geometry pass counting fragments per pixel with
  // imageAtomicAdd, no nodes written) done once before the warm-up: timed frames are clear +
  // append + resolve + glFinish, as an application with a known budget renders them.
  // colors_rgba: one straight-alpha float4 per triangle; background_premul: premultiplied RGBA.
  OitResult linked_list(const std::vector<float>& positions, const std::vector<float>& colors_rgba,
                        const float mvp[16], int w, int h, const float background_premul[4],
                        int repeats);

  // Weighted blended OIT (McGuire & Bavoil 2013) as strata's kernels/methods/wboit.cl computes it:
  // weight w = a·clamp(10 / (1e-5 + (d/5)² + (d/200)⁶), 1e-2, 3e3) (their equation 7) with d the
  // view distance recovered from gl_FragCoord.z and the camera's near and far; two float targets
  // (RGBA32F Σ w·(a·c, a) with glBlendFunci ONE, ONE; R32F Π(1 − a) with ZERO,
  // ONE_MINUS_SRC_COLOR), then a full-screen resolve: C = Σwac / max(Σwa, 1e-5) · (1 − Π),
  // A = 1 − Π, plus Π · background.
  OitResult wboit(const std::vector<float>& positions, const std::vector<float>& colors_rgba,
                  const float mvp[16], int w, int h, float near, float far,
                  const float background_premul[4], int repeats);

  struct Impl;

private:
  explicit Baseline(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

} // namespace strata::gl
