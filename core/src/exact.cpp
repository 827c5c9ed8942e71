// Exact reference solutions (docs/theory.md §4.3 and §9).
#include "pelton/exact.hpp"

#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/special_functions/bessel.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <stdexcept>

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

// ---- acoustic pulse -----------------------------------------------------------------------

// docs/theory.md §9.5. Dimensionless: r and tau in widths, P in units of the amplitude A,
// U in units of A / (rho0 c0).
namespace {

/// sinh(a) / a, 1 at a = 0.
Real sinhc(Real a) { return a == 0.0 ? 1.0 : std::sinh(a) / a; }

/// (sinh a - a cosh a) / a^3 = -sum_{n >= 1} 2n a^(2n-2) / (2n+1)!, for |a| < 1 (13 terms
/// reach the round-off of the sum).
Real sinh_minus_a_cosh_over_a3(Real a) {
  const Real a2 = a * a;
  Real term = 1.0 / 6.0;  // a^(2n-2) / (2n+1)! at n = 1
  Real sum = 0.0;
  for (int n = 1; n <= 13; ++n) {
    sum -= 2.0 * n * term;
    term *= a2 / ((2.0 * n + 2.0) * (2.0 * n + 3.0));
  }
  return sum;
}

AcousticPulse::Profile pulse_1d(Real x, Real tau) {
  // d'Alembert: p = (f(x - tau) + f(x + tau)) / 2, u = (f(x - tau) - f(x + tau)) / 2.
  const Real em = std::exp(-(x - tau) * (x - tau)), ep = std::exp(-(x + tau) * (x + tau));
  AcousticPulse::Profile out;
  out.P = 0.5 * (em + ep);
  out.U = 0.5 * (em - ep);
  // em - ep = 2 exp(-(x^2 + tau^2)) sinh(2 x tau): U / x without cancellation near x = 0.
  const Real a = 2.0 * x * tau;
  out.U_over_r = std::abs(a) < 1.0 ? 2.0 * tau * std::exp(-(x * x + tau * tau)) * sinhc(a)
                                   : out.U / x;
  return out;
}

AcousticPulse::Profile pulse_3d(Real r, Real s) {
  // r p = (g(r - s) + g(r + s)) / 2 with g(x) = x exp(-x^2) (odd), and the radial velocity
  // from rho0 u_t = -p_r (docs/theory.md §9.5):
  //   P = (S - (s/r) D) / 2,   U = (D - (s/r) S + D / (2 r^2)) / 2,
  //   S = E- + E+, D = E- - E+, E-+ = exp(-(r -+ s)^2).
  // Near r = 0 (a = 2 r s < 1) D = 2 e sinh a and D - a S = 2 e a^3 T(a), e = exp(-(r^2 +
  // s^2)), so that nothing is divided by a small r.
  const Real em = std::exp(-(r - s) * (r - s)), ep = std::exp(-(r + s) * (r + s));
  const Real S = em + ep;
  const Real a = 2.0 * r * s;
  AcousticPulse::Profile out;
  if (a < 1.0) {
    const Real e = std::exp(-(r * r + s * s));
    const Real D_over_r = 4.0 * e * s * sinhc(a);
    const Real T = sinh_minus_a_cosh_over_a3(a);
    out.P = 0.5 * (S - s * D_over_r);
    out.U_over_r = 0.5 * (D_over_r + 8.0 * e * s * s * s * T);
    out.U = out.U_over_r * r;
  } else {
    const Real D = em - ep;
    out.P = 0.5 * (S - s / r * D);
    out.U = 0.5 * (D - s / r * S + D / (2.0 * r * r));
    out.U_over_r = out.U / r;
  }
  return out;
}

AcousticPulse::Profile pulse_2d(Real r, Real tau) {
  // P = 2 int exp(-q^2) J0(2qr) cos(2q tau) q dq, U = 2 int exp(-q^2) J1(2qr) sin(2q tau) q dq
  // on [0, 7] (exp(-49) = 5e-22: the rest is below the round-off of the sum), in panels of
  // at most 0.5 and at most 4 / (r + tau), 20 Gauss-Legendre nodes each: the integrand's
  // fastest oscillation is 2 (r + tau) in q, so a panel holds at most 1.3 of its periods,
  // which 20 nodes integrate to round-off (tests/riemann/acoustic_pulse_test.cpp measures
  // 1e-16 A against 30-digit values).
  using GL = boost::math::quadrature::gauss<Real, 20>;
  using Policy = boost::math::policies::policy<boost::math::policies::promote_double<false>>;
  static constexpr Real q_max = 7.0;
  const Real reach = r + tau;
  const Real h_max = reach > 8.0 ? 4.0 / reach : 0.5;
  const auto panels = static_cast<int>(std::ceil(q_max / h_max));
  const Real h = q_max / panels;
  const auto& nodes = GL::abscissa();
  const auto& weights = GL::weights();
  Real P = 0, U = 0, U_r = 0;
  for (int i = 0; i < panels; ++i) {
    const Real mid = (i + 0.5) * h;
    Real p_panel = 0, u_panel = 0, ur_panel = 0;
    for (std::size_t k = 0; k < nodes.size(); ++k) {
      for (const Real side : {-1.0, 1.0}) {
        const Real q = mid + side * 0.5 * h * nodes[k];
        const Real f = weights[k] * std::exp(-q * q) * q;
        const Real z = 2.0 * q * r;
        const Real j0 = boost::math::cyl_bessel_j(0, z, Policy());
        const Real j1 = boost::math::cyl_bessel_j(1, z, Policy());
        const Real j1_over_r = z == 0.0 ? q : 2.0 * q * (j1 / z);  // J1(z) / r, J1(z)/z -> 1/2
        const Real c = std::cos(2.0 * q * tau), s = std::sin(2.0 * q * tau);
        p_panel += f * j0 * c;
        u_panel += f * j1 * s;
        ur_panel += f * j1_over_r * s;
      }
    }
    P += p_panel;
    U += u_panel;
    U_r += ur_panel;
  }
  // 2 x (h / 2) from the integrand's factor and the panel's Jacobian.
  return {h * P, h * U, h * U_r};
}

}  // namespace

