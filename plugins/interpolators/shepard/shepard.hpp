#pragma once
#include "pelton/interpolator.hpp"

namespace pelton::interpolators {

/// Shepard (kernel-weighted average): f(x) = sum_j w_j f_j W_j / sum_j w_j W_j. Reproduces
/// constants only; never fails while at least one source with positive volume is in reach.
class Shepard final : public Interpolator {
 public:
  [[nodiscard]] int order() const override { return 0; }
  [[nodiscard]] SparseWeights build(const InterpolationSources& src, std::size_t m,
                                    const Real* tx) const override;
};

}  // namespace pelton::interpolators
