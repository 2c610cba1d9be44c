// strata — abuffer, the exact method: every fragment of each pixel, sorted by the (depth, key
// id) key, composited. One pass with no fragment storage (kernels/methods/abuffer.cl
// raster_exact); the tiles of more triangles than it sorts go to the fragment lists, and when one
// such tile's fragments exceed the memory budget, depth peeling the frame until done gives the
// same image.
#include "method.hpp"

namespace strata::detail {

namespace {

class ABuffer final : public RenderingMethod {
 public:
  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    // won: the tiles of more than ST_TILE_SORT_MAX triangles
    auto r = p.tile_pass("raster_exact", "raster.exact", g, p.background(), p.image(g));
    record_coverage(s, r.coverage);
    s.passes = 1;
    s.layers = s.max_depth_complexity;
    s.tile_slots = 0;
    s.fragment_bytes = 0;
    if (r.won == 0) return;
    // the count pass's coverage is the whole frame's: the flagged tiles' statistics are its
    if (p.fragment_lists().composite(g, FragmentLists::Order{}, o.memory_budget, s, true)) {
      s.passes += 1;  // the exact pass, then count and fill
      return;
    }
    // one tile's fragments exceed the budget: peel until done (same order, same arithmetic)
    if (!peel_) peel_ = find_method(Method::peel).make();
    FrameStats peel;
    peel_->render(p, g, RenderOptions{}, peel);
    s.passes += peel.passes;
    s.layers = peel.layers;
    s.tile_slots = 0;
    s.fragment_bytes = 0;
  }

 private:
  std::unique_ptr<RenderingMethod> peel_;
};

}  // namespace

MethodEntry abuffer_method() {
  MethodEntry e;
  e.info = method_info(Method::abuffer, "exact: every fragment of a pixel, sorted by the key, composited; memory budget");
  e.make = [] { return std::unique_ptr<RenderingMethod>(new ABuffer); };
  return e;
}

}  // namespace strata::detail
