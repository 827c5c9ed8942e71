// Plugin "exact": riemann/exact, the exact Godunov solver of the Tait Riemann problem.
#include <memory>

#include "exact_solver.hpp"
#include "pelton/plugin.hpp"

namespace {

void register_exact(pelton::Host& host) {
  host.add<pelton::RiemannSolver>(
      "exact",
      "exact solver of the barotropic Tait Riemann problem (Newton on the wave curves, "
      "3-5 iterations); reports vacuum (u_R - u_L >= 2 (c_L + c_R)/(gamma-1)) as a failure",
      pelton::Schema{},
      [](const pelton::Params&, const pelton::Context& ctx) -> std::shared_ptr<pelton::RiemannSolver> {
        return std::make_shared<pelton::riemann::Exact>(ctx.eos);
      });
}

}  // namespace

PELTON_PLUGIN(register_exact)
