// Exact reference solutions (docs/theory.md §4.3 and §9).
#include "pelton/exact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace pelton {

namespace {

bool valid_state(RiemannState k) {
  return std::isfinite(k.rho) && std::isfinite(k.u) && k.rho > 0.0;
}

/// p(rho) - p(rho_k) without the cancellation of two nearly equal powers: for weak waves
/// and for the shock branch just above rho_k the plain difference loses every digit.
Real pressure_difference(const Tait& eos, Real rho_k, Real rho) {
  return eos.B() * std::pow(rho_k / eos.rho0, eos.gamma) *
         std::expm1(eos.gamma * std::log1p((rho - rho_k) / rho_k));
}

/// Secant slope (p(rho) - p(rho_k)) / (rho - rho_k) for rho != rho_k (-> c_k^2 as rho -> rho_k).
Real secant_slope(const Tait& eos, Real rho_k, Real rho) {
  return pressure_difference(eos, rho_k, rho) / (rho - rho_k);
}

/// Speed of the shock of the left (sign = -1) or right (+1) family from state k to rho*:
/// u_k + sign sqrt(q rho* / rho_k), the mass-conservation form
/// (rho* u* - rho_k u_k) / (rho* - rho_k) rewritten so that it stays well conditioned as
/// rho* -> rho_k (where it tends to u_k +- c_k).
Real shock_speed(const Tait& eos, RiemannState k, Real rho_star, Real sign) {
  return k.u + sign * std::sqrt(secant_slope(eos, k.rho, rho_star) * rho_star / k.rho);
}

}  // namespace

// Wave curves f_K and the bracketed Newton iteration: docs/theory.md §4.3.
Real ExactRiemann::wave_function(const Tait& eos, RiemannState k, Real rho, Real* derivative) {
  const Real c = eos.sound_speed(rho);
  if (rho <= k.rho) {
    // Rarefaction: f = 2/(gamma-1) (c - c_k), f' = c / rho (dc/drho = (gamma-1)/2 c / rho).
    if (derivative) *derivative = c / rho;
    return 2.0 / (eos.gamma - 1.0) * (c - eos.sound_speed(k.rho));
  }
  // Shock: f = d sqrt(h), d = rho - rho_k, h = q / (rho rho_k), q the secant slope. Written
  // in d and q (never (p - p_k) / d twice), f' has no 0/0 as d -> 0 and tends to
  // sqrt(h) -> c_k / rho_k, the rarefaction branch's value: the curve is C1 at rho_k.
  const Real d = rho - k.rho;
  const Real q = secant_slope(eos, k.rho, rho);
  const Real h = q / (rho * k.rho);
  const Real sh = std::sqrt(h);
  if (derivative) {
    const Real dh_times_d = (c * c - q) / (rho * k.rho) - d * q / (rho * rho * k.rho);
    *derivative = sh + dh_times_d / (2.0 * sh);
  }
  return d * sh;
}

