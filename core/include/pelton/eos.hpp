#pragma once
// Tait equation of state in the dimensionally correct form B = rho0 c0^2 / gamma
// (the seed paper prints rho0 c0 / gamma, a typo: it would not give c(rho0) = c0).
#include <cmath>

#include "pelton/types.hpp"

namespace pelton {

struct Tait {
  Real rho0 = 1000.0;
  Real c0 = 1450.0;
  Real gamma = 7.0;

  [[nodiscard]] Real B() const { return rho0 * c0 * c0 / gamma; }
  [[nodiscard]] Real pressure(Real rho) const { return B() * (std::pow(rho / rho0, gamma) - 1.0); }
  [[nodiscard]] Real sound_speed(Real rho) const {
    return c0 * std::pow(rho / rho0, 0.5 * (gamma - 1.0));
  }
  /// Inverse of pressure(); tension is allowed down to p = -B (rho -> 0).
  [[nodiscard]] Real density(Real p) const { return rho0 * std::pow(p / B() + 1.0, 1.0 / gamma); }
  /// Density at which the sound speed equals c (inverse of sound_speed()).
  [[nodiscard]] Real density_from_sound_speed(Real c) const {
    return rho0 * std::pow(c / c0, 2.0 / (gamma - 1.0));
  }
};

}  // namespace pelton
