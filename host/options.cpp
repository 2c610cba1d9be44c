// strata — the names of the option enums (strata/types.hpp): the command line's spellings.
#include <iterator>

#include "strata/error.hpp"
#include "strata/types.hpp"

namespace strata {
namespace {

template <typename Enum, size_t N>
struct Names {
  const char* what;  // the value's kind, for messages
  const char* names[N];  // in the enum's order

  std::string name(Enum e) const {
    size_t i = size_t(e);
    if (i >= N)
      throw Error(std::string("no such ") + what + " (" + std::to_string(i) + ")");  // a cast out of range
    return names[i];
  }
  Enum parse(const std::string& text) const {
    for (size_t i = 0; i < N; ++i)
      if (text == names[i]) return Enum(i);
    std::string known;
    for (size_t i = 0; i < N; ++i) known += (i ? ", " : "") + std::string(names[i]);
    throw Error("unknown " + std::string(what) + " '" + text + "' (known: " + known + ")");
  }
};

constexpr Names<Method, 13> kMethods{"method",
                                     {"opaque", "abuffer", "peel", "peel-classic", "dual-peel", "wboit", "kbuffer",
                                      "stipple", "sorted", "convex", "bsp", "wavg", "mboit"}};
static_assert(size_t(Method::mboit) + 1 == 13);
constexpr Names<MomentSet, 3> kMomentSets{"moment set", {"4", "8", "trig3"}};
static_assert(size_t(MomentSet::trig3) + 1 == 3);
constexpr Names<StipplePattern, 4> kPatterns{"stipple pattern", {"checker", "bayer4", "bayer8", "random"}};
static_assert(size_t(StipplePattern::random) + 1 == 4);
constexpr Names<ReflectionMode, 2> kReflections{"reflection mode", {"raster", "raytrace"}};
static_assert(size_t(ReflectionMode::raytrace) + 1 == 2);
constexpr Names<EnvmapKind, 4> kEnvmapKinds{"environment map kind", {"as-loaded", "latlong", "cube", "sphere"}};
static_assert(size_t(EnvmapKind::sphere) + 1 == 4);

}  // namespace

std::string to_string(Method method) { return kMethods.name(method); }
// "mlab" names kbuffer's algorithm (multi-layer alpha blending, Salvi & Vaidyanathan 2014).
Method parse_method(const std::string& name) { return name == "mlab" ? Method::kbuffer : kMethods.parse(name); }
std::string to_string(MomentSet moments) { return kMomentSets.name(moments); }
MomentSet parse_moment_set(const std::string& name) { return kMomentSets.parse(name); }
std::string to_string(StipplePattern pattern) { return kPatterns.name(pattern); }
StipplePattern parse_stipple_pattern(const std::string& name) { return kPatterns.parse(name); }
std::string to_string(ReflectionMode mode) { return kReflections.name(mode); }
ReflectionMode parse_reflection_mode(const std::string& name) { return kReflections.parse(name); }
std::string to_string(EnvmapKind kind) { return kEnvmapKinds.name(kind); }
EnvmapKind parse_envmap_kind(const std::string& name) {
  return name.empty() ? EnvmapKind::as_loaded : kEnvmapKinds.parse(name);
}

}  // namespace strata
