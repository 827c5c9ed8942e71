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
#include <stdexcept>
#include <string>
#include <utility>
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

/// Vacuum threshold of u_R - u_L for densities rho_l, rho_r (docs/theory.md §4.8).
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
      {{r0, -0.45 * dv}, {r0, 0.45 * dv}, 0, "rarefaction at 0.9 of vacuum du"},
      {{r0, -0.495 * dv}, {r0, 0.495 * dv}, 0, "rarefaction at 0.99 of vacuum du"},
      {{1.1 * r0, -0.3 * 0.95 * dva}, {r0, 0.7 * 0.95 * dva}, 0,
       "asymmetric rarefaction at 0.95 of vacuum du"},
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

/// Implied interface densities of a flux, left and right: a first-order update with this
/// flux at CFL 1/2 for the signal speed Lambda (relative to the interface) is a convex
/// combination of the side densities and rho_L - (m - m_L)/Lambda, rho_R - (m_R - m)/Lambda
/// (Einfeldt's positivity argument; m_K = rho_K (u_K - s)). For the exact flux these are
/// convex combinations of the side state and an average of the positive solution. Lambda
/// bounds every wave speed: max |u_K - s| + c_K and the exact outermost waves.
std::pair<Real, Real> implied_densities(const Tait& eos, const Case& k, const RiemannFlux& f) {
  Real lambda = std::max(std::abs(k.l.u - k.s) + eos.sound_speed(k.l.rho),
                         std::abs(k.r.u - k.s) + eos.sound_speed(k.r.rho));
  if (auto ex = ExactRiemann::solve(eos, k.l, k.r))
    lambda = std::max({lambda, std::abs(ex->left_head() - k.s), std::abs(ex->right_head() - k.s)});
  return {k.l.rho - (f.mass - k.l.rho * (k.l.u - k.s)) / lambda,
          k.r.rho - (k.r.rho * (k.r.u - k.s) - f.mass) / lambda};
}

/// The outputs of an interface that is not solved (riemann.hpp, "Vacuum"): mass exactly 0,
/// momentum -B to 1e-12 (a plugin may compute B in another order).
bool is_vacuum_flux(const Tait& eos, const RiemannFlux& f) {
  return f.mass == 0.0 && std::abs(f.momentum + eos.B()) <= 1e-12 * eos.B();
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
    const auto [implied_l, implied_r] = implied_densities(eos, k, f);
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
    check_side(implied_l, k.l.rho, "left");
    check_side(implied_r, k.r.rho, "right");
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
  constexpr std::size_t none = RiemannResult::none;
  std::vector<Case> cases = strong_cases(eos);
  const std::vector<Case> general = with_rays(eos, general_states(eos));
  cases.insert(cases.end(), general.begin(), general.end());
  // A batch of the cases each solved on its own, whose result must be the sentinel.
  std::vector<Case> solved;
  for (const Case& k : cases)
    if (solve_one(solver, k).ok) solved.push_back(k);
  struct Arrays {
    std::vector<Real> rl, ul, rr, ur, s, m, mom;
    explicit Arrays(const std::vector<Case>& cs) {
      for (const Case& c : cs) {
        rl.push_back(c.l.rho);
        ul.push_back(c.l.u);
        rr.push_back(c.r.rho);
        ur.push_back(c.r.u);
        s.push_back(c.s);
      }
      m.assign(cs.size(), nan);
      mom.assign(cs.size(), nan);
    }
    RiemannResult solve(const RiemannSolver& sv) {
      return sv.solve({rl.size(), rl.data(), ul.data(), rr.data(), ur.data(), s.data(), m.data(), mom.data()});
    }
  };
  Arrays all(cases), good(solved);
  const RiemannResult res = all.solve(solver);
  const RiemannResult res_good = good.solve(solver);
  const RiemannResult res_empty = solver.solve(RiemannBatch{});
  Worst diff;
  std::size_t first_failed = none;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const RiemannFlux f = solve_one(solver, cases[i]);
    if (!f.ok && first_failed == none) first_failed = i;
    const Floors fl = floors(eos, cases[i]);
    diff.update(std::max(rel(all.m[i], f.mass, fl.mass), rel(all.mom[i], f.momentum, fl.momentum)),
                describe(cases[i]));
  }
  constexpr Real tol = 1e-14;
  const bool pass = diff.within(tol) && res.failed == first_failed && res_good.failed == none &&
                    res_good.ok() && res_empty.failed == none;
  auto idx = [](std::size_t i) { return i == none ? std::string("none") : std::to_string(i); };
  return {"", pass,
          fmt::format("one batch of {} interfaces vs one-interface calls: max rel. difference "
                      "{:.3e} at {} (tol {:.0e}); first failing index reported {}, expected {}; "
                      "batch of the {} solved ones reports {}, empty batch {} (expected none = "
                      "RiemannResult::none, not n)",
                      cases.size(), diff.err, diff.where, tol, idx(res.failed), idx(first_failed),
                      solved.size(), idx(res_good.failed), idx(res_empty.failed))};
}

