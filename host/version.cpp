// strata::version(): the version of the library linked, from the generated strata/version.hpp.
#include "strata/version.hpp"

namespace strata {

const char* version() noexcept { return STRATA_VERSION_STRING; }

}  // namespace strata
