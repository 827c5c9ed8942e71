// Particle shifting for Lagrangian SPH-ALE (docs/theory.md §2.4, eq. 2.4b): a regular lattice
// is not shifted, the Taylor-Green vortex keeps its particles spread and converges where the
// unshifted run clusters them (and, at 100 x 100, fails), mass and momentum stay exact
// (shifting is a transport field: the ALE fluxes conserve for any v0), and the scenes it is
// not made for yet are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "free_surface_support.hpp"
#include "solver_test_support.hpp"
#include "test_files.hpp"

namespace {

using namespace free_surface_test;
using pelton::Real;

/// share/scenes/taylor_green_2d.toml (Lagrangian, periodic, U = 1, c0 = 10) to t = L/U.
pelton::RunResult taylor_green(const std::string& tag, int particles, const std::string& shifting) {
  pelton::RunResult r;
  run_into(tag, pelton::test::read_scene("taylor_green_2d.toml"),
           {{"run.end_time", "1.0"},
            {"domains.sph.particles", std::to_string(particles)},
            {"domains.sph.shifting", shifting}},
           r);
  return r;
}

TEST(Shifting, RegularLatticeAtRestIsNotShifted) {
  // A periodic box at rest: sum_j vol_j gradW_ij vanishes on the lattice (to round-off), so
  // v0 = v + dv stays 0 and the particles stay where they are.
  const std::string text = R"([run]
dimension = 2
end_time = 0.01
[fluid]
c0 = 10.0
[geometry]
lower = [0.0, 0.0]
upper = [1.0, 1.0]
[boundary]
xmin = "periodic"
xmax = "periodic"
ymin = "periodic"
ymax = "periodic"
[initial]
type = "uniform"
rho = 1000.0
u = [0.0, 0.0]
[domains.sph]
solver = "sph-ale"
particles = 20
shifting = 0.5
)";
  pelton::RunResult r;
  const auto dir = run_into("shift_rest", text, {}, r);
  ASSERT_EQ(r.exit_code, 0);
  const pelton::Samples f = read_samples(dir / "final.csv", 2);
  Real worst = 0;
  for (std::size_t i = 0; i < f.size(); ++i)
    for (int d = 0; d < 2; ++d) {
      const Real x = f.x[2 * i + static_cast<std::size_t>(d)];
      worst = std::max(worst, std::abs(std::fmod(x / 0.05, 1.0) - 0.5) * 0.05);
      worst = std::max(worst, std::abs(f.v[2 * i + static_cast<std::size_t>(d)]));
    }
  EXPECT_LT(worst, 1e-12);
}

TEST(Shifting, LagrangianTaylorGreenConvergesWithShiftingAndKeepsMassExact) {
  // Measured at t = L/U: L1(u) 0.166 and 0.0314 at 25 and 50 particles with C = 0.5 (order
  // 2.4), against 0.220 and 0.0756 unshifted (order 1.5); at 100 shifted 8.6e-3, where the
  // unshifted run fails at t = 0.3 s (docs/studies.md; 40 s, not run here).
  const pelton::RunResult s25 = taylor_green("tg25_shift", 25, "0.5");
  const pelton::RunResult s50 = taylor_green("tg50_shift", 50, "0.5");
  const pelton::RunResult l50 = taylor_green("tg50_plain", 50, "0.0");
  for (const auto* r : {&s25, &s50, &l50}) {
    ASSERT_EQ(r->exit_code, 0) << (r->failure ? r->failure->failure.what : "");
    ASSERT_TRUE(r->err_u);
    EXPECT_LT(std::abs(r->mass_drift), 1e-13);
  }
  const Real order = std::log2(s25.err_u->L1 / s50.err_u->L1);
  std::printf("Taylor-Green, Lagrangian, t = 1: L1(u) shifted %.4g (25), %.4g (50), order %.2f; unshifted %.4g (50)\n",
              s25.err_u->L1, s50.err_u->L1, order, l50.err_u->L1);
  EXPECT_GT(order, 2.0);
  EXPECT_LT(s50.err_u->L1, 0.5 * l50.err_u->L1);
}

TEST(Shifting, ScenesItIsNotMadeForAreRefused) {
  // shifting = 0.5 written into a shipped scene's particle domain.
  const auto with_shifting = [](const std::string& scene, const std::string& transport = "") {
    std::string text = pelton::test::read_scene(scene);
    const std::string key = "solver = \"sph-ale\"\n";
    text.insert(text.find(key) + key.size(), "shifting = 0.5\n");
    if (!transport.empty()) {
      const std::string t = "transport = \"lagrangian\"";
      text.replace(text.find(t), t.size(), "transport = \"" + transport + "\"");
    }
    return text;
  };
  const auto one_error = [](const std::string& text, const std::string& name, const std::string& want) {
    const auto e = pelton::test::diagnostics(text, registry(), name);
    ASSERT_EQ(e.size(), 1u) << name;
    EXPECT_NE(e[0].find(want), std::string::npos) << e[0];
  };
  EXPECT_TRUE(pelton::test::diagnostics(with_shifting("taylor_green_2d.toml"), registry(), "ok.toml").empty());
  one_error(with_shifting("taylor_green_2d.toml", "eulerian"), "eulerian.toml",
            "shifting moves Lagrangian particles: it needs transport = \"lagrangian\"");
  one_error(with_shifting("dam_break_2d.toml"), "surface.toml", "shifting is for fluid that fills the box");
  one_error(with_shifting("taylor_green_2d_coupled.toml"), "coupled.toml",
            "domains.sph.shifting: particle shifting in a scene with FV blocks is not supported yet");
}

}  // namespace