// Weak waves: the errors a solver's accuracy class entitles it to. eps = |drho|/rho +
// |du|/c (rho, c the larger of the two sides); errors of both fluxes against the exact
// flux, in units of rho c (mass) and rho c^2 (momentum), the larger side's. Judged
// (measured maxima over the cases below, mass / momentum, default fluid):
//   exact         err <= 1e-12        exact 0 / 0 (the reference is the same ExactRiemann):
//                                     room for an independent exact solver's round-off
//   second order  err / eps^2 <= 2    hll 0.87 / 0.64, linearized (both variants) 0.25 /
//                                     0.51, roe 0.13 / 0.25, two-rarefaction template
//                                     6e-5 / 8e-5 (it is O(eps^3)): margin 2.3 over hll
//   first order   err / eps <= 1      rusanov 0.50 / 0.51: margin 2
// Two amplitudes, 1e-3 and 1e-4: a first-order error read as second order is 1e3 to 1e4
// times its tolerance, a second-order one read as exact 1e4 times, so a solver cannot
// pass a class stricter than its own. Rays are kept |s - (u -+ c)| >= c/2 away from the acoustic waves: inside a
// weak fan (width O(eps c)) any solver without the fan is O(eps) off, and Roe's entropy
// fix acts near the sonic rays.
struct AccuracyRule {
  int power;  ///< err is divided by eps^power
  Real tol;
};
AccuracyRule accuracy_rule(RiemannAccuracy a) {
  switch (a) {
    case RiemannAccuracy::exact: return {0, 1e-12};
    case RiemannAccuracy::second_order: return {2, 2.0};
    case RiemannAccuracy::first_order: return {1, 1.0};
  }
  return {0, 0.0};
}

