#pragma once
// Roe solver for the barotropic system, in the frame of the moving interface, with
// Harten's entropy fix.
// docs/theory.md §4.6.
//
// Roe matrix: u~ = (sqrt(rho_L) u_L + sqrt(rho_R) u_R) / (sqrt(rho_L) + sqrt(rho_R)),
// c~^2 = (p_R - p_L) / (rho_R - rho_L) (the secant of the EOS, so that
// F_R - F_L = A~ (U_R - U_L) holds exactly). Eigenvalues u~ -+ c~ - s, eigenvectors
// (1, u~ -+ c~). A Galilean shift moves u~ and the eigenvectors' momentum entries alike,
// so the frame-shifted flux is Galilean consistent.
#include <algorithm>
#include <cmath>

#include "pelton/riemann.hpp"

namespace pelton::riemann {

class Roe final : public PointwiseRiemann<Roe> {
 public:
  /// `entropy_fix` = delta / c~ of Harten's fix (0 disables it).
  Roe(const Tait& eos, Real entropy_fix) : PointwiseRiemann<Roe>(eos), fix_(entropy_fix) {}
  /// A linearisation: O(eps^2) on weak waves away from the sonic rays (where the entropy
  /// fix adds O(entropy_fix eps)).
  [[nodiscard]] RiemannAccuracy accuracy() const override { return RiemannAccuracy::second_order; }
  /// No sampled state to lose: beyond the vacuum threshold it returns its flux with
  /// ok = true and the domain stops at Tait::vacuum_density() (stability_tests, Cavitation).
  [[nodiscard]] bool runs_through_vacuum() const override { return true; }

  [[nodiscard]] RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const Real p_l = eos_.pressure(l.rho), p_r = eos_.pressure(r.rho);
    const Real m_l = l.rho * (l.u - s), m_r = r.rho * (r.u - s);
    const Real f_l = m_l * l.u + p_l, f_r = m_r * r.u + p_r;
    const Real drho = r.rho - l.rho;
    const Real dq = r.rho * r.u - l.rho * l.u;
    const Real w_l = std::sqrt(l.rho), w_r = std::sqrt(r.rho);
    const Real u = (w_l * l.u + w_r * r.u) / (w_l + w_r);
    // Secant slope without cancellation (expm1/log1p), from the smaller density so that
    // swapping L and R gives the same value; at (numerically) equal densities its limit,
    // c^2 at the mean density.
    const Real lo = std::min(l.rho, r.rho), ad = std::abs(drho);
    const Real c2 = ad > 1e-12 * lo ? eos_.B() * std::pow(lo / eos_.rho0, eos_.gamma) *
                                          std::expm1(eos_.gamma * std::log1p(ad / lo)) / ad
                                    : square(eos_.sound_speed(0.5 * (l.rho + r.rho)));
    const Real c = std::sqrt(c2);
    const Real a2 = (dq - (u - c) * drho) / (2.0 * c);
    const Real a1 = drho - a2;
    const Real k1 = harten(u - c - s, c) * a1;
    const Real k2 = harten(u + c - s, c) * a2;
    const RiemannFlux roe{0.5 * (m_l + m_r) - 0.5 * (k1 + k2), 0.5 * (f_l + f_r) - 0.5 * (k1 * (u - c) + k2 * (u + c)),
                          true};
    // Positivity near vacuum (docs/theory.md §4.6): the linearisation is not positively
    // conservative (Einfeldt 1991). Its intermediate state U_L + a1 r1 has density
    // rho_L + a1; where that falls below half the smaller side density (a strong
    // rarefaction), the flux is blended into HLL's, fully from a quarter on.
    const Real mid = l.rho + a1, lo_half = 0.5 * lo;
    if (mid >= lo_half) return roe;
    const RiemannFlux hll = hll_flux(eos_, l, r, s);
    const Real a = std::min<Real>(1.0, (lo_half - mid) / (0.5 * lo_half));
    if (!(a < 1.0)) return hll;
    return {(1.0 - a) * roe.mass + a * hll.mass, (1.0 - a) * roe.momentum + a * hll.momentum, true};
  }

 private:
  static Real square(Real x) { return x * x; }
  /// |lambda|, smoothed to (lambda^2 + delta^2) / (2 delta) for |lambda| < delta = fix c~
  /// so that a sonic rarefaction is not kept as an expansion shock.
  [[nodiscard]] Real harten(Real lambda, Real c) const {
    const Real a = std::abs(lambda);
    const Real d = fix_ * c;
    return a < d ? 0.5 * (lambda * lambda / d + d) : a;
  }
  Real fix_;
};

}  // namespace pelton::riemann
