// Free surfaces with SPH-ALE (docs/theory.md §2.8, docs/scenes.md "Fluid regions"): fluid
// blocks place particles on the box lattice, walls under gravity hold a tank at rest (their
// images carry the hydrostatic column and no mass), the shipped tanks and the dam break run
// through the whole stack, and bad blocks are positioned errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/output.hpp"
#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"
#include "free_surface_support.hpp"
#include "run_command.hpp"
#include "solver_test_support.hpp"
#include "test_files.hpp"

namespace {

using namespace free_surface_test;
using pelton::Real;
using pelton_test::run_shell;

TEST(FluidBlocks, ParticlesFillTheUnionOfTheBlocksOnTheBoxLattice) {
  // Spacing 0.05 (20 along x, 12 along y). Two overlapping blocks: [0, 0.3] x [0, 0.5]
  // holds 6 x 10 lattice centres, [0.2, 0.6] x [0, 0.2] holds 8 x 4, 2 x 4 of them shared.
  const std::string blocks =
      "[[domains.water.fluid]]\nlower = [0.0, 0.0]\nupper = [0.3, 0.5]\n"
      "[[domains.water.fluid]]\nlower = [0.2, 0.0]\nupper = [0.6, 0.2]\n";
  const auto scene = pelton::Scene::parse(box_scene(blocks), "blocks.toml", {}, registry());
  pelton::Simulation sim(scene, registry());
  const pelton::Samples s = sim.samples(0);
  ASSERT_EQ(s.size(), 60u + 32u - 8u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Real x = s.x[2 * i], y = s.x[2 * i + 1];
    const bool in_a = x <= 0.3 && y <= 0.5, in_b = x >= 0.2 && x <= 0.6 && y <= 0.2;
    EXPECT_TRUE(in_a || in_b) << x << " " << y;
    // On the lattice of the whole box: centres at (k + 1/2) 0.05.
    EXPECT_NEAR(std::fmod(x / 0.05, 1.0), 0.5, 1e-9);
    EXPECT_NEAR(std::fmod(y / 0.05, 1.0), 0.5, 1e-9);
    EXPECT_DOUBLE_EQ(s.weight[i], 0.05 * 0.05);
  }
  // No blocks: the whole box.
  const auto full = pelton::Scene::parse(box_scene(""), "full.toml", {}, registry());
  pelton::Simulation sim_full(full, registry());
  EXPECT_EQ(sim_full.samples(0).size(), 20u * 12u);
}

TEST(FluidBlocks, BadBlocksArePositionedErrors) {
  const std::string blocks =
      "[[domains.water.fluid]]\nlower = [0.0, 0.0]\nupper = [1.0, 0.7]\n"       // outside along y
      "[[domains.water.fluid]]\nlower = [0.5, 0.0]\nupper = [0.4, 0.2]\n"       // empty along x
      "[[domains.water.fluid]]\nlower = [0.53, 0.53]\nupper = [0.57, 0.57]\n"   // no lattice point
      "[[domains.water.fluid]]\nlower = [0.0]\nupper = [0.3, 0.3]\n";           // 1 entry in 2D
  const auto e = pelton::test::diagnostics(box_scene(blocks), registry(), "bad.toml");
  std::string all;
  for (const auto& d : e) all += d + "\n";
  EXPECT_NE(all.find("bad.toml:22:9: error: domains.water.fluid[0]: the block [0, 0.7] along y is not inside the box "
                     "[0, 0.6]"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("bad.toml:25:9: error: domains.water.fluid[1]: the block is empty along x"), std::string::npos)
      << all;
  EXPECT_NE(all.find("bad.toml:27:9: error: domains.water.fluid[2]: the block holds no particle"), std::string::npos)
      << all;
  EXPECT_NE(all.find("bad.toml:30:9: error: domains.water.fluid[3]: needs 2 entries (run.dimension = 2), got 1"),
            std::string::npos)
      << all;
  // A schema error (a missing key) is reported first; the checks above run once the
  // table is valid.
  const auto m = pelton::test::diagnostics(box_scene("[[domains.water.fluid]]\nupper = [0.3, 0.3]\n"), registry(),
                                           "missing.toml");
  ASSERT_EQ(m.size(), 1u);
  EXPECT_NE(m[0].find("missing.toml:20:1: error: missing required key domains.water.fluid[0].lower"),
            std::string::npos)
      << m[0];
}

TEST(FluidBlocks, ProbeKeysOfTheOtherProbeTypeArePositionedErrors) {
  // A point probe's `axis` and a front probe's `quantity` would be ignored: refused instead.
  const std::string probes =
      "\n[[output.probes]]\nname = \"a\"\nat = [0.5, 0.3]\naxis = \"y\"\n"
      "\n[[output.probes]]\nname = \"f\"\ntype = \"front\"\nquantity = \"rho\"\n";
  const auto e = pelton::test::diagnostics(box_scene("") + probes, registry(), "keys.toml");
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NE(e[0].find("keys.toml:24:8: error: output.probes[0].axis is for front probes"), std::string::npos) << e[0];
  EXPECT_NE(e[1].find("keys.toml:29:12: error: output.probes[1].quantity is for point probes"), std::string::npos)
      << e[1];
}

TEST(FreeSurface, WallImagesHoldTheRestingColumnInItsFirstStep) {
  // The shipped tank at t = 0: the bottom row of particles (y = dx/2) has the whole column
  // above it. With images that continue the column (eq. 2.8a-b) the pressure term balances
  // gravity there to a small part of g; plain mirrors (dp/dn = 0 at the wall) leave the
  // bottom row with about half its support's pressure gradient, an acceleration of order g.
  const auto scene = pelton::Scene::parse(pelton::test::read_scene("hydrostatic_tank_2d.toml"), "tank.toml", {},
                                          registry());
  pelton::Simulation sim(scene, registry());
  pelton::Domain& d = *sim.domains()[0].second;
  std::vector<Real> dudt(d.state().size());
  ASSERT_FALSE(d.rhs(0.0, dudt).has_value());
  const std::size_t n = d.points();
  const auto u = d.state();
  Real worst_bottom = 0, worst_inside = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Real y = u[2 * i + 1], m = u[3 * n + i];
    const Real ay = dudt[4 * n + 2 * i + 1] / m;  // [x | w | m | m v]
    if (y < 0.02) worst_bottom = std::max(worst_bottom, std::abs(ay));
    else if (y < 0.9) worst_inside = std::max(worst_inside, std::abs(ay));
  }
  std::printf("resting tank at t = 0: |a_y| bottom row <= %.3e m/s^2, interior <= %.3e m/s^2\n", worst_bottom,
              worst_inside);
  EXPECT_LT(worst_bottom, 0.05 * 9.81);
  EXPECT_LT(worst_inside, 0.05 * 9.81);
}

TEST(FreeSurface, WallProbesReadTheWallPressureThroughTheImages) {
  // Probes on the floor, on a side wall and in the corner of the resting tank see the
  // particles' wall images (the column continued, eq. 2.8a) besides the particles: the
  // Shepard average is then the column's pressure at the wall itself (to 1e-4), where the
  // particles alone would give that of the fluid about half a support above (3 % low).
  pelton::RunResult r;
  const auto dir = run_into("wallprobes", pelton::test::read_scene("hydrostatic_tank_2d.toml"),
                            {{"run.end_time", "0.001"},
                             {"output.probes", "[{name=\"floor\",at=[0.5,0.0]},{name=\"side\",at=[0.0,0.5]},"
                                               "{name=\"corner\",at=[1.0,0.0]}]"}},
                            r);
  ASSERT_EQ(r.exit_code, 0);
  const Probes p = read_probes(dir / "probes.csv");
  EXPECT_NEAR(p.at(0, "floor"), tait_column_pressure(1.0), 1e-4 * tait_column_pressure(1.0));
  EXPECT_NEAR(p.at(0, "side"), tait_column_pressure(0.5), 1e-4 * tait_column_pressure(0.5));
  EXPECT_NEAR(p.at(0, "corner"), tait_column_pressure(1.0), 1e-4 * tait_column_pressure(1.0));
}

TEST(FreeSurface, ProbesOnAPeriodicFaceSeeTheParticlesAcrossIt) {
  // The periodic simple wave at t = 0: rho = 1000 kg/m^3 at x = 0 = 1 (the wave's node).
  // Probes at both ends of the period read the same Shepard average of both sides; the
  // particles of one side alone would shift it by the wave's slope times half a support.
  pelton::RunResult r;
  const auto dir = run_into("periodic", pelton::test::read_scene("acoustic_wave_sph.toml"),
                            {{"run.end_time", "1e-9"},
                             {"output.probes", "[{name=\"left\",quantity=\"rho\",at=[0.0]},"
                                               "{name=\"right\",quantity=\"rho\",at=[1.0]}]"}},
                            r);
  ASSERT_EQ(r.exit_code, 0);
  const Probes p = read_probes(dir / "probes.csv");
  EXPECT_NEAR(p.at(0, "left"), p.at(0, "right"), 1e-12 * 1000.0);
  EXPECT_NEAR(p.at(0, "left"), 1000.0, 1e-5);
}

TEST(FreeSurface, ShippedTankStaysAtRestForOneSecond) {
  pelton::RunResult r;
  const auto dir = run_into("tank", pelton::test::read_scene("hydrostatic_tank_2d.toml"), {}, r);
  ASSERT_EQ(r.exit_code, 0);
  ASSERT_TRUE(r.err_velocity);
  const Probes p = read_probes(dir / "probes.csv");
  ASSERT_GT(p.rows.size(), 90u);
  const std::size_t last = p.rows.size() - 1;
  EXPECT_DOUBLE_EQ(p.at(last, "t"), 1.0);
  const Real sqrt_gh = std::sqrt(9.81 * 1.0), dx = 1.0 / 40.0;
  std::printf("tank after 1 s: p = %.1f %.1f %.1f Pa (column %.1f %.1f %.1f, rho0 g d %.1f %.1f %.1f), "
              "|v| Linf %.3e m/s, surface %+.4f dx, mass drift %.2e\n",
              p.at(last, "p_025"), p.at(last, "p_050"), p.at(last, "p_075"), tait_column_pressure(0.75),
              tait_column_pressure(0.5), tait_column_pressure(0.25), 7357.5, 4905.0, 2452.5, r.err_velocity->Linf,
              (p.at(last, "surface") - p.at(0, "surface")) / dx, r.mass_drift);
  for (const auto& [name, depth] : {std::pair{"p_025", 0.75}, std::pair{"p_050", 0.5}, std::pair{"p_075", 0.25}}) {
    // The issue's measure, rho0 g (H - y) within 1 %; the Tait column is 0.5-1 % above it
    // (rho > rho0 under the surface), and the probes are within 0.2 % of the column.
    EXPECT_NEAR(p.at(last, name), 1000.0 * 9.81 * depth, 0.01 * 1000.0 * 9.81 * depth) << name;
    EXPECT_NEAR(p.at(last, name), tait_column_pressure(depth), 2e-3 * tait_column_pressure(depth)) << name;
  }
  EXPECT_LT(r.err_velocity->Linf, 1e-3 * sqrt_gh);
  EXPECT_LT(std::abs(p.at(last, "v_050")), 3e-4 * sqrt_gh);
  EXPECT_LT(std::abs(p.at(last, "surface") - p.at(0, "surface")), 0.1 * dx);
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);  // walls are impermeable: no mass through images
}

