// Plugin "linearized": riemann/linearized, the acoustic solver of the SPH-ALE literature.
#include <memory>

#include "linearized.hpp"
#include "pelton/plugin.hpp"

namespace {

using pelton::riemann::AcousticVariant;
using pelton::riemann::Linearized;

void register_linearized(pelton::Host& host) {
  pelton::Schema schema;
  schema
      .choice("variant", {"averaged", "impedance"},
              "star state: 'averaged' uses arithmetic means rho_bar, c_bar: "
              "u_E = u_bar - (p_R-p_L)/(2 rho_bar c_bar), p_E = p_bar - rho_bar c_bar (u_R-u_L)/2; "
              "'impedance' weights by Z = rho c: u_E = (Z_L u_L + Z_R u_R + p_L - p_R)/(Z_L+Z_R), "
              "p_E = (Z_R p_L + Z_L p_R - Z_L Z_R (u_R-u_L))/(Z_L+Z_R). Both miss p* of the seed "
              "shock tube by about 10 %")
      .def(std::string("averaged"));
  host.add<pelton::RiemannSolver>(
      "linearized",
      "acoustic (linearised) solver; rho_E = rho(p_E) from the EOS; state selected on the ray "
      "x/t = s (L left of u_L - c_L, R right of u_R + c_R, star between); below p_E = -B/4 blended into "
      "the two-rarefaction solution (exact vacuum threshold); beyond the threshold the HLL flux "
      "(runs through vacuum)",
      schema,
      [](const pelton::Params& p, const pelton::Context& ctx) -> std::shared_ptr<pelton::RiemannSolver> {
        if (p.string("variant") == "impedance")
          return std::make_shared<Linearized<AcousticVariant::impedance>>(ctx.eos);
        return std::make_shared<Linearized<AcousticVariant::averaged>>(ctx.eos);
      });
}

}  // namespace

PELTON_PLUGIN(register_linearized)
