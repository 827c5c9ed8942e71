#pragma once
// Exact reference solutions (docs/theory.md §4.3 and §9).
#include <optional>

#include "pelton/eos.hpp"
#include "pelton/riemann.hpp"

namespace pelton {

/// Exact solution of the 1D barotropic Tait Riemann problem (two waves, no contact).
class ExactRiemann {
 public:
  /// Newton on f_L(rho*) + f_R(rho*) + u_R - u_L = 0 from the two-rarefaction start.
  /// Returns nullopt when the data create vacuum (cavitation):
  /// u_R - u_L >= 2 (c_L + c_R) / (gamma - 1), and for invalid data (rho <= 0, NaN).
  /// Bracketed (never diverges); stops when |F| reaches its rounding level, which near
  /// vacuum (F' = c/rho -> 0) is what keeps the iteration count at 0-5.
  static std::optional<ExactRiemann> solve(const Tait& eos, RiemannState left, RiemannState right);

  [[nodiscard]] Real rho_star() const { return rho_star_; }
  [[nodiscard]] Real u_star() const { return u_star_; }
  [[nodiscard]] Real p_star() const { return eos_.pressure(rho_star_); }
  [[nodiscard]] bool left_shock() const { return rho_star_ > left_.rho; }
  [[nodiscard]] bool right_shock() const { return rho_star_ > right_.rho; }
  /// Left wave: head and tail speeds (equal, the shock speed, for a shock); right likewise.
  [[nodiscard]] Real left_head() const;
  [[nodiscard]] Real left_tail() const;
  [[nodiscard]] Real right_head() const;
  [[nodiscard]] Real right_tail() const;
  /// Self-similar solution at xi = x / t.
  [[nodiscard]] RiemannState sample(Real xi) const;
  [[nodiscard]] int newton_iterations() const { return iterations_; }

  /// f_K(rho) and its derivative for state K (rarefaction for rho <= rho_K, shock above);
  /// the derivative uses the limit c/rho as rho -> rho_K+.
  static Real wave_function(const Tait& eos, RiemannState k, Real rho, Real* derivative);

 private:
  Tait eos_;
  RiemannState left_{}, right_{};
  Real rho_star_ = 0, u_star_ = 0;
  int iterations_ = 0;
};

/// Simple-wave solution of a sinusoidal inlet u(0, t) = U0 sin(omega t) into fluid at rest
/// at rho0 (valid before the shock forms at x_s = 2 c0^2 / ((gamma + 1) U0 omega)).
class SimpleWaveInlet {
 public:
  SimpleWaveInlet(const Tait& eos, Real U0, Real frequency);
  /// State at (x, t); ahead of the front (x > c0 t) the fluid is at rest at rho0.
  [[nodiscard]] RiemannState sample(Real x, Real t) const;
  [[nodiscard]] Real shock_distance() const;

 private:
  Tait eos_;
  Real U0_, omega_;
};

/// Exact right-running simple wave on a periodic domain: initial velocity
/// u_base + amplitude sin(2 pi (x - x_lower) / wavelength), density from the Riemann
/// invariant u - 2c/(gamma - 1) = const (c = c_base + (gamma - 1)(u - u_base)/2), each
/// value carried at u + c. Valid before the wave breaks, at
/// t_b = wavelength / (pi (gamma + 1) |amplitude|).
class PeriodicSimpleWave {
 public:
  PeriodicSimpleWave(const Tait& eos, Real amplitude, Real wavelength, Real rho_base, Real u_base,
                     Real x_lower);
  [[nodiscard]] RiemannState sample(Real x, Real t) const;
  [[nodiscard]] Real breaking_time() const;

 private:
  Tait eos_;
  Real amplitude_, wavelength_, u_base_, x_lower_, c_base_;
};

}  // namespace pelton
