// Solid obstacles in SPH-ALE (docs/theory.md §2.9, docs/scenes.md "Obstacles"): lattice
// points inside an obstacle hold no particle, wall points around its surface take the state
// of the fluid near them and exchange no mass. A tank with obstacles stays at rest as the
// plain tank does, concave corners with the box walls hold, the flow past a disc keeps the
// mirror symmetry of the scene, the dam break over an obstacle keeps its mass and its
// particles out of it, and bad obstacles are positioned errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "free_surface_support.hpp"
#include "pelton/domain.hpp"
#include "pelton/simulation.hpp"
#include "solver_test_support.hpp"
#include "test_files.hpp"

namespace {

using namespace free_surface_test;
using pelton::Real;

TEST(Obstacles, LatticePointsInsideAnObstacleHoldNoParticle) {
  // Spacing 0.05. The block [0.2, 0.4] x [0, 0.2] holds 4 x 4 lattice centres, the disc of
  // radius 0.1 about (0.7, 0.3) holds the 12 centres (0.625 + 0.05 i, 0.225 + 0.05 j) within
  // 0.1 of it; the fluid block [0, 1] x [0, 0.5] holds 20 x 10.
  const std::string extra =
      "[[domains.water.fluid]]\nlower = [0.0, 0.0]\nupper = [1.0, 0.5]\n"
      "[[domains.water.obstacle]]\nshape = \"block\"\nlower = [0.2, 0.0]\nupper = [0.4, 0.2]\n"
      "[[domains.water.obstacle]]\nshape = \"cylinder\"\ncenter = [0.7, 0.3]\nradius = 0.1\n";
  const auto scene = pelton::Scene::parse(box_scene(extra), "inside.toml", {}, registry());
  pelton::Simulation sim(scene, registry());
  const pelton::Samples s = sim.samples(0);
  int in_disc = 0;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 10; ++j) {
      const Real x = 0.025 + 0.05 * i, y = 0.025 + 0.05 * j;
      if (std::hypot(x - 0.7, y - 0.3) <= 0.1) ++in_disc;
    }
  EXPECT_EQ(in_disc, 12);
  ASSERT_EQ(s.size(), 200u - 16u - 12u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Real x = s.x[2 * i], y = s.x[2 * i + 1];
    EXPECT_FALSE(x >= 0.2 && x <= 0.4 && y <= 0.2) << x << " " << y;
    EXPECT_GT(std::hypot(x - 0.7, y - 0.3), 0.1) << x << " " << y;
  }
}

TEST(Obstacles, ShippedTankWithAStepABlockAndADiscStaysAtRestForOneSecond) {
  // share/scenes/hydrostatic_tank_obstacles_2d.toml: the plain tank's measures
  // (FreeSurface.ShippedTankStaysAtRestForOneSecond) with a step on the floor at the right
  // wall (concave corners with the floor and the wall), a submerged block and a disc.
  // Measured: |v| Linf 2.25e-3 m/s (plain tank 2.57e-3), largest within 2 dx of an obstacle 4.1e-4 m/s,
  // probes within 0.2 % of the column, surface +0.036 dx, mass drift 1e-15.
  pelton::RunResult r;
  const auto dir = run_into("tank_obstacles", pelton::test::read_scene("hydrostatic_tank_obstacles_2d.toml"), {}, r);
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  ASSERT_TRUE(r.err_velocity);
  const Probes p = read_probes(dir / "probes.csv");
  const std::size_t last = p.rows.size() - 1;
  EXPECT_DOUBLE_EQ(p.at(last, "t"), 1.0);
  const Real sqrt_gh = std::sqrt(9.81 * 1.0), dx = 1.0 / 40.0;
  std::printf("tank with obstacles after 1 s: p = %.1f %.1f %.1f Pa (column %.1f %.1f %.1f), |v| Linf %.3e m/s, "
              "surface %+.4f dx, mass drift %.2e\n",
              p.at(last, "p_025"), p.at(last, "p_050"), p.at(last, "p_075"), tait_column_pressure(0.75),
              tait_column_pressure(0.5), tait_column_pressure(0.25), r.err_velocity->Linf,
              (p.at(last, "surface") - p.at(0, "surface")) / dx, r.mass_drift);
  for (const auto& [name, depth] : {std::pair{"p_025", 0.75}, std::pair{"p_050", 0.5}, std::pair{"p_075", 0.25}})
    EXPECT_NEAR(p.at(last, name), tait_column_pressure(depth), 2e-3 * tait_column_pressure(depth)) << name;
  EXPECT_LT(r.err_velocity->Linf, 1e-3 * sqrt_gh);
  EXPECT_LT(std::abs(p.at(last, "surface") - p.at(0, "surface")), 0.1 * dx);
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);  // wall points exchange no mass

  // Next to the obstacles (within two spacings of a surface, the concave corners of the
  // step included) the water is as still as anywhere.
  const pelton::Samples f = read_samples(dir / "final.csv", 2);
  Real near = 0;
  std::size_t n_near = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Real x = f.x[2 * i], y = f.x[2 * i + 1];
    const auto outside = [](Real q, Real lo, Real hi) { return std::max({lo - q, 0.0, q - hi}); };
    const Real d_step = std::hypot(outside(x, 0.75, 1.0), outside(y, 0.0, 0.25));
    const Real d_block = std::hypot(outside(x, 0.2, 0.4), outside(y, 0.3, 0.45));
    const Real d_disc = std::hypot(x - 0.65, y - 0.7) - 0.1;
    if (std::min({d_step, d_block, d_disc}) > 2 * dx) continue;
    ++n_near;
    near = std::max(near, std::hypot(f.v[2 * i], f.v[2 * i + 1]));
  }
  std::printf("  %zu particles within 2 dx of an obstacle: |v| <= %.3e m/s\n", n_near, near);
  EXPECT_GT(n_near, 100u);
  EXPECT_LT(near, 3e-4 * sqrt_gh);
}

