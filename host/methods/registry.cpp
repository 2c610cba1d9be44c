// strata — the list of methods (method.hpp).
#include <algorithm>

#include "method.hpp"

namespace strata::detail {

// Each method's home defines its entries (host/methods/<name>.cpp).
MethodEntry opaque_method();
MethodEntry abuffer_method();
MethodEntry peel_method(bool classic);
MethodEntry dual_peel_method();
MethodEntry wboit_method(bool average);
MethodEntry kbuffer_method();
MethodEntry stipple_method();
MethodEntry sorted_method(bool convex);
MethodEntry bsp_method();
MethodEntry mboit_method();

const std::vector<MethodEntry>& method_registry() {
  static const std::vector<MethodEntry> m = {
      // in the order of Method
      opaque_method(),   abuffer_method(), peel_method(false),   peel_method(true),  dual_peel_method(),
      wboit_method(false), kbuffer_method(), stipple_method(),    sorted_method(false), sorted_method(true),
      bsp_method(),      wboit_method(true), mboit_method(),
  };
  return m;
}

const MethodEntry& find_method(Method method) {
  for (const auto& m : method_registry())
    if (m.info.method == method) return m;
  throw Error("RenderOptions::method: no such method (" + std::to_string(int(method)) + ")");
}

MethodInfo method_info(Method method, const char* summary) { return {method, to_string(method), summary}; }

void check_method_options(const RenderOptions& o, const Scene& scene, bool mirrors) {
  const MethodEntry& m = find_method(o.method);
  const std::string& name = m.info.name;
  if (o.layers < 0) throw Error("RenderOptions::layers must not be negative, got " + std::to_string(o.layers));
  if (o.layers > 0 && !m.takes_layers) throw Error("layers: method '" + name + "' does not take a layer count");
  if (m.max_layers > 0 && o.layers > m.max_layers)
    throw Error("layers: " + name + " keeps at most " + std::to_string(m.max_layers) + " fragments a pixel, got " +
                std::to_string(o.layers));
  if (!(o.tolerance >= 0.0f && o.tolerance < 1.0f))
    throw Error("RenderOptions::tolerance must be in [0, 1), got " + std::to_string(o.tolerance));
  if (o.tolerance > 0 && !m.front_to_back && !mirrors)
    throw Error("tolerance: method '" + name + "' does not peel front to back, and the scene has no mirrors");
  if (m.check) m.check(o, scene);
}

RenderingMethod& MethodSet::get(Method method) {
  for (auto& [n, m] : made_)
    if (n == method) return *m;
  made_.emplace_back(method, find_method(method).make());
  return *made_.back().second;
}

void MethodSet::geometry_changed() {
  for (auto& [n, m] : made_) m->geometry_changed();
}

}  // namespace strata::detail

namespace strata {
const std::vector<MethodInfo>& methods() {
  static const std::vector<MethodInfo> infos = [] {
    std::vector<MethodInfo> v;
    for (const auto& m : detail::method_registry()) v.push_back(m.info);
    return v;
  }();
  return infos;
}
}  // namespace strata
