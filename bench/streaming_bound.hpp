// strata-bench — the machine's streaming bound for compositing: presorted premultiplied layers
// read once and blended front to back, one work-item per pixel (the library's stream_blend
// kernel, as strata-raster-bench measures it). No method can composite fragments faster than
// this, so each method's fragments/s is reported as a fraction of it.
#pragma once

#include "strata/renderer.hpp"

namespace strata::bench {

struct StreamingBound {
  int pixels = 0, layers = 0, repeats = 0;
  TimeSummary ms;                  // device time of one launch, the first (warm-up) excluded
  double fragments_per_second = 0; // pixels · layers / median
};

StreamingBound measure_streaming_bound(Context& ctx, int width, int height, int layers, int repeats);

}  // namespace strata::bench
