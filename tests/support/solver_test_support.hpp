#pragma once
// Shared by the solver plugins' tests (tests/fv, tests/sph): the shipped scenes' text,
// positioned diagnostics of a scene, a bare shock-tube scene to add a domain to, and a
// run that keeps the sampled fields.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"

namespace pelton::test {

/// Star density of the seed shock tube, 1100 | 1000 kg/m^3 at rest (docs/theory.md §9.1).
inline constexpr Real kRhoStar = 1052.3324349;

/// The text of share/scenes/<name>.
inline std::string read_scene(const std::string& name) {
  std::ifstream in(std::string(PELTON_SOURCE_DIR) + "/share/scenes/" + name);
  EXPECT_TRUE(in) << name;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Scene diagnostics of `text` (read as file `name`), one string per problem (none when the
/// scene is valid).
inline std::vector<std::string> diagnostics(const std::string& text, Registry& reg, const std::string& name = "test.toml") {
  try {
    (void)Scene::parse(text, name, {}, reg);
  } catch (const SceneError& e) {
    std::vector<std::string> out;
    for (const auto& d : e.diagnostics()) out.push_back(d.str());
    return out;
  }
  return {};
}

/// The seed shock tube without a domain: append "[domains.x]" and its keys.
inline constexpr const char* kBase = R"(
[run]
end_time = 1.0e-5
[boundary]
xmin = "transmissive"
xmax = "transmissive"
[initial]
type = "riemann"
x0 = 0.5
left = { rho = 1100.0 }
right = { rho = 1000.0 }
)";

struct Run {
  RunResult result;
  std::vector<std::pair<std::string, Samples>> samples;
};

/// Simulation::run of `text` (file name test.toml), no files written.
inline Run run_scene(const std::string& text, const std::vector<Override>& overrides, Registry& reg) {
  const auto scene = Scene::parse(text, "test.toml", overrides, reg);
  Simulation sim(scene, reg);
  Run r;
  r.result = sim.run({.output_dir = {}, .progress = false, .write_files = false});
  r.samples = sim.samples();
  return r;
}

}  // namespace pelton::test
