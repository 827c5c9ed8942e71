// Plugin "hll": riemann/hll.
#include <memory>

#include "hll.hpp"
#include "pelton/plugin.hpp"

namespace {

void register_hll(pelton::Host& host) {
  host.add<pelton::RiemannSolver>(
      "hll",
      "HLL with Davis speeds S_L = min(u_L-c_L, u_R-c_R), S_R = max(u_L+c_L, u_R+c_R), "
      "frame-shifted to the moving interface; positive, diffusive",
      pelton::Schema{},
      [](const pelton::Params&, const pelton::Context& ctx) -> std::shared_ptr<pelton::RiemannSolver> {
        return std::make_shared<pelton::riemann::Hll>(ctx.eos);
      });
}

}  // namespace

PELTON_PLUGIN(register_hll)
