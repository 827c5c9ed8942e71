#pragma once
// Shared by the config tests: the fixture registry and helpers to collect diagnostics.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"

namespace config_test {

/// Components of the fixture plugin only (tests/config/fixture).
inline pelton::Registry& fixture_registry() {
  static pelton::Registry reg({PELTON_TEST_FIXTURE_DIR "/config"});
  return reg;
}

/// A valid 1D scene naming only fixture components.
inline const std::string base_scene = R"([run]
end_time = 1.0e-4

[initial]
type = "riemann"
x0 = 0.5
left = { rho = 1100.0 }
right = { rho = 1000.0 }

[domains.sph]
solver = "test-solver"
tolerance = 1e-6
)";

inline pelton::Scene parse(const std::string& text, const std::vector<pelton::Override>& overrides = {}) {
  return pelton::Scene::parse(text, "scene.toml", overrides, fixture_registry());
}

/// The diagnostics of a scene that must fail, as printed ("file:line:col: error: ...").
inline std::vector<std::string> errors(const std::string& text, const std::vector<pelton::Override>& overrides = {},
                                       const std::string& name = "scene.toml",
                                       pelton::Registry* registry = nullptr) {
  try {
    (void)pelton::Scene::parse(text, name, overrides, registry ? *registry : fixture_registry());
  } catch (const pelton::SceneError& e) {
    std::vector<std::string> out;
    for (const auto& d : e.diagnostics()) out.push_back(d.str());
    return out;
  }
  ADD_FAILURE() << "scene was accepted:\n" << text;
  return {};
}

inline std::vector<pelton::Override> sets(std::initializer_list<const char*> args) {
  std::vector<pelton::Override> out;
  for (const char* a : args) out.push_back(pelton::parse_override(a));
  return out;
}

}  // namespace config_test
