// Properties of the SPH-ALE discretisation: conservation, free-stream preservation,
// Galilean consistency, mirror symmetry, failure reporting, transport field, coupling hooks.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sph_support.hpp"

namespace {

using pelton::BoundaryType;
using pelton::Index;
using pelton::Real;
using pelton::sph::Settings;
using pelton::sph::SphAle;
using pelton::sph::Transport;
using namespace sphtest;

constexpr Real kPi = std::numbers::pi;

/// Smooth waves plus two jumps: exercises limiter, shocks and rarefactions.
pelton::InitialState rough_1d() {
  return [](const Real* x, Real& rho, Real* v) {
    rho = 1000.0 + 30.0 * std::sin(2 * kPi * x[0]) + (x[0] > 0.3 && x[0] < 0.6 ? 60.0 : 0.0);
    v[0] = 25.0 * std::cos(6 * kPi * x[0]) + 10.0;
  };
}

pelton::InitialState rough_2d() {
  return [](const Real* x, Real& rho, Real* v) {
    rho = 1000.0 + 20.0 * std::sin(2 * kPi * x[0]) * std::cos(2 * kPi * x[1]) +
          ((x[0] - 0.5) * (x[0] - 0.5) + (x[1] - 0.4) * (x[1] - 0.4) < 0.04 ? 50.0 : 0.0);
    v[0] = 15.0 * std::cos(2 * kPi * x[1]) + 5.0;
    v[1] = -10.0 * std::sin(2 * kPi * x[0]);
  };
}

struct Drift {
  Real mass = 0;
  std::array<Real, 3> momentum{0, 0, 0};  ///< relative to total mass * c0
};

Drift drift(const pelton::Totals& a, const pelton::Totals& b) {
  Drift d;
  d.mass = std::abs(b.mass - a.mass) / a.mass;
  for (std::size_t k = 0; k < 3; ++k)
    d.momentum[k] = std::abs(b.momentum[k] - a.momentum[k]) / (a.mass * 1450.0);
  return d;
}

struct Variant {
  Transport transport;
  pelton::Limiter limiter;
  bool renormalise;
};

const Variant kVariants[] = {
    {Transport::lagrangian, pelton::Limiter::minmod, false},
    {Transport::lagrangian, pelton::Limiter::van_leer, true},
    {Transport::eulerian, pelton::Limiter::superbee, false},
    {Transport::eulerian, pelton::Limiter::none, true},
};

Settings settings(Index particles, const Variant& v) {
  Settings s;
  s.particles = particles;
  s.transport = v.transport;
  s.limiter = v.limiter;
  s.renormalise = v.renormalise;
  s.h_over_dx = 1.97;
  return s;
}

TEST(SphAleConservation, MassAndMomentumToRoundOffPeriodic1D) {
  for (const Variant& v : kVariants) {
    Problem su;
    su.faces = all(BoundaryType::periodic);
    su.initial = rough_1d();
    auto d = make_domain<1>(make_context(su), settings(300, v));
    const auto t0 = d->totals();
    Runner r{d.get()};
    ASSERT_FALSE(r.run_to(1.0, 300));  // 300 steps
    const Drift dr = drift(t0, d->totals());
    EXPECT_LT(dr.mass, 1e-13);
    EXPECT_LT(dr.momentum[0], 1e-13);
    // The run really changed the state (momentum is redistributed, not frozen).
    EXPECT_GT(std::abs(d->samples().v[150] - 10.0 - 25.0 * std::cos(6 * kPi * d->samples().x[150])), 1e-3);
  }
}

TEST(SphAleConservation, MassToRoundOffBetweenWalls1D) {
  for (const Variant& v : kVariants) {
    Problem su;
    su.faces = all(BoundaryType::wall);
    su.initial = rough_1d();
    auto d = make_domain<1>(make_context(su), settings(300, v));
    const auto t0 = d->totals();
    Runner r{d.get()};
    ASSERT_FALSE(r.run_to(1.0, 300));
    EXPECT_LT(drift(t0, d->totals()).mass, 1e-13);
    // Walls push: momentum is not conserved, it must have changed.
    EXPECT_GT(drift(t0, d->totals()).momentum[0], 1e-6);
  }
}

TEST(SphAleConservation, MassAndMomentumToRoundOffPeriodic2D) {
  for (const Variant& v : {kVariants[0], kVariants[3]}) {
    Problem su;
    su.dim = 2;
    su.faces = all(BoundaryType::periodic);
    su.initial = rough_2d();
    auto d = make_domain<2>(make_context(su), settings(32, v));
    ASSERT_EQ(d->points(), 32u * 32u);
    const auto t0 = d->totals();
    Runner r{d.get()};
    ASSERT_FALSE(r.run_to(1.0, 40));
    const Drift dr = drift(t0, d->totals());
    EXPECT_LT(dr.mass, 1e-13);
    EXPECT_LT(dr.momentum[0], 1e-13);
    EXPECT_LT(dr.momentum[1], 1e-13);
  }
}

TEST(SphAleConservation, MassAndMomentumToRoundOffPeriodic3D) {
  Problem su;
  su.dim = 3;
  su.faces = all(BoundaryType::periodic);
  su.initial = [](const Real* x, Real& rho, Real* v) {
    rho = 1000.0 + 20.0 * std::sin(2 * kPi * x[0]) * std::cos(2 * kPi * x[1]) * std::sin(2 * kPi * x[2]);
    v[0] = 10.0 * std::cos(2 * kPi * x[2]);
    v[1] = -5.0 * std::sin(2 * kPi * x[0]);
    v[2] = 3.0;
  };
  Settings s = settings(10, kVariants[1]);
  s.h_over_dx = 1.3;  // keeps the 3D pair count (and the test) small
  auto d = make_domain<3>(make_context(su), s);
  ASSERT_EQ(d->points(), 1000u);
  const auto t0 = d->totals();
  Runner r{d.get()};
  ASSERT_FALSE(r.run_to(1.0, 8));
  const Drift dr = drift(t0, d->totals());
  EXPECT_LT(dr.mass, 1e-13);
  for (int k = 0; k < 3; ++k) EXPECT_LT(dr.momentum[static_cast<std::size_t>(k)], 1e-13) << k;
}

TEST(SphAleConservation, MassAndAxialMomentumInPeriodicChannelWithWalls2D) {
  Problem su;
  su.dim = 2;
  su.upper = {1.0, 0.5, 0};
  su.faces = all(BoundaryType::wall);
  su.faces[0] = su.faces[1] = BoundaryType::periodic;
  su.initial = rough_2d();
  auto d = make_domain<2>(make_context(su), settings(32, kVariants[1]));
  ASSERT_EQ(d->points(), 32u * 16u);
  EXPECT_GT(d->ghost_count(), 0u);
  const auto t0 = d->totals();
  Runner r{d.get()};
  ASSERT_FALSE(r.run_to(1.0, 40));
  const Drift dr = drift(t0, d->totals());
  EXPECT_LT(dr.mass, 1e-13);
  EXPECT_LT(dr.momentum[0], 1e-13);  // slip walls exert normal forces only
  EXPECT_GT(dr.momentum[1], 1e-7);
}

// ---- neighbour list reuse ---------------------------------------------------------------

TEST(SphAleNeighbours, VerletListReuseGivesBitwiseTheSameRun) {
  struct Case {
    int dim;
    BoundaryType face;
    Variant variant;
  };
  for (const Case& c :
       {Case{1, BoundaryType::wall, kVariants[0]}, Case{1, BoundaryType::periodic, kVariants[1]},
        Case{2, BoundaryType::wall, kVariants[1]}}) {
    std::array<std::vector<Real>, 2> state;
    std::array<std::size_t, 2> searches{};
    for (int k = 0; k < 2; ++k) {
      Problem su;
      su.dim = c.dim;
      su.faces = all(c.face);
      su.initial = c.dim == 1 ? rough_1d() : rough_2d();
      Settings s = settings(c.dim == 1 ? 300 : 24, c.variant);
      s.skin = k == 0 ? 0.0 : 0.15;
      std::shared_ptr<pelton::Domain> d;
      if (c.dim == 1) {
        auto d1 = make_domain<1>(make_context(su), s);
        d = d1;
        Runner r{d.get()};
        ASSERT_FALSE(r.run_to(1.0, 60));
        searches[k] = d1->searches();
      } else {
        auto d2 = make_domain<2>(make_context(su), s);
        d = d2;
        Runner r{d.get()};
        ASSERT_FALSE(r.run_to(1.0, 20));
        searches[k] = d2->searches();
      }
      state[k].assign(d->state().begin(), d->state().end());
    }
    ASSERT_EQ(state[0].size(), state[1].size());
    for (std::size_t q = 0; q < state[0].size(); ++q)
      ASSERT_EQ(state[0][q], state[1][q]) << c.dim << " " << q;
    EXPECT_LT(4 * searches[1], searches[0]) << searches[1] << " vs " << searches[0];
  }
}

// ---- free stream -----------------------------------------------------------------------

template <int D>
void expect_uniform(SphAle<D>& d, Real rho0, const std::array<Real, 3>& v0) {
  const auto s = d.samples();
  Real erho = 0, ev = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    erho = std::max(erho, std::abs(s.rho[i] - rho0) / rho0);
    for (int k = 0; k < D; ++k) ev = std::max(ev, std::abs(s.v[i * D + k] - v0[static_cast<std::size_t>(k)]));
  }
  EXPECT_LT(erho, 1e-12);
  EXPECT_LT(ev, 1e-9);
}

