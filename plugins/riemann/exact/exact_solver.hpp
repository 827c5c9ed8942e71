#pragma once
// Exact (Godunov) solver: pelton::ExactRiemann from the core, sampled on the ray x/t = s.
#include "pelton/exact.hpp"
#include "pelton/riemann.hpp"

namespace pelton::riemann {

class Exact final : public PointwiseRiemann<Exact> {
 public:
  explicit Exact(const Tait& eos) : PointwiseRiemann<Exact>(eos) {}

  [[nodiscard]] RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const auto solution = ExactRiemann::solve(eos_, l, r);
    // Vacuum (or invalid input): no state exists; finite vacuum values, flagged.
    if (!solution) return {0.0, -eos_.B(), false};
    return physical_flux(eos_, solution->sample(s), s);
  }
};

}  // namespace pelton::riemann
