// Plugin "shepard": interpolator/shepard.
#include <memory>

#include "pelton/plugin.hpp"
#include "shepard.hpp"

namespace {

void register_shepard(pelton::Host& host) {
  host.add<pelton::Interpolator>(
      "shepard", "kernel-weighted (Shepard) average; reproduces constants", pelton::Schema{},
      [](const pelton::Params&, const pelton::Context&) -> std::shared_ptr<pelton::Interpolator> {
        return std::make_shared<pelton::interpolators::Shepard>();
      });
}

}  // namespace

PELTON_PLUGIN(register_shepard)
