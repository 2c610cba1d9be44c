// strata — dual depth peeling (Bavoil & Myers 2008): each pass peels the nearest and the
// farthest remaining layer, front layers under-composited and back layers over-composited
// (kernels/methods/dual_peel.cl), then blended.
#include "method.hpp"

namespace strata::detail {

namespace {

class DualPeel final : public RenderingMethod {
 public:
  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    Runtime& rt = p.runtime();
    const cl_uint pixels = cl_uint(g.pixels());
    const size_t n = g.pixels();
    cl::Buffer* state[7] = {&front_z_.ensure(rt, n * 4), &front_id_.ensure(rt, n * 4), &back_z_.ensure(rt, n * 4),
                            &back_id_.ensure(rt, n * 4), &p.image(g),
                            &front_t_.ensure(rt, n * (rt.tint() ? sizeof(cl_float4) : 4)),  // per channel with tint
                            &back_acc_.ensure(rt, n * (rt.tint() ? sizeof(cl_float8) : sizeof(cl_float4)))};
    cl::Kernel init = rt.kernel("dual_init");
    cl_check(init.setArg(0, pixels), "clSetKernelArg(dual_init)");
    for (cl_uint b = 0; b < 7; ++b) cl_check(init.setArg(b + 1, *state[b]), "clSetKernelArg(dual_init)");
    rt.launch("dual.init", init, pixels, kLocal1D);
    const uint32_t max_passes = o.layers > 0 ? uint32_t(o.layers + 1) / 2 : ~0u;
    for (uint32_t pass = 1;; ++pass) {
      auto r = p.tile_pass("raster_dual_peel", "raster.dual_peel", g, *state[0], *state[1], *state[2], *state[3],
                           *state[4], *state[5], *state[6]);
      s.passes = pass;
      if (pass == 1) record_coverage(s, r.coverage);
      if (r.won == 0) break;
      s.layers = std::min(2 * pass, s.max_depth_complexity);
      if (pass >= max_passes) break;
    }
    cl::Kernel finish = rt.kernel("finish_dual");
    set_args(finish, pixels, p.image(g), *state[5], *state[6], p.background());
    rt.launch("dual.finish", finish, pixels, kLocal1D);
  }

 private:
  DeviceBuffer front_z_{"dual front depths"}, front_id_{"dual front ids"}, back_z_{"dual back depths"},
      back_id_{"dual back ids"}, front_t_{"dual front transmittance"}, back_acc_{"dual back accumulator"};
};

}  // namespace

MethodEntry dual_peel_method() {
  MethodEntry e;
  e.info = method_info(Method::dual_peel, "dual depth peeling: nearest and farthest layer per pass, N/2+1 passes; layers N");
  e.takes_layers = true;
  e.make = [] { return std::unique_ptr<RenderingMethod>(new DualPeel); };
  return e;
}

}  // namespace strata::detail
