// Exact reference solutions (core/src/exact.cpp) against docs/theory.md §4.3 and §9.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "pelton/exact.hpp"

namespace {

using pelton::ExactRiemann;
using pelton::PeriodicSimpleWave;
using pelton::Real;
using pelton::RiemannState;
using pelton::SimpleWaveInlet;
using pelton::Tait;

const Tait water{};  // rho0 = 1000, c0 = 1450, gamma = 7: the seed's EOS

Real rel(Real a, Real b) { return std::abs(a - b) / std::abs(b); }

Real vacuum_du(Real rho_l, Real rho_r) {
  return 2.0 * (water.sound_speed(rho_l) + water.sound_speed(rho_r)) / (water.gamma - 1.0);
}

// ---- ExactRiemann ---------------------------------------------------------------------------

TEST(ExactRiemann, MatchesReferenceStarStateOfSeedShockTube) {
  const auto r = ExactRiemann::solve(water, {1100.0, 0.0}, {1000.0, 0.0});
  ASSERT_TRUE(r);
  EXPECT_LT(rel(r->rho_star(), 1052.3324349), 1e-7) << r->rho_star();
  EXPECT_LT(rel(r->u_star(), 80.0609390), 1e-7) << r->u_star();
  EXPECT_LT(rel(r->p_star(), 1.28891232e8), 1e-7) << r->p_star();
  EXPECT_FALSE(r->left_shock());
  EXPECT_TRUE(r->right_shock());
}

TEST(ExactRiemann, WaveSpeedsOfSeedShockTubeMatchReference) {
  const auto r = ExactRiemann::solve(water, {1100.0, 0.0}, {1000.0, 0.0});
  ASSERT_TRUE(r);
  // Half a unit of the last digit docs/theory.md §9.1 prints.
  EXPECT_NEAR(r->left_head(), -1929.95, 5e-3);
  EXPECT_NEAR(r->left_tail(), -1609.7062, 5e-5);
  EXPECT_NEAR(r->right_head(), 1609.9141, 5e-5);
  EXPECT_EQ(r->right_head(), r->right_tail());
  // The rarefaction tail is u* - c*.
  EXPECT_NEAR(r->left_tail(), r->u_star() - water.sound_speed(r->rho_star()), 1e-9);
}

TEST(ExactRiemann, SeedShockTubeConvergesInAtMostFiveNewtonIterations) {
  const auto r = ExactRiemann::solve(water, {1100.0, 0.0}, {1000.0, 0.0});
  ASSERT_TRUE(r);
  EXPECT_GE(r->newton_iterations(), 1);
  EXPECT_LE(r->newton_iterations(), 5);
}

TEST(ExactRiemann, ConvergesInAtMostEightNewtonIterationsOnAWideFamily) {
  // Density ratios up to 4 (tension to 38 GPa) and velocity jumps up to 800 m/s.
  int worst = 0, solved = 0;
  for (Real rl : {500.0, 900.0, 1000.0, 1000.1, 1100.0, 1500.0, 2000.0})
    for (Real rr : {500.0, 1000.0, 1233.0, 2000.0})
      for (Real ul : {-400.0, -50.0, 0.0, 200.0})
        for (Real ur : {-400.0, 0.0, 1.0, 400.0}) {
          const auto r = ExactRiemann::solve(water, {rl, ul}, {rr, ur});
          if (!r) continue;
          ++solved;
          worst = std::max(worst, r->newton_iterations());
          // Converged: both wave curves give the same u* at rho*.
          Real d = 0;
          const Real ua = ul - ExactRiemann::wave_function(water, {rl, ul}, r->rho_star(), &d);
          const Real ub = ur + ExactRiemann::wave_function(water, {rr, ur}, r->rho_star(), &d);
          EXPECT_NEAR(ua, ub, 1e-9 * water.c0) << rl << " " << rr << " " << ul << " " << ur;
        }
  EXPECT_GT(solved, 400);
  EXPECT_LE(worst, 8);
}

TEST(ExactRiemann, DoubleRarefactionEqualsTheClosedForm) {
  const RiemannState l{1000.0, -100.0}, r{1050.0, 150.0};
  const auto s = ExactRiemann::solve(water, l, r);
  ASSERT_TRUE(s);
  const Real cl = water.sound_speed(l.rho), cr = water.sound_speed(r.rho);
  const Real c_star = 0.5 * (cl + cr) - 0.25 * (water.gamma - 1.0) * (r.u - l.u);
  const Real u_star = 0.5 * (l.u + r.u) + (cl - cr) / (water.gamma - 1.0);
  EXPECT_LT(rel(s->rho_star(), water.density_from_sound_speed(c_star)), 1e-13);
  EXPECT_NEAR(s->u_star(), u_star, 1e-10);
  EXPECT_LE(s->newton_iterations(), 1);  // the start is the solution
}

TEST(ExactRiemann, ShocksSatisfyRankineHugoniot) {
  // Collision: two shocks.
  const RiemannState l{1100.0, 200.0}, r{1000.0, -200.0};
  const auto s = ExactRiemann::solve(water, l, r);
  ASSERT_TRUE(s);
  ASSERT_TRUE(s->left_shock() && s->right_shock());
  const Real rs = s->rho_star(), us = s->u_star(), ps = s->p_star();
  for (auto [k, speed] : {std::pair{l, s->left_head()}, std::pair{r, s->right_head()}}) {
    const Real mass_star = rs * (us - speed), mass_k = k.rho * (k.u - speed);
    EXPECT_LT(std::abs(mass_star - mass_k), 1e-11 * std::abs(mass_k));
    const Real mom_star = mass_star * us + ps, mom_k = mass_k * k.u + water.pressure(k.rho);
    EXPECT_LT(std::abs(mom_star - mom_k), 1e-11 * std::abs(mom_k));
  }
}

TEST(ExactRiemann, WaveFunctionDerivativeTendsToCOverRhoAboveRhoK) {
  const RiemannState k{1100.0, 0.0};
  const Real limit = water.sound_speed(k.rho) / k.rho;
  for (Real eps : {1e-15, 1e-12, 1e-9, 1e-6}) {
    const Real rho = k.rho * (1.0 + eps);
    const Real jump = rho - k.rho;  // the representable distance
    Real d = 0;
    const Real f = ExactRiemann::wave_function(water, k, rho, &d);
    EXPECT_TRUE(std::isfinite(d)) << eps;
    EXPECT_LT(rel(d, limit), 5.0 * eps + 1e-13) << eps;
    EXPECT_GT(f, 0.0) << eps;
    EXPECT_LT(rel(f, limit * jump), 5.0 * eps + 1e-12) << eps;
  }
  Real d_at = 0;
  EXPECT_EQ(ExactRiemann::wave_function(water, k, k.rho, &d_at), 0.0);
  EXPECT_LT(rel(d_at, limit), 1e-15);
}

TEST(ExactRiemann, WaveFunctionDerivativeMatchesFiniteDifferencesOnBothBranches) {
  const RiemannState k{1000.0, 0.0};
  for (Real rho : {300.0, 800.0, 999.0, 1001.0, 1100.0, 1500.0, 2500.0}) {
    const Real h = 1e-5 * rho;
    Real d = 0, unused = 0;
    ExactRiemann::wave_function(water, k, rho, &d);
    const Real fd = (ExactRiemann::wave_function(water, k, rho + h, &unused) -
                     ExactRiemann::wave_function(water, k, rho - h, &unused)) /
                    (2.0 * h);
    EXPECT_LT(rel(d, fd), 1e-8) << rho;
  }
}

TEST(ExactRiemann, DetectsVacuumAtAndJustBeyondTheCriterion) {
  for (auto [rl, rr] : {std::pair{1000.0, 1000.0}, std::pair{1100.0, 950.0}}) {
    const Real crit = vacuum_du(rl, rr);
    auto solve_du = [&](Real du) { return ExactRiemann::solve(water, {rl, -0.5 * du}, {rr, 0.5 * du}); };
    EXPECT_FALSE(solve_du(crit)) << "at the criterion, " << rl << "|" << rr;
    EXPECT_FALSE(solve_du(crit * (1.0 + 1e-12))) << "just beyond";
    EXPECT_FALSE(solve_du(2.0 * crit)) << "well beyond";
    // Just short of it: a solution with a tiny density and a tension close to -B.
    const auto near = solve_du(crit * (1.0 - 1e-9));
    ASSERT_TRUE(near);
    EXPECT_GT(near->rho_star(), 0.0);
    EXPECT_LT(near->rho_star(), 0.01 * water.rho0);
    EXPECT_LT(near->p_star(), -0.999999 * water.B());
    EXPECT_TRUE(std::isfinite(near->sample(0.0).rho));
    EXPECT_LE(near->newton_iterations(), 8);
  }
  EXPECT_FALSE(ExactRiemann::solve(water, {0.0, 0.0}, {1000.0, 0.0})) << "zero density";
  EXPECT_FALSE(ExactRiemann::solve(water, {std::nan(""), 0.0}, {1000.0, 0.0})) << "NaN input";
}

TEST(ExactRiemann, SampleIsContinuousAcrossFanEdgesAndJumpsOnlyAtShocks) {
  const Real eps = 1e-7;
  // Seed (left fan, right shock) and a double rarefaction (two fans).
  for (auto [l, r] : {std::pair{RiemannState{1100.0, 0.0}, RiemannState{1000.0, 0.0}},
                      std::pair{RiemannState{1000.0, -100.0}, RiemannState{1050.0, 150.0}}}) {
    const auto s = ExactRiemann::solve(water, l, r);
    ASSERT_TRUE(s);
    std::vector<Real> edges = {s->left_head(), s->left_tail()};
    if (!s->right_shock()) {
      edges.push_back(s->right_tail());
      edges.push_back(s->right_head());
    }
    for (Real xi : edges) {
      const RiemannState a = s->sample(xi - eps), b = s->sample(xi + eps);
      EXPECT_LT(std::abs(a.rho - b.rho), 1e-8 * l.rho) << "edge " << xi;
      EXPECT_LT(std::abs(a.u - b.u), 1e-8 * water.c0) << "edge " << xi;
    }
    // Inside the left fan u = xi + c (the characteristic through the origin).
    const Real mid = 0.5 * (s->left_head() + s->left_tail());
    const RiemannState q = s->sample(mid);
    EXPECT_NEAR(q.u, mid + water.sound_speed(q.rho), 1e-9 * water.c0);
    EXPECT_EQ(s->sample(-1e4).rho, l.rho);
    EXPECT_EQ(s->sample(1e4).rho, r.rho);
    EXPECT_EQ(s->sample(s->u_star()).rho, s->rho_star());
  }
  // The seed's shock is a jump from rho* to rho_R.
  const auto seed = ExactRiemann::solve(water, {1100.0, 0.0}, {1000.0, 0.0});
  EXPECT_NEAR(seed->sample(seed->right_head() - eps).rho, seed->rho_star(), 1e-9);
  EXPECT_EQ(seed->sample(seed->right_head() + eps).rho, 1000.0);
}

// ---- SimpleWaveInlet ------------------------------------------------------------------------

TEST(SimpleWaveInlet, LinearLimitMatchesAcoustics) {
  const Real U0 = 1e-3, f = 200.0, w = 2.0 * std::numbers::pi * f;
  const SimpleWaveInlet sw(water, U0, f);
  const Real t = 2e-3;
  Real max_du = 0, max_dp = 0;
  for (int i = 0; i < 200; ++i) {
    const Real x = water.c0 * t * (i + 0.5) / 200.0;
    const RiemannState q = sw.sample(x, t);
    const Real u_ac = U0 * std::sin(w * (t - x / water.c0));
    max_du = std::max(max_du, std::abs(q.u - u_ac));
    max_dp = std::max(max_dp, std::abs(water.pressure(q.rho) - water.rho0 * water.c0 * u_ac));
  }
  // Nonlinear corrections are O(U0 / c0) relative: ~1e-6.
  EXPECT_LT(max_du, 1e-5 * U0) << max_du;
  EXPECT_LT(max_dp, 1e-5 * water.rho0 * water.c0 * U0) << max_dp;
}

TEST(SimpleWaveInlet, FluidAheadOfTheFrontIsAtRest) {
  const SimpleWaveInlet sw(water, 5.0, 100.0);
  const Real t = 1e-3, front = water.c0 * t;
  for (Real x : {front, front * (1.0 + 1e-9), 2.0 * front}) {
    const RiemannState q = sw.sample(x, t);
    EXPECT_EQ(q.u, 0.0) << x;
    EXPECT_EQ(q.rho, water.rho0) << x;
  }
  // Behind the front the wave starts from u = 0 (sin(0)) and grows continuously.
  const RiemannState behind = sw.sample(front * (1.0 - 1e-6), t);
  EXPECT_GT(behind.u, 0.0);
  EXPECT_LT(behind.u, 1e-3);
  EXPECT_EQ(sw.sample(0.5, 0.0).rho, water.rho0);
}

TEST(SimpleWaveInlet, CharacteristicsCarryTheInletValueAndTheInvariant) {
  const Real U0 = 20.0, f = 100.0, w = 2.0 * std::numbers::pi * f;
  const SimpleWaveInlet sw(water, U0, f);
  const Real t = 4e-3;
  ASSERT_LT(water.c0 * t, sw.shock_distance());  // before any shock
  const Real k = 0.5 * (water.gamma + 1.0) * U0;
  const Real invariant = -2.0 * water.c0 / (water.gamma - 1.0);
  for (Real tau : {0.1e-3, 1.3e-3, 2.5e-3, 3.7e-3, 3.99e-3}) {
    const Real x = (water.c0 + k * std::sin(w * tau)) * (t - tau);
    const RiemannState q = sw.sample(x, t);
    EXPECT_NEAR(q.u, U0 * std::sin(w * tau), 1e-9 * U0) << tau;
    EXPECT_NEAR(q.u - 2.0 * water.sound_speed(q.rho) / (water.gamma - 1.0), invariant, 1e-9) << tau;
  }
  EXPECT_NEAR(sw.sample(0.0, t).u, U0 * std::sin(w * t), 1e-12);
}

TEST(SimpleWaveInlet, ShockDistanceIsTwoC0SquaredOverGammaPlusOneU0Omega) {
  const SimpleWaveInlet sw(water, 10.0, 50.0);
  const Real expected = 2.0 * water.c0 * water.c0 / (8.0 * 10.0 * 2.0 * std::numbers::pi * 50.0);
  EXPECT_LT(rel(sw.shock_distance(), expected), 1e-14);
  EXPECT_TRUE(std::isinf(SimpleWaveInlet(water, 0.0, 50.0).shock_distance()));
}

// ---- PeriodicSimpleWave ---------------------------------------------------------------------

TEST(PeriodicSimpleWave, EqualsTheInitialDataAtTimeZero) {
  const Real A = 15.0, L = 0.4, x0 = -0.1, rho_b = 1020.0, u_b = 3.0;
  const PeriodicSimpleWave pw(water, A, L, rho_b, u_b, x0);
  const Real c_b = water.sound_speed(rho_b);
  for (int i = 0; i <= 40; ++i) {
    const Real x = x0 + L * i / 40.0;
    const RiemannState q = pw.sample(x, 0.0);
    const Real u = u_b + A * std::sin(2.0 * std::numbers::pi * (x - x0) / L);
    EXPECT_NEAR(q.u, u, 1e-12 * A) << x;
    EXPECT_NEAR(water.sound_speed(q.rho), c_b + 0.5 * (water.gamma - 1.0) * (u - u_b), 1e-9) << x;
  }
  EXPECT_NEAR(pw.sample(x0, 0.0).rho, rho_b, 1e-9);
}

TEST(PeriodicSimpleWave, RiemannInvariantIsConstantAndValuesTravelAtUPlusC) {
  const Real A = 15.0, L = 0.4, x0 = 0.0, rho_b = 1000.0, u_b = -5.0;
  const PeriodicSimpleWave pw(water, A, L, rho_b, u_b, x0);
  const Real g = water.gamma, c_b = water.sound_speed(rho_b);
  const Real invariant = u_b - 2.0 * c_b / (g - 1.0);
  const Real t = 0.9 * pw.breaking_time();
  for (int i = 0; i < 50; ++i) {
    const Real foot = x0 + L * i / 50.0;
    const Real u0 = u_b + A * std::sin(2.0 * std::numbers::pi * (foot - x0) / L);
    const Real speed = u0 + c_b + 0.5 * (g - 1.0) * (u0 - u_b);
    const RiemannState q = pw.sample(foot + speed * t, t);
    EXPECT_NEAR(q.u, u0, 1e-9 * A) << foot;
    EXPECT_NEAR(q.u - 2.0 * water.sound_speed(q.rho) / (g - 1.0), invariant, 1e-9) << foot;
  }
}

TEST(PeriodicSimpleWave, IsPeriodicAndTendsToLinearAcoustics) {
  const Real L = 0.4;
  const PeriodicSimpleWave pw(water, 10.0, L, 1000.0, 0.0, 0.0);
  const Real t = 0.5 * pw.breaking_time();
  for (Real x : {0.013, 0.2, 0.37}) {
    EXPECT_NEAR(pw.sample(x + L, t).u, pw.sample(x, t).u, 1e-9);
    EXPECT_NEAR(pw.sample(x - 3.0 * L, t).rho, pw.sample(x, t).rho, 1e-9);
  }
  const Real A = 1e-4;
  const PeriodicSimpleWave lin(water, A, L, 1000.0, 0.0, 0.0);
  const Real tl = 3e-4;
  for (Real x : {0.0, 0.1, 0.25}) {
    const Real u_ac = A * std::sin(2.0 * std::numbers::pi * (x - water.c0 * tl) / L);
    EXPECT_NEAR(lin.sample(x, tl).u, u_ac, 1e-5 * A) << x;  // nonlinear shift ~2e-6 A
  }
}

}  // namespace
