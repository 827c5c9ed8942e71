// 2D validation (docs/studies.md, "2D validation: Taylor-Green and acoustic pulse"): the
// Taylor-Green vortex at t = L/U with SPH-ALE alone, FV alone and coupled, and the wave the
// faces of an FV block reflect when the 2D acoustic pulse crosses it. The scenes are the
// shipped ones (share/scenes/taylor_green_2d*.toml, acoustic_pulse_2d*.toml), changed only
// by the overrides written here. The bounds are the measured values of docs/studies.md with
// a margin; every measured number is printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"
#include "test_files.hpp"

namespace {

using namespace pelton;

std::string read_scene(const std::string& file) { return pelton::test::shipped_scene(file); }

/// KE = sum 0.5 rho |v|^2 weight over every point of every domain (a particle under the FV
/// block counts with its norm weight: 0 when covered, its uncovered part when cut).
double kinetic_energy(const std::vector<std::pair<std::string, Samples>>& samples) {
  double ke = 0;
  for (const auto& [name, s] : samples)
    for (std::size_t i = 0; i < s.size(); ++i) {
      double v2 = 0;
      for (int d = 0; d < s.dim; ++d) {
        const double c = s.v[i * static_cast<std::size_t>(s.dim) + static_cast<std::size_t>(d)];
        v2 += c * c;
      }
      ke += 0.5 * s.rho[i] * v2 * s.weight[i];
    }
  return ke;
}

struct Outcome {
  RunResult result;
  std::vector<std::pair<std::string, Samples>> samples;
  double ke_change = 0;  ///< KE(t)/KE(0) - 1
  double l1u = 0;        ///< summary.json errors.u.L1
  double wall = 0;
};

Outcome run_scene(const std::string& file, const std::vector<Override>& overrides) {
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  const Scene scene = Scene::parse(read_scene(file), file, overrides, reg);
  Simulation sim(scene, reg);
  Outcome r;
  const double ke0 = kinetic_energy(sim.samples());
  const auto t0 = std::chrono::steady_clock::now();
  r.result = sim.run({.output_dir = {}, .progress = false, .write_files = false});
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.samples = sim.samples();
  r.ke_change = kinetic_energy(r.samples) / ke0 - 1;
  if (r.result.err_u) r.l1u = r.result.err_u->L1;
  return r;
}

// Taylor-Green runs to t = L/U = 1 s (the scenes stop at 0.25 s). The particle runs use
// transport = "eulerian": with the scenes' Lagrangian transport the 100 x 100 runs (SPH-ALE
// alone and coupled) break down at t = 0.30 s (docs/studies.md), so the study's three
// resolutions are Eulerian, and so are these, its two coarsest.
Outcome taylor_green(const std::string& method, int n, const std::vector<Override>& extra = {}) {
  const std::string end{"1.0"}, transport{"\"eulerian\""}, ns = std::to_string(n);
  Outcome r;
  if (method == "sph")
    r = run_scene("taylor_green_2d.toml",
                  {{"run.end_time", end}, {"domains.sph.particles", ns}, {"domains.sph.transport", transport}});
  else if (method == "fv")
    r = run_scene("taylor_green_2d_fv.toml", {{"run.end_time", end}, {"domains.fv.cells", ns}});
  else {  // the block is 0.5 wide: (n + 1) / 2 cells give the particle spacing
    std::vector<Override> o = {{"run.end_time", end},
                               {"domains.sph.particles", ns},
                               {"domains.fv.cells", std::to_string((n + 1) / 2)},
                               {"domains.sph.transport", transport}};
    o.insert(o.end(), extra.begin(), extra.end());  // later overrides win
    r = run_scene("taylor_green_2d_coupled.toml", o);
  }
  std::printf("Taylor-Green %-7s n = %3d, t = %.3f s: %zu steps, KE(t)/KE(0) - 1 = %+.4e, L1(u) = %.4e, "
              "L1(|v - v_ref|) = %.4e, mass drift %.2e, wall %.2f s\n",
              method.c_str(), n, r.result.end_time, r.result.steps, r.ke_change, r.l1u,
              r.result.err_velocity ? r.result.err_velocity->L1 : -1.0, r.result.mass_drift, r.wall);
  return r;
}

double order(double coarse, double fine) { return std::log(coarse / fine) / std::log(2.0); }

}  // namespace

