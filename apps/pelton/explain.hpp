#pragma once
// `pelton run --explain`: what a scene loads and allocates, and why, without running it.
#include <ostream>

namespace pelton {
class Registry;
class Scene;
class Simulation;
}  // namespace pelton

/// Prints the plugins loaded (with the scene keys that name them) and those left out,
/// every domain's and the coupling's memory with the setting that asks for it, and the
/// process's resident size after building.
void explain_run(const pelton::Scene& scene, const pelton::Registry& registry, const pelton::Simulation& sim,
                 std::ostream& os);
