#pragma once
// Linearised (acoustic) Riemann solver of the SPH-ALE literature (docs/theory.md §4.2).
// The star state comes from the acoustic approximation; its density is rho_E = rho(p_E)
// from the Tait EOS (not a linearised density), so the sampled state lies on the EOS and
// equal states return the physical flux exactly.
#include <cmath>
#include <cstddef>
#include <limits>

#include "pelton/riemann.hpp"
#include "pelton/simd.hpp"

namespace pelton::riemann {

enum class AcousticVariant {
  averaged,   ///< arithmetic means of rho and c: u_E = u_bar - dp/(2 Z_bar), p_E = p_bar - Z_bar du/2
  impedance,  ///< Z = rho c weighted: exact for linear acoustics across an impedance jump
};

/// Below this star pressure (as a fraction of -B) the acoustic star state is blended into
/// the two-rarefaction solution, which it equals from twice this depth on (docs/theory.md
/// §4.2, "Strong rarefactions"). The acoustic pressure falls linearly with u_R - u_L and
/// reaches -B at 43 % of the vacuum threshold, where no state exists; the two-rarefaction
/// solution is exact for two rarefactions and has the exact threshold. At -B/4 (u_R - u_L
/// about 250 m/s in water at rest) the two differ by under 1 % in density.
inline constexpr Real strong_rarefaction_start = 0.25;

/// The exact solution of a Riemann problem made of two rarefactions (docs/theory.md §4.2),
/// sampled on the ray x/t = s: the Riemann invariants u -+ 2c/(gamma - 1) are exact for the
/// barotropic Tait fluid. A wave the invariants call compressive (c* above its side) is
/// taken as a jump at the mean of its head and tail speeds. Requires c* > 0 (no vacuum).
template <class Eos>
[[nodiscard]] RiemannFlux two_rarefaction_flux(const Eos& eos, RiemannState l, RiemannState r, Real c_l, Real c_r,
                                               Real s) {
  const Real gamma = eos.gamma, gm1 = gamma - 1.0;
  const Real c_star = 0.5 * (c_l + c_r) - 0.25 * gm1 * (r.u - l.u);
  const Real u_star = 0.5 * (l.u + r.u) + (c_l - c_r) / gm1;
  const auto state = [&](Real c, Real u) {
    const Real rho = eos.rho0 * std::pow(c / eos.c0, 2.0 / gm1);
    const Real m = rho * (u - s);
    return RiemannFlux{m, m * u + eos.pressure(rho), true};
  };
  const auto side = [&](RiemannState k) {
    const Real m = k.rho * (k.u - s);
    return RiemannFlux{m, m * k.u + eos.pressure(k.rho), true};
  };
  const Real k = 2.0 / (gamma + 1.0);
  // Left wave: head u_L - c_L, tail u* - c*.
  const Real head_l = l.u - c_l, tail_l = u_star - c_star;
  if (c_star <= c_l) {
    if (s <= head_l) return side(l);
    if (s < tail_l) {
      const Real c = k * (c_l + 0.5 * gm1 * (l.u - s));
      return state(c, s + c);
    }
  } else if (s < 0.5 * (head_l + tail_l)) {
    return side(l);
  }
  // Right wave: tail u* + c*, head u_R + c_R.
  const Real head_r = r.u + c_r, tail_r = u_star + c_star;
  if (c_star <= c_r) {
    if (s >= head_r) return side(r);
    if (s > tail_r) {
      const Real c = k * (c_r - 0.5 * gm1 * (r.u - s));
      return state(c, s - c);
    }
  } else if (s > 0.5 * (head_r + tail_r)) {
    return side(r);
  }
  return state(c_star, u_star);
}

template <AcousticVariant V>
class Linearized final : public RiemannSolver {
 public:
  explicit Linearized(const Tait& eos) : RiemannSolver(eos) {}
  [[nodiscard]] RiemannAccuracy accuracy() const override { return RiemannAccuracy::second_order; }
  /// Beyond the vacuum threshold the HLL flux, ok = true (docs/theory.md §4.2): a grid-scale
  /// jump between two cells of a strong rarefaction fan can pass the threshold while the flow
  /// itself is far from cavitation (u = -+400 m/s, rho* = 556); the run then stops only when
  /// a density really falls below Tait::vacuum_density().
  [[nodiscard]] bool runs_through_vacuum() const override { return true; }

