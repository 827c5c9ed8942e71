// CouplingManager on mock domains (mock_domains.hpp): geometry hand-over, ghost
// interpolation, time stepping modes, totals and refused layouts.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "mock_domains.hpp"
#include "pelton/coupling.hpp"
#include "pelton/integrator.hpp"
#include "pelton/overlap.hpp"

namespace {

using namespace pelton;
using namespace pelton::testing;

Params coupling_params(const std::string& time_stepping) {
  Schema s;
  s.choice("time_stepping", {"global", "subcycle"}, "coupling time stepping").def(std::string("subcycle"));
  return Params::from_toml("time_stepping = \"" + time_stepping + "\"\n", s, "coupling_test.toml");
}

Context unit_context() {
  Context ctx;
  ctx.dim = 1;
  ctx.bounds.lower[0] = 0;
  ctx.bounds.upper[0] = 1;
  return ctx;
}

using Named = std::vector<std::pair<std::string, Domain*>>;

std::unique_ptr<CouplingManager> make(const std::string& mode, Named domains,
                                      std::shared_ptr<Interpolator> interp = std::make_shared<MockMls1>()) {
  return std::make_unique<CouplingManager>(coupling_params(mode), std::move(domains), std::move(interp),
                                           unit_context());
}

/// Hand formula in 1D: the cells of one mesh tile [a, b], so the covered part of a
/// particle is just its box intersected with [a, b].
Real expected_w_bar(Real x, Real w, Real a, Real b) {
  const Real covered = std::max(0.0, std::min(x + 0.5 * w, b) - std::max(x - 0.5 * w, a));
  const Real wb = w - covered;
  return wb <= overlap::covered_fraction * w ? 0.0 : wb;
}

TEST(CouplingManager, OverlapHandedToParticlesHasCutWeightsAndTheCellsAsNeighbours) {
  MockParticles sph(10, 0, 1, 1.3, 1000, 0);
  MockMesh fv(0.42, 0.58, 8, 0, 1, 1100, 2.0);
  auto cm = make("global", {{"sph", &sph}, {"fv", &fv}});
  ASSERT_GE(sph.overlap_calls, 1u);  // the constructor exchanges once
  const Overlap& o = sph.last_overlap;
  ASSERT_EQ(o.w_bar.size(), 10u);
  EXPECT_NEAR(o.w_bar[4], 0.02, 1e-15);
  EXPECT_NEAR(o.x_bar[4], 0.41, 1e-14);
  EXPECT_NEAR(o.w_bar[5], 0.02, 1e-15);
  EXPECT_NEAR(o.x_bar[5], 0.59, 1e-14);
  EXPECT_EQ(o.w_bar[0], 0.1);
  ASSERT_EQ(o.cells.size(), 8u);
  for (std::size_t l = 0; l < 8; ++l) {
    EXPECT_NEAR(o.cells.x[l], 0.43 + 0.02 * static_cast<Real>(l), 1e-14);
    EXPECT_NEAR(o.cells.volume[l], 0.02, 1e-15);
    EXPECT_EQ(o.cells.rho[l], 1100.0);
    EXPECT_EQ(o.cells.v[l], 2.0);
  }
  EXPECT_EQ(cm->stats().cut, 2u);
  EXPECT_EQ(cm->stats().covered, 0u);
}

TEST(CouplingManager, TotalsCountParticlesWithReducedWeightAndCellsWithVolume) {
  MockParticles sph(10, 0, 1, 1.3, 1000, 1.5);
  MockMesh fv(0.3, 0.7, 20, 0, 1, 1100, -2.0);
  auto cm = make("subcycle", {{"sph", &sph}, {"fv", &fv}});
  const Totals t = cm->totals();
  // Particles outside [0.3, 0.7] (total 0.6) at 1000, cells (0.4) at 1100.
  EXPECT_NEAR(t.mass, 1000 * 0.6 + 1100 * 0.4, 1e-10);
  EXPECT_NEAR(t.momentum[0], 1000 * 0.6 * 1.5 + 1100 * 0.4 * -2.0, 1e-9);
  EXPECT_EQ(cm->stats().covered, 4u);
  // Norm weights of the composite solution partition the domain.
  Real wsum = 0;
  for (const char* name : {"sph", "fv"}) {
    const Samples s = cm->samples(name);
    for (Real w : s.weight) wsum += w;
  }
  EXPECT_NEAR(wsum, 1.0, 1e-14);
  EXPECT_EQ(cm->samples("sph").weight[4], 0.0);
  EXPECT_THROW((void)cm->samples("nope"), std::invalid_argument);
}

TEST(CouplingManager, RetagsAsParticlesMove) {
  MockParticles sph(20, 0, 1, 1.3, 1000, 0);
  sph.move_speed = 1.0;
  sph.dt_limit = 0.0037 / 0.5;  // dt = 0.0037 at cfl 0.5
  MockMesh fv(0.43, 0.61, 9, 0, 1, 1000, 0);
  auto cm = make("global", {{"sph", &sph}, {"fv", &fv}});
  // Forward Euler: the particles move once per step, so exactly one re-tag per step
  // (with SSP-RK2 at constant speed the final positions equal the first stage's).
  Integrator integ(TimeScheme::euler);
  Real t = 0;
  const std::size_t retags0 = cm->stats().retags;
  for (int step = 0; step < 15; ++step) {
    const Real dt = cm->stable_dt(0.5);
    ASSERT_NEAR(dt, 0.0037, 1e-15);
    ASSERT_FALSE(cm->advance(integ, t, dt, 0.5));
    t += dt;
    // The last overlap handed over belongs to the particles where they are now.
    const auto& o = sph.last_overlap;
    std::size_t cut = 0, covered = 0;
    for (std::size_t i = 0; i < 20; ++i) {
      const Real x = sph.x()[i], w = sph.w()[i];
      const Real wb = expected_w_bar(x, w, 0.43, 0.61);
      ASSERT_NEAR(o.w_bar[i], wb, 1e-14) << "step " << step << " particle " << i << " at " << x;
      if (wb == 0) ++covered;
      else if (wb < w) ++cut;
    }
    EXPECT_EQ(cm->stats().cut, cut);
    EXPECT_EQ(cm->stats().covered, covered);
  }
  EXPECT_NEAR(sph.x()[0], 0.025 + 15 * 0.0037, 1e-13);
  EXPECT_EQ(cm->stats().retags - retags0, 15u);
}

TEST(CouplingManager, ParticlesThatDoNotMoveAreTaggedOnce) {
  MockParticles sph(20, 0, 1, 1.3, 1000, 0);
  sph.rho_rate = [](Real, Real) { return 10.0; };  // data change, geometry does not
  MockMesh fv(0.43, 0.61, 9, 0, 1, 1000, 0);
  fv.a = 1.0;
  for (const char* mode : {"global", "subcycle"}) {
    auto cm = make(mode, {{"sph", &sph}, {"fv", &fv}});
    Integrator integ(TimeScheme::ssp_rk3);
    Real t = 0;
    for (int step = 0; step < 5; ++step) {
      const Real dt = cm->stable_dt(0.5);
      ASSERT_FALSE(cm->advance(integ, t, dt, 0.5));
      t += dt;
    }
    EXPECT_EQ(cm->stats().retags, 1u) << mode;
    EXPECT_GT(cm->stats().seconds, 0.0);
  }
}

// Linear data on irregularly placed particles: linear MLS gives the FV ghosts the exact
// linear values (rho and velocity); Shepard only constants.
TEST(CouplingManager, GhostValuesReproduceALinearFieldWithLinearMls) {
  MockParticles sph(50, 0, 1, 1.3, 1000, 0);
  for (std::size_t i = 0; i < 50; ++i) {
    const Real x = sph.x()[i] + 0.004 * std::sin(7.0 * static_cast<Real>(i));
    sph.x()[i] = x;
    sph.r()[i] = 1000 + 50 * x;
    sph.v()[i] = 3 - 2 * x;
  }
  MockMesh fv(0.45, 0.55, 50, 0, 1, 1000, 0);
  auto cm = make("global", {{"sph", &sph}, {"fv", &fv}});
  const auto gx = fv.coupled_ghost_positions();
  ASSERT_EQ(gx.size(), 4u);
  ASSERT_EQ(fv.ghost_rho.size(), 4u);
  for (std::size_t g = 0; g < 4; ++g) {
    EXPECT_NEAR(fv.ghost_rho[g], 1000 + 50 * gx[g], 1e-10) << "ghost at " << gx[g];
    EXPECT_NEAR(fv.ghost_v[g], 3 - 2 * gx[g], 1e-12) << "ghost at " << gx[g];
  }

  for (std::size_t i = 0; i < 50; ++i) sph.r()[i] = 1234.5;
  MockMesh fv2(0.45, 0.55, 50, 0, 1, 1000, 0);
  auto cs = make("global", {{"sph", &sph}, {"fv", &fv2}}, std::make_shared<MockShepard>());
  for (std::size_t g = 0; g < 4; ++g) EXPECT_NEAR(fv2.ghost_rho[g], 1234.5, 1e-10);
}

// Particle density rho(t) = 1000 + k t^2 (uniform in space, integrated exactly by
// SSP-RK2). In subcycle mode every FV stage must see the ghost value interpolated
// linearly in time between the window ends, not the particles' current value.
TEST(CouplingManager, SubcycledFvSeesGhostsLinearInTimeBetweenWindowEnds) {
  const Real k = 4e6;
  MockParticles sph(40, 0, 1, 1.3, 1000, 0);
  sph.rho_rate = [k](Real, Real t) { return 2 * k * t; };
  sph.dt_limit = 0.01 / 0.5;  // particle step 0.01
  MockMesh fv(0.4, 0.6, 40, 0, 1, 1000, 0);
  fv.a = 1.0;  // stable dt 0.5 * 0.005 = 0.0025: four substeps per particle step
  auto cm = make("subcycle", {{"sph", &sph}, {"fv", &fv}});
  Integrator integ(TimeScheme::ssp_rk2);
  Real t = 0;
  for (int step = 0; step < 3; ++step) {
    const Real dt = cm->stable_dt(0.5);
    ASSERT_NEAR(dt, 0.01, 1e-15);
    fv.ghost_log.clear();
    ASSERT_FALSE(cm->advance(integ, t, dt, 0.5));
    ASSERT_EQ(fv.ghost_log.size(), 8u);  // 4 substeps x 2 stages
    const Real g0 = 1000 + k * t * t, g1 = 1000 + k * (t + dt) * (t + dt);
    for (const auto& rec : fv.ghost_log) {
      const Real a = (rec.t - t) / dt;
      ASSERT_GE(a, -1e-12);
      ASSERT_LE(a, 1 + 1e-12);
      for (Real g : rec.rho) EXPECT_NEAR(g, (1 - a) * g0 + a * g1, 1e-9) << "stage time " << rec.t;
    }
    // The interpolated value differs from the current one at mid-window (k t^2 is curved).
    const Real tm = fv.ghost_log[2].t;
    EXPECT_GT(std::abs(fv.ghost_log[2].rho[0] - (1000 + k * tm * tm)), 1.0);
    t += dt;
  }
  EXPECT_EQ(cm->stats().substeps, 12u);
  // After advance the FV ghosts carry the particles' state at t^{n+1}.
  EXPECT_NEAR(fv.ghost_rho[0], 1000 + k * t * t, 1e-9);
}

TEST(CouplingManager, UniformStateStaysUniformInBothModes) {
  for (const char* mode : {"global", "subcycle"}) {
    MockParticles sph(100, 0, 1, 1.3, 1000, 2.0);
    sph.dt_limit = 0.006 / 0.4;
    MockMesh fv(0.37, 0.61, 60, 0, 1, 1000, 2.0);
    fv.a = 1.0;
    auto cm = make(mode, {{"sph", &sph}, {"fv", &fv}});
    const Totals t0 = cm->totals();
    Integrator integ(TimeScheme::ssp_rk3);
    Real t = 0;
    for (int step = 0; step < 30; ++step) {
      const Real dt = cm->stable_dt(0.4);
      ASSERT_FALSE(cm->advance(integ, t, dt, 0.4));
      t += dt;
    }
    for (Real r : fv.r()) ASSERT_NEAR(r, 1000.0, 1e-10) << mode;
    for (Real g : fv.ghost_rho) ASSERT_NEAR(g, 1000.0, 1e-10) << mode;
    for (Real g : fv.ghost_v) ASSERT_NEAR(g, 2.0, 1e-13) << mode;
    const Totals t1 = cm->totals();
    EXPECT_NEAR(t1.mass, t0.mass, 1e-12 * t0.mass) << mode;
    EXPECT_NEAR(t1.momentum[0], t0.momentum[0], 1e-12 * std::abs(t0.momentum[0])) << mode;
  }
}

// Advection of a Gaussian pulse rho = g(x - t) into the FV region [0.4, 0.6]; the
// particles carry the exact solution. The modes differ only through the time treatment
// of the ghosts (exact stage values vs linear interpolation over a particle step that is
// `ratio` FV steps long), an O(dt^2) effect that must stay well below the FV scheme's
// own error and shrink by about 4 when the particle step is halved.
struct PulseResult {
  Real err_global, err_subcycle, diff;
  std::size_t substeps;
};

PulseResult run_pulse(int ratio) {
  const auto g = [](Real x) { return 1000 + 10 * std::exp(-std::pow((x - 0.25) / 0.04, 2)); };
  const auto dg = [](Real x) {
    const Real s = (x - 0.25) / 0.04;
    return 10 * std::exp(-s * s) * (-2 * s / 0.04);
  };
  std::vector<Real> rho[2];
  Real err[2];
  std::size_t substeps = 0;
  const Real cfl = 0.5, T = 0.3;
  for (int m = 0; m < 2; ++m) {
    MockParticles sph(400, 0, 1, 1.3, 1000, 0);
    for (std::size_t i = 0; i < 400; ++i) sph.r()[i] = g(sph.x()[i]);
    sph.rho_rate = [dg](Real x, Real t) { return -dg(x - t); };
    MockMesh fv(0.4, 0.6, 200, 0, 1, 1000, 0);
    fv.a = 1.0;
    for (std::size_t l = 0; l < 200; ++l) fv.r()[l] = g(fv.centres()[l]);
    sph.dt_limit = ratio * fv.dx();  // particle step = ratio FV steps at any cfl
    auto cm = make(m == 0 ? "global" : "subcycle", {{"sph", &sph}, {"fv", &fv}});
    Integrator integ(TimeScheme::ssp_rk2);
    Real t = 0;
    while (t < T - 1e-12) {
      const Real dt = std::min(cm->stable_dt(cfl), T - t);
      EXPECT_FALSE(cm->advance(integ, t, dt, cfl));
      t += dt;
    }
    rho[m].assign(fv.r().begin(), fv.r().end());
    err[m] = 0;
    for (std::size_t l = 0; l < 200; ++l) err[m] += std::abs(rho[m][l] - g(fv.centres()[l] - T)) / 200;
    if (m == 1) substeps = cm->stats().substeps;
  }
  Real diff = 0;
  for (std::size_t l = 0; l < 200; ++l) diff += std::abs(rho[0][l] - rho[1][l]) / 200;
  return {err[0], err[1], diff, substeps};
}

TEST(CouplingManager, GlobalAndSubcycleAgreeToSecondOrderOnASmoothPulse) {
  const PulseResult r4 = run_pulse(4), r8 = run_pulse(8);
  std::printf("pulse: ratio 4: L1 err global %.4e subcycle %.4e, mode diff %.4e (%zu substeps)\n",
              r4.err_global, r4.err_subcycle, r4.diff, r4.substeps);
  std::printf("pulse: ratio 8: L1 err global %.4e subcycle %.4e, mode diff %.4e (%zu substeps)\n",
              r8.err_global, r8.err_subcycle, r8.diff, r8.substeps);
  EXPECT_GT(r4.err_global, 0.01);  // the pulse did enter the mesh: there is something to compare
  EXPECT_LT(r4.diff, 0.05 * r4.err_global);
  EXPECT_LT(r8.diff, 0.2 * r8.err_global);
  const Real order = std::log2(r8.diff / r4.diff);
  EXPECT_GT(order, 1.5);
  EXPECT_LT(order, 2.5);
}

TEST(CouplingManager, TwoDisjointMeshesOnOneParticleDomainWork) {
  MockParticles sph(50, 0, 1, 1.3, 1000, 0);
  for (std::size_t i = 0; i < 50; ++i) sph.r()[i] = 1000 + 20 * sph.x()[i];
  MockMesh a(0.2, 0.33, 13, 0, 1, 1000, 0), b(0.33, 0.5, 17, 0, 1, 1000, 0);
  auto cm = make("subcycle", {{"sph", &sph}, {"a", &a}, {"b", &b}});
  EXPECT_EQ(sph.last_overlap.cells.size(), 30u);
  ASSERT_EQ(a.ghost_rho.size(), 4u);
  ASSERT_EQ(b.ghost_rho.size(), 4u);
  const auto ga = a.coupled_ghost_positions(), gb = b.coupled_ghost_positions();
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_NEAR(a.ghost_rho[k], 1000 + 20 * ga[k], 1e-9);
    EXPECT_NEAR(b.ghost_rho[k], 1000 + 20 * gb[k], 1e-9);
  }
  // Particles 10..24 ([0.2, 0.5]) covered by the two meshes together.
  EXPECT_EQ(cm->stats().covered, 15u);
  EXPECT_EQ(cm->stats().cut, 0u);
}

