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

  [[nodiscard]] RiemannFlux flux(RiemannState l, RiemannState r, Real s) const { return hll_flux(eos_, l, r, s); }
};

}  // namespace pelton::riemann
