// strata — the k-buffer: the K nearest fragments of each pixel kept in arrival order of depth,
// the rest merged behind them as they arrive, then composited (kernels/methods/kbuffer.cl).
#include "method.hpp"

namespace strata::detail {

namespace {

constexpr int kKBufferDefault = 4;

class KBuffer final : public RenderingMethod {
 public:
  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    const uint32_t k_slots = uint32_t(o.layers > 0 ? o.layers : kKBufferDefault);
    record_coverage(s, p.tile_pass("raster_kbuffer", "raster.kbuffer", g, p.background(), cl_uint(k_slots), p.image(g))
                           .coverage);
    s.passes = 1;
    s.layers = k_slots;
  }
};

}  // namespace

MethodEntry kbuffer_method() {
  MethodEntry e;
  e.info = method_info(Method::kbuffer, "the K nearest fragments per pixel, the rest merged behind them; layers K (default 4)");
  e.takes_layers = true;
  e.max_layers = ST_KBUFFER_MAX;
  e.make = [] { return std::unique_ptr<RenderingMethod>(new KBuffer); };
  return e;
}

}  // namespace strata::detail