CheckResult check_weak_waves(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  const RiemannAccuracy cls = solver.accuracy();
  const AccuracyRule rule = accuracy_rule(cls);
  const std::vector<Real> amplitudes = {1e-3, 1e-4};
  Worst mass, momentum;  // err / eps^power
  std::vector<Worst> raw_mass(amplitudes.size()), raw_momentum(amplitudes.size());  // err
  int n = 0, failed = 0;
  std::string failed_where;
  for (std::size_t ia = 0; ia < amplitudes.size(); ++ia) {
    const Real amp = amplitudes[ia];
    for (Real base : {eos.rho0, 1.05 * eos.rho0, eos.density(1e9)}) {
      const Real c = eos.sound_speed(base);
      const Real du = amp * c;  // the velocity jump of an acoustic wave of the same strength
      const std::string ratio = fmt::format("density ratio {}", 1.0 + amp);
      const std::string jump = fmt::format("velocity jump {:g} c", amp);
      for (Real u : {0.0, 20.0, -35.0}) {
        const std::vector<Case> shapes = {
            {{(1.0 + amp) * base, u}, {base, u}, 0, ratio},
            {{base, u}, {(1.0 + amp) * base, u}, 0, "inverse " + ratio},
            {{base, u - 0.5 * du}, {base, u + 0.5 * du}, 0, jump + " (expansion)"},
            {{base, u + 0.5 * du}, {base, u - 0.5 * du}, 0, jump + " (compression)"},
        };
        const std::vector<std::pair<Real, const char*>> rays = {
            {u, "s = u"},           {0.0, "s = 0"},           {u - 0.5 * c, "s = u - c/2"},
            {u + 0.5 * c, "s = u + c/2"}, {u - 1.5 * c, "s = u - 1.5 c"}, {u + 2.0 * c, "s = u + 2 c"}};
        for (const Case& shape : shapes)
          for (const auto& [ray, ray_name] : rays) {
            Case k = shape;
            k.s = ray;
            k.label = shape.label + ", " + ray_name;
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
            Real rho = 0, cs = 0;
            for (const RiemannState& q : {k.l, k.r}) {
              rho = std::max(rho, q.rho);
              cs = std::max(cs, eos.sound_speed(q.rho));
            }
            const Real eps = std::abs(k.r.rho - k.l.rho) / rho + std::abs(k.r.u - k.l.u) / cs;
            const Real em = std::abs(f.mass - ref.mass) / (rho * cs);
            const Real eM = std::abs(f.momentum - ref.momentum) / (rho * cs * cs);
            const Real scale = std::pow(eps, rule.power);
            raw_mass[ia].update(em, describe(k));
            raw_momentum[ia].update(eM, describe(k));
            mass.update(em / scale, describe(k));
            momentum.update(eM / scale, describe(k));
          }
      }
    }
  }
  const bool pass = failed == 0 && mass.within(rule.tol) && momentum.within(rule.tol);
  const char* measure = rule.power == 0 ? "err" : rule.power == 1 ? "err / eps" : "err / eps^2";
  std::string raw;
  for (std::size_t ia = 0; ia < amplitudes.size(); ++ia)
    raw += fmt::format("; at eps = {:.0e}: err mass {:.3e}, momentum {:.3e}", amplitudes[ia], raw_mass[ia].err,
                       raw_momentum[ia].err);
  return {"", pass,
          fmt::format("accuracy class {} (declared by accuracy()): {} <= {:g} for both fluxes; "
                      "{} weak waves (density ratio 1 + eps or velocity jump eps c, eps = 1e-3 "
                      "and 1e-4; base rho0, 1.05 rho0, 1 GPa; u = 0, 20, -35 m/s; rays s = u, 0, "
                      "u -+ c/2, u - 1.5 c, u + 2 c) vs the exact flux, err in units of rho c "
                      "(mass) and rho c^2 (momentum): max {} mass {:.3e} at {}; momentum {:.3e} "
                      "at {}{}; not ok: {}{}",
                      to_string(cls), measure, rule.tol, n, measure, mass.err, mass.where, momentum.err,
                      momentum.where, raw, failed, failed ? " (" + failed_where + ")" : "")};
}

