// strata-bench samples: what anti-aliasing (RenderOptions::samples) costs (samples_cost.cpp).
#pragma once

#include <string>
#include <vector>

namespace strata::bench {

struct SamplesCostOptions {
  std::vector<std::string> methods = {"abuffer", "wboit"};
  std::vector<int> samples = {1, 2, 4, 8, 16};
  int width = 0, height = 0;  // 0: the demo scene's (1024 × 768)
  int rounds = 7;             // timed frames of each (method, samples), interleaved round by round
  std::string out;            // JSON results ("" : none)
};

// Prints, per method and sample count, the frame time's median and min–max over the rounds, the
// ratio to one sample (the median, min and max of the rounds' own ratios) and the image's error
// against the 16-sample exact reference (after the timing); writes `out`.
// Returns 0. Throws strata::Error.
int samples_cost_main(const SamplesCostOptions& options);

}  // namespace strata::bench