AcousticPulse::Profile AcousticPulse::profile(int dim, Real r, Real tau) {
  tau = std::max<Real>(tau, 0.0);
  switch (dim) {
    case 1: return pulse_1d(r, tau);
    case 2: return pulse_2d(std::abs(r), tau);
    case 3: return pulse_3d(std::abs(r), tau);
    default: throw std::invalid_argument("AcousticPulse: dimension must be 1, 2 or 3");
  }
}

// ---- the 2D table -----------------------------------------------------------------------

namespace {
/// Chebyshev points of the first kind on [0, r_max] and the coefficients of the interpolant.
Real chebyshev_node(std::size_t j, std::size_t n) {
  return std::cos(std::numbers::pi * (static_cast<Real>(j) + 0.5) / static_cast<Real>(n));
}
std::vector<Real> chebyshev_coefficients(const std::vector<Real>& f) {
  const std::size_t n = f.size();
  std::vector<Real> c(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    Real sum = 0;
    for (std::size_t j = 0; j < n; ++j)
      sum += f[j] * std::cos(std::numbers::pi * static_cast<Real>(k) * (static_cast<Real>(j) + 0.5) /
                             static_cast<Real>(n));
    c[k] = (k == 0 ? 1.0 : 2.0) * sum / static_cast<Real>(n);
  }
  return c;
}
Real clenshaw(const std::vector<Real>& c, Real y) {
  Real b1 = 0, b2 = 0;
  for (std::size_t k = c.size() - 1; k > 0; --k) {
    const Real b = 2.0 * y * b1 - b2 + c[k];
    b2 = b1;
    b1 = b;
  }
  return y * b1 - b2 + c[0];
}
}  // namespace

AcousticPulse::Table::Table(Real tau, Real r_max) : tau_(std::max<Real>(tau, 0.0)), r_max_(std::max<Real>(r_max, 1e-3)) {
  const auto n = static_cast<std::size_t>(std::ceil(7.0 * r_max_)) + 31;
  std::vector<Real> P(n), U(n), Ur(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Real r = 0.5 * r_max_ * (1.0 + chebyshev_node(j, n));
    const Profile pr = pulse_2d(r, tau_);
    P[j] = pr.P;
    U[j] = pr.U;
    Ur[j] = pr.U_over_r;
  }
  P_ = chebyshev_coefficients(P);
  U_ = chebyshev_coefficients(U);
  U_over_r_ = chebyshev_coefficients(Ur);
}

