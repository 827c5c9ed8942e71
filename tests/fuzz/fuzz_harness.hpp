#pragma once
// One fuzz input through the scene parser and validator, shared by the libFuzzer target
// (scene_fuzzer.cpp) and the replay of its past findings (regression_test.cpp).
//
// Input: a scene text, then optionally NUL-separated `--set` arguments
// ("SCENE\0KEY=VALUE\0KEY=VALUE..."), each given to parse_override() and, when it parses,
// applied as an override. SceneError is the only exception the parser may throw for bad
// input: anything else escaping here, or any crash or sanitizer report, is a finding.
#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"

namespace pelton_fuzz {

/// The scene part and the overrides that parse (at most 16).
inline std::pair<std::string_view, std::vector<pelton::Override>> split(std::string_view input) {
  const std::size_t nul = input.find('\0');
  std::vector<pelton::Override> out;
  if (nul == std::string_view::npos) return {input, out};
  std::string_view rest = input.substr(nul + 1);
  while (out.size() < 16) {
    const std::size_t end = rest.find('\0');
    try {
      out.push_back(pelton::parse_override(rest.substr(0, end)));
    } catch (const pelton::SceneError& e) {
      (void)e.diagnostics().front().str();
    }
    if (end == std::string_view::npos) break;
    rest.remove_prefix(end + 1);
  }
  return {input.substr(0, nul), out};
}

/// Returns true when the scene was accepted.
inline bool run_one(std::string_view input, pelton::Registry& registry) {
  const auto [text, overrides] = split(input);
  try {
    const pelton::Scene scene = pelton::Scene::parse(text, "fuzz.toml", overrides, registry);
    // What a caller reads right after loading: every value is there, the reference can be sampled.
    (void)scene.effective_text().size();
    for (const auto& name : scene.domain_names()) (void)scene.domain(name).keys();
    const pelton::Context& ctx = scene.context();
    const pelton::Real t = scene.run().real("end_time");
    std::array<pelton::Real, 3> x{ctx.bounds.lower[0], ctx.bounds.lower[1], ctx.bounds.lower[2]};
    std::array<pelton::Real, 3> v{0, 0, 0};
    pelton::Real rho = 0;
    for (int k = 0; k <= 4; ++k) {
      x[0] = ctx.bounds.lower[0] + (ctx.bounds.upper[0] - ctx.bounds.lower[0]) * k / 4.0;
      if (ctx.initial) ctx.initial(x.data(), rho, v.data());
      if (scene.reference()) scene.reference()(x.data(), t, rho, v.data());
    }
    return true;
  } catch (const pelton::SceneError& e) {
    for (const auto& d : e.diagnostics()) (void)d.str();
    return false;
  }
}

}  // namespace pelton_fuzz
