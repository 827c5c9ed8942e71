#pragma once
// Test helpers for the SPH-ALE solver: small local kernel and Riemann solver (so that the
// solver's tests do not depend on other plugins), context construction, a time loop.
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/exact.hpp"
#include "pelton/integrator.hpp"
#include "sph_ale.hpp"

namespace sphtest {

using pelton::Real;

/// Wendland C2 (docs/theory.md §8.2).
class TestWendland final : public pelton::RadialKernel<TestWendland> {
 public:
  static constexpr Real radius = 2.0;
  [[nodiscard]] Real sigma(int dim) const {
    return dim == 1   ? 5.0 / 8.0
           : dim == 2 ? 7.0 / (4.0 * std::numbers::pi)
                      : 21.0 / (16.0 * std::numbers::pi);
  }
  [[nodiscard]] Real f(Real q, int dim) const {
    const Real t = 1.0 - 0.5 * q;
    if (t <= 0) return 0;
    return dim == 1 ? t * t * t * (1.5 * q + 1.0) : t * t * t * t * (2.0 * q + 1.0);
  }
  [[nodiscard]] Real dfdq(Real q, int dim) const {
    const Real t = 1.0 - 0.5 * q;
    if (t <= 0) return 0;
    return dim == 1 ? -3.0 * q * t * t : -5.0 * q * t * t * t;
  }
};

/// Averaged linearised (acoustic) solver with wave selection on the ray s; rho_E = rho(p_E).
class TestLinearized final : public pelton::PointwiseRiemann<TestLinearized> {
 public:
  using PointwiseRiemann::PointwiseRiemann;
  [[nodiscard]] pelton::RiemannFlux flux(pelton::RiemannState l, pelton::RiemannState r, Real s) const {
    const Real cl = eos_.sound_speed(l.rho), cr = eos_.sound_speed(r.rho);
    if (r.u - l.u >= 2.0 * (cl + cr) / (eos_.gamma - 1.0)) return {0, 0, false};
    if (s <= l.u - cl) return pelton::physical_flux(eos_, l, s);
    if (s >= r.u + cr) return pelton::physical_flux(eos_, r, s);
    const Real pl = eos_.pressure(l.rho), pr = eos_.pressure(r.rho);
    const Real rb = 0.5 * (l.rho + r.rho), cb = 0.5 * (cl + cr);
    const Real ue = 0.5 * (l.u + r.u) - (pr - pl) / (2.0 * rb * cb);
    const Real pe = 0.5 * (pl + pr) - 0.5 * rb * cb * (r.u - l.u);
    if (pe <= -eos_.B()) return {0, 0, false};
    const Real re = eos_.density(pe);
    const Real m = re * (ue - s);
    return {m, m * ue + pe, true};
  }
};

inline pelton::Tait water() { return pelton::Tait{1000.0, 1450.0, 7.0}; }

struct Problem {
  int dim = 1;
  std::array<Real, 3> lower{0, 0, 0};
  std::array<Real, 3> upper{1, 1, 1};
  std::array<pelton::BoundaryType, 6> faces{};  // wall
  pelton::InitialState initial;
  std::array<Real, 3> gravity{0, 0, 0};
};

inline pelton::Context make_context(const Problem& s) {
  pelton::Context ctx;
  ctx.dim = s.dim;
  ctx.eos = water();
  ctx.gravity = s.gravity;
  ctx.bounds.lower = s.lower;
  ctx.bounds.upper = s.upper;
  for (std::size_t f = 0; f < 6; ++f) ctx.boundaries[f].type = s.faces[f];
  ctx.initial = s.initial;
  ctx.domain_name = "sph";
  return ctx;
}

inline std::array<pelton::BoundaryType, 6> all(pelton::BoundaryType t) {
  std::array<pelton::BoundaryType, 6> a{};
  a.fill(t);
  return a;
}

/// Shock tube data of docs/theory.md §9.1, plus a uniform velocity u.
inline pelton::InitialState shock_tube(Real x0 = 0.5, Real u = 0.0) {
  return [x0, u](const Real* x, Real& rho, Real* v) {
    rho = x[0] < x0 ? 1100.0 : 1000.0;
    v[0] = u;
  };
}

template <int D>
std::shared_ptr<pelton::sph::SphAle<D>> make_domain(const pelton::Context& ctx,
                                                    const pelton::sph::Settings& s) {
  auto kernel = std::make_shared<TestWendland>();
  auto riemann = std::make_shared<TestLinearized>(ctx.eos);
  return std::make_shared<pelton::sph::SphAle<D>>(s, ctx, kernel, riemann);
}

/// Advances one domain to t_end with the adaptive step (last step shortened).
struct Runner {
  pelton::Domain* domain;
  Real cfl = 0.4;
  pelton::TimeScheme scheme = pelton::TimeScheme::ssp_rk2;
  Real t = 0;
  std::size_t steps = 0;

  std::optional<pelton::StepFailure> run_to(Real t_end, std::size_t max_steps = 1000000) {
    pelton::Integrator integ(scheme);
    pelton::Domain* doms[] = {domain};
    const std::string names[] = {"sph"};
    while (t < t_end * (1 - 1e-12) && steps < max_steps) {
      const Real dt = std::min(domain->stable_dt(cfl), t_end - t);
      if (auto f = integ.step(doms, names, t, dt)) return f;
      t += dt;
      ++steps;
      domain->end_step(t);
      if (auto f = domain->check()) return pelton::StepFailure{"sph", *f};
    }
    return std::nullopt;
  }
};

/// L1 error of rho against the exact shock-tube solution (volume weighted, normalised by
/// the total volume).
inline Real shock_tube_l1(const pelton::Samples& s, Real t, Real x0 = 0.5, Real u = 0.0) {
  const auto ex = pelton::ExactRiemann::solve(water(), {1100.0, u}, {1000.0, u});
  Real e = 0, wsum = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Real ref = ex->sample((s.x[i * s.dim] - x0) / t).rho;
    e += s.weight[i] * std::abs(s.rho[i] - ref);
    wsum += s.weight[i];
  }
  return e / wsum;
}

}  // namespace sphtest
