// strata — depth peeling (Everitt 2001), `peel` and `peel-classic`: one pass per layer, each
// keeping the nearest fragment behind the previous layer (the one-layer pass of kernels/layer.cl),
// under-composited front to back; kernels/methods/peel.cl starts and finishes the accumulation.
// By the key, coplanar fragments are peeled one after the other; classic compares depth only and
// loses all but one of them.
#include "method.hpp"

namespace strata::detail {

namespace {

class Peel final : public RenderingMethod {
 public:
  explicit Peel(bool classic) : classic_(classic) {}

  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    Runtime& rt = p.runtime();
    const cl_uint pixels = cl_uint(g.pixels());
    Pipeline::LayerTargets to;
    to.image = &p.image(g);
    // one float a pixel, four (per channel) in the tint variant (kernels/common.cl)
    to.transmittance = &transmittance_.ensure(rt, g.pixels() * (rt.tint() ? sizeof(cl_float4) : sizeof(float)));
    to.layer_z = &layer_z_.ensure(rt, g.pixels() * sizeof(float));
    to.layer_id = &layer_id_.ensure(rt, g.pixels() * sizeof(uint32_t));
    cl::Kernel init = rt.kernel("peel_init");  // accumulator 0, transmittance 1, no previous layer
    set_args(init, pixels, *to.image, *to.transmittance, *to.layer_z, *to.layer_id);
    rt.launch("peel.init", init, pixels, kLocal1D);
    const StLayerParams lp = layer_params(classic_ ? ST_PEEL_DEPTH : ST_PEEL_KEY, ST_STIPPLE_NONE, ST_RESOLVE_UNDER, false);
    for (uint32_t pass = 1;; ++pass) {
      auto r = p.raster_layer(g, lp, "raster.peel", to);
      s.passes = pass;
      if (pass == 1) record_coverage(s, r.coverage);
      if (r.won == 0) break;  // the occlusion query: nothing left behind the last layer
      s.layers = pass;
      if (o.layers > 0 && pass >= uint32_t(o.layers)) break;
      if (o.tolerance > 0 && r.max_transmittance < o.tolerance) break;
    }
    cl::Kernel finish = rt.kernel("finish_under");  // image = accumulator + transmittance · background
    set_args(finish, pixels, *to.image, *to.transmittance, p.background());
    rt.launch("peel.finish", finish, pixels, kLocal1D);
  }

 private:
  bool classic_;
  DeviceBuffer transmittance_{"peel transmittance"}, layer_z_{"peel layer depths"}, layer_id_{"peel layer ids"};
};

}  // namespace

MethodEntry peel_method(bool classic) {
  MethodEntry e;
  e.info = classic ? method_info(Method::peel_classic, "depth peeling comparing depth only: loses coplanar fragments")
                   : method_info(Method::peel, "depth peeling by the (depth, id) key: a pass per layer; layers N, tolerance T");
  e.takes_layers = true;
  e.front_to_back = true;
  e.make = classic ? +[] { return std::unique_ptr<RenderingMethod>(new Peel(true)); }
                   : +[] { return std::unique_ptr<RenderingMethod>(new Peel(false)); };
  return e;
}

}  // namespace strata::detail
