// strata-bench — the machine's streaming bound for compositing: presorted premultiplied layers
// read once and blended front to back, one work-item per pixel (bench/kernels/stream_blend.cl,
// as strata-raster-bench measures it too). No method can composite fragments faster than
// this, so each method's fragments/s is reported as a fraction of it. The bound moves with the
// machine's load, so the bench times it beside every frame of a run as well as once per process.
#pragma once

#include <memory>

#include "strata/renderer.hpp"

namespace strata::bench {

struct StreamingBound {
  int pixels = 0, layers = 0, repeats = 0;
  TimeSummary ms;                  // device time of one launch, the first (warm-up) excluded
  double fragments_per_second = 0; // pixels · layers / median
};

// The bound's buffers and kernel, made once; each launch() is one timed pass.
class StreamingBoundProbe {
 public:
  StreamingBoundProbe(Context& ctx, int width, int height, int layers);
  ~StreamingBoundProbe();
  StreamingBoundProbe(const StreamingBoundProbe&) = delete;
  StreamingBoundProbe& operator=(const StreamingBoundProbe&) = delete;

  double launch_ms();  // device time of one launch (waits for it)
  double fragments_per_second(double ms) const { return double(pixels_) * layers_ / (ms * 1e-3); }
  int pixels() const { return pixels_; }
  int layers() const { return layers_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int pixels_, layers_;
};

// One warm-up launch, then `repeats` timed ones.
StreamingBound measure_streaming_bound(StreamingBoundProbe& probe, int repeats);

}  // namespace strata::bench
