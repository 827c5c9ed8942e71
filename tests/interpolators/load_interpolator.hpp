#pragma once
// Interpolators and kernels as the coupling gets them: through the registry.
#include <memory>
#include <string>

#include "pelton/interpolator.hpp"
#include "pelton/registry.hpp"

namespace pelton::test {

inline Registry& registry() {
  static Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

/// `keys` are the component's own keys as in a scene, e.g. "order = 2": validated the way
/// a scene validates `coupling.interpolator = { type = "mls", order = 2 }`.
template <class I>
std::shared_ptr<I> load(const std::string& name, const std::string& keys = {}) {
  static const Context ctx;
  Schema outer;
  outer.component("c", I::category, name, "component under test");
  const std::string text = "c = { type = \"" + name + "\"" + (keys.empty() ? "" : ", " + keys) + " }";
  const Params p = Params::from_toml(text, outer, "test.toml", &registry());
  return registry().create<I>(p.sub("c"), ctx);
}

/// The interpolator's Params with defaults filled in (to read back schema defaults).
inline Params defaults(const std::string& name) {
  return Params::defaults(registry().info(Category::interpolator, name).schema, name);
}

}  // namespace pelton::test