TEST(CouplingManager, MeshTouchingTheGlobalBoundaryIsCoupledOnlyInside) {
  MockParticles sph(50, 0, 1, 1.3, 1000, 0);
  MockMesh fv(0.0, 0.23, 23, 0, 1, 1000, 0);
  auto cm = make("global", {{"sph", &sph}, {"fv", &fv}});
  EXPECT_EQ(fv.coupled_ghost_positions().size(), 2u);
  EXPECT_EQ(fv.ghost_rho.size(), 2u);
  EXPECT_EQ(cm->stats().covered, 11u);
  EXPECT_EQ(cm->stats().cut, 1u);  // the particle [0.22, 0.24]
  EXPECT_NEAR(cm->totals().mass, 1000.0, 1e-10);
}

/// Runs `f`, expects a SceneError, returns its joined message.
template <class F>
std::string scene_error(F&& f) {
  try {
    f();
  } catch (const SceneError& e) {
    std::string s;
    for (const auto& d : e.diagnostics()) {
      EXPECT_EQ(d.pos.file, "coupling_test.toml");
      s += d.str() + "\n";
    }
    return s;
  }
  ADD_FAILURE() << "no SceneError thrown";
  return {};
}

TEST(CouplingManager, OverlappingMeshesAreRefusedNamingBoth) {
  MockParticles sph(50, 0, 1, 1.3, 1000, 0);
  MockMesh a(0.2, 0.4, 20, 0, 1, 1000, 0), b(0.35, 0.5, 15, 0, 1, 1000, 0);
  const std::string msg = scene_error([&] { make("global", {{"sph", &sph}, {"fva", &a}, {"fvb", &b}}); });
  EXPECT_NE(msg.find("'fva'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'fvb'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("overlap each other"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[0.35, 0.5]"), std::string::npos) << msg;
}

