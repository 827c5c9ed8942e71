// Numerics of the FV domain, driven directly (FvDomain + pelton::Integrator) with a
// test-local Rusanov flux, so that these tests prove the scheme and not a Riemann plugin.
#include <gtest/gtest.h>

#include <ctime>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>

#include "fv_support.hpp"

namespace {

using fvtest::Real;
using pelton::BoundaryType;
using pelton::Limiter;
using pelton::RiemannState;
using pelton::TimeScheme;

constexpr RiemannState kLeft{1100.0, 0.0};
constexpr RiemannState kRight{1000.0, 0.0};
constexpr Real kRhoStar = 1052.3324349;  // docs/theory.md §9.1

Real mass_of(const pelton::Domain& d) { return d.totals().mass; }
Real momentum_of(const pelton::Domain& d) { return d.totals().momentum[0]; }

/// Scale of momentum for round-off statements: sum V rho (|u| + c).
Real momentum_scale(const pelton::Domain& d) {
  const auto s = d.samples();
  const auto eos = fvtest::water();
  Real m = 0;
  for (std::size_t i = 0; i < s.size(); ++i) m += s.weight[i] * s.rho[i] * (std::abs(s.v[i]) + eos.sound_speed(s.rho[i]));
  return m;
}

// ---- mesh --------------------------------------------------------------------------------

TEST(FvMesh, GradedFacesAreMirrorSymmetricWithTheRequestedRatio) {
  for (std::size_t n : {7u, 8u}) {
    const Real r = 1.1;
    const auto f = pelton::fv::graded_faces(n, 0.2, 1.0, r);
    ASSERT_EQ(f.size(), n + 1);
    EXPECT_EQ(f.front(), 0.2);
    EXPECT_EQ(f.back(), 1.0);
    for (std::size_t l = 0; l < n; ++l) {
      const Real dl = f[l + 1] - f[l];
      const Real dm = f[n - l] - f[n - l - 1];
      EXPECT_NEAR(dl, dm, 1e-14) << "mesh not mirror symmetric at cell " << l;
      // Moving outwards from the middle, consecutive sizes grow by r.
      if (2 * l + 2 < n) {
        const Real inner = f[l + 2] - f[l + 1];
        EXPECT_NEAR(dl / inner, r, 1e-12) << "cell " << l;
      }
    }
    if (n % 2 == 0) {
      EXPECT_NEAR(f[n / 2] - f[n / 2 - 1], f[n / 2 + 1] - f[n / 2], 1e-14);
    }
  }
  const auto u = pelton::fv::graded_faces(4, 0.0, 1.0, 1.0);
  for (std::size_t l = 0; l < 4; ++l) EXPECT_NEAR(u[l + 1] - u[l], 0.25, 1e-15);
}

// ---- conservation ------------------------------------------------------------------------

class FvConservation : public ::testing::TestWithParam<std::tuple<Limiter, Real>> {};

TEST_P(FvConservation, MassAndMomentumToRoundOffOnPeriodicAxis) {
  const auto [lim, stretch] = GetParam();
  // A moving smooth pulse plus a jump: fluxes of every sign cross the periodic seam.
  auto init = [](const Real* x, Real& rho, Real* v) {
    rho = 1000.0 + 20.0 * std::exp(-100.0 * (x[0] - 0.3) * (x[0] - 0.3)) + (x[0] > 0.7 ? 30.0 : 0.0);
    v[0] = 40.0 * std::sin(2.0 * std::numbers::pi * x[0]) + 15.0;
  };
  auto ctx = fvtest::context(BoundaryType::periodic, init);
  auto d = fvtest::make_domain(200, ctx, lim, stretch);
  const Real m0 = mass_of(*d), p0 = momentum_of(*d), pscale = momentum_scale(*d);
  const auto st = fvtest::run(*d, TimeScheme::ssp_rk2, 0.4, 2e-4);
  ASSERT_FALSE(st.failure) << st.failure->failure.what;
  ASSERT_GT(st.steps, 100u);
  EXPECT_LT(std::abs(mass_of(*d) - m0) / m0, 1e-13);
  EXPECT_LT(std::abs(momentum_of(*d) - p0) / pscale, 1e-13);
}

TEST_P(FvConservation, MassToRoundOffAndMomentumStaysZeroBetweenWalls) {
  const auto [lim, stretch] = GetParam();
  // Symmetric data on the (mirror-symmetric) mesh: the wall forces cancel, total momentum 0.
  auto init = [](const Real* x, Real& rho, Real* v) {
    const Real y = x[0] - 0.5;
    rho = 1000.0 + 50.0 * std::exp(-200.0 * y * y);
    v[0] = 0.0;
  };
  auto ctx = fvtest::context(BoundaryType::wall, init);
  auto d = fvtest::make_domain(200, ctx, lim, stretch);
  const Real m0 = mass_of(*d), pscale = momentum_scale(*d);
  // Long enough for the pulses to hit the walls and come back.
  const auto st = fvtest::run(*d, TimeScheme::ssp_rk3, 0.4, 5e-4);
  ASSERT_FALSE(st.failure) << st.failure->failure.what;
  EXPECT_LT(std::abs(mass_of(*d) - m0) / m0, 1e-13);
  // Mirror symmetry holds to round-off only (the momentum flux adds its terms in another
  // order for the mirrored pair, and face coordinates round differently); superbee's
  // compressive switches amplify that (4e-12 measured on the stretched mesh, 1e-13 or less
  // with the other limiters).
  const Real sym = std::abs(momentum_of(*d)) / pscale;
  std::printf("[ walls ] limiter %d stretching %.2f: |momentum| / scale = %.2e\n", static_cast<int>(lim), stretch, sym);
  EXPECT_LT(sym, lim == Limiter::superbee ? 2e-11 : 2e-13);
  // The walls did something: the state is no longer at rest.
  const auto s = d->samples();
  EXPECT_GT(*std::max_element(s.v.begin(), s.v.end()), 1.0);
}

INSTANTIATE_TEST_SUITE_P(LimitersAndStretching, FvConservation,
                         ::testing::Combine(::testing::Values(Limiter::none, Limiter::minmod,
                                                              Limiter::van_leer, Limiter::superbee),
                                            ::testing::Values(1.0, 1.02)));

// ---- free stream -------------------------------------------------------------------------

TEST(FvFreeStream, UniformMovingStateIsPreservedOnEveryBoundaryAndMesh) {
  auto init = [](const Real*, Real& rho, Real* v) {
    rho = 1013.0;
    v[0] = 55.0;
  };
  for (auto type : {BoundaryType::periodic, BoundaryType::transmissive}) {
    for (Real stretch : {1.0, 0.97, 1.05}) {
      for (auto lim : {Limiter::none, Limiter::minmod, Limiter::van_leer, Limiter::superbee}) {
        auto ctx = fvtest::context(type, init);
        auto d = fvtest::make_domain(101, ctx, lim, stretch);
        const auto st = fvtest::run(*d, TimeScheme::ssp_rk3, 0.5, 1e-4);
        ASSERT_FALSE(st.failure);
        const auto s = d->samples();
        for (std::size_t i = 0; i < s.size(); ++i) {
          ASSERT_NEAR(s.rho[i], 1013.0, 1e-12 * 1013.0) << "cell " << i;
          ASSERT_NEAR(s.v[i], 55.0, 1e-11 * 55.0) << "cell " << i;
        }
      }
    }
  }
}

// ---- shock tube (docs/theory.md §4.3 and §9.1) ----------------------------------------------

struct ShockTubeResult {
  Real l1 = 0;
  Real plateau_dev = 0;  ///< max |rho - rho*| / rho* over the inner plateau
  Real mass_drift = 0;
  std::size_t steps = 0;
};

ShockTubeResult shock_tube(std::size_t cells, Limiter lim, Real stretch, Real shift, TimeScheme scheme,
                           Real t_end = 2e-4) {
  const RiemannState left{kLeft.rho, kLeft.u + shift}, right{kRight.rho, kRight.u + shift};
  const auto exact = pelton::ExactRiemann::solve(fvtest::water(), left, right);
  EXPECT_TRUE(exact);
  auto ctx = fvtest::context(BoundaryType::transmissive, fvtest::riemann_initial(0.5, left, right));
  auto d = fvtest::make_domain(cells, ctx, lim, stretch);
  const Real m0 = mass_of(*d);
  ShockTubeResult r;
  const auto st = fvtest::run(*d, scheme, 0.4, t_end);
  EXPECT_FALSE(st.failure);
  r.steps = st.steps;
  r.mass_drift = (mass_of(*d) - m0) / m0;
  r.l1 = fvtest::rho_error(*d, [&](Real x) { return exact->sample((x - 0.5) / t_end).rho; }).l1;
  const Real xa = 0.5 + exact->left_tail() * t_end, xb = 0.5 + exact->right_head() * t_end;
  const auto s = d->samples();
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.x[i] > xa + 0.05 && s.x[i] < xb - 0.05)
      r.plateau_dev = std::max(r.plateau_dev, std::abs(s.rho[i] - exact->rho_star()) / exact->rho_star());
  return r;
}