TEST(SphAleFreeStream, UniformFlowStaysUniform1D) {
  struct Case {
    BoundaryType face;
    Transport transport;
    Real u;
  };
  const Case cases[] = {{BoundaryType::periodic, Transport::lagrangian, 40.0},
                        {BoundaryType::periodic, Transport::eulerian, 40.0},
                        {BoundaryType::transmissive, Transport::eulerian, 40.0},
                        {BoundaryType::wall, Transport::lagrangian, 0.0},
                        {BoundaryType::wall, Transport::eulerian, 0.0}};
  for (const Case& c : cases) {
    for (bool renorm : {false, true}) {
      Problem su;
      su.faces = all(c.face);
      const Real u = c.u;
      su.initial = [u](const Real*, Real& rho, Real* v) {
        rho = 1020.0;
        v[0] = u;
      };
      Settings s;
      s.particles = 200;
      s.transport = c.transport;
      s.renormalise = renorm;
      auto d = make_domain<1>(make_context(su), s);
      Runner r{d.get()};
      ASSERT_FALSE(r.run_to(1.0, 100));
      expect_uniform(*d, 1020.0, {u, 0, 0});
    }
  }
}

TEST(SphAleFreeStream, UniformFlowStaysUniform2D) {
  for (Transport tr : {Transport::lagrangian, Transport::eulerian}) {
    Problem su;
    su.dim = 2;
    su.faces = all(BoundaryType::periodic);
    su.initial = [](const Real*, Real& rho, Real* v) {
      rho = 990.0;
      v[0] = 30.0;
      v[1] = -20.0;
    };
    Settings s;
    s.particles = 24;
    s.transport = tr;
    auto d = make_domain<2>(make_context(su), s);
    Runner r{d.get()};
    ASSERT_FALSE(r.run_to(1.0, 30));
    expect_uniform(*d, 990.0, {30.0, -20.0, 0});
  }
  // Fluid at rest in a closed box (walls, edge and corner ghosts).
  Problem su;
  su.dim = 2;
  su.initial = [](const Real*, Real& rho, Real* v) {
    rho = 1000.0;
    v[0] = v[1] = 0;
  };
  Settings s;
  s.particles = 20;
  auto d = make_domain<2>(make_context(su), s);
  Runner r{d.get()};
  ASSERT_FALSE(r.run_to(1.0, 30));
  expect_uniform(*d, 1000.0, {0, 0, 0});
}

