#pragma once
#include "pelton/interpolator.hpp"

namespace pelton::interpolators {

/// Moving least squares (docs/theory.md §7.5): a(x) = M^-1 sum_j w_j W_j p(x_j - x) f_j,
/// M = sum_j w_j W_j p p^T, f(x) = a_0, with a linear or quadratic basis in D dimensions
/// scaled by the mean h of the sources in reach. Where M is near-singular (reciprocal
/// condition number below rcond, e.g. collinear sources in 2D or too few sources) the
/// target falls back to Shepard and is counted in SparseWeights::fallbacks.
class Mls final : public Interpolator {
 public:
  Mls(int order, Real rcond);
  [[nodiscard]] int order() const override { return order_; }
  [[nodiscard]] Real rcond() const { return rcond_; }
  [[nodiscard]] SparseWeights build(const InterpolationSources& src, std::size_t m,
                                    const Real* tx) const override;

 private:
  int order_;
  Real rcond_;
};

}  // namespace pelton::interpolators
