// Coupled scenes through the whole stack (Scene -> Simulation -> CouplingManager with the
// sph-ale and fv solver plugins). Every measured number is printed, so that the report
// can quote them whether the checks pass or not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"
#include "test_files.hpp"

namespace {

using namespace pelton;

std::string read_scene(const std::string& file) { return pelton::test::shipped_scene(file); }

struct Outcome {
  RunResult result;
  std::vector<std::pair<std::string, Samples>> samples;  ///< composite weights
  ReferenceSolution reference;                            ///< copied: outlives the scene
  Tait eos;
};

Outcome run_scene(const std::string& file, const std::vector<Override>& overrides) {
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  const Scene scene = Scene::parse(read_scene(file), file, overrides, reg);
  Simulation sim(scene, reg);
  Outcome o;
  o.result = sim.run({.output_dir = {}, .progress = false, .write_files = false});
  o.samples = sim.samples();
  o.reference = scene.reference();
  o.eos = scene.context().eos;
  return o;
}

const char* mode_name(const Outcome& o) {
  return o.result.coupling ? "coupled" : "single";
}

void print_run(const std::string& what, const Outcome& o) {
  const auto& r = o.result;
  std::printf("%-44s steps %5zu  L1(rho) %.4e  L1(u) %.4e  L1(p) %.4e  mass drift %+.2e  %s",
              what.c_str(), r.steps, r.err_rho ? r.err_rho->L1 : -1.0, r.err_u ? r.err_u->L1 : -1.0,
              r.err_p ? r.err_p->L1 : -1.0, r.mass_drift, mode_name(o));
  if (r.coupling)
    std::printf("  cut %zu covered %zu retags %zu substeps %zu coupling %.3f s of %.3f s", r.coupling->cut,
                r.coupling->covered, r.coupling->retags, r.coupling->substeps, r.coupling->seconds,
                r.wall_time_s);
  if (r.failure) std::printf("  FAILED in '%s': %s", r.failure->domain.c_str(), r.failure->failure.what.c_str());
  std::printf("\n");
}

const std::map<std::string, std::string> kInterpolators = {
    {"mls", "{ type = \"mls\", order = 1 }"}, {"shepard", "{ type = \"shepard\" }"}};

// ---- shock tube -------------------------------------------------------------------------

TEST(CoupledShockTube, HalvesTheL1ErrorsOfThe1000ParticleSphRunWithEveryInterpolatorAndMode) {
  const Outcome sph = run_scene("shock_tube_sph.toml", {{"domains.sph.particles", "1000"}, {"run.end_time", "1.0e-5"}});
  print_run("shock tube SPH 1000 particles, t = 1e-5", sph);
  ASSERT_FALSE(sph.result.failure);
  ASSERT_TRUE(sph.result.err_rho && sph.result.err_u);
  for (const auto& [interp, table] : kInterpolators)
    for (const char* mode : {"global", "subcycle"}) {
      const Outcome c = run_scene("shock_tube_coupled.toml", {{"coupling.interpolator", table},
                                                               {"coupling.time_stepping", mode}});
      print_run("shock tube coupled " + interp + " " + mode + ", t = 1e-5", c);
      ASSERT_FALSE(c.result.failure) << interp << " " << mode;
      EXPECT_LE(c.result.err_rho->L1, 0.5 * sph.result.err_rho->L1) << interp << " " << mode;
      EXPECT_LE(c.result.err_u->L1, 0.5 * sph.result.err_u->L1) << interp << " " << mode;
    }
}

TEST(CoupledShockTube, StaysBoundedAndNearlyConservativeUntil2e4AfterTheWavesLeaveTheMesh) {
  const Outcome sph = run_scene("shock_tube_sph.toml", {{"run.end_time", "2.0e-4"}, {"domains.sph.particles", "800"}});
  print_run("shock tube SPH 800 particles, t = 2e-4", sph);
  ASSERT_FALSE(sph.result.failure);
  // Sub-cycling only: the global mode needs 4447 steps of the 800 particles to get
  // there (17 s here), too slow for the suite; it was measured by hand (see the report).
  for (const char* mode : {"subcycle"}) {
    const Outcome c =
        run_scene("shock_tube_coupled.toml", {{"run.end_time", "2.0e-4"}, {"coupling.time_stepping", mode}});
    print_run(std::string("shock tube coupled mls ") + mode + ", t = 2e-4", c);
    ASSERT_FALSE(c.result.failure) << mode;
    EXPECT_NEAR(c.result.end_time, 2.0e-4, 1e-12);
    // Stable means bounded and physical: no density outside the range the exact solution
    // spans, widened by a generous 5 % of the jump for the usual MUSCL overshoots.
    for (const auto& [name, s] : c.samples)
      for (std::size_t i = 0; i < s.size(); ++i) {
        ASSERT_TRUE(std::isfinite(s.rho[i]) && std::isfinite(s.v[i])) << name << " " << i;
        ASSERT_GT(s.rho[i], 1000.0 - 5.0) << name << " at x = " << s.x[i];
        ASSERT_LT(s.rho[i], 1100.0 + 5.0) << name << " at x = " << s.x[i];
      }
    // Mass of the composite system (particles with w_bar, plus cells): the coupling is
    // not conservative (FV takes ghost values; touched particles use p_E - p_i); measured
    // 4.8e-5 at t = 2e-4.
    EXPECT_LT(std::abs(c.result.mass_drift), 1e-3) << mode;
  }
}

// After the waves have left the mesh they travel on the 800 coarse particles only, so the
// coupled run cannot beat the 800 particles alone; the interfaces must not add more than a
// few per cent to their error. Measured L1(rho) 0.327 vs 0.335, L1(u) 0.520 vs 0.533 at
// t = 2e-4 (it was 0.457 before the pressure difference form of the overlap).
TEST(CoupledShockTube, ErrorAt2e4IsWithinFivePercentOfThe800ParticleRunAfterTheWavesLeaveTheMesh) {
  const Outcome sph = run_scene("shock_tube_sph.toml", {{"run.end_time", "2.0e-4"}, {"domains.sph.particles", "800"}});
  const Outcome c = run_scene("shock_tube_coupled.toml", {{"run.end_time", "2.0e-4"}});
  ASSERT_FALSE(c.result.failure);
  EXPECT_LE(c.result.err_rho->L1, 1.05 * sph.result.err_rho->L1);
  EXPECT_LE(c.result.err_u->L1, 1.05 * sph.result.err_u->L1);
}

// ---- free stream ------------------------------------------------------------------------

struct Deviation {
  Real rho = 0, u = 0;
};

/// Largest deviation from (rho0, u0) over every point in [a, b] (away from the global
/// boundaries, whose own treatment is not under test here).
Deviation deviation(const Outcome& o, Real rho0, Real u0, Real a, Real b) {
  Deviation d;
  for (const auto& [name, s] : o.samples)
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.x[i] < a || s.x[i] > b) continue;
      d.rho = std::max(d.rho, std::abs(s.rho[i] - rho0));
      d.u = std::max(d.u, std::abs(s.v[i] - u0));
    }
  return d;
}