TEST(FvShockTube, L1ConvergesAndPlateauMatchesExactStarDensity) {
  std::vector<Real> h, e;
  for (std::size_t n : {250u, 500u, 1000u, 2000u}) {
    const auto r = shock_tube(n, Limiter::minmod, 1.0, 0.0, TimeScheme::ssp_rk2);
    std::printf("[ shock tube ] cells %5zu  steps %5zu  L1(rho) %.4e  plateau dev %.2e  mass drift %.1e\n",
                n, r.steps, r.l1, r.plateau_dev, r.mass_drift);
    h.push_back(1.0 / static_cast<Real>(n));
    e.push_back(r.l1);
    EXPECT_LT(r.plateau_dev, 1e-3) << n << " cells";
    // Transmissive ends let out the exponentially small precursors of the scheme (a signal
    // moves a cell per stage), hence not round-off on the coarsest mesh.
    EXPECT_LT(std::abs(r.mass_drift), 1e-10);
  }
  const Real order = fvtest::observed_order(h, e);
  std::printf("[ shock tube ] observed L1 order %.3f\n", order);
  EXPECT_GE(order, 0.8);
  // The exact reference value of docs/theory.md §9.1, independent of the core's exact solver.
  const auto exact = pelton::ExactRiemann::solve(fvtest::water(), kLeft, kRight);
  ASSERT_TRUE(exact);
  EXPECT_NEAR(exact->rho_star(), kRhoStar, 1e-6);
}