// ---- Galilean consistency --------------------------------------------------------------

TEST(SphAleGalilean, LagrangianShockTubeMovesWithAddedVelocity) {
  const Real U = 200.0, t_end = 1.0e-4;
  std::array<pelton::Samples, 2> out;
  std::array<std::size_t, 2> steps{};
  for (int k = 0; k < 2; ++k) {
    Problem su;
    su.faces = all(BoundaryType::periodic);
    su.initial = shock_tube(0.5, k * U);
    Settings s;
    s.particles = 400;
    s.renormalise = true;
    auto d = make_domain<1>(make_context(su), s);
    Runner r{d.get()};
    ASSERT_FALSE(r.run_to(t_end));
    out[k] = d->samples();
    steps[k] = r.steps;
  }
  EXPECT_EQ(steps[0], steps[1]);  // c + |v - v0| is frame independent
  Real ex = 0, erho = 0, ev = 0;
  for (std::size_t i = 0; i < out[0].size(); ++i) {
    Real shift = out[1].x[i] - out[0].x[i] - U * t_end;
    shift -= std::round(shift);  // periodic wrap
    ex = std::max(ex, std::abs(shift));
    erho = std::max(erho, std::abs(out[1].rho[i] - out[0].rho[i]));
    ev = std::max(ev, std::abs(out[1].v[i] - U - out[0].v[i]));
  }
  EXPECT_LT(ex, 1e-12);
  EXPECT_LT(erho, 1e-8);  // rho ~ 1e3
  EXPECT_LT(ev, 1e-8);    // u* ~ 80 m/s
  // The waves did form.
  Real rmax = 0;
  for (Real r : out[0].rho) rmax = std::max(rmax, r);
  EXPECT_GT(rmax, 1050.0);
}