TEST(FreeSurface, CoupledTankStaysAtRestAndItsPressureIsContinuousAcrossTheBlock) {
  // The coupled variant: an FV block [0, 1] x [0, 0.5] under the particles. Probes on a
  // vertical line through the block's upper face y = 0.5: two cell centres below it (the
  // block's cells) and two lattice heights above (Shepard averages of particles).
  std::string text = pelton::test::read_scene("hydrostatic_tank_2d_coupled.toml");
  for (const Real y : {0.4625, 0.4875, 0.5125, 0.5375})
    text += "\n[[output.probes]]\nname = \"line_" + std::to_string(static_cast<int>(std::lround(y * 1e4))) +
            "\"\nat = [0.5125, " + std::to_string(y) + "]\n";
  pelton::RunResult r;
  const auto dir = run_into("coupled", text, {}, r);
  ASSERT_EQ(r.exit_code, 0);
  ASSERT_TRUE(r.err_velocity);
  const Probes p = read_probes(dir / "probes.csv");
  const std::size_t last = p.rows.size() - 1;
  const Real sqrt_gh = std::sqrt(9.81);
  std::printf("coupled tank after 1 s: p = %.1f %.1f %.1f Pa, |v| Linf %.3e m/s (%.2e sqrt(gH)), mass drift %.2e\n",
              p.at(last, "p_025"), p.at(last, "p_050"), p.at(last, "p_075"), r.err_velocity->Linf,
              r.err_velocity->Linf / sqrt_gh, r.mass_drift);
  for (const auto& [name, depth] :
       {std::pair{"p_025", 0.7375}, std::pair{"p_050", 0.4875}, std::pair{"p_075", 0.2375}})
    EXPECT_NEAR(p.at(last, name), tait_column_pressure(depth), 2e-3 * tait_column_pressure(depth)) << name;
  // Across the face: each probe on the column to 0.3 % (the jump between neighbours is
  // the column's, rho g dy = 245 Pa, within 15 Pa).
  for (const Real y : {0.4625, 0.4875, 0.5125, 0.5375}) {
    const std::string name = "line_" + std::to_string(static_cast<int>(std::lround(y * 1e4)));
    EXPECT_NEAR(p.at(last, name), tait_column_pressure(1.0 - y), 3e-3 * tait_column_pressure(1.0 - y)) << name;
  }
  EXPECT_LT(r.err_velocity->Linf, 1e-3 * sqrt_gh);
  // The coupling is not conservative (ADR 0005): measured 1.7e-5.
  EXPECT_LT(std::abs(r.mass_drift), 5e-5);
}

