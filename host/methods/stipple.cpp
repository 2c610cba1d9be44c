// strata — screen-door transparency: one opaque pass in which a fragment survives where a
// threshold pattern's value is below its alpha (kernels/methods/stipple.cl, in the one-layer
// pass of kernels/layer.cl).
#include "method.hpp"

namespace strata::detail {

namespace {

uint32_t stipple_pattern(StipplePattern pattern) {
  switch (pattern) {
    case StipplePattern::checker: return ST_STIPPLE_CHECKER;
    case StipplePattern::bayer4: return ST_STIPPLE_BAYER4;
    case StipplePattern::bayer8: return ST_STIPPLE_BAYER8;
    case StipplePattern::random: return ST_STIPPLE_RANDOM;
  }
  throw Error("RenderOptions::pattern: no such stipple pattern (" + std::to_string(int(pattern)) + ")");
}

class Stipple final : public RenderingMethod {
 public:
  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    render_one_layer(p, g, o, s, stipple_pattern(o.pattern), "raster.stipple");
  }
};

}  // namespace

MethodEntry stipple_method() {
  MethodEntry e;
  e.info = method_info(Method::stipple, "screen-door: one opaque pass through a threshold pattern (checker, bayer4, bayer8, "
                                                     "random)");
  e.check = [](const RenderOptions& o, const Scene&) { stipple_pattern(o.pattern); };
  e.make = [] { return std::unique_ptr<RenderingMethod>(new Stipple); };
  return e;
}

}  // namespace strata::detail