/// Piecewise-linear interpolation of a periodic particle profile at x.
Real profile_at(const pelton::Samples& s, Real x) {
  std::vector<std::pair<Real, Real>> pts;
  for (std::size_t i = 0; i < s.size(); ++i) pts.emplace_back(s.x[i] - std::floor(s.x[i]), s.rho[i]);
  std::sort(pts.begin(), pts.end());
  x -= std::floor(x);
  auto it = std::upper_bound(pts.begin(), pts.end(), std::pair<Real, Real>{x, -1e300});
  const auto hi = it == pts.end() ? std::pair<Real, Real>{pts.front().first + 1, pts.front().second} : *it;
  const auto lo =
      it == pts.begin() ? std::pair<Real, Real>{pts.back().first - 1, pts.back().second} : *(it - 1);
  return lo.second + (hi.second - lo.second) * (x - lo.first) / (hi.first - lo.first);
}

TEST(SphAleGalilean, EulerianShockTubeMovesWithAddedVelocity) {
  // Fixed particles see the flow through them: Galilean invariance holds only up to the
  // scheme's error, which the comparison measures against the error itself.
  const Real U = 100.0, t_end = 1.0e-4;
  std::array<pelton::Samples, 2> out;
  for (int k = 0; k < 2; ++k) {
    Problem su;
    su.faces = all(BoundaryType::periodic);
    su.initial = shock_tube(0.5, k * U);
    Settings s;
    s.particles = 800;
    s.transport = Transport::eulerian;
    auto d = make_domain<1>(make_context(su), s);
    Runner r{d.get()};
    ASSERT_FALSE(r.run_to(t_end));
    out[k] = d->samples();
  }
  // Difference of the profiles after undoing the shift, and each run's distance to the
  // exact solution (in the periodic domain the jump at x = 0 makes its own waves; at
  // t_end neither pair of waves has reached the other).
  Real diff = 0, err0 = 0;
  const auto ex = pelton::ExactRiemann::solve(water(), {1100.0, 0}, {1000.0, 0});
  const auto ex2 = pelton::ExactRiemann::solve(water(), {1000.0, 0}, {1100.0, 0});
  for (std::size_t i = 0; i < out[0].size(); ++i) {
    const Real x = out[0].x[i];
    diff += std::abs(profile_at(out[1], x + U * t_end) - out[0].rho[i]) / out[0].size();
    const Real xi = (x - 0.5) / t_end;
    const Real ref =
        std::abs(x - 0.5) < 0.25 ? ex->sample(xi).rho : ex2->sample((x < 0.5 ? x : x - 1.0) / t_end).rho;
    err0 += std::abs(out[0].rho[i] - ref) / out[0].size();
  }
  EXPECT_LT(diff, 0.25 * err0) << "diff " << diff << " err " << err0;
}

// ---- mirror symmetry -------------------------------------------------------------------

