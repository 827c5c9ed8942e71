#pragma once
// Linearised (acoustic) Riemann solver of the SPH-ALE literature (NUMERICS.md section 4).
// The star state comes from the acoustic approximation; its density is rho_E = rho(p_E)
// from the Tait EOS (not a linearised density), so the sampled state lies on the EOS and
// equal states return the physical flux exactly.
#include "pelton/riemann.hpp"

namespace pelton::riemann {

enum class AcousticVariant {
  averaged,   ///< arithmetic means of rho and c: u_E = u_bar - dp/(2 Z_bar), p_E = p_bar - Z_bar du/2
  impedance,  ///< Z = rho c weighted: exact for linear acoustics across an impedance jump
};

template <AcousticVariant V>
class Linearized final : public RiemannSolver {
 public:
  explicit Linearized(const Tait& eos) : RiemannSolver(eos) {}

  RiemannResult solve(const RiemannBatch& b) const override {
    // Water's gamma = 7 with the powers fixed at compile time; any other gamma through
    // Tait (same results: TaitFixed does the same products).
    if (eos_.gamma == 7.0) {
      const TaitFixed<7> eos(eos_);
      return solve_pointwise(b, [eos](RiemannState l, RiemannState r, Real s) { return flux_of(eos, l, r, s); });
    }
    const Tait eos = eos_;
    return solve_pointwise(b, [eos](RiemannState l, RiemannState r, Real s) { return flux_of(eos, l, r, s); });
  }

  [[nodiscard]] RiemannFlux flux(RiemannState l, RiemannState r, Real s) const { return flux_of(eos_, l, r, s); }

 private:
  template <class Eos>
  [[nodiscard]] static RiemannFlux flux_of(const Eos& eos, RiemannState l, RiemannState r, Real s) {
    const Real p_l = eos.pressure(l.rho), p_r = eos.pressure(r.rho);
    const Real c_l = eos.sound_speed(l.rho), c_r = eos.sound_speed(r.rho);
    const Real du = r.u - l.u;
    Real u_e, p_e;
    if constexpr (V == AcousticVariant::averaged) {
      const Real z = 0.25 * (l.rho + r.rho) * (c_l + c_r);
      u_e = 0.5 * (l.u + r.u) - (p_r - p_l) / (2.0 * z);
      p_e = 0.5 * (p_l + p_r) - 0.5 * z * du;
    } else {
      const Real z_l = l.rho * c_l, z_r = r.rho * c_r;
      const Real inv = 1.0 / (z_l + z_r);
      u_e = (z_l * l.u + z_r * r.u + p_l - p_r) * inv;
      p_e = (z_r * p_l + z_l * p_r - z_l * z_r * du) * inv;
    }
    // Wave selection on the ray x/t = s: outside the acoustic fan the upwind state.
    if (s < l.u - c_l) {
      const Real m = l.rho * (l.u - s);
      return {m, m * l.u + p_l, true};
    }
    if (s > r.u + c_r) {
      const Real m = r.rho * (r.u - s);
      return {m, m * r.u + p_r, true};
    }
    // The acoustic star pressure has no floor: below -B (tension beyond the vacuum
    // density) no state exists. Report it with finite vacuum values.
    if (!(p_e > -eos.B())) return {0.0, -eos.B(), false};
    // The tangent of the EOS at the left state is close to rho(p_e) (second order in
    // p_e - p_l): a good start for the Newton iteration that replaces a pow.
    const Real rho_e = eos.density_near(p_e, l.rho + (p_e - p_l) / (c_l * c_l));
    const Real m = rho_e * (u_e - s);
    return {m, m * u_e + p_e, true};
  }
};

}  // namespace pelton::riemann
