#pragma once
// B-spline kernels (Monaghan & Lattanzio 1985; Morris 1996), normalised as in
// docs/theory.md §8.2. Both have their knots at integer q, so on a uniform lattice with
// integer h/dx they reproduce linear fields exactly (lattice first moment M1 = 1).
#include <numbers>
#include <stdexcept>

#include "pelton/kernel.hpp"

namespace pelton::kernels {

/// M4 cubic spline, support 2h.
class CubicSpline final : public RadialKernel<CubicSpline> {
 public:
  static constexpr Real radius = 2.0;
  /// Lattice first moment on a uniform 1D lattice: M1(2.0) = 1.000000 (to round-off);
  /// M1 = 1.0224 at 1.2, 1.0224 at 1.3, 0.98765 at 1.5 (docs/theory.md §2.6).
  static constexpr Real default_h_over_dx = 2.0;

  [[nodiscard]] Real sigma(int dim) const {
    switch (dim) {
      case 1: return 2.0 / 3.0;
      case 2: return 10.0 / (7.0 * std::numbers::pi);
      case 3: return 1.0 / std::numbers::pi;
      default: throw std::invalid_argument("cubic-spline: dimension must be 1, 2 or 3");
    }
  }
  [[nodiscard]] Real f(Real q, int /*dim*/) const {
    if (q < 1.0) return 1.0 - 1.5 * q * q + 0.75 * q * q * q;
    const Real t = 2.0 - q;
    return q < 2.0 ? 0.25 * t * t * t : 0.0;
  }
  [[nodiscard]] Real dfdq(Real q, int /*dim*/) const {
    if (q < 1.0) return -3.0 * q + 2.25 * q * q;
    const Real t = 2.0 - q;
    return q < 2.0 ? -0.75 * t * t : 0.0;
  }
};

/// M6 quintic spline, support 3h.
class QuinticSpline final : public RadialKernel<QuinticSpline> {
 public:
  static constexpr Real radius = 3.0;
  /// M1(1.0) = 1.000000 (to round-off); M1 = 1.00081 at 1.2, 1.00144 at 1.3,
  /// 0.99909 at 1.5, 1.000000 at 2.0.
  static constexpr Real default_h_over_dx = 1.0;

  [[nodiscard]] Real sigma(int dim) const {
    switch (dim) {
      case 1: return 1.0 / 120.0;
      case 2: return 7.0 / (478.0 * std::numbers::pi);
      // Not 3/(359 pi): that widely copied constant is 0.28 % too large.
      case 3: return 1.0 / (120.0 * std::numbers::pi);
      default: throw std::invalid_argument("quintic-spline: dimension must be 1, 2 or 3");
    }
  }
  [[nodiscard]] Real f(Real q, int /*dim*/) const {
    return pow5(3.0 - q) - 6.0 * pow5(2.0 - q) + 15.0 * pow5(1.0 - q);
  }
  [[nodiscard]] Real dfdq(Real q, int /*dim*/) const {
    return -5.0 * pow4(3.0 - q) + 30.0 * pow4(2.0 - q) - 75.0 * pow4(1.0 - q);
  }

 private:
  // Truncated powers: only the terms with positive base contribute.
  static Real pow4(Real t) { return t > 0.0 ? (t * t) * (t * t) : 0.0; }
  static Real pow5(Real t) { return t > 0.0 ? (t * t) * (t * t) * t : 0.0; }
};

}  // namespace pelton::kernels
