// strata — the list of methods (method.hpp).
#include <algorithm>

#include "method.hpp"

namespace strata::detail {

// Each method's home defines its entries (host/methods/<name>.cpp).
MethodEntry opaque_method();
MethodEntry abuffer_method();
MethodEntry peel_method(bool classic);
MethodEntry dual_peel_method();
MethodEntry wboit_method();
MethodEntry kbuffer_method();
MethodEntry stipple_method();
MethodEntry sorted_method(bool convex);
MethodEntry bsp_method();

const std::vector<MethodEntry>& method_registry() {
  static const std::vector<MethodEntry> m = {
      opaque_method(),      abuffer_method(), peel_method(false),    peel_method(true),   dual_peel_method(),
      wboit_method(),       kbuffer_method(), stipple_method(),      sorted_method(false), sorted_method(true),
      bsp_method(),
  };
  return m;
}

const MethodEntry& find_method(const std::string& name) {
  for (const auto& m : method_registry())
    if (m.info.name == name) return m;
  std::string known;
  for (const auto& m : method_registry()) known += (known.empty() ? "" : ", ") + m.info.name;
  throw Error("unknown method '" + name + "' (known: " + known + ")");
}

void check_method_options(const RenderOptions& o, bool mirrors) {
  const MethodEntry& m = find_method(o.method);
  if (o.layers < 0) throw Error("--layers must not be negative");
  if (o.layers > 0 && !m.takes_layers) throw Error("--layers: method '" + o.method + "' does not take a layer count");
  if (m.max_layers > 0 && o.layers > m.max_layers)
    throw Error("--layers: " + o.method + " keeps at most " + std::to_string(m.max_layers) + " fragments a pixel");
  if (!(o.tolerance >= 0.0f && o.tolerance < 1.0f)) throw Error("--tolerance must be in [0, 1)");
  if (o.tolerance > 0 && !m.front_to_back && !mirrors)
    throw Error("tolerance: method '" + o.method + "' does not peel front to back, and the scene has no mirrors");
  if (m.check) m.check(o);
}

Method& MethodSet::get(const std::string& name) {
  for (auto& [n, m] : made_)
    if (n == name) return *m;
  made_.emplace_back(name, find_method(name).make());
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