TEST(SphAleSymmetry, SymmetricProblemStaysMirrorSymmetric1D) {
  for (const Variant& v : kVariants) {
    Problem su;
    su.initial = [](const Real* x, Real& rho, Real* vel) {
      const Real e = (x[0] - 0.5) / 0.08;
      rho = 1000.0 + 80.0 * std::exp(-e * e);
      vel[0] = 30.0 * std::sin(2 * kPi * (x[0] - 0.5));  // odd
    };
    auto d = make_domain<1>(make_context(su), settings(301, v));
    Runner r{d.get()};
    ASSERT_FALSE(r.run_to(1.0, 150));
    const auto s = d->samples();
    const std::size_t n = s.size();
    Real erho = 0, ev = 0, ex = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = n - 1 - i;
      erho = std::max(erho, std::abs(s.rho[i] - s.rho[j]));
      ev = std::max(ev, std::abs(s.v[i] + s.v[j]));
      ex = std::max(ex, std::abs(s.x[i] + s.x[j] - 1.0));
    }
    EXPECT_LT(erho, 1e-9);
    EXPECT_LT(ev, 1e-9);
    EXPECT_LT(ex, 1e-12);
  }
}

TEST(SphAleSymmetry, SymmetricProblemStaysMirrorSymmetric2D) {
  Problem su;
  su.dim = 2;
  su.faces = all(BoundaryType::wall);
  su.initial = [](const Real* x, Real& rho, Real* v) {
    const Real r2 = ((x[0] - 0.5) * (x[0] - 0.5) + (x[1] - 0.5) * (x[1] - 0.5)) / 0.02;
    rho = 1000.0 + 60.0 * std::exp(-r2);
    v[0] = v[1] = 0;
  };
  auto d = make_domain<2>(make_context(su), settings(24, kVariants[1]));
  Runner r{d.get()};
  ASSERT_FALSE(r.run_to(1.0, 30));
  const auto s = d->samples();
  const std::size_t nx = 24;
  Real e = 0;
  for (std::size_t iy = 0; iy < nx; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix) {
      const std::size_t a = iy * nx + ix, b = iy * nx + (nx - 1 - ix), c = (nx - 1 - iy) * nx + ix,
                        t = ix * nx + iy;  // transpose
      e = std::max({e, std::abs(s.rho[a] - s.rho[b]), std::abs(s.rho[a] - s.rho[c]),
                    std::abs(s.rho[a] - s.rho[t]), std::abs(s.v[2 * a] + s.v[2 * b]),
                    std::abs(s.v[2 * a + 1] - s.v[2 * b + 1]), std::abs(s.v[2 * a] - s.v[2 * t + 1])});
    }
  EXPECT_LT(e, 1e-9);
  EXPECT_GT(std::abs(s.v[2 * (12 * nx + 14)]), 1e-3);  // something moved
}

// ---- failures, checks ------------------------------------------------------------------

TEST(SphAleFailure, VacuumInRiemannProblemIsReportedWithParticle) {
  Problem su;
  su.faces = all(BoundaryType::transmissive);
  su.initial = [](const Real* x, Real& rho, Real* v) {
    rho = 1000.0;
    v[0] = x[0] < 0.5 ? -3000.0 : 3000.0;  // 6000 > 2 (c_L + c_R)/(gamma - 1) = 967
  };
  Settings s;
  s.particles = 100;
  s.limiter = pelton::Limiter::none;
  auto d = make_domain<1>(make_context(su), s);
  std::vector<Real> k(d->state().size());
  const auto f = d->rhs(0.0, k);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->what, "vacuum in Riemann problem");
  EXPECT_GE(f->index, 45u);
  EXPECT_LT(f->index, 50u);  // the first pair crossing x = 0.5 has i < 50
  EXPECT_NEAR(f->x[0], 0.5, 0.05);
  EXPECT_NEAR(f->rho, 1000.0, 1e-9);
  EXPECT_NEAR(f->v[0], -3000.0, 1e-9);
}

