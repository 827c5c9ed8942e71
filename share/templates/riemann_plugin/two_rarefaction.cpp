// Template Riemann solver plugin: the two-rarefaction approximation for the barotropic
// Tait system (exact when both waves are rarefactions, very good for water).
//
// What a Riemann plugin must do (see docs/plugin-guide.md):
//  - solve the *moving* problem: sample the self-similar solution on the ray x/t = s;
//  - return fluxes in the interface frame: mass = rho (u - s), momentum = rho u (u - s) + p;
//  - at and beyond the vacuum threshold (pelton::beyond_vacuum), and wherever there is no
//    solution, return pelton::vacuum_flux(eos_): ok = false, mass 0, momentum -B (the flux
//    of the vacuum state; the contract is in pelton/riemann.hpp, "Vacuum");
//  - declare accuracy(): the class `pelton selftest` judges the weak-wave errors by (the
//    default is exact, the strictest).
// PointwiseRiemann turns the inline flux() below into the batched solve() the solvers call.
#include <pelton/plugin.hpp>
#include <pelton/riemann.hpp>

#include <cmath>

namespace {

using pelton::Real;

class TwoRarefaction final : public pelton::PointwiseRiemann<TwoRarefaction> {
 public:
  TwoRarefaction(const pelton::Tait& eos, Real vacuum_tolerance)
      : PointwiseRiemann(eos), vacuum_tolerance_(vacuum_tolerance) {}

  // Exact for two rarefactions; a weak shock is followed along its rarefaction curve, which
  // agrees with the Hugoniot curve to second order: O(eps^2) at least.
  [[nodiscard]] pelton::RiemannAccuracy accuracy() const override { return pelton::RiemannAccuracy::second_order; }

  [[nodiscard]] pelton::RiemannFlux flux(pelton::RiemannState l, pelton::RiemannState r, Real s) const {
    const Real gm1 = eos_.gamma - 1.0;
    const Real cl = eos_.sound_speed(l.rho), cr = eos_.sound_speed(r.rho);
    // Both Riemann invariants carried through rarefactions (docs/theory.md §4.7).
    const Real c_star = 0.5 * (cl + cr) - 0.25 * gm1 * (r.u - l.u);
    const Real u_star = 0.5 * (l.u + r.u) + (cl - cr) / gm1;
    // Cavitation: c* <= 0 is the vacuum threshold itself; beyond_vacuum() makes it exact
    // whatever the rounding of c* (vacuum_tolerance may be 0).
    if (c_star <= vacuum_tolerance_ * eos_.c0 || pelton::beyond_vacuum(l.u, r.u, cl, cr, eos_.gamma))
      return pelton::vacuum_flux(eos_);

    // A wave whose fan would be inverted (c* above the side's c: compressive) is a shock;
    // it is placed at the mean of its two characteristic speeds. Left and right are
    // treated alike, so the solver is mirror-symmetric.
    const Real k = 2.0 / (eos_.gamma + 1.0);
    if (c_star > cl) {
      if (s < 0.5 * ((l.u - cl) + (u_star - c_star))) return pelton::physical_flux(eos_, l, s);
    } else if (s <= l.u - cl) {
      return pelton::physical_flux(eos_, l, s);
    } else if (s < u_star - c_star) {  // inside the left fan
      const Real c = k * (cl + 0.5 * gm1 * (l.u - s));
      return pelton::physical_flux(eos_, {eos_.density_from_sound_speed(c), s + c}, s);
    }
    if (c_star > cr) {
      if (s > 0.5 * ((r.u + cr) + (u_star + c_star))) return pelton::physical_flux(eos_, r, s);
    } else if (s >= r.u + cr) {
      return pelton::physical_flux(eos_, r, s);
    } else if (s > u_star + c_star) {  // inside the right fan
      const Real c = k * (cr - 0.5 * gm1 * (r.u - s));
      return pelton::physical_flux(eos_, {eos_.density_from_sound_speed(c), s - c}, s);
    }
    const pelton::RiemannState e{eos_.density_from_sound_speed(c_star), u_star};
    return pelton::physical_flux(eos_, e, s);
  }

 private:
  Real vacuum_tolerance_;
};

void register_components(pelton::Host& host) {
  pelton::Schema schema;
  schema.real("vacuum_tolerance", "star sound speed, relative to c0, below which the interface is reported as vacuum")
      .def(1e-6)
      .range(0.0, 0.5);
  host.add<pelton::RiemannSolver>(
      "two-rarefaction", "two-rarefaction approximate Riemann solver (template plugin)", schema,
      [](const pelton::Params& p, const pelton::Context& ctx) {
        return std::make_shared<TwoRarefaction>(ctx.eos, p.real("vacuum_tolerance"));
      });
}

}  // namespace

PELTON_PLUGIN(register_components)