namespace {

// SPH-ALE alone and FV alone converge on the Taylor-Green vortex at t = L/U: L1(u) falls
// from 25 to 50 points along x at an observed order above 2 (measured 2.48 for SPH-ALE,
// 2.75 for FV; 2.89 and 2.74 from 50 to 100), and so does the kinetic-energy loss.
TEST(TaylorGreen2D, SphAleAndFvAloneConvergeAtSecondOrderInL1uAtTEqualsLOverU) {
  for (const std::string method : {"sph", "fv"}) {
    const Outcome coarse = taylor_green(method, 25), fine = taylor_green(method, 50);
    for (const Outcome* r : {&coarse, &fine}) {
      ASSERT_FALSE(r->result.failure) << r->result.failure->failure.what;
      ASSERT_NEAR(r->result.end_time, 1.0, 1e-12);
    }
    const double ou = order(coarse.l1u, fine.l1u), ok = order(-coarse.ke_change, -fine.ke_change);
    std::printf("%s alone, 25 -> 50: observed order of L1(u) %.3f, of the KE loss %.3f\n", method.c_str(), ou, ok);
    EXPECT_GT(ou, 2.0) << method;
    EXPECT_LT(coarse.ke_change, 0.0) << method << ": the vortex must lose energy (numerical dissipation)";
    EXPECT_GT(ok, 1.8) << method;  // measured 2.20 (SPH-ALE), 2.74 (FV)
  }
}

// The coupled run (FV block over the centre, cells at the particle spacing) converges too:
// measured order 1.55 from 25 to 50 particles (2.22 from 50 to 100), against 2.48 for the
// particles alone. Part of its excess over the particles alone is the FV ghost values:
// linear MLS (here the same as Shepard to four digits) smooths the curved vortex by O(h^2),
// h = 1.97 dx; quadratic MLS ghosts lower L1(u) at 25 particles from 0.2586 to 0.1749
// (0.68 times; at 50 from 0.0881 to 0.0407), docs/studies.md.
TEST(TaylorGreen2D, CoupledRunConvergesAndQuadraticGhostsLowerItsError) {
  const Outcome coarse = taylor_green("coupled", 25), fine = taylor_green("coupled", 50);
  const Outcome quadratic = taylor_green("coupled", 25, {{"coupling.interpolator", "{ type = \"mls\", order = 2 }"}});
  for (const Outcome* r : {&coarse, &fine, &quadratic}) {
    ASSERT_FALSE(r->result.failure) << r->result.failure->failure.what;
    ASSERT_NEAR(r->result.end_time, 1.0, 1e-12);
    ASSERT_TRUE(r->result.coupling);
    EXPECT_GT(r->result.coupling->cut, 0u) << "the block must cut particles";
  }
  const double ou = order(coarse.l1u, fine.l1u);
  std::printf("coupled, 25 -> 50: observed order of L1(u) %.3f, of the KE loss %.3f; quadratic ghosts at 25: L1(u) "
              "%.3f of the linear ones\n",
              ou, order(-coarse.ke_change, -fine.ke_change), quadratic.l1u / coarse.l1u);
  EXPECT_GT(ou, 1.3);
  EXPECT_LT(-fine.ke_change, -coarse.ke_change);
  EXPECT_LT(quadratic.l1u, 0.8 * coarse.l1u);
}

constexpr double kAmplitude = 1.0e4;  // acoustic_pulse_2d.toml initial.amplitude (Pa)
constexpr double kBlockXmin = 0.6;    // acoustic_pulse_2d.toml domains.fv.region.lower[0]

const Samples& particles_of(const Outcome& r) {
  for (const auto& [name, s] : r.samples)
    if (name == "sph") return s;
  throw std::runtime_error("no sph domain");
}

/// max |p_coupled - p_sph| / A over the particles with x < x_max (both runs hold the same
/// particles in the same order, which is checked).
double reflected(const Outcome& coupled, const Outcome& sph, double x_max) {
  const Samples &a = particles_of(coupled), &b = particles_of(sph);
  EXPECT_EQ(a.size(), b.size());
  double worst = 0, moved = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    moved = std::max({moved, std::abs(a.x[2 * i] - b.x[2 * i]), std::abs(a.x[2 * i + 1] - b.x[2 * i + 1])});
    if (a.x[2 * i] < x_max) worst = std::max(worst, std::abs(a.p[i] - b.p[i]));
  }
  EXPECT_LT(moved, 1e-4) << "the runs' particles do not match";  // spacing 0.01 m
  return worst / kAmplitude;
}

// The 2D acoustic pulse crosses the FV block (share/scenes/acoustic_pulse_2d.toml). The
// coupled run minus the run of the same particles alone (acoustic_pulse_2d_sph.toml)
// cancels the pulse, its 2D wake and the particles' own error; left of the block (x < 0.6)
// what remains can only have come back out of the block (the direct rays from the centre
// to x < 0.6 never enter it). It must stay below 1 % of the amplitude at t = 7e-5 s (the
// peak on the face x = 0.6: measured 0.79 %; 0.82 % at 7.07e-5 s is the largest of the
// study's snapshots), at 1.5e-4 s (0.60 %) and at the end, 2.6e-4 s, when the front has
// passed the whole block (0.25 %; docs/studies.md). At the end the error against the exact solution is no worse than the
// particles' alone (L1(p) measured 83.97 against 84.95 Pa).
TEST(AcousticPulse2D, BlockInterfacesReflectLessThanOnePercentOfTheAmplitude) {
  const double h = 1.97 * 0.01;
  for (const char* t : {"7.0e-5", "1.5e-4", "2.6e-4"}) {
    const Outcome coupled = run_scene("acoustic_pulse_2d.toml", {{"run.end_time", t}}),
                  sph = run_scene("acoustic_pulse_2d_sph.toml", {{"run.end_time", t}});
    for (const Outcome* r : {&coupled, &sph}) {
      ASSERT_FALSE(r->result.failure) << r->result.failure->failure.what;
      ASSERT_TRUE(r->result.err_p);
    }
    ASSERT_TRUE(coupled.result.coupling);
    const double r_left = reflected(coupled, sph, kBlockXmin), r_far = reflected(coupled, sph, kBlockXmin - 2 * h);
    const double ec = coupled.result.err_p->L1, es = sph.result.err_p->L1;
    std::printf("acoustic pulse at t = %.3e s: max |p_coupled - p_sph| / A for x < 0.6: %.3e, for x < 0.6 - 2h: "
                "%.3e; L1(p) coupled %.3f Pa, SPH-ALE alone %.3f Pa (ratio %.4f); Linf(p) %.2f and %.2f Pa; "
                "wall %.1f + %.1f s\n",
                coupled.result.end_time, r_left, r_far, ec, es, ec / es, coupled.result.err_p->Linf,
                sph.result.err_p->Linf, coupled.wall, sph.wall);
    EXPECT_LT(r_left, 0.01) << t;
    EXPECT_GT(r_left, 1e-5) << t << ": the measurement must see the block";
    if (std::string(t) == "2.6e-4") {
      EXPECT_LE(ec, es);
    }
  }
}

}  // namespace