/// Uniform state (rho0, u0) in the shock-tube layout (800 particles, 200 cells on
/// [0.48, 0.52]) until t; the check window [0.35, 0.65] is out of reach of the global
/// boundaries (c t < 0.15).
void expect_uniform_stays_uniform(Real rho0, Real u0, const std::string& t) {
  for (const char* mode : {"global", "subcycle"}) {
    const Outcome c = run_scene("shock_tube_coupled.toml",
                                {{"run.end_time", t},
                                 {"initial", fmt::format("{{ type = \"uniform\", rho = {}, u = {} }}", rho0, u0)},
                                 {"coupling.time_stepping", mode}});
    print_run(fmt::format("uniform rho = {}, u = {}, coupled {}", rho0, u0, mode), c);
    ASSERT_FALSE(c.result.failure) << mode;
    const Deviation d = deviation(c, rho0, u0, 0.35, 0.65);
    std::printf("  uniform rho = %g, u = %g, %s, t = %s: max |rho - rho0| = %.3e, max |u - u0| = %.3e\n", rho0,
                u0, mode, t.c_str(), d.rho, d.u);
    EXPECT_LT(d.rho, 1e-9 * rho0) << mode;
    EXPECT_LT(d.u, 1e-9 * 1450.0) << mode;
  }
}

