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
  bool multisample() const override { return true; }

  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    Pipeline::Sampling& ms = p.sampling();
    if (ms.multisample.size() > 1) {
      // coverage per sample, shaded once per pixel; the tiles of more than ST_TILE_SORT_MAX
      // triangles from fragment lists, one sample at a time, added into the image; when one of
      // their tiles exceeds the memory budget, the renderer renders the frame per sample
      cl_int16 sx{}, sy{};
      for (size_t k = 0; k < ms.multisample.size(); ++k) {
        sx.s[k] = ms.multisample[k].x;
        sy.s[k] = ms.multisample[k].y;
      }
      auto r = p.tile_pass("raster_exact_ms", "raster.exact_ms", g, p.background(), p.image(g),
                           cl_uint(ms.multisample.size()), sx, sy);
      one_pass(s, r);
      if (r.won == 0) return;
      const uint32_t n = uint32_t(ms.multisample.size());
      FrameStats lists;
      for (uint32_t k = 0; k < n && !ms.fallback; ++k) {
        ms.fragment_sample = true;
        ms.sample_x = ms.multisample[k].x;
        ms.sample_y = ms.multisample[k].y;
        ms.sample_index = k;
        ms.sample_count = n;
        ms.fallback = !p.fragment_lists().composite(g, FragmentLists::Order{}, o.memory_budget, lists, true);
      }
      ms.fragment_sample = false;
      ms.sample_x = ms.sample_y = 0;
      ms.sample_index = ms.sample_count = 0;
      // the frame's coverage with the crowded tiles' at the last sample
      s.fragments = lists.fragments;
      s.max_depth_complexity = lists.max_depth_complexity;
      s.mean_depth_complexity = lists.mean_depth_complexity;
      s.layers = s.max_depth_complexity;
      s.passes += 2 * n;  // count and composite per sample
      s.tile_slots = lists.tile_slots;
      s.fragment_bytes = lists.fragment_bytes;
      return;
    }
    // won: the tiles of more than ST_TILE_SORT_MAX triangles
    auto r = p.tile_pass("raster_exact", "raster.exact", g, p.background(), p.image(g));
    one_pass(s, r);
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
  // The register pass's statistics: one pass, no fragment storage.
  static void one_pass(FrameStats& s, const Pipeline::TileResults& r) {
    record_coverage(s, r.coverage);
    s.passes = 1;
    s.layers = s.max_depth_complexity;
    s.tile_slots = 0;
    s.fragment_bytes = 0;
  }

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