  RiemannResult solve(const RiemannBatch& b) const override {
    // Water's gamma = 7 with the powers fixed at compile time; any other gamma through
    // Tait (same results: TaitFixed does the same products).
    if (eos_.gamma == 7.0) return solve_batch(TaitFixed<7>(eos_), b);
    if (eos_.newton_gamma()) return solve_batch(Tait(eos_), b);
    // A fractional gamma: rho(p_E) by pow (Tait::density_near), one interface at a time.
    const Tait eos = eos_;
    return solve_pointwise(b, [eos](RiemannState l, RiemannState r, Real s) { return flux_of(eos, l, r, s); });
  }

  [[nodiscard]] RiemannFlux flux(RiemannState l, RiemannState r, Real s) const { return flux_of(eos_, l, r, s); }

 private:
  /// Acoustic star state (u_E, p_E) from both states, their pressures and sound speeds.
  /// (Plain numbers, no RiemannState: structs in a simd loop block its vectorisation.)
  static void star(Real rho_l, Real u_l, Real rho_r, Real u_r, Real p_l, Real p_r, Real c_l, Real c_r,
                   Real& u_e, Real& p_e) {
    const Real du = u_r - u_l;
    if constexpr (V == AcousticVariant::averaged) {
      const Real z = 0.25 * (rho_l + rho_r) * (c_l + c_r);
      u_e = 0.5 * (u_l + u_r) - (p_r - p_l) / (2.0 * z);
      p_e = 0.5 * (p_l + p_r) - 0.5 * z * du;
    } else {
      const Real z_l = rho_l * c_l, z_r = rho_r * c_r;
      const Real inv = 1.0 / (z_l + z_r);
      u_e = (z_l * u_l + z_r * u_r + p_l - p_r) * inv;
      p_e = (z_r * p_l + z_l * p_r - z_l * z_r * du) * inv;
    }
  }