// At rho0 the pressure is 0: only the exchange itself (ghost values, cut weights, the cells
// as neighbours of particles moving through them) could disturb the flow.
TEST(CoupledFreeStream, FlowAtZeroPressureStaysUniformToRoundOffWhileParticlesCrossTheMesh) {
  expect_uniform_stays_uniform(1000.0, 80.0, "5.0e-5");
}

// At the star state of the shock tube (p = 1.29e8 Pa) every defect of the composite
// partition, sum_j w_bar_j gradW_ij + sum_l V_l gradW_il != 0, would become a force 2 p M0
// (measured 0.44 kg/m^3 at rest after 1e-4 s with the conservative form). The particles
// the overlap touches use p_E - p_i instead (sph_ale.hpp, mark_touched()).
TEST(CoupledFreeStream, PressurisedFluidAtRestStaysUniformToRoundOff) {
  expect_uniform_stays_uniform(1052.0, 0.0, "1.0e-4");
}

TEST(CoupledFreeStream, PressurisedFlowStaysUniformToRoundOffWhileParticlesCrossTheMesh) {
  expect_uniform_stays_uniform(1052.0, 80.0, "5.0e-5");
}

// ---- sinusoidal inlet -------------------------------------------------------------------

/// Left-running Riemann invariant J- = u - 2 (c - c0) / (gamma - 1): zero in the exact
/// simple wave; a left-running wave of velocity amplitude u_r has J- = 2 u_r.
Real left_invariant(const Tait& eos, Real rho, Real u) {
  return u - 2.0 * (eos.sound_speed(rho) - eos.c0) / (eos.gamma - 1.0);
}

struct InletMeasure {
  Real reflection = 0;    ///< max over x < 0.45 of |J-| / 2 (left-running velocity amplitude)
  Real err_out_u = 0;     ///< L1(u) over particles outside [0.45, 0.55], composite weights
  Real err_out_rho = 0;
  std::vector<Real> x, jminus, u;  ///< particles with x < 0.45, for the run-to-run comparison
};

InletMeasure measure_inlet(const Outcome& o, Real t) {
  InletMeasure m;
  Real wsum = 0;
  for (const auto& [name, s] : o.samples) {
    if (name != "sph") continue;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Real x = s.x[i];
      if (x < 0.45) {
        const Real j = left_invariant(o.eos, s.rho[i], s.v[i]);
        m.reflection = std::max(m.reflection, 0.5 * std::abs(j));
        m.x.push_back(x);
        m.jminus.push_back(j);
        m.u.push_back(s.v[i]);
      }
      if (x >= 0.45 && x <= 0.55) continue;
      Real rho = 0, v[3] = {0, 0, 0};
      o.reference(&s.x[i], t, rho, v);
      m.err_out_u += s.weight[i] * std::abs(s.v[i] - v[0]);
      m.err_out_rho += s.weight[i] * std::abs(s.rho[i] - rho);
      wsum += s.weight[i];
    }
  }
  if (wsum > 0) m.err_out_u /= wsum, m.err_out_rho /= wsum;
  return m;
}