// Beyond the vacuum threshold, on every ray: ok = false with vacuum_flux()'s values, or,
// for a solver that declares runs_through_vacuum(), ok = true with finite fluxes whose
// implied densities stay positive. Wherever a strong case (positivity's set) is not
// solved, the outputs must be the vacuum values too.
CheckResult check_vacuum(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  const Real r0 = eos.rho0, g1 = eos.density(1e9);
  const Real dv = vacuum_du(eos, r0, r0), dva = vacuum_du(eos, 1.1 * r0, r0), dvg = vacuum_du(eos, g1, r0);
  const bool through = solver.runs_through_vacuum();
  const std::vector<Case> states = {
      {{r0, -0.525 * dv}, {r0, 0.525 * dv}, 0, "1.05 x vacuum du"},
      {{r0, -0.75 * dv}, {r0, 0.75 * dv}, 0, "1.5 x vacuum du"},
      {{1.1 * r0, -0.3 * 1.2 * dva}, {r0, 0.7 * 1.2 * dva}, 0, "asymmetric, 1.2 x vacuum du"},
      {{g1, -0.5 * 1.1 * dvg}, {r0, 0.5 * 1.1 * dvg}, 0, "1 GPa | rho0, 1.1 x vacuum du"},
      {{r0, 300.0 - 0.55 * dv}, {r0, 300.0 + 0.55 * dv}, 0, "1.1 x vacuum du, moving at 300 m/s"},
  };
  int n = 0, wrong_ok = 0, wrong_values = 0, non_finite = 0, negative = 0, n_failed = 0;
  std::string wrong_ok_where, wrong_values_where, non_finite_where, negative_where;
  auto values = [](const Case& k, const RiemannFlux& f) {
    return fmt::format("{} -> ok = {}, ({}, {})", describe(k), f.ok, f.mass, f.momentum);
  };
  auto check_failed = [&](const Case& k, const RiemannFlux& f) {
    ++n_failed;
    if (!is_vacuum_flux(eos, f)) {
      ++wrong_values;
      wrong_values_where = values(k, f);
    }
  };
  for (const Case& c : states)
    for (Real ray : {0.0, 0.5 * (c.l.u + c.r.u), 0.5 * eos.c0, -0.5 * eos.c0, -2.5 * eos.c0, 2.5 * eos.c0}) {
      Case k = c;
      k.s = ray;
      const RiemannFlux f = solve_one(solver, k);
      ++n;
      if (!finite(f)) {
        ++non_finite;
        non_finite_where = values(k, f);
      }
      if (f.ok != through) {
        ++wrong_ok;
        wrong_ok_where = values(k, f);
      }
      if (!f.ok) {
        check_failed(k, f);
      } else if (through) {
        const auto [il, ir] = implied_densities(eos, k, f);
        if (!(il > 0.0) || !(ir > 0.0)) {
          ++negative;
          negative_where = fmt::format("{} (implied densities {:.6g}, {:.6g})", describe(k), il, ir);
        }
      }
    }
  int n_strong = 0;
  for (const Case& k : strong_cases(eos)) {
    const RiemannFlux f = solve_one(solver, k);
    ++n_strong;
    if (!f.ok) check_failed(k, f);
  }
  const bool pass = wrong_ok == 0 && wrong_values == 0 && non_finite == 0 && negative == 0;
  return {"", pass,
          fmt::format("{} cases beyond the vacuum threshold u_R - u_L >= 2 (c_L + c_R)/(gamma - 1) "
                      "(1.05-1.5 x, rho0 to 1 GPa, moving; rays 0, mean u, -+c0/2, -+2.5 c0): "
                      "runs_through_vacuum() = {}, so ok = {} required there{}; every interface "
                      "not solved (among these and {} strong cases: {}) must give mass 0, "
                      "momentum -B = {:.6g}; wrong ok: {}{}; other values: {}{}; non-finite: {}{}{}",
                      n, through, through, through ? " with positive implied densities" : "", n_strong,
                      n_failed, -eos.B(), wrong_ok, wrong_ok ? " (" + wrong_ok_where + ")" : "", wrong_values,
                      wrong_values ? " (" + wrong_values_where + ")" : "", non_finite,
                      non_finite ? " (" + non_finite_where + ")" : "",
                      through ? fmt::format("; implied density <= 0: {}{}", negative,
                                            negative ? " (" + negative_where + ")" : "")
                              : std::string())};
}

