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
  bool ok = true;  ///< false: no physical solution (vacuum / cavitation)
};

/// Result of a batch: `failed == n` when every interface was solved.
struct RiemannResult {
  std::size_t failed = std::numeric_limits<std::size_t>::max();  ///< first failing index
  [[nodiscard]] bool ok() const { return failed == std::numeric_limits<std::size_t>::max(); }
};

class RiemannSolver {
 public:
  static constexpr Category category = Category::riemann;
  explicit RiemannSolver(const Tait& eos) : eos_(eos) {}
  virtual ~RiemannSolver() = default;
  /// Solve every interface of the batch. On an unsolvable interface (vacuum), fill the
  /// outputs of the others and report the first failing index.
  virtual RiemannResult solve(const RiemannBatch& batch) const = 0;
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

/// Physical (Euler) flux in a frame moving with normal velocity s.
inline RiemannFlux physical_flux(const Tait& eos, RiemannState q, Real s) {
  const Real m = q.rho * (q.u - s);
  return {m, m * q.u + eos.pressure(q.rho), true};
}

}  // namespace pelton