TEST(FreeSurface, ThreeDimensionalTankStaysNearRestWithItsMassExact) {
  // A 1 x 0.5 x 1.2 m tank filled to 1 m, 20 x 10 x 20 particles (dx = 0.05 m), walls on
  // every face, g along -z, default kernel (h = 1.97 dx). Measured after 0.3 s: |v| Linf
  // 4.3e-3 m/s (1.4e-3 sqrt(gH): four times coarser than the 2D tank), the mid-depth probe
  // within 0.6 % of the column (an acoustic oscillation about it), mass drift 2e-14.
  const std::string text = tank_3d_scene("0.3") + R"([output]
probe_every = 0.05
[[output.probes]]
name = "p_mid"
at = [0.525, 0.275, 0.525]
)";
  pelton::RunResult r;
  const auto dir = run_into("tank3d", text, {}, r);
  ASSERT_EQ(r.exit_code, 0);
  ASSERT_TRUE(r.err_velocity);
  EXPECT_EQ(r.points, 20u * 10u * 20u);
  const Probes p = read_probes(dir / "probes.csv");
  for (std::size_t i = 0; i < p.rows.size(); ++i)
    EXPECT_NEAR(p.at(i, "p_mid"), tait_column_pressure(0.475), 8e-3 * tait_column_pressure(0.475)) << i;
  EXPECT_LT(r.err_velocity->Linf, 2e-3 * std::sqrt(9.81));
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);
}

