#pragma once
// HLL with Davis wave-speed estimates, in the frame of the moving interface.
// docs/theory.md §4.4.
#include <algorithm>

#include "pelton/riemann.hpp"

namespace pelton::riemann {

class Hll final : public PointwiseRiemann<Hll> {
 public:
  explicit Hll(const Tait& eos) : PointwiseRiemann<Hll>(eos) {}
  /// Second order, not first: the barotropic 1D system has only the two acoustic waves, so
  /// HLL's one intermediate state is the linearised star state up to the O(eps c) error of
  /// the Davis speeds (selftest: err <= 0.87 eps^2; rusanov, one speed for both: 0.5 eps).
  [[nodiscard]] RiemannAccuracy accuracy() const override { return RiemannAccuracy::second_order; }
  /// Positive through cavitation (riemann_solver_tests, PositiveSolver): ok = true beyond
  /// the vacuum threshold, the domain stops at Tait::vacuum_density().
  [[nodiscard]] bool runs_through_vacuum() const override { return true; }

  [[nodiscard]] RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const Real c_l = eos_.sound_speed(l.rho), c_r = eos_.sound_speed(r.rho);
    // Frame shift: U is unchanged, F -> F - s U, wave speeds -> S - s.
    const Real m_l = l.rho * (l.u - s), m_r = r.rho * (r.u - s);
    const Real f_l = m_l * l.u + eos_.pressure(l.rho);
    const Real f_r = m_r * r.u + eos_.pressure(r.rho);
    // Clamping the speeds at 0 folds the supersonic cases (F_L for S_L >= 0, F_R for
    // S_R <= 0) into the one formula; S_R - S_L > 0 always since c > 0.
    const Real sl = std::min(std::min(l.u - c_l, r.u - c_r) - s, 0.0);
    const Real sr = std::max(std::max(l.u + c_l, r.u + c_r) - s, 0.0);
    const Real inv = 1.0 / (sr - sl);
    const Real mass = (sr * m_l - sl * m_r + sl * sr * (r.rho - l.rho)) * inv;
    const Real momentum = (sr * f_l - sl * f_r + sl * sr * (r.rho * r.u - l.rho * l.u)) * inv;
    return {mass, momentum, true};
  }
};

}  // namespace pelton::riemann
