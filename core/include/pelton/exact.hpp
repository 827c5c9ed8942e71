#pragma once
// Exact reference solutions (docs/theory.md §4.3 and §9).
#include <array>
#include <memory>
#include <optional>
#include <vector>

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

/// Linear acoustics of a Gaussian pressure pulse p'(x, 0) = amplitude exp(-|x - center|^2 /
/// width^2) in fluid at rest at rho0 (docs/theory.md §9.5): the exact solution of
/// p'_t + rho0 c0^2 div v = 0, rho0 v_t + grad p' = 0 in free space (no boundary, no image).
/// 1D: d'Alembert; 3D: the spherical wave r p' = (g(r - c0 t) + g(r + c0 t)) / 2 in closed
/// form; 2D: the Hankel integrals of `profile`, by composite Gauss-Legendre quadrature.
class AcousticPulse {
 public:
  /// The dimensionless solution at distance r (in widths; signed in 1D) and time tau =
  /// c0 t / width: p' = amplitude P, radial velocity amplitude / (rho0 c0) U, and U / r
  /// (finite at r = 0), from which the velocity vector is built without dividing by r.
  struct Profile {
    Real P = 0, U = 0, U_over_r = 0;
  };
  /// dim = 1, 2 or 3. In 2D
  ///   P = 2 int_0^inf exp(-q^2) J0(2 q r) cos(2 q tau) q dq,
  ///   U = 2 int_0^inf exp(-q^2) J1(2 q r) sin(2 q tau) q dq.
  [[nodiscard]] static Profile profile(int dim, Real r, Real tau);

  /// The 2D profile at one tau on r in [0, r_max], as Chebyshev interpolants of P, U and U/r
  /// (they are entire functions of r whose spectrum the Gaussian bounds: degree 7 r_max + 30
  /// reaches the accuracy of profile()); outside [0, r_max], profile() itself. A table costs
  /// about 7 r_max + 31 quadratures, then each point a few hundred flops.
  class Table {
   public:
    Table(Real tau, Real r_max);
    [[nodiscard]] Profile operator()(Real r) const;
    [[nodiscard]] Real tau() const { return tau_; }
    [[nodiscard]] std::size_t degree() const { return P_.size() - 1; }

   private:
    Real tau_, r_max_;
    std::vector<Real> P_, U_, U_over_r_;  ///< Chebyshev coefficients on [0, r_max]
  };

  /// `reach` (m): the largest distance from the centre at which sample() will be asked (the
  /// box's farthest corner); in 2D sample() tabulates [0, reach] at each new time (Table),
  /// so that a whole final.csv costs a few quadratures per table node, not per point.
  AcousticPulse(const Tait& eos, int dim, Real amplitude, Real width, std::array<Real, 3> center,
                Real reach = 0);
  /// Pressure perturbation p' (Pa), density rho0 + p'/c0^2 and velocity (dim entries) at (x, t).
  /// Safe to call from several threads (the 2D table is built under a lock).
  void sample(const Real* x, Real t, Real& p_prime, Real& rho, Real* v) const;

 private:
  struct Cache;
  Tait eos_;
  int dim_;
  Real amplitude_, width_, reach_;
  std::array<Real, 3> center_;
  std::shared_ptr<Cache> cache_;  ///< the 2D table of the last time asked (shared by copies)
};

/// The Taylor-Green vortex on a periodic box of side L (docs/theory.md §9.6), k = 2 pi / L,
/// x measured from `lower`, base density rho_b (pressure p_b = p(rho_b)):
///   2D: u = U sin kx cos ky, v = -U cos kx sin ky, p = p_b + rho_b U^2/4 (cos 2kx + cos 2ky);
///   3D: u = U sin kx cos ky cos kz, v = -U cos kx sin ky cos kz, w = 0,
///       p = p_b + rho_b U^2/16 (cos 2kx + cos 2ky)(cos 2kz + 2);
/// density from the Tait EOS of p. The 2D field is a steady solution of the incompressible
/// Euler equations; the 3D one is not steady (it is the classic initial condition).
class TaylorGreen {
 public:
  TaylorGreen(const Tait& eos, int dim, Real U, Real length, Real rho_base, std::array<Real, 3> lower);
  /// Pressure (Pa), density and velocity (dim entries) at x.
  void sample(const Real* x, Real& p, Real& rho, Real* v) const;

 private:
  Tait eos_;
  int dim_;
  Real U_, k_, rho_base_, p_base_;
  std::array<Real, 3> lower_;
};

}  // namespace pelton
