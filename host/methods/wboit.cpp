// strata — weighted blended OIT (McGuire & Bavoil 2013): one pass, an order-independent
// depth-weighted average of the fragments (kernels/methods/wboit.cl); approximate. Its
// predecessor, the weighted average (Bavoil & Myers 2008, `wavg`), is the same pass without the
// depth weights and with the coverage from the fragment count.
#include "method.hpp"

namespace strata::detail {

namespace {

class Wboit final : public RenderingMethod {
 public:
  explicit Wboit(bool average) : average_(average) {}
  bool multisample() const override { return true; }

  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions&, FrameStats& s) override {
    const Camera& cam = p.scene().camera;
    const std::vector<SamplePosition>& ms = p.sampling().multisample;
    if (ms.size() > 1) {  // coverage per sample, each fragment shaded once per pixel
      cl_int16 sx{}, sy{};
      for (size_t k = 0; k < ms.size(); ++k) {
        sx.s[k] = ms[k].x;
        sy.s[k] = ms[k].y;
      }
      record_coverage(s, p.tile_pass("raster_wboit_ms", average_ ? "raster.wavg_ms" : "raster.wboit_ms", g,
                                     p.background(), cam.near, cam.far, cl_uint(average_ ? 1 : 0), p.image(g),
                                     cl_uint(ms.size()), sx, sy)
                             .coverage);
      s.passes = 1;
      s.layers = 1;
      return;
    }
    record_coverage(s, p.tile_pass("raster_wboit", average_ ? "raster.wavg" : "raster.wboit", g, p.background(),
                                   cam.near, cam.far, cl_uint(average_ ? 1 : 0), p.image(g))
                           .coverage);
    s.passes = 1;
    s.layers = 1;
  }

 private:
  bool average_;
};

}  // namespace

MethodEntry wboit_method(bool average) {
  MethodEntry e;
  e.info = average ? method_info(Method::wavg,
                                 "weighted average: one pass, alpha-weighted colours, coverage from the count; "
                                 "approximate")
                   : method_info(Method::wboit, "weighted blended OIT: one pass, a depth-weighted average; approximate");
  if (average)
    e.make = [] { return std::unique_ptr<RenderingMethod>(new Wboit(true)); };
  else
    e.make = [] { return std::unique_ptr<RenderingMethod>(new Wboit(false)); };
  return e;
}

}  // namespace strata::detail