TEST(FvShockTube, FirstOrderWithoutLimiterIsConvergentButLessAccurate) {
  const auto r1 = shock_tube(500, Limiter::none, 1.0, 0.0, TimeScheme::euler);
  const auto r2 = shock_tube(500, Limiter::minmod, 1.0, 0.0, TimeScheme::ssp_rk2);
  const auto r3 = shock_tube(1000, Limiter::none, 1.0, 0.0, TimeScheme::euler);
  EXPECT_LT(r2.l1, 0.8 * r1.l1);
  EXPECT_LT(r3.l1, r1.l1);
}

TEST(FvShockTube, StretchedMeshIsConservativeAndConvergent) {
  std::vector<Real> h, e;
  for (std::size_t n : {250u, 500u, 1000u, 2000u}) {
    // Fixed mesh shape (largest/smallest cell about 3) as n grows: r = 3^(1/(n/2)).
    const Real r = std::pow(3.0, 2.0 / static_cast<Real>(n));
    const auto res = shock_tube(n, Limiter::minmod, r, 0.0, TimeScheme::ssp_rk2);
    std::printf("[ stretched shock tube ] cells %5zu  ratio %.5f  L1(rho) %.4e  plateau dev %.2e\n", n, r,
                res.l1, res.plateau_dev);
    h.push_back(1.0 / static_cast<Real>(n));
    e.push_back(res.l1);
    EXPECT_LT(std::abs(res.mass_drift), 1e-10);  // see the uniform case
    EXPECT_LT(res.plateau_dev, 1e-3);
  }
  const Real order = fvtest::observed_order(h, e);
  std::printf("[ stretched shock tube ] observed L1 order %.3f\n", order);
  EXPECT_GE(order, 0.8);
}

TEST(FvShockTube, GalileanShiftGivesTheSameErrorAndStarState) {
  for (std::size_t n : {500u, 1000u}) {
    const auto rest = shock_tube(n, Limiter::minmod, 1.0, 0.0, TimeScheme::ssp_rk2);
    const auto moving = shock_tube(n, Limiter::minmod, 1.0, 250.0, TimeScheme::ssp_rk2);
    std::printf("[ galilean ] cells %zu  L1 rest %.4e  moving %.4e  plateau dev %.2e\n", n, rest.l1,
                moving.l1, moving.plateau_dev);
    EXPECT_LT(moving.plateau_dev, 1e-3);
    EXPECT_NEAR(moving.l1, rest.l1, 0.25 * rest.l1);
  }
}

