// strata — opaque: the nearest fragment per pixel by the (depth, key id) key, shaded, alpha
// ignored. One pass of the shared one-layer kernel (kernels/layer.cl); stipple is the same pass
// through a threshold pattern (stipple.cpp).
#include "method.hpp"

namespace strata::detail {

void render_one_layer(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s,
                      uint32_t pattern, const char* stage) {
  Pipeline::LayerTargets to;
  to.image = &p.image(g);
  if (o.read_nearest_keys) to.keys = &p.nearest_keys(g);
  auto r = p.raster_layer(g, layer_params(ST_PEEL_NONE, pattern, ST_RESOLVE_OPAQUE, o.read_nearest_keys), stage, to);
  record_coverage(s, r.coverage);
  s.passes = 1;
  s.layers = 1;
}

namespace {

class Opaque final : public RenderingMethod {
 public:
  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    render_one_layer(p, g, o, s, ST_STIPPLE_NONE, "raster.layer");
  }
};

}  // namespace

MethodEntry opaque_method() {
  MethodEntry e;
  e.info = method_info(Method::opaque, "nearest fragment per pixel by the (depth, id) key, shaded; alpha ignored");
  e.make = [] { return std::unique_ptr<RenderingMethod>(new Opaque); };
  return e;
}

}  // namespace strata::detail
