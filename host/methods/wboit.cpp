// strata — weighted blended OIT (McGuire & Bavoil 2013): one pass, an order-independent
// depth-weighted average of the fragments (kernels/methods/wboit.cl); approximate.
#include "method.hpp"

namespace strata::detail {

namespace {

class Wboit final : public RenderingMethod {
 public:
  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions&, FrameStats& s) override {
    const Camera& cam = p.scene().camera;
    record_coverage(s, p.tile_pass("raster_wboit", "raster.wboit", g, p.background(), cam.near, cam.far, p.image(g))
                           .coverage);
    s.passes = 1;
    s.layers = 1;
  }
};

}  // namespace

MethodEntry wboit_method() {
  MethodEntry e;
  e.info = method_info(Method::wboit, "weighted blended OIT: one pass, a depth-weighted average; approximate");
  e.make = [] { return std::unique_ptr<RenderingMethod>(new Wboit); };
  return e;
}

}  // namespace strata::detail
