// Plugin "roe": riemann/roe.
#include <memory>

#include "pelton/plugin.hpp"
#include "roe.hpp"

namespace {

void register_roe(pelton::Host& host) {
  pelton::Schema schema;
  schema
      .real("entropy_fix",
            "Harten entropy fix: eigenvalues with |lambda| < delta = entropy_fix * c~ (relative "
            "to the interface) use (lambda^2 + delta^2)/(2 delta) instead of |lambda|, so that "
            "sonic rarefactions are not kept as expansion shocks; 0 disables the fix")
      .def(0.1)
      .range(0.0, 1.0);
  host.add<pelton::RiemannSolver>(
      "roe",
      "Roe solver (u~ Roe average, c~^2 = (p_R-p_L)/(rho_R-rho_L)) with Harten entropy fix, "
      "frame-shifted to the moving interface",
      schema,
      [](const pelton::Params& p, const pelton::Context& ctx) -> std::shared_ptr<pelton::RiemannSolver> {
        return std::make_shared<pelton::riemann::Roe>(ctx.eos, p.real("entropy_fix"));
      });
}

}  // namespace

PELTON_PLUGIN(register_roe)
