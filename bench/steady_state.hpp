// strata-bench steady-state: the library API's frames against the CLI's (steady_state.cpp).
#pragma once

#include <string>

namespace strata::bench {

struct SteadyStateOptions {
  std::string method = "abuffer";
  int width = 1024, height = 768;
  int frames = 21;
  std::string cli;  // the strata CLI to compare with
  std::string out;  // JSON results ("" : none)
};

// Prints the comparison (and writes `out`); returns 0 when no API frame after the first rebuilt
// the program or uploaded scene data, 1 otherwise. Throws strata::Error.
int steady_state_main(const SteadyStateOptions& options);

}  // namespace strata::bench
