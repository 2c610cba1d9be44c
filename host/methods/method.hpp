// strata — a rendering method: one class behind this interface, in host/methods/<name>.cpp with
// its kernels in kernels/methods/<name>.cl, listed in registry.cpp. A method runs its passes on
// a view that the pipeline has set up and binned, and leaves the premultiplied image in the
// pipeline's image buffer. Adding one touches its two files and the registry.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "../fragment_lists.hpp"
#include "../pipeline.hpp"
#include "strata/types.hpp"

namespace strata::detail {

class RenderingMethod {
 public:
  virtual ~RenderingMethod() = default;
  // One-time work for the scene before a frame's clock starts (the BSP tree); true when it was
  // done by this call.
  virtual bool prepare(Pipeline&) { return false; }
  // Renders the view set up and binned as `g` into p.image(g), and fills the method's statistics
  // (passes, layers, fragments, depth complexity, memory).
  virtual void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) = 0;
  // The scene's geometry changed: drop what prepare() built from it.
  virtual void geometry_changed() {}
  // Whether render() takes a multisample view (Pipeline::Sampling::multisample) in one pass;
  // the others are run once per sample position.
  virtual bool multisample() const { return false; }
  // Whether render() reads the setup records' barycentric planes where shading would not (the
  // BSP method's classification of straddling fragments): Pipeline::set_method_reads_planes.
  virtual bool reads_planes() const { return false; }
};

// What the registry knows of a method before making one.
struct MethodEntry {
  MethodInfo info;
  bool takes_layers = false;  // RenderOptions::layers
  int max_layers = 0;         // 0: no bound
  bool front_to_back = false;  // composites front to back, so a tolerance can end it early
  // its own options and what it needs of the scene, checked before any device work
  void (*check)(const RenderOptions&, const Scene&) = nullptr;
  std::unique_ptr<RenderingMethod> (*make)() = nullptr;
};

// Every method, in the order `strata methods` lists them.
const std::vector<MethodEntry>& method_registry();
// Throws BadInput for a value outside Method.
const MethodEntry& find_method(Method method);
// A method's MethodInfo: its name as to_string gives it, and `summary`.
MethodInfo method_info(Method method, const char* summary);

// Throws BadInput for an unknown method, an option the method does not take, or a scene the
// method refuses (the painter's methods: triangles but no objects); `mirrors`: the frame renders
// mirrors (the tolerance then also bounds their reflections, under any method).
void check_method_options(const RenderOptions& options, const Scene& scene, bool mirrors = false);

// One opaque pass of the one-layer kernel through stipple `pattern` (ST_STIPPLE_NONE: none), with
// each pixel's nearest key when RenderOptions::read_nearest_keys (opaque.cpp; opaque and stipple).
void render_one_layer(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s,
                      uint32_t pattern, const char* stage);

// The methods a Renderer has made, each on first use and kept (with what it prepared) until the
// scene's geometry changes.
class MethodSet {
 public:
  RenderingMethod& get(Method method);
  void geometry_changed();

 private:
  std::vector<std::pair<Method, std::unique_ptr<RenderingMethod>>> made_;
};

}  // namespace strata::detail
