#pragma once
// Exact (Godunov) solver: pelton::ExactRiemann from the core, sampled on the ray x/t = s.
// docs/theory.md §4.3.
#include "pelton/exact.hpp"
#include "pelton/riemann.hpp"

namespace pelton::riemann {

class Exact final : public PointwiseRiemann<Exact> {
 public:
  explicit Exact(const Tait& eos) : PointwiseRiemann<Exact>(eos) {}
  [[nodiscard]] RiemannAccuracy accuracy() const override { return RiemannAccuracy::exact; }

  [[nodiscard]] RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const auto solution = ExactRiemann::solve(eos_, l, r);
    // Vacuum (or invalid input): no state exists; the vacuum values, flagged.
    if (!solution) return vacuum_flux(eos_);
    return physical_flux(eos_, solution->sample(s), s);
  }
};

}  // namespace pelton::riemann
