#pragma once
// Wendland (1995) kernels with support 2h, normalised as in docs/theory.md §8.2. The 1D
// functions differ from the 2D/3D ones (positive definiteness depends on the dimension).
#include <numbers>
#include <stdexcept>

#include "pelton/kernel.hpp"

namespace pelton::kernels {

class WendlandC2 final : public RadialKernel<WendlandC2> {
 public:
  static constexpr Real radius = 2.0;
  /// M1(1.97) = 1.000045 on a uniform 1D lattice; the neighbouring round values are
  /// worse: 0.9796 at 1.2, 1.0100 at 1.3, 1.0042 at 1.8, 0.9961 at 2.0.
  static constexpr Real default_h_over_dx = 1.97;

  [[nodiscard]] Real sigma(int dim) const {
    switch (dim) {
      case 1: return 5.0 / 8.0;
      case 2: return 7.0 / (4.0 * std::numbers::pi);
      case 3: return 21.0 / (16.0 * std::numbers::pi);
      default: throw std::invalid_argument("wendland-c2: dimension must be 1, 2 or 3");
    }
  }
  [[nodiscard]] Real f(Real q, int dim) const {
    const Real t = 1.0 - 0.5 * q;
    if (t <= 0.0) return 0.0;
    const Real t3 = t * t * t;
    return dim == 1 ? t3 * (1.5 * q + 1.0) : t3 * t * (2.0 * q + 1.0);
  }
  [[nodiscard]] Real dfdq(Real q, int dim) const {
    const Real t = 1.0 - 0.5 * q;
    if (t <= 0.0) return 0.0;
    return dim == 1 ? -3.0 * q * t * t : -5.0 * q * t * t * t;
  }
};

class WendlandC4 final : public RadialKernel<WendlandC4> {
 public:
  static constexpr Real radius = 2.0;
  /// M1(1.54) = 1.000011 on a uniform 1D lattice; 0.97874 at 1.2, 0.98045 at 1.3,
  /// 0.99863 at 1.5, 0.99997 at 1.6, 0.99976 at 2.0.
  static constexpr Real default_h_over_dx = 1.54;

  [[nodiscard]] Real sigma(int dim) const {
    switch (dim) {
      case 1: return 3.0 / 4.0;
      case 2: return 9.0 / (4.0 * std::numbers::pi);
      case 3: return 495.0 / (256.0 * std::numbers::pi);
      default: throw std::invalid_argument("wendland-c4: dimension must be 1, 2 or 3");
    }
  }
  [[nodiscard]] Real f(Real q, int dim) const {
    const Real t = 1.0 - 0.5 * q;
    if (t <= 0.0) return 0.0;
    const Real t5 = t * t * t * t * t;
    return dim == 1 ? t5 * (2.0 * q * q + 2.5 * q + 1.0)
                    : t5 * t * (35.0 / 12.0 * q * q + 3.0 * q + 1.0);
  }
  [[nodiscard]] Real dfdq(Real q, int dim) const {
    const Real t = 1.0 - 0.5 * q;
    if (t <= 0.0) return 0.0;
    const Real t4 = t * t * t * t;
    return dim == 1 ? -3.5 * q * (2.0 * q + 1.0) * t4
                    : -14.0 / 3.0 * q * (2.5 * q + 1.0) * t4 * t;
  }
};

}  // namespace pelton::kernels