TEST(CouplingManager, OtherUnsupportedLayoutsAreRefusedClearly) {
  MockParticles sph(50, 0, 1, 1.3, 1000, 0), sph2(50, 0, 1, 1.3, 1000, 0);
  MockMesh fv(0.4, 0.6, 20, 0, 1, 1000, 0), wide(0.4, 1.2, 20, 0, 1, 1000, 0);
  std::string msg = scene_error([&] { make("global", {{"a", &sph}, {"b", &sph2}, {"fv", &fv}}); });
  EXPECT_NE(msg.find("one particle domain"), std::string::npos) << msg;
  msg = scene_error([&] { make("global", {{"fv", &fv}, {"fv2", &wide}}); });
  EXPECT_NE(msg.find("needs a particle domain"), std::string::npos) << msg;
  msg = scene_error([&] { make("global", {{"sph", &sph}, {"wide", &wide}}); });
  EXPECT_NE(msg.find("beyond the global domain"), std::string::npos) << msg;

  // Particles only on [0, 0.3]: the FV ghosts near 0.5 have nothing to interpolate from.
  MockParticles left(30, 0, 0.3, 1.3, 1000, 0);
  MockMesh far(0.5, 0.6, 10, 0, 1, 1000, 0);
  msg = scene_error([&] { make("subcycle", {{"sph", &left}, {"fv", &far}}); });
  EXPECT_NE(msg.find("no particle of domain 'sph' within kernel reach"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(0.495)"), std::string::npos) << msg;
}

}  // namespace
