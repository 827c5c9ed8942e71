#pragma once
// Riemann solver interface: one virtual call per batch of interfaces.
//
// Every solver solves the *moving* 1D Riemann problem in the normal direction of an
// interface that moves with normal velocity s (the ALE interface velocity v0_ij . n for
// SPH-ALE pairs, 0 for fixed FV faces). Outputs are fluxes in the interface frame:
//     mass_flux     = rho_E (u_E - s)
//     momentum_flux = rho_E u_E (u_E - s) + p_E         (normal momentum, pressure included)
// where E is the state sampled on the ray x/t = s. For HLL-type solvers these are the
// frame-shifted approximate fluxes F - s U. Tangential momentum is upwinded by the caller
// with the sign of mass_flux.
// docs/theory.md §4.1 (paper eq. 4: F = F_E - v0 Phi); vacuum: §4.8.
//
// Vacuum: the one contract for an interface a solver cannot solve (RiemannFlux::ok,
// RiemannResult, RiemannSolver::solve and runs_through_vacuum() below refer to it).
//  - Threshold: u_R - u_L >= 2 (c_L + c_R) / (gamma - 1) (beyond_vacuum()). There even two
//    rarefactions down to rho = 0 cannot absorb the divergence: the exact solution has a
//    vacuum region, which the model (no vapour phase) does not have.
//  - An interface that is not solved is reported with ok = false and the outputs of
//    vacuum_flux(): mass flux 0, momentum flux -B, on every ray s. These are the fluxes of
//    the model's vacuum state itself (rho = 0, p(0) = -B), the limit of the exact flux as
//    u_R - u_L rises to the threshold (rho* -> 0, p* -> -B). Why these values: the callers
//    (sph-ale, fv) stop the run with a diagnostic when a batch fails, but the outputs
//    exist before they look (sph-ale adds its block's fluxes into dudt first; a failed
//    state is written and rolled back). So they must be finite (no NaN into sums, dumps or
//    a trapping FPU), fixed (the selftest compares them), and harmless: (0, -B) continues
//    the solution at the threshold instead of jumping (zero momentum flux would be a
//    pressure jump of B, 3e8 Pa in water), is no larger than fluxes returned just below
//    the threshold, and moves no mass.
//  - Every solver reports ok = false at and beyond the threshold, whatever the ray, unless
//    it declares runs_through_vacuum(): a flux that needs no sampled state there and keeps
//    the implied densities of a first-order update positive (hll, rusanov, roe; the
//    selftest checks it on these cases). It returns its flux with ok = true there, and the
//    domain stops once a density falls below Tait::vacuum_density().
//  - Below the threshold a solution exists: every solver solves it, up to 0.99 of the
//    threshold, with finite fluxes and positive implied densities (`pelton selftest`,
//    vacuum-threshold). An approximate star state that does not exist there (the acoustic
//    one reaches p = -B at 43 % of the threshold) is the solver's problem, not vacuum: the
//    linearized solver switches to the two-rarefaction solution (docs/theory.md §4.2).
#include <algorithm>
#include <cstddef>
#include <limits>
#include <string>

#include "pelton/eos.hpp"
#include "pelton/params.hpp"
#include "pelton/types.hpp"

namespace pelton {

/// Structure-of-arrays batch; all pointers have n entries.
struct RiemannBatch {
  std::size_t n = 0;
  const Real* rho_l = nullptr;
  const Real* u_l = nullptr;  ///< normal velocity of the left state
  const Real* rho_r = nullptr;
  const Real* u_r = nullptr;
  const Real* s = nullptr;  ///< normal velocity of the interface (sampling ray)
  Real* mass_flux = nullptr;
  Real* momentum_flux = nullptr;
};

/// One interface state, for pointwise solvers.
struct RiemannState {
  Real rho;
  Real u;
};
struct RiemannFlux {
  Real mass;
  Real momentum;
  /// false: not solved (see "Vacuum" above); then mass = 0 and momentum = -B (vacuum_flux()).
  bool ok = true;
};

/// Result of a batch: `failed` is the index of the first interface with ok = false, or
/// RiemannResult::none (SIZE_MAX, not n) when every interface was solved. The sentinel does
/// not depend on n, so the results of slices of a batch merge by offset and min
/// (solve_in_slices()).
struct RiemannResult {
  static constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  std::size_t failed = none;  ///< first failing index, or none
  [[nodiscard]] bool ok() const { return failed == none; }
};

/// u_R - u_L at or beyond the vacuum threshold 2 (c_L + c_R) / (gamma - 1) (the test of
/// ExactRiemann::solve, operation for operation).
[[nodiscard]] inline bool beyond_vacuum(Real u_l, Real u_r, Real c_l, Real c_r, Real gamma) {
  return u_r - u_l >= 2.0 * (c_l + c_r) / (gamma - 1.0);
}

/// The outputs of an interface that is not solved: the flux of the vacuum state
/// (rho = 0, p = -B), with ok = false. See "Vacuum" above for why.
template <class Eos>
[[nodiscard]] inline RiemannFlux vacuum_flux(const Eos& eos) {
  return {0.0, -eos.B(), false};
}

/// How close a solver's flux is to the exact (Godunov) flux on a weak wave of strength
/// eps = |rho_R - rho_L| / rho + |u_R - u_L| / c, on rays away from the acoustic ones
/// (|s - (u -+ c)| >= c/2): what `pelton selftest` (weak-waves-vs-exact) holds it to. The
/// errors are those of both fluxes, in units of rho c (mass) and rho c^2 (momentum).
enum class RiemannAccuracy {
  exact,         ///< the exact flux to round-off (exact)
  second_order,  ///< error O(eps^2): a linearised star state (linearized, roe, hll: two
                 ///< waves only, see hll.hpp; the two-rarefaction template is O(eps^3))
  first_order,   ///< error O(eps): one dissipation speed for both waves (rusanov)
};
[[nodiscard]] inline const char* to_string(RiemannAccuracy a) {
  switch (a) {
    case RiemannAccuracy::exact: return "exact";
    case RiemannAccuracy::second_order: return "second-order";
    case RiemannAccuracy::first_order: return "first-order";
  }
  return "?";
}

class RiemannSolver {
 public:
  static constexpr Category category = Category::riemann;
  explicit RiemannSolver(const Tait& eos) : eos_(eos) {}
  virtual ~RiemannSolver() = default;
  /// Solve every interface of the batch: fill the outputs of all n (those not solved with
  /// vacuum_flux()'s values) and return the index of the first one not solved, or
  /// RiemannResult::none. See "Vacuum" above.
  virtual RiemannResult solve(const RiemannBatch& batch) const = 0;
  /// The accuracy class the selftest judges the solver by. The default is the strictest:
  /// a solver that does not say is held to the exact flux; override it to claim less.
  [[nodiscard]] virtual RiemannAccuracy accuracy() const { return RiemannAccuracy::exact; }
  /// true: beyond the vacuum threshold the flux stays positive and is returned with
  /// ok = true (see "Vacuum" above); false (default): those interfaces are reported failed.
  [[nodiscard]] virtual bool runs_through_vacuum() const { return false; }
  [[nodiscard]] const Tait& eos() const { return eos_; }