// ---- smooth acoustic wave ------------------------------------------------------------------

struct WaveCase {
  TimeScheme scheme;
  Limiter limiter;
  Real min_order;
};

class FvAcousticWave : public ::testing::TestWithParam<WaveCase> {};

std::vector<Real> wave_errors(const std::vector<std::size_t>& cells, TimeScheme scheme, Limiter lim,
                              bool stretched, std::vector<Real>& h) {
  const auto eos = fvtest::water();
  const Real amplitude = 2.0;  // m/s: rho' ~ 1.4 kg/m^3, far below breaking in one period
  const pelton::PeriodicSimpleWave wave(eos, amplitude, 1.0, eos.rho0, 0.0, 0.0);
  const Real t_end = 1.0 / eos.c0;  // one period
  EXPECT_LT(t_end, 0.1 * wave.breaking_time());
  std::vector<Real> err;
  h.clear();
  for (std::size_t n : cells) {
    auto ctx = fvtest::context(BoundaryType::periodic, fvtest::simple_wave_initial(wave));
    const Real r = stretched ? std::pow(2.0, 2.0 / static_cast<Real>(n)) : 1.0;
    auto d = fvtest::make_domain(n, ctx, lim, r);
    const auto st = fvtest::run(*d, scheme, 0.4, t_end);
    EXPECT_FALSE(st.failure);
    const auto e = fvtest::rho_error(*d, [&](Real x) { return wave.sample(x, t_end).rho; });
    h.push_back(1.0 / static_cast<Real>(n));
    err.push_back(e.l1);
    std::printf("[ acoustic wave ] cells %4zu  L1(rho) %.4e  Linf %.4e\n", n, e.l1, e.linf);
  }
  return err;
}

TEST_P(FvAcousticWave, ConvergesAtSecondOrderAgainstExactSimpleWave) {
  const auto c = GetParam();
  std::vector<Real> h;
  const auto err = wave_errors({50, 100, 200, 400}, c.scheme, c.limiter, false, h);
  // Asymptotic order from the two finest meshes, and the fit over all of them.
  const Real fine = std::log(err[2] / err[3]) / std::log(2.0);
  const Real fit = fvtest::observed_order(h, err);
  std::printf("[ acoustic wave ] observed order: fit %.3f, finest pair %.3f\n", fit, fine);
  EXPECT_GE(fine, c.min_order);
  EXPECT_GE(fit, c.min_order - 0.1);
}

INSTANTIATE_TEST_SUITE_P(MusclSsp, FvAcousticWave,
                         ::testing::Values(WaveCase{TimeScheme::ssp_rk2, Limiter::minmod, 1.8},
                                           WaveCase{TimeScheme::ssp_rk3, Limiter::minmod, 1.8},
                                           WaveCase{TimeScheme::ssp_rk2, Limiter::van_leer, 1.9},
                                           WaveCase{TimeScheme::ssp_rk3, Limiter::van_leer, 1.9}),
                         [](const auto& p) {
                           return std::string(p.param.scheme == TimeScheme::ssp_rk2 ? "SspRk2" : "SspRk3") +
                                  (p.param.limiter == Limiter::minmod ? "Minmod" : "VanLeer");
                         });

TEST(FvAcousticWaveFirstOrder, WithoutLimiterConvergesAtFirstOrder) {
  std::vector<Real> h;
  const auto err = wave_errors({100, 200, 400}, TimeScheme::euler, Limiter::none, false, h);
  const Real order = fvtest::observed_order(h, err);
  EXPECT_GT(order, 0.8);
  EXPECT_LT(order, 1.3);
}

TEST(FvAcousticWaveStretched, SmoothlyStretchedMeshStaysSecondOrder) {
  std::vector<Real> h;
  const auto err = wave_errors({50, 100, 200, 400}, TimeScheme::ssp_rk3, Limiter::van_leer, true, h);
  const Real fine = std::log(err[2] / err[3]) / std::log(2.0);
  std::printf("[ stretched acoustic wave ] finest-pair order %.3f\n", fine);
  EXPECT_GE(fine, 1.8);
}

// ---- boundaries ----------------------------------------------------------------------------