TEST(Obstacles, UniformFlowPastADiscKeepsTheMirrorSymmetryOfTheChannel) {
  // A channel periodic along x, walls at y = 0 and 0.5, water at rest and u = 1 m/s
  // impulsively (Ma = 0.05), no gravity, a disc of radius 0.06 on the centre line. The
  // scene is symmetric about y = 0.25, so the flow must be: v(x, y) = -v(x, 0.5 - y),
  // u and rho equal, to round-off (the pair sums add in different orders on the two
  // sides). The disc is impermeable: mass exact, every particle outside it.
  const std::string text = R"([run]
dimension = 2
end_time = 0.05
cfl = 0.5
integrator = "ssp-rk2"
[fluid]
c0 = 20.0
[geometry]
lower = [0.0, 0.0]
upper = [1.0, 0.5]
[boundary]
xmin = "periodic"
xmax = "periodic"
ymin = "wall"
ymax = "wall"
[initial]
type = "uniform"
rho = 1000.0
u = [1.0, 0.0]
[domains.water]
solver = "sph-ale"
particles = 100
[[domains.water.obstacle]]
shape = "cylinder"
center = [0.5, 0.25]
radius = 0.06
)";
  pelton::RunResult r;
  const auto dir = run_into("disc_channel", text, {}, r);
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);
  const pelton::Samples f = read_samples(dir / "final.csv", 2);
  // Partners by their initial lattice position is not what final.csv keeps; match the
  // mirror image of each particle's current position instead (positions are symmetric too).
  std::map<std::pair<long, long>, std::size_t> at;
  const auto key = [](Real x, Real y) { return std::pair{std::lround(x * 1e7), std::lround(y * 1e7)}; };
  for (std::size_t i = 0; i < f.size(); ++i) at[key(f.x[2 * i], f.x[2 * i + 1])] = i;
  Real worst_v = 0, worst_u = 0, worst_rho = 0, vmax = 0;
  std::size_t matched = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const auto it = at.find(key(f.x[2 * i], 0.5 - f.x[2 * i + 1]));
    if (it == at.end()) continue;
    ++matched;
    const std::size_t j = it->second;
    worst_v = std::max(worst_v, std::abs(f.v[2 * i + 1] + f.v[2 * j + 1]));
    worst_u = std::max(worst_u, std::abs(f.v[2 * i] - f.v[2 * j]));
    worst_rho = std::max(worst_rho, std::abs(f.rho[i] - f.rho[j]));
    vmax = std::max(vmax, std::abs(f.v[2 * i + 1]));
  }
  std::printf("disc in a channel: %zu of %zu particles matched by mirror position; asymmetry |v + v'| %.2e, "
              "|u - u'| %.2e, |rho - rho'| %.2e (largest |v| %.3f m/s)\n",
              matched, f.size(), worst_v, worst_u, worst_rho, vmax);
  EXPECT_EQ(matched, f.size());  // positions mirror to 1e-7 m
  EXPECT_GT(vmax, 0.1);          // the disc deflects the flow
  EXPECT_LT(worst_v, 1e-9);
  EXPECT_LT(worst_u, 1e-9);
  EXPECT_LT(worst_rho, 1e-9);
  // Nobody inside the disc beyond the lattice's resolution of its surface (check() would
  // have failed the run beyond dx): at most the depth of its notches, about dx/2.
  for (std::size_t i = 0; i < f.size(); ++i)
    EXPECT_GT(std::hypot(f.x[2 * i] - 0.5, f.x[2 * i + 1] - 0.25), 0.06 - 0.6 * 0.01) << i;
}

