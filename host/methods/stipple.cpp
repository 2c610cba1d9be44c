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
    render_one_layer(p, g, o, s, stipple_pattern(o.pattern), "raster.stipple");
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