TEST(SinusoidalInlet, InterfacesReflectLessThanOnePercentOfU0AndKeepTheOuterError) {
  const Real U0 = 1.0, t = 6.2e-4;
  const Outcome sph = run_scene("sinusoidal_inlet_sph.toml", {});
  print_run("sinusoidal inlet SPH only", sph);
  ASSERT_FALSE(sph.result.failure);
  const InletMeasure ms = measure_inlet(sph, t);
  std::printf("  SPH only: max |J-|/2 for x < 0.45 = %.4e m/s (%.3f %% of U0); outside FV: L1(u) %.4e "
              "L1(rho) %.4e\n",
              ms.reflection, 100 * ms.reflection / U0, ms.err_out_u, ms.err_out_rho);
  for (const auto& [interp, table] : kInterpolators)
    for (const char* mode : {"subcycle", "global"}) {
      const Outcome c =
          run_scene("sinusoidal_inlet.toml", {{"coupling.interpolator", table}, {"coupling.time_stepping", mode}});
      print_run("sinusoidal inlet coupled " + interp + " " + mode, c);
      ASSERT_FALSE(c.result.failure) << interp << " " << mode;
      const InletMeasure mc = measure_inlet(c, t);
      // What the interfaces add: the difference of J- between the runs left of the mesh
      // (the right-running wave there is the same in both; only reflections differ).
      Real added = 0;
      ASSERT_EQ(mc.x.size(), ms.x.size());
      for (std::size_t k = 0; k < mc.x.size(); ++k) added = std::max(added, 0.5 * std::abs(mc.jminus[k] - ms.jminus[k]));
      std::printf("  coupled %s %s: max |J-|/2 for x < 0.45 = %.4e m/s (%.3f %% of U0), added by the "
                  "interfaces %.4e m/s (%.3f %%); outside FV: L1(u) %.4e (SPH only %.4e, ratio %.3f), "
                  "L1(rho) %.4e (SPH only %.4e)\n",
                  interp.c_str(), mode, mc.reflection, 100 * mc.reflection / U0, added, 100 * added / U0,
                  mc.err_out_u, ms.err_out_u, mc.err_out_u / ms.err_out_u, mc.err_out_rho, ms.err_out_rho);
      EXPECT_LT(added, 0.01 * U0) << interp << " " << mode;
      // A refinement must not spoil the solution around it. Measured: 3.6 % worse with
      // sub-cycling (left of the mesh 1 % better, right of it 3 % worse), 12.6 % with the
      // global step, where the particles take the cells' 19 times smaller step: the SPH run
      // alone at that step is already 5 % worse than at CFL 0.4 (L1(u) 0.0447 vs 0.0426).
      const Real bound = std::string(mode) == "subcycle" ? 1.05 : 1.15;
      EXPECT_LT(mc.err_out_u, bound * ms.err_out_u) << interp << " " << mode;
    }
}

TEST(SinusoidalInlet, GlobalAndSubcycleAgreeToTheSchemesAccuracy) {
  const Outcome g = run_scene("sinusoidal_inlet.toml", {{"coupling.time_stepping", "global"}});
  const Outcome s = run_scene("sinusoidal_inlet.toml", {{"coupling.time_stepping", "subcycle"}});
  ASSERT_FALSE(g.result.failure);
  ASSERT_FALSE(s.result.failure);
  // Same points in both runs (particles move, but by far less than their spacing
  // differently); compare point by point with the composite weights of the global run.
  Real diff = 0, wsum = 0;
  ASSERT_EQ(g.samples.size(), s.samples.size());
  for (std::size_t d = 0; d < g.samples.size(); ++d) {
    const Samples& a = g.samples[d].second;
    const Samples& b = s.samples[d].second;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      diff += a.weight[i] * std::abs(a.v[i] - b.v[i]);
      wsum += a.weight[i];
    }
  }
  diff /= wsum;
  std::printf("sinusoidal inlet: L1(u) global %.4e subcycle %.4e, L1 |u_global - u_subcycle| %.4e\n",
              g.result.err_u->L1, s.result.err_u->L1, diff);
  EXPECT_LT(diff, 0.5 * std::min(g.result.err_u->L1, s.result.err_u->L1));
}

}  // namespace
