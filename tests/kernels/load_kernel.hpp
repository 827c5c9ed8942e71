#pragma once
// Kernels as the solvers get them: through the registry, with their schema defaults.
#include <memory>
#include <string>

#include "pelton/kernel.hpp"
#include "pelton/registry.hpp"

namespace pelton::test {

struct LoadedKernel {
  std::shared_ptr<Kernel> kernel;
  Real default_h_over_dx = 0;
  const ParamSpec* h_over_dx = nullptr;  ///< the schema entry
};

inline Registry& registry() {
  static Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

inline LoadedKernel load_kernel(const std::string& name) {
  static const Context ctx;
  const ComponentInfo& info = registry().info(Category::kernel, name);
  const Params p = Params::defaults(info.schema, name);
  return {registry().create<Kernel>(p, ctx), p.real("h_over_dx"), info.schema.find("h_over_dx")};
}

}  // namespace pelton::test