  /// The batch in two passes. The first is the whole solver without branches: both wave
  /// selections computed and blended, rho(p_E) by Tait::newton_min_steps Newton steps,
  /// so the compiler vectorises it (two interfaces per instruction with SSE2, four with
  /// AVX2: PELTON_SIMD_CLONES). An
  /// interface it cannot settle (no star state beyond vacuum, a Newton iteration that
  /// needs more steps: a strong wave) gets a NaN mass flux, and the second pass
  /// recomputes those with the pointwise flux_of(), whose first steps are the same
  /// operations: the batch equals flux() bit for bit.
  template <class Eos>
  PELTON_SIMD_CLONES static RiemannResult solve_batch(const Eos eos, const RiemannBatch& b) {
    const std::size_t n = b.n;
    const Real* __restrict rho_l = b.rho_l;
    const Real* __restrict u_l = b.u_l;
    const Real* __restrict rho_r = b.rho_r;
    const Real* __restrict u_r = b.u_r;
    const Real* __restrict s = b.s;
    Real* __restrict mass = b.mass_flux;
    Real* __restrict momentum = b.momentum_flux;
    const Real B = eos.B(), rho0 = eos.rho0;
    const Real gamma = eos.gamma;
    const unsigned g = static_cast<unsigned>(gamma);
    const Real inv_g = 1.0 / static_cast<Real>(g);
    const Real unsettled = std::numeric_limits<Real>::quiet_NaN();
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i) {
      const Real rl = rho_l[i], ul = u_l[i], rr = rho_r[i], ur = u_r[i], si = s[i];
      const Real p_l = eos.pressure(rl), p_r = eos.pressure(rr);
      const Real c_l = eos.sound_speed(rl), c_r = eos.sound_speed(rr);
      Real u_e, p_e;
      star(rl, ul, rr, ur, p_l, p_r, c_l, c_r, u_e, p_e);
      const bool left = si < ul - c_l;
      // Bitwise & and | below: every comparison is evaluated, so there is no branch
      // (a short-circuit would make later comparisons conditional, and GCC does not
      // speculate floating-point comparisons, which may trap, out of a branch).
      const bool right = !left & (si > ur + c_r);
      const Real y = p_e / B + 1.0;
      Real z = Tait::density_taylor(gamma, rl, p_l, c_l, p_e) / rho0;
      bool positive = z > 0;
      static_assert(Tait::newton_min_steps == 2, "the steps below are written out");
      Real dz = eos.newton_step(z, g, y, inv_g);
      z -= dz;
      positive = positive & (z > 0);
      dz = eos.newton_step(z, g, y, inv_g);
      z -= dz;
      const bool solvable = !beyond_vacuum(ul, ur, c_l, c_r, gamma);  // else vacuum on every ray
      const bool settled =
          solvable &
          (left | right |
           ((p_e > -strong_rarefaction_start * B) & (y > 0) & positive & Tait::newton_converged(dz, z)));
      // Two-way selects of values computed above: GCC if-converts those into blends.
      const Real rho_e = rho0 * z;
      const Real rho_o = right ? rr : rho_e, u_o = right ? ur : u_e, p_o = right ? p_r : p_e;
      const Real rho = left ? rl : rho_o, u = left ? ul : u_o, p = left ? p_l : p_o;
      const Real m = rho * (u - si);
      mass[i] = settled ? m : unsettled;
      momentum[i] = m * u + p;
    }
    RiemannResult res;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isnan(mass[i])) continue;
      const RiemannFlux f = flux_of(eos, RiemannState{rho_l[i], u_l[i]}, RiemannState{rho_r[i], u_r[i]}, s[i]);
      mass[i] = f.mass;
      momentum[i] = f.momentum;
      if (!f.ok && res.ok()) res.failed = i;
    }
    return res;
  }

  template <class Eos>
  [[nodiscard]] static RiemannFlux flux_of(const Eos& eos, RiemannState l, RiemannState r, Real s) {
    const Real p_l = eos.pressure(l.rho), p_r = eos.pressure(r.rho);
    const Real c_l = eos.sound_speed(l.rho), c_r = eos.sound_speed(r.rho);
    // At and beyond the vacuum threshold no state exists: the positive HLL flux
    // (riemann.hpp, "Vacuum").
    if (beyond_vacuum(l.u, r.u, c_l, c_r, eos.gamma)) return hll_flux(eos, l, r, s);
    Real u_e, p_e;
    star(l.rho, l.u, r.rho, r.u, p_l, p_r, c_l, c_r, u_e, p_e);
    // Wave selection on the ray x/t = s: outside the acoustic fan the upwind state.
    if (s < l.u - c_l) {
      const Real m = l.rho * (l.u - s);
      return {m, m * l.u + p_l, true};
    }
    if (s > r.u + c_r) {
      const Real m = r.rho * (r.u - s);
      return {m, m * r.u + p_r, true};
    }
    // Strong rarefactions: the acoustic star pressure has no floor (below -B no state
    // exists, from 43 % of the vacuum threshold on); blend into the two-rarefaction solution.
    const Real start = -strong_rarefaction_start * eos.B();
    if (std::isnan(p_e)) return vacuum_flux(eos);  // invalid data: not solved
    if (!(p_e > start)) {
      const RiemannFlux tr = two_rarefaction_flux(eos, l, r, c_l, c_r, s);
      const Real a = std::min<Real>(1.0, (start - p_e) / (strong_rarefaction_start * eos.B()));
      if (!(a < 1.0)) return tr;  // also NaN data
      const Real rho_a = eos.density_near(p_e, Tait::density_taylor(eos.gamma, l.rho, p_l, c_l, p_e));
      const Real m_a = rho_a * (u_e - s);
      return {(1.0 - a) * m_a + a * tr.mass, (1.0 - a) * (m_a * u_e + p_e) + a * tr.momentum, true};
    }
    // The EOS expanded about the left state to second order is close to rho(p_e) (third
    // order in p_e - p_l): a good start for the Newton iteration that replaces a pow.
    const Real rho_e = eos.density_near(p_e, Tait::density_taylor(eos.gamma, l.rho, p_l, c_l, p_e));
    const Real m = rho_e * (u_e - s);
    return {m, m * u_e + p_e, true};
  }
};

}  // namespace pelton::riemann
