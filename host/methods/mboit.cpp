// strata — moment-based order-independent transparency (Münstermann, Krumpen, Klein & Peters
// 2018): per tile, a walk over its triangles that sums each pixel's absorbance and the moments of
// its depth, a second that weights each fragment by the transmittance the moments bound in front
// of it, and the resolve (kernels/methods/mboit.cl); approximate, two passes over the geometry.
#include <cmath>

#include "method.hpp"

namespace strata::detail {

namespace {

uint32_t moment_set(MomentSet moments) {
  switch (moments) {
    case MomentSet::power4: return ST_MBOIT_POWER4;
    case MomentSet::power8: return ST_MBOIT_POWER8;
    case MomentSet::trig3: return ST_MBOIT_TRIG3;
  }
  throw Error("RenderOptions::moments: no such moment set (" + std::to_string(int(moments)) + ")");
}

// The moment bias β when RenderOptions::mboit_bias is 0: the paper's 5e-7 for 4 power moments
// in float32; for 8 and trig3 the value measured best on the test scenes (errors fall from 5e-4
// down to 1e-6 and stay finite below; docs/methods.md, "mboit").
float default_bias(MomentSet moments) {
  switch (moments) {
    case MomentSet::power4: return 5e-7f;
    case MomentSet::power8: return 1e-6f;
    case MomentSet::trig3: return 1e-6f;
  }
  return 0;
}

class Mboit final : public RenderingMethod {
 public:
  void render(Pipeline& p, const Pipeline::Geometry& g, const RenderOptions& o, FrameStats& s) override {
    const Camera& cam = p.scene().camera;
    const float bias = o.mboit_bias > 0 ? o.mboit_bias : default_bias(o.moments);
    record_coverage(s, p.tile_pass("raster_mboit", "raster.mboit", g, p.background(), cam.near, cam.far,
                                   cl_uint(moment_set(o.moments)), bias, o.mboit_overestimation, p.image(g))
                           .coverage);
    s.passes = 2;  // the moments, then the weighted colours: two walks over every tile's triangles
    s.layers = 1;
  }
};

void check(const RenderOptions& o, const Scene&) {
  moment_set(o.moments);
  if (!(o.mboit_bias >= 0.0f && o.mboit_bias <= 1.0f))
    throw Error("RenderOptions::mboit_bias must be in [0, 1] (0: the moment set's default), got " +
                std::to_string(o.mboit_bias));
  if (!(o.mboit_overestimation >= 0.0f && o.mboit_overestimation <= 1.0f))
    throw Error("RenderOptions::mboit_overestimation must be in [0, 1], got " +
                std::to_string(o.mboit_overestimation));
}

}  // namespace

MethodEntry mboit_method() {
  MethodEntry e;
  e.info = method_info(Method::mboit,
                       "moment-based OIT: two passes, transmittance from 4 or 8 power or 3 trig moments; "
                       "approximate");
  e.check = check;
  e.make = [] { return std::unique_ptr<RenderingMethod>(new Mboit); };
  return e;
}

}  // namespace strata::detail