TEST(Obstacles, DamBreakOverTheObstacleKeepsMassExactAndEveryParticleOutOfItAndInTheTank) {
  // share/scenes/dam_break_obstacle_2d.toml at a/dx = 20, to T = 4.6 (the jet off the
  // obstacle hits the right wall). check() fails the run if a particle leaves the tank or
  // comes more than dx into the obstacle.
  pelton::RunResult r;
  const auto dir = run_into("dam_obstacle", pelton::test::read_scene("dam_break_obstacle_2d.toml"),
                            {{"domains.water.particles", "80"}}, r);
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);
  const Probes p = read_probes(dir / "probes.csv");
  // The surge reaches the obstacle (x = 0.292) and its pressure probe sees the impact,
  // well above the column's 1000 g 0.012 = 118 Pa at the probe's height once it is there.
  Real pmax = 0, front_max = 0;
  for (std::size_t i = 0; i < p.rows.size(); ++i) {
    if (!std::isnan(p.at(i, "p_obstacle"))) pmax = std::max(pmax, p.at(i, "p_obstacle"));
    front_max = std::max(front_max, p.at(i, "front"));
  }
  std::printf("dam break over the obstacle, a/dx = 20: p at the obstacle up to %.0f Pa, front up to %.3f m\n", pmax,
              front_max);
  EXPECT_GT(pmax, 1000.0 * 9.81 * 0.1);
  EXPECT_GT(front_max, 0.55);  // water beyond the obstacle, at the right wall
}

TEST(Obstacles, ThreeDimensionalTankWithACylinderStaysNearRest) {
  // A 1 x 0.5 x 1.2 m tank filled to 1 m (20 x 10 x 20 particles), a cylinder of radius
  // 0.12 m parallel to y through (0.5, *, 0.4), across the whole tank: it meets the y walls,
  // whose images mirror its wall points. Measured after 0.2 s: |v| Linf 4.0e-3 m/s (the
  // plain 3D tank: 4.3e-3 after 0.3 s), mass drift 1e-15.
  const std::string text = tank_3d_scene("0.2") + R"([[domains.water.obstacle]]
shape = "cylinder"
center = [0.5, 0.25, 0.4]
radius = 0.12
axis = "y"
)";
  pelton::RunResult r;
  run_into("tank3d_cylinder", text, {}, r);
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  ASSERT_TRUE(r.err_velocity);
  std::printf("3D tank with a cylinder after 0.2 s: |v| Linf %.3e m/s, mass drift %.2e, %zu particles\n",
              r.err_velocity->Linf, r.mass_drift, r.points);
  EXPECT_LT(r.points, 20u * 10u * 20u);
  EXPECT_LT(r.err_velocity->Linf, 2e-3 * std::sqrt(9.81));
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);
}

