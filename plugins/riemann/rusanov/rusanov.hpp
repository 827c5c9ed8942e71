#pragma once
// Rusanov (local Lax-Friedrichs) flux in the frame of the moving interface.
// docs/theory.md §4.5.
#include <algorithm>
#include <cmath>

#include "pelton/riemann.hpp"

namespace pelton::riemann {

class Rusanov final : public PointwiseRiemann<Rusanov> {
 public:
  explicit Rusanov(const Tait& eos) : PointwiseRiemann<Rusanov>(eos) {}
  [[nodiscard]] RiemannAccuracy accuracy() const override { return RiemannAccuracy::first_order; }
  /// Positive through cavitation (riemann_solver_tests, PositiveSolver): ok = true beyond
  /// the vacuum threshold, the domain stops at Tait::vacuum_density().
  [[nodiscard]] bool runs_through_vacuum() const override { return true; }

  [[nodiscard]] RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const Real c_l = eos_.sound_speed(l.rho), c_r = eos_.sound_speed(r.rho);
    const Real m_l = l.rho * (l.u - s), m_r = r.rho * (r.u - s);
    const Real f_l = m_l * l.u + eos_.pressure(l.rho);
    const Real f_r = m_r * r.u + eos_.pressure(r.rho);
    // Largest signal speed relative to the interface.
    const Real a = std::max(std::abs(l.u - s) + c_l, std::abs(r.u - s) + c_r);
    return {0.5 * (m_l + m_r) - 0.5 * a * (r.rho - l.rho),
            0.5 * (f_l + f_r) - 0.5 * a * (r.rho * r.u - l.rho * l.u), true};
  }
};

}  // namespace pelton::riemann