TEST(DamBreak, CoarseRunKeepsMassExactEveryParticleInTheTankAndTheFrontBetweenMeasurementAndRitter) {
  // a/dx = 20 (particles = 80), to T = t sqrt(2 g / a) = 3.5: through the impact on the
  // right wall. check() fails the run if a particle leaves the tank.
  pelton::RunResult r;
  const auto dir = run_into("dam", pelton::test::read_scene("dam_break_2d.toml"),
                            {{"domains.water.particles", "80"}, {"run.end_time", "0.30"}}, r);
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);
  const Probes p = read_probes(dir / "probes.csv");
  const Real a = 0.146, k = std::sqrt(2 * 9.81 / a);
  // Z(T) by linear interpolation of the front probe.
  const auto z_at = [&](Real T) {
    for (std::size_t i = 1; i < p.rows.size(); ++i) {
      const Real t0 = p.at(i - 1, "t") * k, t1 = p.at(i, "t") * k;
      if (t1 >= T) return (p.at(i - 1, "front") + (p.at(i, "front") - p.at(i - 1, "front")) * (T - t0) / (t1 - t0)) / a;
    }
    return std::nan("");
  };
  std::printf("dam break a/dx = 20: Z(1) = %.3f, Z(2) = %.3f, Z(2.5) = %.3f; %zu steps, %.2f s\n", z_at(1.0),
              z_at(2.0), z_at(2.5), r.steps, r.wall_time_s);
  // Before the impact the front only advances.
  for (std::size_t i = 1; i < p.rows.size() && p.at(i, "front") < 3.9 * a; ++i)
    EXPECT_GE(p.at(i, "front"), p.at(i - 1, "front") - 1e-12) << i;
  // Between the measurements (Koshizuka & Oka 1996: Z = 2.24 at T = 1.94, 2.62 at 2.32;
  // share/data/dam_break_front.csv) and the frictionless shallow-water bound Z = 1 + 2 T.
  EXPECT_GT(z_at(2.0), 2.2);
  EXPECT_LT(z_at(2.0), 2.9);
  // It reaches the right wall (x = 4 a) and stays in the tank.
  EXPECT_GT(p.at(p.rows.size() - 1, "front"), 3.9 * a);
  EXPECT_LE(p.at(p.rows.size() - 1, "front"), 4.0 * a);
  // The wall pressure probe sees the impact.
  Real pmax = 0;
  for (std::size_t i = 0; i < p.rows.size(); ++i)
    if (!std::isnan(p.at(i, "p_wall"))) pmax = std::max(pmax, p.at(i, "p_wall"));
  EXPECT_GT(pmax, 1000.0 * 9.81 * a);

  // share/plot/plot_dam_break.py scores the run against both experiments and draws it.
  REQUIRE_PYTHON_MODULE("matplotlib", "python3-matplotlib");
  const auto png = dir / "front.png";
  const auto plot = run_shell(kPython + " \"" + PELTON_SOURCE_DIR + "/share/plot/plot_dam_break.py\" \"" +
                              (dir / "probes.csv").string() + "=coarse\" --out \"" + png.string() + "\"");
  ASSERT_EQ(plot.code, 0) << plot.out;
  EXPECT_NE(plot.out.find("coarse: koshizuka_oka_1996: MAE = "), std::string::npos) << plot.out;
  EXPECT_NE(plot.out.find("coarse: martin_moyce_1952: MAE = "), std::string::npos) << plot.out;
  EXPECT_EQ(pelton::test::slurp(png).substr(1, 3), "PNG");
}

