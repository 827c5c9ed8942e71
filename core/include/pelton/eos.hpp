#pragma once
// Tait equation of state in the dimensionally correct form B = rho0 c0^2 / gamma
// (the seed paper prints rho0 c0 / gamma, a typo: it would not give c(rho0) = c0).
// docs/theory.md §1.2-§1.4 (paper eq. 6).
#include <cmath>

#include "pelton/types.hpp"

namespace pelton {

/// x^k by binary powering. With k known at compile time the loop unrolls into the
/// same products that a run-time k gives, so both paths agree bit for bit.
[[nodiscard]] inline Real int_power(Real x, unsigned k) {
  Real r = 1.0, b = x;
  while (true) {
    if (k & 1U) r *= b;
    k >>= 1U;
    if (k == 0) return r;
    b *= b;
  }
}

namespace detail {
template <unsigned K>
inline void int_power_bits(Real& r, Real& b) {
  if constexpr ((K & 1U) != 0) r *= b;
  if constexpr ((K >> 1U) != 0) {
    b *= b;
    int_power_bits<(K >> 1U)>(r, b);
  }
}
}  // namespace detail

/// x^K for a compile-time K: the products of int_power(x, K) in the same order (equal bit
/// for bit), written out, so that loops calling it have no inner loop and vectorise.
template <unsigned K>
[[nodiscard]] inline Real int_power(Real x) {
  Real r = 1.0, b = x;
  detail::int_power_bits<K>(r, b);
  return r;
}

struct Tait {
  Real rho0 = 1000.0;
  Real c0 = 1450.0;
  Real gamma = 7.0;

  [[nodiscard]] Real B() const { return rho0 * c0 * c0 / gamma; }
  /// Below this density the fluid counts as cavitated: p + B < 0.01^gamma B (1e-14 B for
  /// water), the vacuum of the model, which has no vapour phase. Solvers stop there with
  /// a diagnostic; positivity-preserving fluxes would otherwise run on at p = -B.
  [[nodiscard]] Real vacuum_density() const { return 1e-2 * rho0; }
  [[nodiscard]] Real pressure(Real rho) const { return B() * (power(rho / rho0, gamma) - 1.0); }
  [[nodiscard]] Real sound_speed(Real rho) const { return c0 * power(rho / rho0, 0.5 * (gamma - 1.0)); }
  /// Inverse of pressure(); tension is allowed down to p = -B (rho -> 0).
  [[nodiscard]] Real density(Real p) const { return rho0 * std::pow(p / B() + 1.0, 1.0 / gamma); }
  /// density(p) from a density known to lie near it (within a few per cent): Newton
  /// steps on (rho/rho0)^gamma, which for a whole-number gamma take a few multiplications
  /// each instead of a pow. Agrees with density(p) to an ulp or two; a poor guess or a
  /// fractional gamma falls back to density(p).
  [[nodiscard]] Real density_near(Real p, Real rho_guess) const {
    if (!newton_gamma()) return density(p);
    return newton_density(*this, static_cast<unsigned>(gamma), p, rho_guess);
  }
  /// gamma is a whole number 2 .. 32: density_near() iterates instead of calling pow.
  [[nodiscard]] bool newton_gamma() const { return gamma >= 2.0 && gamma <= 32.0 && gamma == std::floor(gamma); }
  /// Density at which the sound speed equals c (inverse of sound_speed()).
  [[nodiscard]] Real density_from_sound_speed(Real c) const {
    return rho0 * std::pow(c / c0, 2.0 / (gamma - 1.0));
  }

  /// x^e: products when e is a whole number up to 32 (gamma = 7 gives x^7 for the
  /// pressure and x^3 for the sound speed), std::pow otherwise. std::pow was most of
  /// the cost of every Riemann solve; the products differ from it by a few ulp.
  [[nodiscard]] static Real power(Real x, Real e) {
    if (e >= 1.0 && e <= 32.0 && e == std::floor(e)) return int_power(x, static_cast<unsigned>(e));
    return std::pow(x, e);
  }