TEST(FvBoundary, InletImposesItsVelocityAndTheOutgoingInvariant) {
  auto ctx = fvtest::context(BoundaryType::transmissive, [](const Real*, Real& rho, Real* v) {
    rho = 1000.0;
    v[0] = 0.0;
  });
  ctx.boundaries[0].type = BoundaryType::inlet;
  ctx.boundaries[0].u = 10.0;
  auto d = fvtest::make_domain(200, ctx, Limiter::minmod);
  const auto st = fvtest::run(*d, TimeScheme::ssp_rk2, 0.4, 3e-4);
  ASSERT_FALSE(st.failure);
  const auto eos = fvtest::water();
  const Real rho_b = eos.density_from_sound_speed(eos.c0 + 0.5 * (eos.gamma - 1.0) * 10.0);
  const auto s = d->samples();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.x[i] > 0.3) break;
    EXPECT_NEAR(s.v[i], 10.0, 0.02 * 10.0) << "x = " << s.x[i];
    EXPECT_NEAR(s.rho[i], rho_b, 1e-4 * rho_b) << "x = " << s.x[i];
  }
  // Ahead of the front (c0 t ~ 0.44 m) the fluid is still at rest.
  EXPECT_NEAR(s.v.back(), 0.0, 1e-9);
}

// ---- coupled ghosts ------------------------------------------------------------------------

pelton::Context linear_context(Real slope) {
  return fvtest::context(BoundaryType::wall, [slope](const Real* x, Real& rho, Real* v) {
    rho = 1000.0 + slope * (x[0] - 0.25);
    v[0] = 0.0;
  });
}

TEST(FvCoupling, GhostPositionsAscendAroundAnInnerRegion) {
  auto ctx = linear_context(0.0);
  auto d = fvtest::make_domain(10, ctx, Limiter::minmod, 1.0, {}, std::pair<Real, Real>{0.25, 0.75});
  const auto g = d->coupled_ghost_positions();
  ASSERT_EQ(g.size(), 4u);
  const Real dx = 0.05;
  EXPECT_NEAR(g[0], 0.25 - 1.5 * dx, 1e-14);
  EXPECT_NEAR(g[1], 0.25 - 0.5 * dx, 1e-14);
  EXPECT_NEAR(g[2], 0.75 + 0.5 * dx, 1e-14);
  EXPECT_NEAR(g[3], 0.75 + 1.5 * dx, 1e-14);
  EXPECT_EQ(d->region().lower[0], 0.25);
  EXPECT_EQ(d->region().upper[0], 0.75);
  EXPECT_THROW(d->set_ghost_values(std::vector<Real>(3, 1000.0), std::vector<Real>(3, 0.0)), std::invalid_argument);

  // Region touching the lower global face: only the upper side is coupled.
  auto half = fvtest::make_domain(10, ctx, Limiter::minmod, 1.0, {}, std::pair<Real, Real>{0.0, 0.5});
  const auto gh = half->coupled_ghost_positions();
  ASSERT_EQ(gh.size(), 2u);
  EXPECT_NEAR(gh[0], 0.525, 1e-14);
  EXPECT_NEAR(gh[1], 0.575, 1e-14);
  // The whole domain: no coupled ghosts.
  EXPECT_TRUE(fvtest::make_domain(10, ctx)->coupled_ghost_positions().empty());
}