AcousticPulse::Profile AcousticPulse::Table::operator()(Real r) const {
  r = std::abs(r);
  if (r > r_max_) return pulse_2d(r, tau_);
  const Real y = 2.0 * r / r_max_ - 1.0;
  return {clenshaw(P_, y), clenshaw(U_, y), clenshaw(U_over_r_, y)};
}

struct AcousticPulse::Cache {
  std::mutex mutex;
  std::shared_ptr<const Table> table;
};

AcousticPulse::AcousticPulse(const Tait& eos, int dim, Real amplitude, Real width, std::array<Real, 3> center,
                             Real reach)
    : eos_(eos), dim_(dim), amplitude_(amplitude), width_(width), reach_(reach), center_(center),
      cache_(std::make_shared<Cache>()) {
  if (dim < 1 || dim > 3) throw std::invalid_argument("AcousticPulse: dimension must be 1, 2 or 3");
}

void AcousticPulse::sample(const Real* x, Real t, Real& p_prime, Real& rho, Real* v) const {
  const Real c0 = eos_.c0;
  const Real tau = c0 * std::max<Real>(t, 0.0) / width_;
  std::array<Real, 3> d{0, 0, 0};
  Real r2 = 0;
  for (int k = 0; k < dim_; ++k) {
    const auto a = static_cast<std::size_t>(k);
    d[a] = (x[k] - center_[a]) / width_;
    r2 += d[a] * d[a];
  }
  const Real r = dim_ == 1 ? d[0] : std::sqrt(r2);
  Profile pr;
  if (dim_ == 2 && reach_ > 0 && r <= reach_ / width_) {
    std::shared_ptr<const Table> table;
    {
      const std::lock_guard<std::mutex> lock(cache_->mutex);
      if (!cache_->table || cache_->table->tau() != tau) cache_->table = std::make_shared<const Table>(tau, reach_ / width_);
      table = cache_->table;
    }
    pr = (*table)(r);
  } else {
    pr = profile(dim_, r, tau);
  }
  p_prime = amplitude_ * pr.P;
  rho = eos_.rho0 + p_prime / (c0 * c0);
  const Real scale = amplitude_ / (eos_.rho0 * c0);
  if (dim_ == 1) {
    v[0] = scale * pr.U;
  } else {
    for (int k = 0; k < dim_; ++k) v[k] = scale * pr.U_over_r * d[static_cast<std::size_t>(k)];
  }
}

// ---- Taylor-Green vortex ------------------------------------------------------------------

// docs/theory.md §9.6.
TaylorGreen::TaylorGreen(const Tait& eos, int dim, Real U, Real length, Real rho_base, std::array<Real, 3> lower)
    : eos_(eos), dim_(dim), U_(U), k_(2.0 * std::numbers::pi / length), rho_base_(rho_base),
      p_base_(eos.pressure(rho_base)), lower_(lower) {
  if (dim != 2 && dim != 3) throw std::invalid_argument("TaylorGreen: dimension must be 2 or 3");
}

void TaylorGreen::sample(const Real* x, Real& p, Real& rho, Real* v) const {
  const Real X = k_ * (x[0] - lower_[0]), Y = k_ * (x[1] - lower_[1]);
  const Real q = rho_base_ * U_ * U_;
  if (dim_ == 2) {
    v[0] = U_ * std::sin(X) * std::cos(Y);
    v[1] = -U_ * std::cos(X) * std::sin(Y);
    p = p_base_ + 0.25 * q * (std::cos(2.0 * X) + std::cos(2.0 * Y));
  } else {
    const Real Z = k_ * (x[2] - lower_[2]);
    v[0] = U_ * std::sin(X) * std::cos(Y) * std::cos(Z);
    v[1] = -U_ * std::cos(X) * std::sin(Y) * std::cos(Z);
    v[2] = 0.0;
    p = p_base_ + q / 16.0 * (std::cos(2.0 * X) + std::cos(2.0 * Y)) * (std::cos(2.0 * Z) + 2.0);
  }
  rho = eos_.density(p);
}

}  // namespace pelton