TEST(SphAleCheck, ReportsFirstBadParticle) {
  Problem su;
  su.initial = shock_tube();
  Settings s;
  s.particles = 50;
  auto d = make_domain<1>(make_context(su), s);
  EXPECT_FALSE(d->check());
  auto u = d->state();
  const std::size_t n = 50;
  u[n + 7] = -1e-6;      // volume of particle 7
  u[2 * n + 30] = -1.0;  // mass of particle 30
  auto f = d->check();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->index, 7u);
  EXPECT_EQ(f->what, "non-positive volume");
  u[n + 7] = 0.02;
  f = d->check();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->index, 30u);
  EXPECT_EQ(f->what, "non-positive density");
  EXPECT_NEAR(f->x[0], 0.61, 1e-12);
  u[3] = std::nan("");
  f = d->check();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->index, 3u);
  EXPECT_EQ(f->what, "non-finite state");
}

// ---- transport field, time step, gravity ---------------------------------------------

TEST(SphAleTransport, LagrangianIsBlendedToEulerianNearOpenFacesOnly) {
  Problem su;
  su.faces = all(BoundaryType::transmissive);
  su.faces[1] = BoundaryType::wall;
  su.initial = [](const Real*, Real& rho, Real* v) {
    rho = 1000.0;
    v[0] = 5.0;
  };
  Settings s;
  s.particles = 100;
  auto d = make_domain<1>(make_context(su), s);
  const Real R = d->support_radius();
  const auto v0 = d->transport_velocities();
  const auto x = d->positions();
  for (std::size_t i = 0; i < 100; ++i) {
    const Real dist = x[i];  // open face at x = 0; the wall at x = 1 is not buffered
    const Real expect = dist <= R ? 0.0 : dist >= 2 * R ? 5.0 : 5.0 * (dist / R - 1.0);
    EXPECT_NEAR(v0[i], expect, 1e-12) << i;
  }
}

TEST(SphAleTransport, PrescribedVelocityIsUsedAwayFromFaces) {
  Problem su;
  su.faces = all(BoundaryType::periodic);
  su.initial = [](const Real*, Real& rho, Real* v) {
    rho = 1000.0;
    v[0] = 0.0;
  };
  Settings s;
  s.particles = 100;
  s.transport = Transport::prescribed;
  s.transport_velocity = {-7.0, 0, 0};
  auto d = make_domain<1>(make_context(su), s);
  for (Real v0 : d->transport_velocities()) EXPECT_EQ(v0, -7.0);
  // The time step sees the flow relative to the particles: c + |v - v0|.
  EXPECT_NEAR(d->stable_dt(0.5), 0.5 * d->smoothing_length() / (1450.0 + 7.0), 1e-15);
  // Uniform fluid at rest seen by moving particles stays at rest.
  Runner r{d.get()};
  ASSERT_FALSE(r.run_to(1.0, 50));
  expect_uniform(*d, 1000.0, {0, 0, 0});
}

TEST(SphAleSource, GravityAddsMassTimesAcceleration) {
  Problem su;
  su.faces = all(BoundaryType::periodic);
  su.gravity = {-9.81, 0, 0};
  su.initial = [](const Real*, Real& rho, Real* v) {
    rho = 1000.0;
    v[0] = 0.0;
  };
  Settings s;
  s.particles = 64;
  auto d = make_domain<1>(make_context(su), s);
  std::vector<Real> k(d->state().size());
  ASSERT_FALSE(d->rhs(0.0, k));
  const auto m = d->state().subspan(2 * 64, 64);
  for (std::size_t i = 0; i < 64; ++i) {
    EXPECT_NEAR(k[3 * 64 + i], -9.81 * m[i], 1e-9 * m[i]);
    EXPECT_NEAR(k[2 * 64 + i], 0.0, 1e-9);
  }
}

// ---- coupling hooks --------------------------------------------------------------------