  /// rho(p) to second order about a state (rho_a, p_a, c_a) of the EOS: e = (p - p_a)/c_a^2,
  /// rho_a + e - (g - 1)/(2 rho_a) e^2 (drho/dp = 1/c^2, d2rho/dp2 = -(g - 1)/(rho c^4)).
  /// The start of density_near() in the Riemann solvers: two Newton steps from it are
  /// converged for density jumps up to about 1 % (the tangent alone: about 0.3 %).
  [[nodiscard]] static Real density_taylor(Real g, Real rho_a, Real p_a, Real c_a, Real p) {
    const Real e = (p - p_a) / (c_a * c_a);
    return rho_a + e - (0.5 * (g - 1.0)) * (e * e) / rho_a;
  }

  /// Newton on z^g = p/B + 1 (z = rho/rho0, g = gamma a whole number >= 2) from rho_guess.
  /// Always newton_min_steps steps, then more (up to 6) while a step exceeds 1e-9 z: a
  /// batched loop can then run the first steps without branches and vectorise
  /// (riemann/linearized), and agree with this function bit for bit.
  static constexpr int newton_min_steps = 2;
  /// One Newton step: the correction dz, z -> z - dz (inv_g = 1/g).
  [[nodiscard]] static Real newton_step(Real z, unsigned g, Real y, Real inv_g) {
    return newton_correction(z, int_power(z, g - 1), y, inv_g);
  }
  /// The same from zg1 = z^(g-1).
  [[nodiscard]] static Real newton_correction(Real z, Real zg1, Real y, Real inv_g) {
    return (zg1 * z - y) * inv_g / zg1;
  }
  /// The step size below which the iteration stops: the error after a step is about
  /// (g - 1)/2 dz^2 / z, below round-off there.
  [[nodiscard]] static bool newton_converged(Real dz, Real z) { return std::abs(dz) <= 1e-9 * z; }
  template <class E>
  [[nodiscard]] static Real newton_density(const E& eos, unsigned g, Real p, Real rho_guess) {
    const Real y = p / eos.B() + 1.0;
    if (!(y > 0)) return eos.density(p);
    const Real inv_g = 1.0 / static_cast<Real>(g);
    Real z = rho_guess / eos.rho0;
    for (int it = 0; it < 6 && z > 0; ++it) {
      const Real dz = eos.newton_step(z, g, y, inv_g);
      z -= dz;
      if (it + 1 >= newton_min_steps && newton_converged(dz, z)) return eos.rho0 * z;
    }
    return eos.density(p);
  }
};

/// Tait with gamma = G fixed at compile time, for batched loops: the same formulas and
/// products as Tait (results agree bit for bit), with B held instead of recomputed and
/// no run-time test of gamma.
template <unsigned G>
struct TaitFixed {
  static_assert(G >= 2 && G <= 32);
  explicit TaitFixed(const Tait& t) : rho0(t.rho0), c0(t.c0), b(t.B()), tait(t) {}
  static constexpr Real gamma = G;
  Real rho0, c0, b;
  Tait tait;

  [[nodiscard]] Real B() const { return b; }
  [[nodiscard]] Real pressure(Real rho) const { return b * (int_power<G>(rho / rho0) - 1.0); }
  [[nodiscard]] Real sound_speed(Real rho) const {
    if constexpr (G % 2 == 1) return c0 * int_power<(G - 1) / 2>(rho / rho0);
    return tait.sound_speed(rho);
  }
  /// Tait::newton_step with the power written out (g is G).
  [[nodiscard]] static Real newton_step(Real z, unsigned /*g*/, Real y, Real inv_g) {
    return Tait::newton_correction(z, int_power<G - 1>(z), y, inv_g);
  }
  [[nodiscard]] Real density(Real p) const { return tait.density(p); }
  [[nodiscard]] Real density_near(Real p, Real rho_guess) const {
    return Tait::newton_density(*this, G, p, rho_guess);
  }
};

}  // namespace pelton
