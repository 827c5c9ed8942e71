#pragma once
// Helpers of the FV tests: a hand-built Context, a test-local Riemann solver (so that the
// numerics tests do not depend on the Riemann plugins), a run loop over pelton::Integrator
// and error norms against exact solutions.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "fv_domain.hpp"
#include "pelton/domain.hpp"
#include "pelton/exact.hpp"
#include "pelton/integrator.hpp"

namespace fvtest {

using pelton::Real;

inline pelton::Tait water() { return pelton::Tait{1000.0, 1450.0, 7.0}; }

/// Rusanov (local Lax-Friedrichs) flux in the frame of the interface: consistent, mirror
/// symmetric and positive, which is all the conservation and convergence tests need.
/// For gamma = 7 the EOS powers are multiplications (cheap enough for the throughput test).
class Rusanov final : public pelton::PointwiseRiemann<Rusanov> {
 public:
  explicit Rusanov(const pelton::Tait& eos)
      : PointwiseRiemann(eos), seven_(eos.gamma == 7.0), inv_rho0_(1.0 / eos.rho0), B_(eos.B()) {}
  [[nodiscard]] pelton::RiemannFlux flux(pelton::RiemannState L, pelton::RiemannState R, Real s) const {
    Real cl, cr, pl, pr;
    eos(L.rho, cl, pl);
    eos(R.rho, cr, pr);
    const Real ml = L.rho * (L.u - s), mr = R.rho * (R.u - s);
    const Real a = std::max(std::abs(L.u - s) + cl, std::abs(R.u - s) + cr);
    pelton::RiemannFlux f;
    f.mass = 0.5 * (ml + mr) - 0.5 * a * (R.rho - L.rho);
    f.momentum = 0.5 * (ml * L.u + pl + mr * R.u + pr) - 0.5 * a * (R.rho * R.u - L.rho * L.u);
    f.ok = L.rho > 0 && R.rho > 0;
    return f;
  }