std::optional<ExactRiemann> ExactRiemann::solve(const Tait& eos, RiemannState left,
                                                RiemannState right) {
  if (!valid_state(left) || !valid_state(right)) return std::nullopt;
  const Real g = eos.gamma;
  const Real c_l = eos.sound_speed(left.rho);
  const Real c_r = eos.sound_speed(right.rho);
  const Real du = right.u - left.u;
  // Vacuum: even rho* -> 0 (both rarefactions to c = 0) cannot absorb the divergence.
  if (du >= 2.0 * (c_l + c_r) / (g - 1.0)) return std::nullopt;

  // Also returns the rounding level of F (its terms are O(c) while F -> 0): below it the
  // Newton step is noise. Near vacuum f' = c/rho is tiny and that noise would be amplified
  // into a random walk.
  auto residual = [&](Real rho, Real& slope, Real& noise) {
    Real dl = 0, dr = 0;
    const Real fl = wave_function(eos, left, rho, &dl), fr = wave_function(eos, right, rho, &dr);
    slope = dl + dr;
    noise = 8.0 * std::numeric_limits<Real>::epsilon() *
            (std::abs(fl) + std::abs(fr) + std::abs(du) + 2.0 / (g - 1.0) * (c_l + c_r));
    return fl + fr + du;
  };

  // F is increasing in rho with F(0+) = du - 2 (c_l + c_r)/(gamma-1) < 0: keep a bracket
  // [lo, hi] around the root and fall back to bisection (or doubling while no upper bound
  // is known) whenever a Newton step leaves it, so the iteration cannot diverge.
  Real lo = 0.0;
  Real hi = std::numeric_limits<Real>::infinity();
  const Real c_tr = 0.5 * (c_l + c_r) - 0.25 * (g - 1.0) * du;
  Real rho = eos.density_from_sound_speed(c_tr);
  ExactRiemann r;
  r.eos_ = eos;
  r.left_ = left;
  r.right_ = right;
  constexpr int max_iterations = 200;
  constexpr Real tolerance = 1e-14;
  for (int it = 1; it <= max_iterations; ++it) {
    Real slope = 0, noise = 0;
    const Real f = residual(rho, slope, noise);
    if (std::abs(f) <= noise) break;
    if (f < 0.0)
      lo = rho;
    else
      hi = rho;
    r.iterations_ = it;
    const Real newton = rho - f / slope;
    // Converged: accept the last Newton correction even when round-off puts it on the
    // bracket's edge (the edge is the current iterate).
    if (std::abs(newton - rho) <= tolerance * rho) {
      rho = newton;
      break;
    }
    const bool inside = newton > lo && newton < hi;
    rho = inside ? newton : (std::isfinite(hi) ? 0.5 * (lo + hi) : 2.0 * rho);
    if (hi - lo <= tolerance * rho) break;
  }
  Real unused = 0;
  r.rho_star_ = rho;
  r.u_star_ = 0.5 * ((left.u - wave_function(eos, left, rho, &unused)) +
                     (right.u + wave_function(eos, right, rho, &unused)));
  return r;
}

Real ExactRiemann::left_head() const {
  return left_shock() ? shock_speed(eos_, left_, rho_star_, -1.0)
                      : left_.u - eos_.sound_speed(left_.rho);
}
Real ExactRiemann::left_tail() const {
  return left_shock() ? shock_speed(eos_, left_, rho_star_, -1.0)
                      : u_star_ - eos_.sound_speed(rho_star_);
}
Real ExactRiemann::right_head() const {
  return right_shock() ? shock_speed(eos_, right_, rho_star_, 1.0)
                       : right_.u + eos_.sound_speed(right_.rho);
}
Real ExactRiemann::right_tail() const {
  return right_shock() ? shock_speed(eos_, right_, rho_star_, 1.0)
                       : u_star_ + eos_.sound_speed(rho_star_);
}

RiemannState ExactRiemann::sample(Real xi) const {
  const Real g = eos_.gamma;
  const RiemannState star{rho_star_, u_star_};
  if (xi < u_star_) {
    if (xi < left_head()) return left_;
    if (left_shock() || xi >= left_tail()) return star;
    const Real c = 2.0 / (g + 1.0) * (eos_.sound_speed(left_.rho) + 0.5 * (g - 1.0) * (left_.u - xi));
    return {eos_.density_from_sound_speed(c), xi + c};
  }
  if (xi > right_head()) return right_;
  if (right_shock() || xi <= right_tail()) return star;
  const Real c = 2.0 / (g + 1.0) * (eos_.sound_speed(right_.rho) - 0.5 * (g - 1.0) * (right_.u - xi));
  return {eos_.density_from_sound_speed(c), xi - c};
}

// ---- sinusoidal inlet ---------------------------------------------------------------------

// docs/theory.md §9.2.
SimpleWaveInlet::SimpleWaveInlet(const Tait& eos, Real U0, Real frequency)
    : eos_(eos), U0_(U0), omega_(2.0 * std::numbers::pi * frequency) {}

Real SimpleWaveInlet::shock_distance() const {
  const Real a = (eos_.gamma + 1.0) * std::abs(U0_) * omega_;
  return a > 0.0 ? 2.0 * eos_.c0 * eos_.c0 / a : std::numeric_limits<Real>::infinity();
}