 protected:
  Tait eos_;
};

/// The batched loop over a pointwise flux callable `flux(RiemannState, RiemannState, s)`.
/// Pass the callable by value with what it needs captured by value: the stores to the
/// flux arrays cannot alias those copies, so the compiler keeps the EOS constants in
/// registers instead of reloading them for every interface.
template <class Flux>
RiemannResult solve_pointwise(const RiemannBatch& b, const Flux flux) {
  RiemannResult r;
  const std::size_t n = b.n;
  const Real *rho_l = b.rho_l, *u_l = b.u_l, *rho_r = b.rho_r, *u_r = b.u_r, *s = b.s;
  Real* mass = b.mass_flux;
  Real* momentum = b.momentum_flux;
  for (std::size_t i = 0; i < n; ++i) {
    const RiemannFlux f = flux(RiemannState{rho_l[i], u_l[i]}, RiemannState{rho_r[i], u_r[i]}, s[i]);
    mass[i] = f.mass;
    momentum[i] = f.momentum;
    if (!f.ok && r.ok()) r.failed = i;
  }
  return r;
}

/// CRTP adaptor: write one inline pointwise function
///     RiemannFlux flux(RiemannState L, RiemannState R, Real s) const;
/// and get the batched loop (which the compiler can inline and vectorise).
template <class Derived>
class PointwiseRiemann : public RiemannSolver {
 public:
  using RiemannSolver::RiemannSolver;
  RiemannResult solve(const RiemannBatch& b) const final {
    const auto& self = static_cast<const Derived&>(*this);
    return solve_pointwise(b, [&self](RiemannState l, RiemannState r, Real s) { return self.flux(l, r, s); });
  }
};

/// HLL flux with Davis wave speeds in the frame moving with s (docs/theory.md §4.4): the
/// `hll` solver, and the positive flux other solvers fall back on where no sampled state
/// exists (beyond the vacuum threshold). A first-order update with it keeps densities
/// positive; clamping the speeds at 0 folds the supersonic cases into one formula.
template <class Eos>
[[nodiscard]] inline RiemannFlux hll_flux(const Eos& eos, RiemannState l, RiemannState r, Real s) {
  const Real c_l = eos.sound_speed(l.rho), c_r = eos.sound_speed(r.rho);
  // Frame shift: U is unchanged, F -> F - s U, wave speeds -> S - s.
  const Real m_l = l.rho * (l.u - s), m_r = r.rho * (r.u - s);
  const Real f_l = m_l * l.u + eos.pressure(l.rho);
  const Real f_r = m_r * r.u + eos.pressure(r.rho);
  // S_R - S_L > 0 always since c > 0.
  const Real sl = std::min(std::min(l.u - c_l, r.u - c_r) - s, 0.0);
  const Real sr = std::max(std::max(l.u + c_l, r.u + c_r) - s, 0.0);
  const Real inv = 1.0 / (sr - sl);
  const Real mass = (sr * m_l - sl * m_r + sl * sr * (r.rho - l.rho)) * inv;
  const Real momentum = (sr * f_l - sl * f_r + sl * sr * (r.rho * r.u - l.rho * l.u)) * inv;
  return {mass, momentum, true};
}

/// Physical (Euler) flux in a frame moving with normal velocity s.
inline RiemannFlux physical_flux(const Tait& eos, RiemannState q, Real s) {
  const Real m = q.rho * (q.u - s);
  return {m, m * q.u + eos.pressure(q.rho), true};
}

}  // namespace pelton