TEST(FvCoupling, SetGhostValuesDrivesTheBoundaryFluxes) {
  const Real slope = 40.0;  // kg/m^3 per m
  auto ctx = linear_context(slope);
  const std::size_t n = 10;
  auto d = fvtest::make_domain(n, ctx, Limiter::minmod, 1.0, {}, std::pair<Real, Real>{0.25, 0.75});
  const auto eos = fvtest::water();
  const auto faces_lo = d->lower_faces();
  const auto faces_hi = d->upper_faces();
  const auto vol = d->volumes();
  auto rho_lin = [&](Real x) { return 1000.0 + slope * (x - 0.25); };
  std::vector<Real> k(2 * n);

  // Standalone (no values yet): transmissive, zero-gradient ghosts. Cell 0 then sees the
  // pressure of its own (unreconstructed) state at its lower face.
  ASSERT_FALSE(d->rhs(0.0, k));
  const Real p_face1 = eos.pressure(rho_lin(faces_hi[0]));
  const Real p_face0 = eos.pressure(rho_lin(faces_lo[0]));
  const Real exact_grad = -(p_face1 - p_face0) / vol[0];
  EXPECT_GT(std::abs(k[n] - exact_grad), 1e-3 * std::abs(exact_grad));

  // Linear continuation in the documented order (ascending x): the MUSCL faces at the
  // region boundary become exact, so cell 0 gets exactly the linear pressure gradient.
  const auto g = d->coupled_ghost_positions();
  std::vector<Real> grho(g.size()), gu(g.size(), 0.0);
  for (std::size_t i = 0; i < g.size(); ++i) grho[i] = rho_lin(g[i]);
  d->set_ghost_values(grho, gu);
  ASSERT_FALSE(d->rhs(0.0, k));
  const Real scale = std::abs(exact_grad);
  EXPECT_NEAR(k[0], 0.0, 1e-9 * eos.rho0 * eos.c0 / vol[0]);
  EXPECT_NEAR(k[n], exact_grad, 1e-9 * scale);
  const Real exact_grad_last = -(eos.pressure(rho_lin(faces_hi[n - 1])) - eos.pressure(rho_lin(faces_lo[n - 1]))) / vol[n - 1];
  EXPECT_NEAR(k[2 * n - 1], exact_grad_last, 1e-9 * scale);

  // Swapping the two lower ghosts (wrong order) breaks it: the order matters.
  std::swap(grho[0], grho[1]);
  d->set_ghost_values(grho, gu);
  ASSERT_FALSE(d->rhs(0.0, k));
  EXPECT_GT(std::abs(k[n] - exact_grad), 1e-3 * scale);

  // A known inflow state on the lower side: the mass flux into cell 0 is the Riemann flux
  // between the ghost state and cell 0's reconstructed state.
  auto uniform = fvtest::make_domain(n, fvtest::context(BoundaryType::wall, [](const Real*, Real& rho, Real* v) {
                                       rho = 1000.0;
                                       v[0] = 0.0;
                                     }),
                                     Limiter::minmod, 1.0, {}, std::pair<Real, Real>{0.25, 0.75});
  const std::vector<Real> in_rho{1010.0, 1010.0, 1000.0, 1000.0}, in_u{5.0, 5.0, 0.0, 0.0};
  uniform->set_ghost_values(in_rho, in_u);
  ASSERT_FALSE(uniform->rhs(0.0, k));
  const auto f0 = fvtest::Rusanov(eos).flux({1010.0, 5.0}, {1000.0, 0.0}, 0.0);
  const auto f1 = pelton::physical_flux(eos, {1000.0, 0.0}, 0.0);
  EXPECT_NEAR(k[0], -(f1.mass - f0.mass) / vol[0], 1e-12 * std::abs(f0.mass / vol[0]));
  EXPECT_NEAR(k[n], -(f1.momentum - f0.momentum) / vol[0], 1e-12 * std::abs(f0.momentum / vol[0]));
  for (std::size_t l = 1; l < n; ++l) {
    EXPECT_EQ(k[l], 0.0);
    EXPECT_EQ(k[n + l], 0.0);
  }
}

TEST(FvCoupling, MeshAccessorsDescribeTheCells) {
  auto ctx = linear_context(10.0);
  auto d = fvtest::make_domain(16, ctx, Limiter::minmod, 1.1, {}, std::pair<Real, Real>{0.2, 0.9});
  pelton::MeshCoupling* m = d->mesh_coupling();
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->count(), 16u);
  Real vol = 0;
  for (std::size_t l = 0; l < 16; ++l) {
    EXPECT_NEAR(m->upper_faces()[l] - m->lower_faces()[l], m->volumes()[l], 1e-15);
    EXPECT_NEAR(m->centres()[l], 0.5 * (m->upper_faces()[l] + m->lower_faces()[l]), 1e-15);
    if (l > 0) {
      EXPECT_EQ(m->lower_faces()[l], m->upper_faces()[l - 1]);
    }
    EXPECT_NEAR(m->densities()[l], 1000.0 + 10.0 * (m->centres()[l] - 0.25), 1e-9);
    EXPECT_EQ(m->velocities()[l], 0.0);
    vol += m->volumes()[l];
  }
  EXPECT_NEAR(vol, 0.7, 1e-14);
  EXPECT_EQ(d->method(), "fv");
  EXPECT_EQ(d->points(), 16u);
  EXPECT_EQ(d->state().size(), 32u);
}

// ---- diagnostics ---------------------------------------------------------------------------

