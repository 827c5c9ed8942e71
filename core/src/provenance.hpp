#pragma once
// What summary.json records about how a run was made (core/src/user_input.cpp).
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace pelton {
class Scene;
namespace detail {
/// "provenance": command line, working folder, the scene file's text and the overrides as
/// given (what `pelton run summary.json` runs again), the validated scene with every
/// default (scene_values), Pelton's and the plugins' versions, threads and OpenMP settings.
nlohmann::json provenance_json(const Scene& scene, const std::vector<std::pair<std::string, std::string>>& plugins);
/// "units": field -> unit of every dimensional summary.json field (docs/scenes.md).
nlohmann::json summary_units(int dim);
}  // namespace detail
}  // namespace pelton
