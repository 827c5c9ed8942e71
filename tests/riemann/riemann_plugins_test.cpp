// Riemann solver plugins (plugins/riemann/*), loaded as the solvers get them: through the
// registry with validated parameters. Each runs the conformance suite, plus the facts that
// are specific to it.
#include <gtest/gtest.h>

#include <limits>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "pelton/conformance.hpp"
#include "pelton/exact.hpp"
#include "pelton/registry.hpp"
#include "pelton/riemann.hpp"
#include "linearized/linearized.hpp"

namespace {

using pelton::Category;
using pelton::ExactRiemann;
using pelton::Real;
using pelton::RiemannFlux;
using pelton::RiemannSolver;
using pelton::RiemannState;
using pelton::Tait;

const Tait water{};
constexpr Real p_star_ref = 1.28891232e8;
constexpr Real u_star_ref = 80.0609390;

pelton::Registry& registry() {
  static pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

/// `params`: TOML keys of the solver's table besides `type` (empty: schema defaults).
std::shared_ptr<RiemannSolver> load(const std::string& name, const std::string& params = {},
                                    const Tait& eos = water) {
  pelton::Context ctx;
  ctx.eos = eos;
  if (params.empty()) {
    const auto& info = registry().info(Category::riemann, name);
    return registry().create<RiemannSolver>(pelton::Params::defaults(info.schema, name), ctx);
  }
  pelton::Schema outer;
  outer.component("riemann", Category::riemann, name, "solver under test");
  const auto p = pelton::Params::from_toml(
      fmt::format("riemann = {{ type = \"{}\", {} }}", name, params), outer, "test.toml", &registry());
  return registry().create<RiemannSolver>(p.sub("riemann"), ctx);
}

RiemannFlux flux(const RiemannSolver& solver, RiemannState l, RiemannState r, Real s) {
  Real m = std::nan(""), mom = std::nan("");
  const pelton::RiemannBatch b{1, &l.rho, &l.u, &r.rho, &r.u, &s, &m, &mom};
  const bool ok = solver.solve(b).ok();  // before reading m, mom (braced lists run left to right)
  return {m, mom, ok};
}

Real rel(Real a, Real b) { return std::abs(a - b) / std::abs(b); }

TEST(RiemannPlugins, RegistryProvidesEveryInTreeSolver) {
  const auto names = registry().names(Category::riemann);
  for (const char* n : {"exact", "hll", "linearized", "roe", "rusanov"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

TEST(RiemannPlugins, EverySchemaParameterIsDocumented) {
  for (const char* n : {"exact", "hll", "linearized", "roe", "rusanov"}) {
    const auto& info = registry().info(Category::riemann, n);
    EXPECT_FALSE(info.doc.empty()) << n;
    for (const auto& spec : info.schema.specs()) EXPECT_GT(spec.doc.size(), 40u) << n << "." << spec.name;
  }
}

struct Variant {
  std::string name, params;
};
void PrintTo(const Variant& v, std::ostream* os) { *os << v.name << (v.params.empty() ? "" : " " + v.params); }

class EveryRiemannSolver : public ::testing::TestWithParam<Variant> {};

TEST_P(EveryRiemannSolver, PassesEveryConformanceCheck) {
  const auto solver = load(GetParam().name, GetParam().params);
  ASSERT_TRUE(solver);
  const auto results = pelton::check_riemann(*solver, GetParam().name);
  EXPECT_EQ(results.size(), GetParam().name == "exact" ? 10u : 8u);
  for (const auto& r : results) {
    std::cout << "  " << (r.passed ? "PASS " : "FAIL ") << GetParam().name << " " << GetParam().params
              << " " << r.check << ": " << r.detail << "\n";
    EXPECT_TRUE(r.passed) << r.check << ": " << r.detail;
  }
}

INSTANTIATE_TEST_SUITE_P(Plugins, EveryRiemannSolver,
                         ::testing::Values(Variant{"linearized", ""},
                                           Variant{"linearized", "variant = \"impedance\""},
                                           Variant{"exact", ""}, Variant{"hll", ""},
                                           Variant{"rusanov", ""}, Variant{"roe", ""},
                                           Variant{"roe", "entropy_fix = 0.0"}),
                         [](const auto& param_info) {
                           const Variant& v = param_info.param;
                           return v.name + (v.params.empty() ? "" : "_variant") +
                                  std::to_string(param_info.index);
                         });

// ---- linearized ------------------------------------------------------------------------------

/// The star state of a star-state solver, recovered from its fluxes on two rays inside the
/// star region: m(s) = rho_E (u_E - s), M(s) = m u_E + p_E.
struct Star {
  Real rho, u, p;
};
Star star_from_fluxes(const RiemannSolver& solver, RiemannState l, RiemannState r) {
  const Real s1 = 0.0, s2 = 50.0;
  const RiemannFlux f1 = flux(solver, l, r, s1), f2 = flux(solver, l, r, s2);
  const Real rho = (f1.mass - f2.mass) / (s2 - s1);
  const Real u = s1 + f1.mass / rho;
  return {rho, u, f1.momentum - f1.mass * u};
}

TEST(LinearizedSolver, MissesSeedStarPressureByAboutTenPercent) {
  for (const char* params : {"variant = \"averaged\"", "variant = \"impedance\""}) {
    const auto solver = load("linearized", params);
    const Star e = star_from_fluxes(*solver, {1100.0, 0.0}, {1000.0, 0.0});
    const Real err = rel(e.p, p_star_ref);
    std::cout << "  linearized " << params << ": p_E = " << e.p << " (" << 100.0 * (e.p / p_star_ref - 1.0)
              << " % vs p*), u_E = " << e.u << ", rho_E = " << e.rho << "\n";
    EXPECT_GT(err, 0.05) << params;
    EXPECT_LT(err, 0.15) << params;
    // rho_E is the EOS density of p_E (the documented choice), not a linearised density.
    EXPECT_LT(rel(e.rho, water.density(e.p)), 1e-10) << params;
  }
  // The averaged variant's p_E is p_bar here (u_L = u_R): above p*; impedance weighting
  // leans to the softer right state: below.
  EXPECT_GT(star_from_fluxes(*load("linearized"), {1100.0, 0.0}, {1000.0, 0.0}).p, p_star_ref);
  EXPECT_LT(star_from_fluxes(*load("linearized", "variant = \"impedance\""), {1100.0, 0.0}, {1000.0, 0.0}).p,
            p_star_ref);
}

TEST(LinearizedSolver, SelectsTheUpwindStateOutsideTheAcousticFan) {
  const auto solver = load("linearized");
  const RiemannState l{1100.0, 10.0}, r{1000.0, -20.0};
  const Real head_l = l.u - water.sound_speed(l.rho), head_r = r.u + water.sound_speed(r.rho);
  for (Real s : {head_l - 1.0, head_l - 500.0}) {
    const RiemannFlux f = flux(*solver, l, r, s), ref = pelton::physical_flux(water, l, s);
    EXPECT_EQ(f.mass, ref.mass);
    EXPECT_EQ(f.momentum, ref.momentum);
  }
  for (Real s : {head_r + 1.0, head_r + 500.0}) {
    const RiemannFlux f = flux(*solver, l, r, s), ref = pelton::physical_flux(water, r, s);
    EXPECT_EQ(f.mass, ref.mass);
    EXPECT_EQ(f.momentum, ref.momentum);
  }
  // Inside the fan: the star state, whose mass flux is not the upwind one.
  EXPECT_NE(flux(*solver, l, r, head_l + 1.0).mass, pelton::physical_flux(water, l, head_l + 1.0).mass);
}

// The batch runs a vectorised branch-free pass (AVX2 clone on CPUs that have it) and
// recomputes the interfaces it cannot settle one at a time: strong waves whose density
// needs more Newton steps, supersonic rays, vacuum. Whatever path an interface takes, its
// fluxes must be the one-interface call's to the bit, and the failure index the first one.
TEST(LinearizedSolver, BatchEqualsOneInterfaceCallsBitForBitOnEveryPath) {
  std::mt19937_64 gen(2026);
  std::uniform_real_distribution<Real> unit(0.0, 1.0);
  for (const Real gamma : {7.0, 5.0, 7.15}) {  // TaitFixed<7>, Tait with powers, Tait with pow
    for (const char* variant : {"averaged", "impedance"}) {
      const auto solver = load("linearized", fmt::format("variant = \"{}\"", variant), Tait{1000.0, 1450.0, gamma});
      // 4099 interfaces (not a multiple of the vector width): a third weak (jumps below
      // 0.1 %), a third moderate (up to 3 %), a sixth strong (up to 60 %), the rest
      // near vacuum; rays anywhere from far left to far right of the fan.
      const std::size_t n = 4099, kInvalid = 3001;
      std::vector<Real> rl(n), ul(n), rr(n), ur(n), s(n), m(n), mom(n);
      for (std::size_t i = 0; i < n; ++i) {
        const Real amp = i % 6 < 2 ? 1e-3 : i % 6 < 4 ? 3e-2 : i % 6 == 4 ? 0.6 : 0.0;
        if (i % 6 == 5) {  // near vacuum: strong rarefaction
          rl[i] = rr[i] = 1000.0 * (0.995 + 0.01 * unit(gen));
          ul[i] = -1500.0 - 3000.0 * unit(gen);
          ur[i] = -ul[i];
        } else {
          rl[i] = 1000.0 * (1.0 + amp * (2.0 * unit(gen) - 1.0));
          rr[i] = 1000.0 * (1.0 + amp * (2.0 * unit(gen) - 1.0));
          ul[i] = 1450.0 * amp * (2.0 * unit(gen) - 1.0);
          ur[i] = 1450.0 * amp * (2.0 * unit(gen) - 1.0);
        }
        s[i] = (unit(gen) < 0.9 ? 100.0 : 4000.0) * (2.0 * unit(gen) - 1.0);
      }
      rl[kInvalid] = std::numeric_limits<Real>::quiet_NaN();  // invalid data: not solved
      const pelton::RiemannBatch b{n, rl.data(), ul.data(), rr.data(), ur.data(), s.data(), m.data(), mom.data()};
      const pelton::RiemannResult res = solver->solve(b);
      // Reference: the header's pointwise flux() (scalar code, the generic Tait), not the
      // plugin called with one interface, which would run the same vector pass.
      const Tait eos{1000.0, 1450.0, gamma};
      const auto pointwise = [&](RiemannState l, RiemannState r, Real ray) {
        using pelton::riemann::AcousticVariant;
        using pelton::riemann::Linearized;
        if (std::string(variant) == "averaged") return Linearized<AcousticVariant::averaged>(eos).flux(l, r, ray);
        return Linearized<AcousticVariant::impedance>(eos).flux(l, r, ray);
      };
      std::size_t first_failed = n, different = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const RiemannFlux f = pointwise({rl[i], ul[i]}, {rr[i], ur[i]}, s[i]);
        if (!f.ok && first_failed == n) first_failed = i;
        if (std::memcmp(&f.mass, &m[i], sizeof(Real)) != 0 || std::memcmp(&f.momentum, &mom[i], sizeof(Real)) != 0)
          ++different;
      }
      EXPECT_EQ(different, 0U) << "gamma " << gamma << ", " << variant;
      // Near vacuum and beyond the solver runs through (two-rarefaction, HLL); only the
      // invalid interface is not solved, and the batch reports it.
      EXPECT_EQ(first_failed, kInvalid) << "gamma " << gamma << ", " << variant;
      EXPECT_EQ(res.failed, kInvalid) << "gamma " << gamma << ", " << variant;
    }
  }
}

// ---- exact -----------------------------------------------------------------------------------

TEST(ExactSolver, FluxesAreTheExactSolutionSampledOnTheRay) {
  const auto solver = load("exact");
  const RiemannState l{1100.0, 0.0}, r{1000.0, 0.0};
  const auto ex = ExactRiemann::solve(water, l, r);
  ASSERT_TRUE(ex);
  for (Real s : {-2500.0, -1800.0, -1000.0, 0.0, u_star_ref, 1000.0, 1700.0}) {
    const RiemannFlux f = flux(*solver, l, r, s);
    const RiemannFlux ref = pelton::physical_flux(water, ex->sample(s), s);
    EXPECT_TRUE(f.ok);
    EXPECT_EQ(f.mass, ref.mass) << s;
    EXPECT_EQ(f.momentum, ref.momentum) << s;
  }
  const RiemannFlux at_star = flux(*solver, l, r, u_star_ref);
  EXPECT_LT(rel(at_star.momentum, p_star_ref), 1e-7) << at_star.momentum;
  EXPECT_LT(std::abs(at_star.mass), 1e-7 * 1052.3324349 * water.sound_speed(1052.3324349));
}

TEST(ExactSolver, ReportsVacuumInABatchWithFiniteOutputs) {
  const auto solver = load("exact");
  const Real v = 600.0;  // u_R - u_L = 1200 > 966.7 m/s
  const Real rl[] = {1100.0, 1000.0, 1000.0, 1000.0}, ul[] = {0.0, -v, 0.0, -v};
  const Real rr[] = {1000.0, 1000.0, 1000.0, 1000.0}, ur[] = {0.0, v, 0.0, v};
  const Real s[] = {0.0, 0.0, 0.0, 0.0};
  Real m[4], mom[4];
  const pelton::RiemannBatch b{4, rl, ul, rr, ur, s, m, mom};
  const pelton::RiemannResult res = solver->solve(b);
  EXPECT_FALSE(res.ok());
  EXPECT_EQ(res.failed, 1u);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(std::isfinite(m[i]) && std::isfinite(mom[i])) << i;
  EXPECT_EQ(mom[0], flux(*solver, {1100.0, 0.0}, {1000.0, 0.0}, 0.0).momentum);
  EXPECT_EQ(m[2], 0.0);  // equal states at rest at rho0: no flux
  EXPECT_NEAR(mom[2], 0.0, 1e-6);
}

// ---- hll, rusanov: positivity of a first-order update through cavitation -----------------

class PositiveSolver : public ::testing::TestWithParam<std::string> {};

TEST_P(PositiveSolver, FirstOrderUpdateStaysPositiveThroughACavitatingRarefaction) {
  const auto solver = load(GetParam());
  // u_R - u_L = 1200 m/s > 966.7 m/s: the exact solution has vacuum.
  ASSERT_FALSE(ExactRiemann::solve(water, {1000.0, -600.0}, {1000.0, 600.0}));
  const int n = 200;
  const Real dx = 1e-3;
  std::vector<Real> rho(n, 1000.0), mom(n);
  for (int i = 0; i < n; ++i) mom[i] = rho[i] * (i < n / 2 ? -600.0 : 600.0);
  std::vector<Real> rl(n + 1), ul(n + 1), rr(n + 1), ur(n + 1), s(n + 1, 0.0), fm(n + 1), fq(n + 1);
  Real min_rho = 1000.0;
  for (int step = 0; step < 150; ++step) {
    Real lambda = 0;
    for (int i = 0; i < n; ++i)
      lambda = std::max(lambda, std::abs(mom[i] / rho[i]) + water.sound_speed(rho[i]));
    const Real dt = 0.5 * dx / lambda;
    for (int f = 0; f <= n; ++f) {  // face f between cells f-1 and f; transmissive ends
      const int a = std::max(f - 1, 0), b = std::min(f, n - 1);
      rl[f] = rho[a];
      ul[f] = mom[a] / rho[a];
      rr[f] = rho[b];
      ur[f] = mom[b] / rho[b];
    }
    const pelton::RiemannBatch batch{static_cast<std::size_t>(n + 1), rl.data(), ul.data(), rr.data(),
                                     ur.data(), s.data(), fm.data(), fq.data()};
    ASSERT_TRUE(solver->solve(batch).ok()) << "step " << step;
    for (int i = 0; i < n; ++i) {
      rho[i] -= dt / dx * (fm[i + 1] - fm[i]);
      mom[i] -= dt / dx * (fq[i + 1] - fq[i]);
      ASSERT_TRUE(std::isfinite(rho[i]) && std::isfinite(mom[i])) << "step " << step << " cell " << i;
      ASSERT_GT(rho[i], 0.0) << "step " << step << " cell " << i;
      min_rho = std::min(min_rho, rho[i]);
    }
  }
  std::cout << "  " << GetParam() << ": smallest density through cavitation " << min_rho << " kg/m^3\n";
  EXPECT_LT(min_rho, 100.0);  // it did cavitate
}

INSTANTIATE_TEST_SUITE_P(Plugins, PositiveSolver, ::testing::Values("hll", "rusanov"));

// ---- roe -------------------------------------------------------------------------------------

TEST(RoeSolver, SupersonicRaysGiveTheUpwindFluxExactlyByTheRoeProperty) {
  // With every eigenvalue of one sign, Roe's flux is F_L (or F_R) only if
  // F_R - F_L = A~ (U_R - U_L) holds, i.e. if u~ and the secant c~^2 are right.
  for (const char* params : {"entropy_fix = 0.0", "entropy_fix = 0.1"}) {
    const auto solver = load("roe", params);
    for (auto [l, r] : {std::pair{RiemannState{1100.0, 30.0}, RiemannState{1000.0, -70.0}},
                        std::pair{RiemannState{1500.0, 0.0}, RiemannState{1000.0, 200.0}},
                        std::pair{RiemannState{1000.0, 0.0}, RiemannState{1000.0 * (1 + 1e-13), 0.0}}}) {
      for (Real s : {-6000.0, 6000.0}) {
        const RiemannFlux f = flux(*solver, l, r, s);
        const RiemannFlux ref = pelton::physical_flux(water, s < 0 ? l : r, s);
        EXPECT_LT(rel(f.mass, ref.mass), 1e-12) << params << " s=" << s;
        EXPECT_LT(std::abs(f.momentum - ref.momentum), 1e-12 * std::abs(ref.mass) * 6000.0)
            << params << " s=" << s;
      }
    }
  }
}

TEST(RoeSolver, EntropyFixActsOnlyNearSonicEigenvalues) {
  const auto plain = load("roe", "entropy_fix = 0.0");
  const auto fixed = load("roe");  // default 0.1
  const RiemannState l{1000.0, -300.0}, r{1000.0, 300.0};  // transonic rarefaction
  const Real c = water.sound_speed(1000.0);
  // On the ray s = u~ + c~ (= c here) the 2-eigenvalue vanishes: the fix adds dissipation.
  EXPECT_NE(flux(*plain, l, r, c).mass, flux(*fixed, l, r, c).mass);
  // At s = 0 both |lambda| = c~ > delta: identical.
  EXPECT_EQ(flux(*plain, l, r, 0.0).mass, flux(*fixed, l, r, 0.0).mass);
  EXPECT_EQ(flux(*plain, l, r, 0.0).momentum, flux(*fixed, l, r, 0.0).momentum);
}

}  // namespace