RiemannState SimpleWaveInlet::sample(Real x, Real t) const {
  const RiemannState rest{eos_.rho0, 0.0};
  const Real c0 = eos_.c0;
  const Real k = 0.5 * (eos_.gamma + 1.0) * U0_;
  if (t <= 0.0 || x >= c0 * t || U0_ == 0.0) return rest;
  // The characteristic through (x, t) left the inlet at tau: G(tau) = 0 with
  // G = (c0 + k sin(omega tau)) (t - tau) - x, decreasing in tau before characteristics
  // cross. Bracket [0, t] (G(0) >= 0 >= G(t)); x < 0 continues the wave upstream of the
  // inlet (ghost points) with tau > t.
  Real lo = 0.0, hi = t;
  if (x < 0.0) {
    if (c0 <= std::abs(k)) {  // no monotone continuation: hold the inlet state
      const Real u = U0_ * std::sin(omega_ * t);
      return {eos_.density_from_sound_speed(c0 + 0.5 * (eos_.gamma - 1.0) * u), u};
    }
    lo = t;
    hi = t - x / (c0 - std::abs(k));
  }
  auto G = [&](Real tau, Real& slope) {
    const Real sn = std::sin(omega_ * tau);
    slope = k * omega_ * std::cos(omega_ * tau) * (t - tau) - (c0 + k * sn);
    return (c0 + k * sn) * (t - tau) - x;
  };
  Real tau = std::clamp(t - x / c0, lo, hi);
  for (int it = 0; it < 200; ++it) {
    Real slope = 0;
    const Real g = G(tau, slope);
    if (g == 0.0) break;
    if (g > 0.0)
      lo = tau;
    else
      hi = tau;
    const Real newton = tau - g / slope;
    if (std::abs(newton - tau) <= 1e-15 * std::max(t, 1.0 / omega_)) {
      tau = newton;
      break;
    }
    tau = (newton > lo && newton < hi) ? newton : 0.5 * (lo + hi);
    if (hi - lo <= 1e-15 * t) break;
  }
  const Real u = U0_ * std::sin(omega_ * tau);
  return {eos_.density_from_sound_speed(c0 + 0.5 * (eos_.gamma - 1.0) * u), u};
}

// ---- periodic simple wave -----------------------------------------------------------------

// docs/theory.md §9.3.
PeriodicSimpleWave::PeriodicSimpleWave(const Tait& eos, Real amplitude, Real wavelength,
                                       Real rho_base, Real u_base, Real x_lower)
    : eos_(eos),
      amplitude_(amplitude),
      wavelength_(wavelength),
      u_base_(u_base),
      x_lower_(x_lower),
      c_base_(eos.sound_speed(rho_base)) {}

Real PeriodicSimpleWave::breaking_time() const {
  const Real a = std::numbers::pi * (eos_.gamma + 1.0) * std::abs(amplitude_);
  return a > 0.0 ? wavelength_ / a : std::numeric_limits<Real>::infinity();
}

RiemannState PeriodicSimpleWave::sample(Real x, Real t) const {
  const Real g = eos_.gamma;
  const Real kw = 2.0 * std::numbers::pi / wavelength_;
  auto sound = [&](Real u) { return c_base_ + 0.5 * (g - 1.0) * (u - u_base_); };
  // u = u0(x - (u + c(u)) t): H(u) = u - u0(x - lambda(u) t) is increasing before
  // breaking and changes sign on [u_base - |A|, u_base + |A|].
  const Real a = std::abs(amplitude_);
  Real lo = u_base_ - a, hi = u_base_ + a;
  auto H = [&](Real u, Real& slope) {
    const Real arg = kw * (x - (u + sound(u)) * t - x_lower_);
    slope = 1.0 + amplitude_ * kw * std::cos(arg) * 0.5 * (g + 1.0) * t;
    return u - (u_base_ + amplitude_ * std::sin(arg));
  };
  Real u = u_base_ + amplitude_ * std::sin(kw * (x - (u_base_ + c_base_) * t - x_lower_));
  if (a > 0.0) {
    for (int it = 0; it < 200; ++it) {
      Real slope = 0;
      const Real h = H(u, slope);
      if (h == 0.0) break;
      if (h < 0.0)
        lo = u;
      else
        hi = u;
      const Real newton = u - h / slope;
      if (std::abs(newton - u) <= 1e-15 * (a + c_base_)) {
        u = newton;
        break;
      }
      u = (newton > lo && newton < hi) ? newton : 0.5 * (lo + hi);
      if (hi - lo <= 1e-15 * (a + c_base_)) break;
    }
  }
  return {eos_.density_from_sound_speed(sound(u)), u};
}

}  // namespace pelton