TEST(SphAleCoupling, TrivialOverlapGivesTheUncoupledRightHandSide) {
  Problem su;
  su.faces = all(BoundaryType::transmissive);
  su.initial = rough_1d();
  auto d = make_domain<1>(make_context(su), settings(200, kVariants[1]));
  std::vector<Real> k0(d->state().size()), k1(k0.size());
  ASSERT_FALSE(d->rhs(0.0, k0));
  pelton::Overlap o;
  o.w_bar.assign(d->volumes().begin(), d->volumes().end());
  o.x_bar.assign(d->positions().begin(), d->positions().end());
  d->set_overlap(o);
  ASSERT_FALSE(d->rhs(0.0, k1));
  for (std::size_t q = 0; q < k0.size(); ++q) EXPECT_EQ(k0[q], k1[q]) << q;
  d->set_overlap({});
  ASSERT_FALSE(d->rhs(0.0, k1));
  for (std::size_t q = 0; q < k0.size(); ++q) EXPECT_EQ(k0[q], k1[q]) << q;
}

TEST(SphAleCoupling, ExternalPointsActLikeTheParticlesTheyCover) {
  // First order: particles in [0.4, 0.6] are covered (w_bar = 0) and replaced by external
  // points with the same positions, volumes and states. The others must get the same
  // right-hand side (volumes included: external points get the particles' transport
  // rule, v0 = v when Lagrangian); covered particles act on nobody but still receive.
  for (Transport tr : {Transport::eulerian, Transport::lagrangian}) {
    Problem su;
    su.faces = all(BoundaryType::periodic);
    su.initial = rough_1d();
    Variant v{tr, pelton::Limiter::none, false};
    auto d = make_domain<1>(make_context(su), settings(200, v));
    std::vector<Real> k0(d->state().size()), k1(k0.size());
    ASSERT_FALSE(d->rhs(0.0, k0));
    const auto x = d->positions();
    const auto w = d->volumes();
    pelton::Overlap o;
    o.w_bar.assign(w.begin(), w.end());
    o.x_bar.assign(x.begin(), x.end());
    std::vector<bool> covered(200);
    for (std::size_t i = 0; i < 200; ++i) {
      if (x[i] < 0.4 || x[i] > 0.6) continue;
      covered[i] = true;
      o.w_bar[i] = 0;
      o.cells.x.push_back(x[i]);
      o.cells.volume.push_back(w[i]);
      o.cells.rho.push_back(d->densities()[i]);
      o.cells.v.push_back(d->velocities()[i]);
    }
    d->set_overlap(o);
    ASSERT_FALSE(d->rhs(0.0, k1));
    const std::size_t n = 200;
    Real scale = 0;
    for (std::size_t i = 0; i < n; ++i) scale = std::max(scale, std::abs(k0[3 * n + i]));
    for (std::size_t i = 0; i < n; ++i) {
      if (covered[i]) {
        EXPECT_NE(k1[2 * n + i], 0.0);  // still receives from its uncovered neighbours... or cells
        continue;
      }
      EXPECT_NEAR(k1[n + i], k0[n + i], 1e-12 * std::abs(k0[n + i]) + 1e-18) << i;  // volume
      EXPECT_NEAR(k1[2 * n + i], k0[2 * n + i], 1e-12 * scale) << i;
      EXPECT_NEAR(k1[3 * n + i], k0[3 * n + i], 1e-12 * scale) << i;
    }
  }
}

TEST(SphAleCoupling, CoveredParticleActsOnNobody) {
  Problem su;
  su.faces = all(BoundaryType::periodic);
  su.initial = rough_1d();
  auto d =
      make_domain<1>(make_context(su), settings(100, {Transport::eulerian, pelton::Limiter::none, false}));
  std::vector<Real> k0(d->state().size()), k1(k0.size());
  pelton::Overlap o;
  o.w_bar.assign(d->volumes().begin(), d->volumes().end());
  o.x_bar.assign(d->positions().begin(), d->positions().end());
  d->set_overlap(o);
  ASSERT_FALSE(d->rhs(0.0, k0));
  o.w_bar[50] = 0;  // covered: its neighbours lose exactly its contribution
  d->set_overlap(o);
  ASSERT_FALSE(d->rhs(0.0, k1));
  const std::size_t n = 100;
  EXPECT_EQ(k0[2 * n + 50], k1[2 * n + 50]);  // it still receives the same
  int changed = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (i != 50 && k0[2 * n + i] != k1[2 * n + i]) {
      ++changed;
      EXPECT_LE(std::abs(static_cast<int>(i) - 50), 4) << i;  // within the kernel support
    }
  EXPECT_GT(changed, 0);
}

}  // namespace