TEST(FvDiagnostics, StableDtTotalsSamplesAndCheck) {
  auto ctx = fvtest::context(BoundaryType::transmissive, fvtest::riemann_initial(0.5, {1100.0, -30.0}, {1000.0, 20.0}));
  auto d = fvtest::make_domain(100, ctx, Limiter::minmod, 1.02);
  const auto eos = fvtest::water();
  const auto s = d->samples();
  Real dxmin = 1e300, smax = 0, mass = 0, mom = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    dxmin = std::min(dxmin, s.weight[i]);
    smax = std::max(smax, std::abs(s.v[i]) + eos.sound_speed(s.rho[i]));
    mass += s.weight[i] * s.rho[i];
    mom += s.weight[i] * s.rho[i] * s.v[i];
    EXPECT_DOUBLE_EQ(s.p[i], eos.pressure(s.rho[i]));
  }
  EXPECT_NEAR(d->stable_dt(0.4), 0.4 * dxmin / smax, 1e-14 * 0.4 * dxmin / smax);
  EXPECT_NEAR(d->totals().mass, mass, 1e-12 * mass);
  EXPECT_NEAR(d->totals().momentum[0], mom, 1e-9 * std::abs(mom) + 1e-12);
  EXPECT_FALSE(d->check());

  auto u = d->state();
  u[37] = -1.0;
  d->state_changed(0.0);
  auto f = d->check();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->index, 37u);
  EXPECT_NE(f->what.find("density"), std::string::npos);
  std::vector<Real> k(200);
  EXPECT_TRUE(d->rhs(0.0, k));  // rhs refuses a non-positive state rather than computing garbage
  u[37] = std::nan("");
  d->state_changed(0.0);
  f = d->check();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->what, "non-finite density");
}

/// Fails on strong jumps, to see rhs report a Riemann failure.
class FailingRiemann final : public pelton::PointwiseRiemann<FailingRiemann> {
 public:
  using PointwiseRiemann::PointwiseRiemann;
  [[nodiscard]] pelton::RiemannFlux flux(pelton::RiemannState L, pelton::RiemannState R, Real s) const {
    auto f = pelton::physical_flux(eos_, L, s);
    f.ok = std::abs(L.rho - R.rho) < 50.0;
    return f;
  }
};

TEST(FvDiagnostics, RiemannFailureIsReturnedByRhs) {
  auto ctx = fvtest::context(BoundaryType::transmissive, fvtest::riemann_initial(0.5, kLeft, kRight));
  auto d = fvtest::make_domain(20, ctx, Limiter::minmod, 1.0, std::make_shared<FailingRiemann>(fvtest::water()));
  std::vector<Real> k(40);
  const auto f = d->rhs(0.0, k);
  ASSERT_TRUE(f);
  EXPECT_NE(f->what.find("Riemann"), std::string::npos);
  EXPECT_NEAR(f->x[0], 0.5, 1e-14);
  EXPECT_EQ(f->index, 10u);  // the cell above the failing face
}

// ---- throughput ------------------------------------------------------------------------------

TEST(FvPerformance, MusclSspRk2Throughput) {
  const std::size_t n = 20000;
  auto ctx = fvtest::context(BoundaryType::periodic, [](const Real* x, Real& rho, Real* v) {
    rho = 1000.0 + std::sin(2 * std::numbers::pi * x[0]);
    v[0] = 0.5 * std::cos(2 * std::numbers::pi * x[0]);
  });
  auto d = fvtest::make_domain(n, ctx, Limiter::minmod);
  pelton::Integrator integ(TimeScheme::ssp_rk2);
  pelton::Domain* doms[] = {d.get()};
  const std::string names[] = {"fv"};
  const int steps = 300;
  Real t = 0;
  // CPU time of this process: the machine is shared, wall time would measure the neighbours.
  const std::clock_t c0 = std::clock();
  for (int s = 0; s < steps; ++s) {
    const Real dt = d->stable_dt(0.4);  // as the run loop does
    ASSERT_FALSE(integ.step(doms, names, t, dt));
    t += dt;
  }
  const double sec = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  const double rate = static_cast<double>(n) * steps / sec;
  std::printf("[ performance ] MUSCL minmod + SSP-RK2 + stable_dt, test-local Rusanov: %.3g cell-steps/s (CPU time)\n",
              rate);
  RecordProperty("cell_steps_per_second", std::to_string(rate));
  // Loose on purpose (sanitizer and debug builds run here too); the measured number is reported.
  EXPECT_GT(rate, 1e6);
}

}  // namespace
