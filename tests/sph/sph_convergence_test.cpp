// Convergence of the SPH-ALE solver against exact solutions: the seed's shock tube
// (docs/theory.md §9.1) and a periodic small-amplitude simple wave (§9.3).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sph_support.hpp"

namespace {

using pelton::BoundaryType;
using pelton::Index;
using pelton::Real;
using pelton::sph::Settings;
using pelton::sph::Transport;
using namespace sphtest;

constexpr Real kRhoStar = 1052.3324349;

struct TubeResult {
  Real l1 = 0;
  Real plateau_dev = 0;  ///< max |rho - rho*| / rho* over x in [0.3, 0.7]
};

TubeResult shock_tube_run(Index particles, Transport transport, bool renormalise) {
  Problem su;
  su.faces = all(BoundaryType::transmissive);
  su.initial = shock_tube();
  Settings s;
  s.particles = particles;
  s.transport = transport;
  s.renormalise = renormalise;
  s.limiter = pelton::Limiter::minmod;
  s.h_over_dx = 1.97;
  auto d = make_domain<1>(make_context(su), s);
  Runner r{d.get()};
  r.cfl = 0.4;
  EXPECT_FALSE(r.run_to(2.0e-4));
  const auto smp = d->samples();
  TubeResult res;
  res.l1 = shock_tube_l1(smp, 2.0e-4);
  for (std::size_t i = 0; i < smp.size(); ++i)
    if (smp.x[i] > 0.3 && smp.x[i] < 0.7)
      res.plateau_dev = std::max(res.plateau_dev, std::abs(smp.rho[i] - kRhoStar) / kRhoStar);
  return res;
}

/// Least-squares slope of log(error) against log(1/N).
Real observed_order(const std::vector<Real>& n, const std::vector<Real>& e) {
  Real sx = 0, sy = 0, sxx = 0, sxy = 0;
  const Real k = static_cast<Real>(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    const Real x = -std::log(n[i]), y = std::log(e[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

void check_shock_tube(Transport transport, bool renormalise) {
  const std::vector<Real> ns{250, 500, 1000, 2000};
  std::vector<Real> l1;
  for (Real n : ns) {
    const TubeResult r = shock_tube_run(static_cast<Index>(n), transport, renormalise);
    l1.push_back(r.l1);
    ::testing::Test::RecordProperty("L1_" + std::to_string(static_cast<int>(n)), std::to_string(r.l1));
    if (n >= 1000) {
      EXPECT_LT(r.plateau_dev, 1e-3) << n << " particles";
    }
  }
  const Real order = observed_order(ns, l1);
  ::testing::Test::RecordProperty("order", std::to_string(order));
  EXPECT_GE(order, 0.8) << "L1 " << l1[0] << " " << l1[1] << " " << l1[2] << " " << l1[3];
  for (std::size_t i = 1; i < l1.size(); ++i) EXPECT_LT(l1[i], 0.75 * l1[i - 1]);
}

TEST(SphAleShockTube, LagrangianRenormalisedConvergesAtFirstOrderWithCorrectPlateau) {
  check_shock_tube(Transport::lagrangian, true);
}

TEST(SphAleShockTube, EulerianConvergesAtFirstOrderWithCorrectPlateau) {
  check_shock_tube(Transport::eulerian, false);
}

// ---- periodic simple wave ------------------------------------------------------------

/// Exact right-running simple wave with u(x, 0) = U sin(k x): u - 2c/(gamma-1) is uniform,
/// so c = c0 + (gamma-1)/2 u, and u is carried at c0 + (gamma+1)/2 u (implicit in u).
void simple_wave(Real x, Real t, Real U, Real& rho, Real& u) {
  const auto eos = water();
  const Real k = 2 * std::numbers::pi;
  const Real a = 0.5 * (eos.gamma + 1);
  u = U * std::sin(k * (x - eos.c0 * t));
  for (int it = 0; it < 50; ++it) {
    const Real ph = k * (x - (eos.c0 + a * u) * t);
    const Real f = u - U * std::sin(ph), df = 1 + U * std::cos(ph) * k * a * t;
    const Real du = f / df;
    u -= du;
    if (std::abs(du) < 1e-15) break;
  }
  rho = eos.density_from_sound_speed(eos.c0 + 0.5 * (eos.gamma - 1) * u);
}

Real acoustic_l1(Index particles, pelton::Limiter limiter) {
  const Real U = 1.0;
  Problem su;
  su.faces = all(BoundaryType::periodic);
  su.initial = [U](const Real* x, Real& rho, Real* v) { simple_wave(x[0], 0, U, rho, v[0]); };
  Settings s;
  s.particles = particles;
  s.limiter = limiter;
  s.renormalise = true;
  s.h_over_dx = 1.97;
  auto d = make_domain<1>(make_context(su), s);
  Runner r{d.get()};
  const Real T = 1.0 / 1450.0;  // one period
  EXPECT_FALSE(r.run_to(T));
  const auto smp = d->samples();
  Real e = 0, ws = 0;
  for (std::size_t i = 0; i < smp.size(); ++i) {
    Real rho = 0, u = 0;
    simple_wave(smp.x[i], T, U, rho, u);
    e += smp.weight[i] * std::abs(smp.rho[i] - rho);
    ws += smp.weight[i];
  }
  return e / ws;
}

TEST(SphAleAcousticWave, ConvergesAtSecondOrderWithSmoothLimiters) {
  // Measured (Lagrangian, renormalised, h/dx 1.97, SSP-RK2, one period, U = 1 m/s):
  // unlimited 2.00, van Leer 2.0, minmod 1.8 (clipped extrema) between 64 and 256.
  struct Case {
    pelton::Limiter limiter;
    Real min_order;
  };
  for (const Case& c : {Case{pelton::Limiter::unlimited, 1.9}, Case{pelton::Limiter::van_leer, 1.8},
                        Case{pelton::Limiter::minmod, 1.6}}) {
    const std::vector<Real> ns{64, 128, 256};
    std::vector<Real> e;
    for (Real n : ns) e.push_back(acoustic_l1(static_cast<Index>(n), c.limiter));
    EXPECT_GE(observed_order(ns, e), c.min_order) << e[0] << " " << e[1] << " " << e[2];
  }
  // First order without reconstruction.
  const Real e1 = acoustic_l1(128, pelton::Limiter::none), e2 = acoustic_l1(256, pelton::Limiter::none);
  EXPECT_GT(std::log2(e1 / e2), 0.8);
  EXPECT_LT(std::log2(e1 / e2), 1.2);
}

}  // namespace
