// Plugin "rusanov": riemann/rusanov.
#include <memory>

#include "pelton/plugin.hpp"
#include "rusanov.hpp"

namespace {

void register_rusanov(pelton::Host& host) {
  host.add<pelton::RiemannSolver>(
      "rusanov",
      "Rusanov (local Lax-Friedrichs): F = (F_L+F_R)/2 - a (U_R-U_L)/2, "
      "a = max(|u_K - s| + c_K); most diffusive, positive",
      pelton::Schema{},
      [](const pelton::Params&, const pelton::Context& ctx) -> std::shared_ptr<pelton::RiemannSolver> {
        return std::make_shared<pelton::riemann::Rusanov>(ctx.eos);
      });
}

}  // namespace

PELTON_PLUGIN(register_rusanov)
