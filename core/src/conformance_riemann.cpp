// Riemann solver contract (pelton::check_riemann): what every RiemannSolver must satisfy,
// whoever wrote it. Each check reports its measured numbers, so that a failure says by how
// much and where.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "pelton/conformance.hpp"
#include "pelton/exact.hpp"

namespace pelton {

namespace {

constexpr Real nan = std::numeric_limits<Real>::quiet_NaN();

struct Case {
  RiemannState l;
  RiemannState r;
  Real s;
  std::string label;
  /// For the positivity set: the solver must return ok (false for cases at or near vacuum).
  bool must_solve = true;
};

std::string describe(const Case& c) {
  return fmt::format("{} [L=({:.10g}, {:.10g}) R=({:.10g}, {:.10g}) s={:.10g}]", c.label, c.l.rho,
                     c.l.u, c.r.rho, c.r.u, c.s);
}

/// One interface through the batch interface (the only one a solver has).
RiemannFlux solve_one(const RiemannSolver& solver, RiemannState l, RiemannState r, Real s) {
  Real mass = nan, momentum = nan;
  RiemannBatch b;
  b.n = 1;
  b.rho_l = &l.rho;
  b.u_l = &l.u;
  b.rho_r = &r.rho;
  b.u_r = &r.u;
  b.s = &s;
  b.mass_flux = &mass;
  b.momentum_flux = &momentum;
  const RiemannResult res = solver.solve(b);
  return {mass, momentum, res.ok()};
}
RiemannFlux solve_one(const RiemannSolver& solver, const Case& c) {
  return solve_one(solver, c.l, c.r, c.s);
}

bool finite(const RiemannFlux& f) { return std::isfinite(f.mass) && std::isfinite(f.momentum); }

/// Relative difference with a floor on the denominator, for references that may be 0
/// (the mass flux through an interface moving with the fluid).
Real rel(Real a, Real b, Real floor) { return std::abs(a - b) / std::max(std::abs(b), floor); }

/// Floors of the relative errors: 1e-3 of the case's own flux scale (mass
/// rho (|u - s| + c), momentum B + |p| + rho (|u| + c)(|u - s| + c), largest of L and R),
/// so that a zero reference (fluid moving with the interface, p = 0 at rho0) does not
/// turn round-off of the GPa-sized intermediate terms into a large relative error.
struct Floors {
  Real mass, momentum;
};
Floors floors(const Tait& eos, const Case& c) {
  Floors f{0, 0};
  for (const RiemannState& k : {c.l, c.r}) {
    const Real a = eos.sound_speed(k.rho);
    const Real w = std::abs(k.u - c.s) + a;
    f.mass = std::max(f.mass, 1e-3 * k.rho * w);
    f.momentum = std::max(
        f.momentum, 1e-3 * (eos.B() + std::abs(eos.pressure(k.rho)) + k.rho * (std::abs(k.u) + a) * w));
  }
  return f;
}

/// Largest error seen and where (NaN counts as the worst).
struct Worst {
  Real err = 0;
  std::string where = "(every case exact)";
  void update(Real e, const std::string& w) {
    if (std::isnan(err)) return;
    if (std::isnan(e) || e > err) {
      err = e;
      where = w;
    }
  }
  [[nodiscard]] bool within(Real tol) const { return !std::isnan(err) && err <= tol; }
};

CheckResult run_check(const std::string& name, const std::function<CheckResult()>& body) {
  try {
    CheckResult r = body();
    r.check = name;
    return r;
  } catch (const std::exception& e) {
    return {name, false, fmt::format("threw: {}", e.what())};
  } catch (...) {
    return {name, false, "threw a non-standard exception"};
  }
}

/// Vacuum threshold of u_R - u_L for densities rho_l, rho_r (NUMERICS.md section 4).
Real vacuum_du(const Tait& eos, Real rho_l, Real rho_r) {
  return 2.0 * (eos.sound_speed(rho_l) + eos.sound_speed(rho_r)) / (eos.gamma - 1.0);
}

/// Left/right states of the general cases used by the symmetry checks.
std::vector<Case> general_states(const Tait& eos) {
  const Real r0 = eos.rho0;
  const Real dv = vacuum_du(eos, r0, r0);
  return {
      {{1.1 * r0, 0.0}, {r0, 0.0}, 0, "seed shock tube"},
      {{1.1 * r0, 30.0}, {r0, -10.0}, 0, "moving shock tube"},
      {{r0, 200.0}, {r0, -200.0}, 0, "collision +-200 m/s"},
      {{1.1 * r0, 150.0}, {r0, -250.0}, 0, "asymmetric collision"},
      {{r0, -150.0}, {1.05 * r0, 100.0}, 0, "double rarefaction"},
      {{eos.density(1e9), 0.0}, {r0, 20.0}, 0, "1 GPa shock tube"},
      {{1.5 * r0, 0.0}, {r0, 0.0}, 0, "density ratio 1.5"},
      {{1.0001 * r0, 0.0}, {r0, 0.0}, 0, "weak wave"},
      {{r0, -0.45 * dv}, {r0, 0.45 * dv}, 0, "near cavitation (0.9 of vacuum du)"},
  };
}

/// Sampling rays for a case: fixed, the exact u*, and supersonic ones on both sides.
std::vector<Real> rays(const Tait& eos, const Case& c) {
  std::vector<Real> s = {0.0, 37.0, -210.0, 0.5 * (c.l.u + c.r.u), 1.2 * eos.c0, -1.4 * eos.c0,
                         3.0 * eos.c0};
  if (auto ex = ExactRiemann::solve(eos, c.l, c.r)) s.push_back(ex->u_star());
  return s;
}

std::vector<Case> with_rays(const Tait& eos, const std::vector<Case>& states) {
  std::vector<Case> out;
  for (const Case& c : states)
    for (Real s : rays(eos, c)) {
      Case k = c;
      k.s = s;
      out.push_back(k);
    }
  return out;
}

// ---- checks -------------------------------------------------------------------------------

CheckResult check_consistency(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  constexpr Real tol = 1e-12;
  Worst mass, momentum;
  int n = 0, not_ok = 0;
  std::string not_ok_where;
  for (Real rho : {eos.rho0, 0.97 * eos.rho0, 1.1 * eos.rho0, eos.density(1e9)})
    for (Real u : {0.0, 35.0, -120.0}) {
      const Real c = eos.sound_speed(rho);
      for (Real s : {u, 0.0, u + 0.5 * c, u - 0.5 * c, u + 1.5 * c, u - 1.5 * c, -300.0}) {
        const Case k{{rho, u}, {rho, u}, s, "equal states"};
        const RiemannFlux f = solve_one(solver, k);
        const RiemannFlux ref = physical_flux(eos, {rho, u}, s);
        const Floors fl = floors(eos, k);
        ++n;
        if (!f.ok) {
          ++not_ok;
          not_ok_where = describe(k);
        }
        mass.update(rel(f.mass, ref.mass, fl.mass), describe(k));
        momentum.update(rel(f.momentum, ref.momentum, fl.momentum), describe(k));
      }
    }
  const bool pass = not_ok == 0 && mass.within(tol) && momentum.within(tol);
  return {"", pass,
          fmt::format("{} cases vs physical_flux in the moving frame; max rel. error mass {:.3e} "
                      "at {}; momentum {:.3e} at {}; tol {:.0e} (floor 1e-3 x flux scale); "
                      "{} cases not ok{}",
                      n, mass.err, mass.where, momentum.err, momentum.where, tol, not_ok,
                      not_ok ? " (e.g. " + not_ok_where + ")" : "")};
}

CheckResult check_mirror(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  constexpr Real tol = 1e-12;
  Worst mass, momentum;
  int n = 0, mismatched_ok = 0;
  std::string ok_where;
  for (const Case& k : with_rays(eos, general_states(eos))) {
    const RiemannFlux f = solve_one(solver, k);
    const RiemannFlux g = solve_one(solver, {k.r.rho, -k.r.u}, {k.l.rho, -k.l.u}, -k.s);
    ++n;
    if (f.ok != g.ok) {
      ++mismatched_ok;
      ok_where = describe(k);
      continue;
    }
    if (!f.ok) continue;
    const Floors fl = floors(eos, k);
    mass.update(rel(-g.mass, f.mass, fl.mass), describe(k));
    momentum.update(rel(g.momentum, f.momentum, fl.momentum), describe(k));
  }
  const bool pass = mismatched_ok == 0 && mass.within(tol) && momentum.within(tol);
  return {"", pass,
          fmt::format("{} cases, mirrored (L,R,s) -> (R,L,-s) with velocities negated: max rel. "
                      "|m + m'| {:.3e} at {}; |M - M'| {:.3e} at {}; tol {:.0e}; ok status "
                      "differs in {} cases{}",
                      n, mass.err, mass.where, momentum.err, momentum.where, tol, mismatched_ok,
                      mismatched_ok ? " (e.g. " + ok_where + ")" : "")};
}

CheckResult check_galilean(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  // The shifted velocities are rounded, so allow a few hundred ulps.
  constexpr Real tol = 1e-10;
  Worst mass, momentum;
  int n = 0, mismatched_ok = 0;
  std::string ok_where;
  for (const Case& k : with_rays(eos, general_states(eos)))
    for (Real a : {150.0, -80.0}) {
      const RiemannFlux f = solve_one(solver, k);
      const RiemannFlux g =
          solve_one(solver, {k.l.rho, k.l.u + a}, {k.r.rho, k.r.u + a}, k.s + a);
      ++n;
      const std::string where = fmt::format("{} a={}", describe(k), a);
      if (f.ok != g.ok) {
        ++mismatched_ok;
        ok_where = where;
        continue;
      }
      if (!f.ok) continue;
      const Floors fl = floors(eos, k);
      mass.update(rel(g.mass, f.mass, fl.mass), where);
      momentum.update(rel(g.momentum, f.momentum + a * f.mass, fl.momentum), where);
    }
  const bool pass = mismatched_ok == 0 && mass.within(tol) && momentum.within(tol);
  return {"", pass,
          fmt::format("{} cases, u_L, u_R, s shifted by a: max rel. |m' - m| {:.3e} at {}; "
                      "|M' - (M + a m)| {:.3e} at {}; tol {:.0e}; ok status differs in {} "
                      "cases{}",
                      n, mass.err, mass.where, momentum.err, momentum.where, tol, mismatched_ok,
                      mismatched_ok ? " (e.g. " + ok_where + ")" : "")};
}

std::vector<Case> strong_cases(const Tait& eos) {
  const Real r0 = eos.rho0;
  const Real g1 = eos.density(1e9), g3 = eos.density(3e9);
  const Real dv = vacuum_du(eos, r0, r0);
  const Real dva = vacuum_du(eos, 1.1 * r0, r0);
  std::vector<Case> states = {
      {{1.5 * r0, 0.0}, {r0, 0.0}, 0, "density ratio 1.5"},
      {{r0, 0.0}, {1.5 * r0, 0.0}, 0, "density ratio 1/1.5"},
      {{2.0 * r0, 0.0}, {r0, 0.0}, 0, "density ratio 2"},
      {{r0, 0.0}, {0.5 * r0, 0.0}, 0, "density ratio 2 into tension"},
      {{g1, 0.0}, {r0, 0.0}, 0, "1 GPa"},
      {{g3, 0.0}, {r0, 0.0}, 0, "3 GPa"},
      {{r0, 0.0}, {g3, -50.0}, 0, "3 GPa, reversed and moving"},
      {{r0, 200.0}, {r0, -200.0}, 0, "collision +-200 m/s"},
      {{1.1 * r0, 200.0}, {r0, -200.0}, 0, "collision +-200 m/s, density ratio 1.1"},
      {{g1, 200.0}, {r0, -200.0}, 0, "collision +-200 m/s at 1 GPa"},
      {{r0, -0.45 * dv}, {r0, 0.45 * dv}, 0, "rarefaction at 0.9 of vacuum du", false},
      {{r0, -0.495 * dv}, {r0, 0.495 * dv}, 0, "rarefaction at 0.99 of vacuum du", false},
      {{1.1 * r0, -0.3 * 0.95 * dva}, {r0, 0.7 * 0.95 * dva}, 0,
       "asymmetric rarefaction at 0.95 of vacuum du", false},
      {{r0, -0.6 * dv}, {r0, 0.6 * dv}, 0, "cavitating (1.2 of vacuum du)", false},
  };
  std::vector<Case> out;
  for (const Case& c : states) {
    std::vector<Real> s = {0.0,           0.5 * (c.l.u + c.r.u), 0.5 * eos.c0, -0.5 * eos.c0,
                           1.2 * eos.c0,  -1.2 * eos.c0,         2.5 * eos.c0, -2.5 * eos.c0};
    if (auto ex = ExactRiemann::solve(eos, c.l, c.r)) {
      s.push_back(ex->u_star());
      s.push_back(ex->left_head() + 1.0);
      s.push_back(ex->right_head() - 1.0);
    }
    for (Real v : s) {
      Case k = c;
      k.s = v;
      out.push_back(k);
    }
  }
  return out;
}

CheckResult check_positivity(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  int n = 0, n_ok = 0, non_finite = 0, unsolved = 0, negative = 0;
  std::string non_finite_where, unsolved_where, negative_where;
  Real min_ratio = std::numeric_limits<Real>::infinity();
  std::string min_where;
  for (const Case& k : strong_cases(eos)) {
    const RiemannFlux f = solve_one(solver, k);
    ++n;
    if (!finite(f)) {
      ++non_finite;
      non_finite_where = fmt::format("{} -> ({}, {})", describe(k), f.mass, f.momentum);
      continue;
    }
    if (!f.ok) {
      if (k.must_solve) {
        ++unsolved;
        unsolved_where = describe(k);
      }
      continue;
    }
    ++n_ok;
    // Implied densities: a first-order update with this flux at CFL 1/2 for the signal
    // speed Lambda (relative to the interface) is a convex combination of the side
    // densities and rho_L - (m - m_L)/Lambda, rho_R - (m_R - m)/Lambda (Einfeldt's
    // positivity argument; m_K = rho_K (u_K - s)). For the exact flux these are convex
    // combinations of the side state and an average of the positive solution. Lambda
    // bounds every wave speed: max |u_K - s| + c_K and the exact outermost waves.
    Real lambda = std::max(std::abs(k.l.u - k.s) + eos.sound_speed(k.l.rho),
                           std::abs(k.r.u - k.s) + eos.sound_speed(k.r.rho));
    if (auto ex = ExactRiemann::solve(eos, k.l, k.r))
      lambda = std::max({lambda, std::abs(ex->left_head() - k.s), std::abs(ex->right_head() - k.s)});
    auto check_side = [&](Real implied, Real base, const char* side) {
      const Real ratio = implied / base;
      const std::string where = fmt::format("{} ({} side: {:.6g})", describe(k), side, implied);
      if (!(implied > 0.0)) {
        ++negative;
        negative_where = where;
      }
      if (ratio < min_ratio || std::isnan(ratio)) {
        min_ratio = ratio;
        min_where = where;
      }
    };
    check_side(k.l.rho - (f.mass - k.l.rho * (k.l.u - k.s)) / lambda, k.l.rho, "left");
    check_side(k.r.rho - (k.r.rho * (k.r.u - k.s) - f.mass) / lambda, k.r.rho, "right");
  }
  const bool pass = non_finite == 0 && unsolved == 0 && negative == 0;
  return {"", pass,
          fmt::format("{} strong cases (density ratios 1.5 and 2, 1-3 GPa, +-200 m/s "
                      "collisions, rarefactions at 0.9-0.99 of vacuum, one cavitating), {} ok; "
                      "finite outputs required always, rho_K - (m - m_K)/Lambda > 0 on both "
                      "sides where ok, ok where not near vacuum; "
                      "non-finite outputs: {}{}; unsolved non-vacuum cases: {}{}; implied "
                      "interface density <= 0: {}{}; smallest implied density / side density "
                      "{:.4g} at {}",
                      n, n_ok, non_finite, non_finite ? " (" + non_finite_where + ")" : "",
                      unsolved, unsolved ? " (" + unsolved_where + ")" : "", negative,
                      negative ? " (" + negative_where + ")" : "", min_ratio, min_where)};
}

CheckResult check_batch(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  std::vector<Case> cases = strong_cases(eos);
  const std::vector<Case> general = with_rays(eos, general_states(eos));
  cases.insert(cases.end(), general.begin(), general.end());
  const std::size_t n = cases.size();
  std::vector<Real> rl(n), ul(n), rr(n), ur(n), s(n), m(n, nan), mom(n, nan);
  for (std::size_t i = 0; i < n; ++i) {
    rl[i] = cases[i].l.rho;
    ul[i] = cases[i].l.u;
    rr[i] = cases[i].r.rho;
    ur[i] = cases[i].r.u;
    s[i] = cases[i].s;
  }
  RiemannBatch b{n, rl.data(), ul.data(), rr.data(), ur.data(), s.data(), m.data(), mom.data()};
  const RiemannResult res = solver.solve(b);
  Worst diff;
  std::size_t first_failed = std::numeric_limits<std::size_t>::max();
  for (std::size_t i = 0; i < n; ++i) {
    const RiemannFlux f = solve_one(solver, cases[i]);
    if (!f.ok && first_failed == std::numeric_limits<std::size_t>::max()) first_failed = i;
    const Floors fl = floors(eos, cases[i]);
    diff.update(std::max(rel(m[i], f.mass, fl.mass), rel(mom[i], f.momentum, fl.momentum)),
                describe(cases[i]));
  }
  constexpr Real tol = 1e-14;
  const bool pass = diff.within(tol) && res.failed == first_failed;
  auto idx = [](std::size_t i) {
    return i == std::numeric_limits<std::size_t>::max() ? std::string("none") : std::to_string(i);
  };
  return {"", pass,
          fmt::format("one batch of {} interfaces vs one-interface calls: max rel. difference "
                      "{:.3e} at {} (tol {:.0e}); first failing index reported {}, expected {}",
                      n, diff.err, diff.where, tol, idx(res.failed), idx(first_failed))};
}

CheckResult check_weak_waves(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  constexpr Real tol = 1e-3;
  Worst momentum, mass;
  int n = 0, failed = 0;
  std::string failed_where;
  for (Real base : {eos.rho0, 1.05 * eos.rho0, eos.density(1e9)}) {
    const Real c = eos.sound_speed(base);
    const Real du = 1e-4 * c;  // the velocity jump of an acoustic wave of the same strength
    std::vector<Case> cases;
    for (Real u : {0.0, 20.0, -35.0}) {
      cases.push_back({{1.0001 * base, u}, {base, u}, u, "density ratio 1.0001, s = u"});
      cases.push_back({{base, u}, {1.0001 * base, u}, u, "density ratio 1/1.0001, s = u"});
      cases.push_back({{base, u - 0.5 * du}, {base, u + 0.5 * du}, u,
                       "velocity jump 1e-4 c (expansion), s = u"});
      cases.push_back({{base, u + 0.5 * du}, {base, u - 0.5 * du}, u,
                       "velocity jump 1e-4 c (compression), s = u"});
    }
    cases.push_back({{1.0001 * base, 0.0}, {base, 0.0}, 0.0, "density ratio 1.0001 at rest, s = 0"});
    cases.push_back({{base, -0.5 * du}, {base, 0.5 * du}, 0.0, "velocity jump 1e-4 c at rest, s = 0"});
    for (const Case& k : cases) {
      const auto ex = ExactRiemann::solve(eos, k.l, k.r);
      if (!ex) throw std::logic_error("weak-wave case without an exact solution: " + describe(k));
      const RiemannFlux ref = physical_flux(eos, ex->sample(k.s), k.s);
      const RiemannFlux f = solve_one(solver, k);
      ++n;
      if (!f.ok) {
        ++failed;
        failed_where = describe(k);
        continue;
      }
      momentum.update(rel(f.momentum, ref.momentum, 0.0), describe(k));
      mass.update(rel(f.mass, ref.mass, floors(eos, k).mass), describe(k));
    }
  }
  const bool pass = failed == 0 && momentum.within(tol);
  return {"", pass,
          fmt::format("{} weak waves (density ratio 1.0001 or velocity jump 1e-4 c; base "
                      "rho0, 1.05 rho0, 1 GPa; Lagrangian s = u and Eulerian at rest) vs the "
                      "exact flux: max rel. momentum error {:.3e} at {} (tol {:.0e}); max mass "
                      "error (not checked) {:.3e} at {}; not ok: {}{}",
                      n, momentum.err, momentum.where, tol, mass.err, mass.where, failed,
                      failed ? " (" + failed_where + ")" : "")};
}

// NUMERICS.md section 4, seed shock tube.
constexpr Real ref_rho_star = 1052.3324349;
constexpr Real ref_u_star = 80.0609390;
constexpr Real ref_p_star = 1.28891232e8;

bool is_seed_eos(const Tait& eos) {
  return eos.rho0 == 1000.0 && eos.c0 == 1450.0 && eos.gamma == 7.0;
}

CheckResult check_exact_reference(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  if (!is_seed_eos(eos))
    return {"", false,
            fmt::format("the reference needs rho0 = 1000, c0 = 1450, gamma = 7; the solver's "
                        "EOS is rho0 = {}, c0 = {}, gamma = {}",
                        eos.rho0, eos.c0, eos.gamma)};
  constexpr Real tol = 1e-7;
  const Real mass_scale = ref_rho_star * eos.sound_speed(ref_rho_star);
  const RiemannFlux f = solve_one(solver, {1100.0, 0.0}, {1000.0, 0.0}, ref_u_star);
  // Mirrored problem: star velocity -u*, same pressure.
  const RiemannFlux g = solve_one(solver, {1000.0, 0.0}, {1100.0, 0.0}, -ref_u_star);
  const Real em = std::max(std::abs(f.mass), std::abs(g.mass)) / mass_scale;
  const Real ep = std::max(rel(f.momentum, ref_p_star, 0.0), rel(g.momentum, ref_p_star, 0.0));
  const bool pass = f.ok && g.ok && em <= tol && ep <= tol;
  return {"", pass,
          fmt::format("seed shock tube (1100 | 1000, u = 0) sampled at s = u* = {}: mass flux "
                      "{:.6e} (|m| / (rho* c*) = {:.3e}), momentum flux {:.10e} vs p* = {:.8e} "
                      "(rel. {:.3e}); mirrored: mass {:.6e}, momentum {:.10e}; tol {:.0e}; ok {} {}",
                      ref_u_star, f.mass, em, f.momentum, ref_p_star, ep, g.mass, g.momentum, tol,
                      f.ok, g.ok)};
}

CheckResult check_exact_vacuum(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  const Real r0 = eos.rho0;
  const Real dv = vacuum_du(eos, r0, r0);
  const RiemannFlux cav = solve_one(solver, {r0, -0.55 * dv}, {r0, 0.55 * dv}, 0.0);
  const RiemannFlux at = solve_one(solver, {r0, -0.5 * dv}, {r0, 0.5 * dv}, 0.0);
  const RiemannFlux near = solve_one(solver, {r0, -0.495 * dv}, {r0, 0.495 * dv}, 0.0);
  const bool pass = !cav.ok && finite(cav) && !at.ok && finite(at) && near.ok && finite(near);
  return {"", pass,
          fmt::format("u_R - u_L = 1.1 x vacuum threshold {:.6g} m/s: ok = {}, fluxes ({}, {}); "
                      "exactly at the threshold: ok = {}, fluxes ({}, {}); at 0.99 of it: ok = {} "
                      "(expected false, false, true; all finite)",
                      dv, cav.ok, cav.mass, cav.momentum, at.ok, at.mass, at.momentum, near.ok)};
}

}  // namespace

std::vector<CheckResult> check_riemann(const RiemannSolver& solver, const std::string& name) {
  std::vector<CheckResult> out;
  out.push_back(run_check("consistency", [&] { return check_consistency(solver); }));
  out.push_back(run_check("mirror-symmetry", [&] { return check_mirror(solver); }));
  out.push_back(run_check("galilean-consistency", [&] { return check_galilean(solver); }));
  out.push_back(run_check("positivity", [&] { return check_positivity(solver); }));
  out.push_back(run_check("batch-consistency", [&] { return check_batch(solver); }));
  out.push_back(run_check("weak-waves-vs-exact", [&] { return check_weak_waves(solver); }));
  if (name == "exact") {
    out.push_back(run_check("exact-reference", [&] { return check_exact_reference(solver); }));
    out.push_back(run_check("exact-vacuum", [&] { return check_exact_vacuum(solver); }));
  }
  return out;
}

}  // namespace pelton