TEST(Obstacles, BadObstaclesArePositionedErrors) {
  const std::string extra =
      "[[domains.water.obstacle]]\nshape = \"block\"\nlower = [0.1, 0.1]\nupper = [0.2, 0.2]\nradius = 0.1\n"  // foreign key
      "[[domains.water.obstacle]]\nshape = \"cylinder\"\ncenter = [0.5, 0.3]\n"                                 // no radius
      "[[domains.water.obstacle]]\nshape = \"cylinder\"\ncenter = [0.5, 0.3]\nradius = -1.0\n"                  // radius <= 0
      "[[domains.water.obstacle]]\nshape = \"block\"\nlower = [1.5, 0.1]\nupper = [1.7, 0.2]\n"                 // outside
      "[[domains.water.obstacle]]\nshape = \"block\"\nlower = [0.51, 0.51]\nupper = [0.52, 0.52]\n"             // no point
      "[[domains.water.obstacle]]\nshape = \"block\"\nlower = [0.1]\nupper = [0.2, 0.2]\n"                      // 1 entry
      "[[domains.water.obstacle]]\nshape = \"cylinder\"\ncenter = [0.5, 0.3]\nradius = 0.1\naxis = \"x\"\n"     // axis in 2D
      "[[domains.water.obstacle]]\nshape = \"block\"\nlower = [0.3, 0.1]\nupper = [0.2, 0.2]\n";                // empty
  const auto e = pelton::test::diagnostics(box_scene(extra), registry(), "bad.toml");
  std::string all;
  for (const auto& d : e) all += d + "\n";
  for (const char* want :
       {"bad.toml:24:10: error: domains.water.obstacle[0]: 'radius' is not a key of a block (its keys: lower, upper)",
        "bad.toml:26:9: error: domains.water.obstacle[1]: a cylinder needs 'radius'",
        "bad.toml:31:10: error: domains.water.obstacle[2]: radius = -1 must be positive",
        "bad.toml:34:9: error: domains.water.obstacle[3]: the obstacle [1.5, 1.7] along x lies outside the box [0, 1]",
        "bad.toml:38:9: error: domains.water.obstacle[4]: the obstacle holds no lattice point",
        "bad.toml:42:9: error: domains.water.obstacle[5]: lower needs 2 entries (run.dimension = 2), got 1",
        "bad.toml:48:8: error: domains.water.obstacle[6]: axis is for 3D cylinders only",
        "bad.toml:52:9: error: domains.water.obstacle[7]: the block is empty along x"})
    EXPECT_NE(all.find(want), std::string::npos) << want << "\n" << all;
  EXPECT_EQ(e.size(), 8u) << all;

  // Near a periodic face, and in 1D.
  const auto periodic = pelton::test::diagnostics(
      box_scene("[[domains.water.obstacle]]\nshape = \"block\"\nlower = [0.0, 0.1]\nupper = [0.2, 0.2]\n") +
          "\n[boundary]\nxmin = \"periodic\"\nxmax = \"periodic\"\n",
      registry(), "periodic.toml");
  ASSERT_EQ(periodic.size(), 1u);
  EXPECT_NE(periodic[0].find("periodic.toml:22:9: error: domains.water.obstacle[0]: the obstacle [0, 0.2] comes within "
                             "a kernel support"),
            std::string::npos)
      << periodic[0];
  const auto one_d = pelton::test::diagnostics(pelton::test::read_scene("shock_tube_sph.toml") +
                                                   "\n[[domains.sph.obstacle]]\nshape = \"block\"\nlower = [0.2]\n"
                                                   "upper = [0.3]\n",
                                               registry(), "1d.toml");
  ASSERT_EQ(one_d.size(), 1u);
  EXPECT_NE(one_d[0].find("obstacles need run.dimension = 2 or 3"), std::string::npos) << one_d[0];
  // Obstacles that leave no fluid.
  const auto covered = pelton::test::diagnostics(
      box_scene("[[domains.water.obstacle]]\nshape = \"cylinder\"\ncenter = [0.5, 0.3]\nradius = 1e300\n"), registry(),
      "covered.toml");
  ASSERT_EQ(covered.size(), 1u);
  EXPECT_NE(covered[0].find("error: domains.water.obstacle: the obstacles cover every lattice point of the fluid"),
            std::string::npos)
      << covered[0];
  // Beside FV blocks (the cells of an overlap have no wall points).
  const std::string coupled = pelton::test::read_scene("hydrostatic_tank_2d_coupled.toml") +
                              "\n[[domains.water.obstacle]]\nshape = \"cylinder\"\ncenter = [0.5, 0.8]\nradius = 0.05\n";
  const auto c = pelton::test::diagnostics(coupled, registry(), "coupled.toml");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NE(c[0].find("error: domains.water.obstacle: obstacles in a scene with FV blocks are not supported yet"),
            std::string::npos)
      << c[0];
}

}  // namespace