 private:
  void eos(Real rho, Real& c, Real& p) const {
    if (seven_) {
      const Real r = rho * inv_rho0_, r3 = r * r * r;
      c = eos_.c0 * r3;
      p = B_ * (r3 * r3 * r - 1.0);
    } else {
      c = eos_.sound_speed(rho);
      p = eos_.pressure(rho);
    }
  }
  bool seven_;
  Real inv_rho0_, B_;
};

/// Builds a 1D context on [lo, hi] with the same boundary type on both faces.
inline pelton::Context context(pelton::BoundaryType type, pelton::InitialState init, Real lo = 0.0,
                               Real hi = 1.0) {
  pelton::Context ctx;
  ctx.dim = 1;
  ctx.eos = water();
  ctx.bounds.lower = {lo, 0, 0};
  ctx.bounds.upper = {hi, 0, 0};
  for (auto& b : ctx.boundaries) b.type = type;
  ctx.initial = std::move(init);
  ctx.domain_name = "fv";
  return ctx;
}

inline pelton::InitialState riemann_initial(Real x0, pelton::RiemannState left, pelton::RiemannState right) {
  return [=](const Real* x, Real& rho, Real* v) {
    const auto& s = x[0] < x0 ? left : right;
    rho = s.rho;
    v[0] = s.u;
  };
}

inline pelton::InitialState simple_wave_initial(const pelton::PeriodicSimpleWave& w) {
  return [w](const Real* x, Real& rho, Real* v) {
    const auto s = w.sample(x[0], 0.0);
    rho = s.rho;
    v[0] = s.u;
  };
}

inline std::shared_ptr<const pelton::RiemannSolver> rusanov() { return std::make_shared<Rusanov>(water()); }

inline std::unique_ptr<pelton::fv::FvDomain> make_domain(std::size_t cells, const pelton::Context& ctx,
                                                         pelton::Limiter lim = pelton::Limiter::minmod,
                                                         Real stretching = 1.0,
                                                         std::shared_ptr<const pelton::RiemannSolver> rs = {},
                                                         std::optional<std::pair<Real, Real>> region = {}) {
  pelton::fv::FvConfig cfg;
  cfg.cells = {cells, 1, 1};
  if (region) {
    pelton::Box b = ctx.bounds;
    b.lower[0] = region->first;
    b.upper[0] = region->second;
    cfg.region = b;
  }
  cfg.stretching = {stretching, stretching, stretching};
  cfg.limiter = lim;
  return std::make_unique<pelton::fv::FvDomain>(cfg, ctx, rs ? std::move(rs) : rusanov());
}

/// A context on the box [lower, upper] in `dim` dimensions with boundary type faces[f] on
/// face f (2d lower, 2d + 1 upper of axis d).
inline pelton::Context box_context(int dim, std::array<Real, 3> lower, std::array<Real, 3> upper,
                                   std::array<pelton::BoundaryType, 6> faces, pelton::InitialState init) {
  pelton::Context ctx;
  ctx.dim = dim;
  ctx.eos = water();
  ctx.bounds.lower = lower;
  ctx.bounds.upper = upper;
  for (std::size_t f = 0; f < 6; ++f) ctx.boundaries[f].type = faces[f];
  ctx.initial = std::move(init);
  ctx.domain_name = "fv";
  return ctx;
}

/// The same boundary type on every face.
inline std::array<pelton::BoundaryType, 6> all_faces(pelton::BoundaryType t) { return {t, t, t, t, t, t}; }

inline std::unique_ptr<pelton::fv::FvDomain> make_block(std::array<std::size_t, 3> cells, const pelton::Context& ctx,
                                                        pelton::Limiter lim = pelton::Limiter::minmod,
                                                        std::array<Real, 3> stretching = {1.0, 1.0, 1.0},
                                                        std::optional<pelton::Box> region = {},
                                                        std::shared_ptr<const pelton::RiemannSolver> rs = {}) {
  pelton::fv::FvConfig cfg;
  cfg.cells = cells;
  cfg.region = region;
  cfg.stretching = stretching;
  cfg.limiter = lim;
  return std::make_unique<pelton::fv::FvDomain>(cfg, ctx, rs ? std::move(rs) : rusanov());
}

/// One step of `d` with the given dt (no stable_dt): for comparisons at equal steps.
inline std::optional<pelton::StepFailure> step(pelton::Integrator& integ, pelton::Domain& d, Real t, Real dt) {
  pelton::Domain* doms[] = {&d};
  const std::string names[] = {"fv"};
  return integ.step(doms, names, t, dt);
}

struct RunStats {
  std::size_t steps = 0;
  std::optional<pelton::StepFailure> failure;
};

/// Advances one domain to t_end with adaptive steps (the last one cut to land on t_end).
/// `after_step` (optional) sees the time after each step.
inline RunStats run(pelton::Domain& d, pelton::TimeScheme scheme, Real cfl, Real t_end,
                    const std::function<void(Real)>& after_step = {}) {
  pelton::Integrator integ(scheme);
  pelton::Domain* doms[] = {&d};
  const std::string names[] = {"fv"};
  RunStats st;
  Real t = 0;
  while (t < t_end) {
    Real dt = d.stable_dt(cfl);
    if (t + dt >= t_end * (1 - 1e-14)) dt = t_end - t;
    st.failure = integ.step(doms, names, t, dt);
    if (st.failure) return st;
    t = (t_end - t == dt) ? t_end : t + dt;
    ++st.steps;
    d.end_step(t);
    if (auto f = d.check()) {
      st.failure = pelton::StepFailure{"fv", *f};
      return st;
    }
    if (after_step) after_step(t);
    if (st.steps > 10000000) throw std::runtime_error("run: too many steps");
  }
  return st;
}

struct Norms {
  Real l1 = 0, linf = 0;
};

/// Volume-weighted error of the cell densities against a point reference at the centres.
inline Norms rho_error(const pelton::Domain& d, const std::function<Real(Real)>& exact) {
  const auto s = d.samples();
  Norms n;
  Real w = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Real e = std::abs(s.rho[i] - exact(s.x[i]));
    n.l1 += s.weight[i] * e;
    n.linf = std::max(n.linf, e);
    w += s.weight[i];
  }
  n.l1 /= w;
  return n;
}

/// Least-squares slope of log(error) against log(h): the observed order.
inline Real observed_order(const std::vector<Real>& h, const std::vector<Real>& err) {
  const std::size_t n = h.size();
  Real sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Real x = std::log(h[i]), y = std::log(err[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const Real dn = static_cast<Real>(n);
  return (dn * sxy - sx * sy) / (dn * sxx - sx * sx);
}

}  // namespace fvtest