TEST(DamBreak, PysphComparisonScriptRunsPysphsOwnDamBreakAndWritesItsFront) {
  // share/studies/dam_break_pysph.py (docs/studies.md "Dam break"), briefly: T = 0.3 at
  // a/dx = 40 on one core (its first run compiles PySPH's generated code, ~10 s).
  REQUIRE_PYTHON_MODULE("pysph", "python3-pysph");
  const auto dir = pelton::test::temp_dir("free_surface", "pysph");
  const auto r = run_shell(kPython + " \"" + PELTON_SOURCE_DIR + "/share/studies/dam_break_pysph.py\" --tf 0.3 --out \"" +
                           dir.string() + "\"");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream csv(dir / "pysph_front_a40.csv");
  std::string line, last;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line.rfind("T,Z", 0), 0u) << line;
  int rows = 0;
  while (std::getline(csv, line)) last = line, ++rows;
  EXPECT_GT(rows, 10);
  // The front has started to move (Z = 1.025 at T = 0: PySPH's column starts dx from its wall).
  const Real T = std::stod(last.substr(0, last.find(','))), Z = std::stod(last.substr(last.find(',') + 1));
  EXPECT_NEAR(T, 0.3, 0.02);
  EXPECT_GT(Z, 1.03);
  EXPECT_LT(Z, 1.2);
  EXPECT_NE(pelton::test::slurp(dir / "pysph_front_a40.json").find("\"status\": \"ok\""), std::string::npos);
}

}  // namespace
