// strata — the device state behind a Context, for strata's own code (host/, tests, benchmarks).
// Not installed: the public Context (strata/renderer.hpp) shows no detail:: type.
#pragma once

#include "runtime.hpp"
#include "strata/renderer.hpp"

namespace strata::detail {

struct ContextAccess {
  static Runtime& runtime(Context& context) { return *context.runtime_; }
};

// The Runtime (device, queue, program, buffers) a Context holds.
inline Runtime& runtime_of(Context& context) { return ContextAccess::runtime(context); }

}  // namespace strata::detail
