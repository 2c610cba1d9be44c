// strata — screen-door transparency: one opaque pass in which a fragment survives where a
// threshold pattern's value is below its alpha (kernels/methods/stipple.cl, in the one-layer
// pass of kernels/layer.cl).
#include "method.hpp"

namespace strata::detail {

namespace {

uint32_t stipple_pattern(const std::string& name) {
  if (name == "checker") return ST_STIPPLE_CHECKER;
  if (name == "bayer4") return ST_STIPPLE_BAYER4;
  if (name == "bayer8") return ST_STIPPLE_BAYER8;
  if (name == "random") return ST_STIPPLE_RANDOM;
  throw Error("--pattern '" + name + "': expected checker, bayer4, bayer8 or random");
}

class Stipple final : public Method {
 public:
  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    Pipeline::LayerTargets to;
    to.image = &p.image(g);
    if (o.read_nearest_keys) to.keys = &p.nearest_keys(g);
    auto r = p.raster_layer(
        g, layer_params(ST_PEEL_NONE, stipple_pattern(o.pattern), ST_RESOLVE_OPAQUE, o.read_nearest_keys),
        "raster.stipple", to);
    record_coverage(s, r.coverage);
    s.passes = 1;
    s.layers = 1;
  }
};

}  // namespace

MethodEntry stipple_method() {
  MethodEntry e;
  e.info = {"stipple", "screen-door: one opaque pass through a threshold pattern (--pattern)"};
  e.check = [](const RenderOptions& o) { stipple_pattern(o.pattern); };
  e.make = [] { return std::unique_ptr<Method>(new Stipple); };
  return e;
}

}  // namespace strata::detail