// Below the vacuum threshold a solution exists (the exact solver finds it): every solver
// must solve it, up to 1 % below the threshold, with finite fluxes whose implied densities
// stay positive (riemann.hpp, "Vacuum"). A solver that reports vacuum earlier stops runs
// whose physics has no problem (the acoustic star pressure alone reaches -B at 43 % of the
// threshold). The message states where each solver first fails, found by bisection.
CheckResult check_vacuum_threshold(const RiemannSolver& solver) {
  const Tait& eos = solver.eos();
  const Real r0 = eos.rho0, g1 = eos.density(1e9);
  struct Base {
    RiemannState l, r;
    Real left_share;  ///< the part of du taken off u_L (the rest is added to u_R)
    Real shift;       ///< common velocity of both states
    const char* name;
  };
  const std::vector<Base> bases = {
      {{r0, 0}, {r0, 0}, 0.5, 0.0, "rho0 | rho0"},
      {{1.1 * r0, 0}, {r0, 0}, 0.3, 0.0, "1.1 rho0 | rho0, asymmetric"},
      {{g1, 0}, {r0, 0}, 0.5, 0.0, "1 GPa | rho0"},
      {{r0, 0}, {r0, 0}, 0.5, 300.0, "rho0 | rho0 moving at 300 m/s"},
  };
  const std::vector<Real> fractions = {0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.99};
  int n = 0, unsolved = 0, non_finite = 0, negative = 0;
  std::string unsolved_where, non_finite_where, negative_where, first_failures;
  const auto at = [&](const Base& b, Real f, Real ray) {
    const Real du = f * vacuum_du(eos, b.l.rho, b.r.rho);
    Case k{{b.l.rho, b.shift - b.left_share * du}, {b.r.rho, b.shift + (1 - b.left_share) * du}, ray, b.name};
    return k;
  };
  for (const Base& b : bases) {
    for (Real f : fractions)
      for (Real ray : {0.0, b.shift, b.shift + 0.5 * eos.c0, b.shift - 0.5 * eos.c0, b.shift + 2.5 * eos.c0}) {
        const Case k = at(b, f, ray);
        const RiemannFlux flux = solve_one(solver, k);
        ++n;
        const std::string where = fmt::format("{} at {:.2f} of vacuum du", describe(k), f);
        if (!finite(flux)) {
          ++non_finite;
          non_finite_where = where;
        } else if (!flux.ok) {
          ++unsolved;
          unsolved_where = where;
        } else {
          const auto [il, ir] = implied_densities(eos, k, flux);
          if (!(il > 0.0) || !(ir > 0.0)) {
            ++negative;
            negative_where = fmt::format("{} (implied densities {:.6g}, {:.6g})", where, il, ir);
          }
        }
      }
    // Where the solver first reports vacuum on the ray of the mean velocity (bisection in
    // the fraction of the threshold; runs_through_vacuum() solvers never do).
    Real lo = 0.0, hi = 1.5;
    if (solve_one(solver, at(b, hi, b.shift)).ok) {
      first_failures += fmt::format("{}{}: never", first_failures.empty() ? "" : "; ", b.name);
      continue;
    }
    for (int it = 0; it < 40; ++it) {
      const Real mid = 0.5 * (lo + hi);
      (solve_one(solver, at(b, mid, b.shift)).ok ? lo : hi) = mid;
    }
    first_failures += fmt::format("{}{}: {:.4f}", first_failures.empty() ? "" : "; ", b.name, hi);
  }
  const bool pass = unsolved == 0 && non_finite == 0 && negative == 0;
  return {"", pass,
          fmt::format("{} cases below the vacuum threshold (0.3-0.99 of it; rho0 to 1 GPa, asymmetric, moving; "
                      "rays 0, u, u -+ c0/2, u + 2.5 c0) must be solved with finite fluxes and positive implied "
                      "densities; unsolved: {}{}; non-finite: {}{}; implied density <= 0: {}{}; first vacuum "
                      "reported at (fraction of the exact threshold): {}",
                      n, unsolved, unsolved ? " (" + unsolved_where + ")" : "", non_finite,
                      non_finite ? " (" + non_finite_where + ")" : "", negative,
                      negative ? " (" + negative_where + ")" : "", first_failures)};
}

// docs/theory.md §9.1, seed shock tube.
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
  out.push_back(run_check("vacuum-contract", [&] { return check_vacuum(solver); }));
  out.push_back(run_check("vacuum-threshold", [&] { return check_vacuum_threshold(solver); }));
  if (name == "exact") {
    out.push_back(run_check("exact-reference", [&] { return check_exact_reference(solver); }));
    out.push_back(run_check("exact-vacuum", [&] { return check_exact_vacuum(solver); }));
  }
  return out;
}

}  // namespace pelton
