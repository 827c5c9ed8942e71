// Checkpoint and restart: a run continued from a checkpoint ends bit-for-bit where the
// uninterrupted run ends, for every kind of domain and coupling; a checkpoint that does
// not fit (other scene, damaged file) is refused with a message naming what differs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pelton/checkpoint.hpp"
#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"

#include "test_files.hpp"

namespace fs = std::filesystem;
using namespace pelton;

using pelton::test::slurp;

namespace {

const std::string kScenes = std::string(PELTON_SOURCE_DIR) + "/share/scenes/";

fs::path temp_dir(const std::string& tag) { return pelton::test::temp_dir("ckpt", tag); }

std::vector<Override> overrides(const std::vector<std::string>& sets) {
  std::vector<Override> out;
  for (const auto& s : sets) out.push_back(parse_override(s));
  return out;
}

RunResult run_scene(const std::string& scene, const std::vector<std::string>& sets, const fs::path& out,
                    const fs::path& restart = {}) {
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  const Scene s = Scene::load(kScenes + scene, overrides(sets), reg);
  Simulation sim(s, reg);
  RunControl ctl;
  if (!restart.empty()) {
    ctl.restart_file = restart;
    ctl.restart = std::make_shared<const Checkpoint>(read_checkpoint(restart));
    EXPECT_TRUE(restart_mismatches(*ctl.restart, s, reg.loaded_plugin_versions()).empty());
  }
  return sim.run({.output_dir = out, .progress = false, .write_files = true}, ctl);
}

struct Case {
  const char* name;
  const char* scene;
  std::vector<std::string> sets;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class RestartBitIdentical : public ::testing::TestWithParam<Case> {};

// Three runs of one scene: plain, with checkpoints at a third and two thirds of the run,
// and restarted from the first checkpoint. All three final states agree in every bit
// (final.csv has 17 significant digits, so equal text means equal doubles).
TEST_P(RestartBitIdentical, RestartedRunEndsInTheSameBitsAsTheUninterruptedOne) {
  const Case& c = GetParam();
  const auto dir = temp_dir(c.name);
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  const Real end = Scene::load(kScenes + c.scene, overrides(c.sets), reg).run().real("end_time");

  const auto plain = run_scene(c.scene, c.sets, dir / "plain");
  ASSERT_EQ(plain.exit_code, 0);
  auto sets = c.sets;
  sets.push_back("run.checkpoint_every=" + std::to_string(end / 3));
  sets.push_back("run.checkpoint_keep=10");
  const auto with = run_scene(c.scene, sets, dir / "with");
  ASSERT_EQ(with.exit_code, 0);
  ASSERT_GE(with.checkpoints.size(), 2U);
  EXPECT_EQ(slurp(dir / "plain" / "final.csv"), slurp(dir / "with" / "final.csv"))
      << "writing checkpoints changed the run";

  const auto first = list_checkpoints(dir / "with").front();
  EXPECT_GT(read_checkpoint(first).clock.steps, 0U);
  const auto restarted = run_scene(c.scene, sets, dir / "restarted", first);
  ASSERT_EQ(restarted.exit_code, 0);
  EXPECT_EQ(restarted.steps, with.steps);
  EXPECT_EQ(restarted.end_time, with.end_time);
  EXPECT_EQ(slurp(dir / "with" / "final.csv"), slurp(dir / "restarted" / "final.csv"));
  // Drifts stay measured from t = 0, not from the restart.
  EXPECT_EQ(restarted.mass_drift, with.mass_drift);
  EXPECT_EQ(restarted.momentum_drift, with.momentum_drift);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, RestartBitIdentical,
    ::testing::Values(Case{"SphShockTube", "shock_tube_sph.toml", {"run.end_time=2.0e-5"}},
                      // Periodic, Lagrangian: the Verlet candidate list is reused across
                      // steps, so the restart must rebuild it where it was built.
                      Case{"SphPeriodicVerletReuse", "acoustic_wave_sph.toml", {"run.end_time=3.0e-4"}},
                      // Open-boundary buffers: particles come in at 300 m/s and leave at
                      // 100 m/s (created and removed before and after the checkpoint), so
                      // the restart changes the particle count.
                      Case{"SphOpenBuffersCreateAndRemove",
                           "shock_tube_sph.toml",
                           {"run.end_time=6.0e-5", "domains.sph.open_boundaries=\"buffer\"",
                            "initial.left={ rho = 1100.0, u = 300.0 }", "initial.right={ rho = 1000.0, u = 100.0 }"}},
                      Case{"SphOpenBuffers2D",
                           "shock_tube_2d_sph.toml",
                           {"run.end_time=6.0e-5", "domains.sph.particles=100", "domains.sph.open_boundaries=\"buffer\"",
                            "initial.left={ rho = 1100.0, u = 300.0 }", "initial.right={ rho = 1000.0, u = 100.0 }"}},
                      // The coupling re-tags a particle count that changed (its restore
                      // checks the count against the restored domain's).
                      Case{"CoupledOpenBuffers",
                           "shock_tube_coupled.toml",
                           {"run.end_time=6.0e-5", "domains.sph.open_boundaries=\"buffer\"",
                            "initial.left={ rho = 1100.0, u = 300.0 }", "initial.right={ rho = 1000.0, u = 100.0 }"}},
                      Case{"FvShockTube", "shock_tube_fv.toml", {}},
                      Case{"CoupledSubcycleMls", "shock_tube_coupled.toml", {}},
                      Case{"CoupledGlobalShepard",
                           "shock_tube_coupled.toml",
                           {"coupling.time_stepping=\"global\"", "coupling.interpolator=\"shepard\""}},
                      Case{"CoupledSinusoidalInlet", "sinusoidal_inlet.toml", {"run.end_time=3.0e-4"}}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(Checkpoint, SphCheckpointCarriesTheVerletReferencePositions) {
  const auto dir = temp_dir("extra");
  const auto r = run_scene("acoustic_wave_sph.toml", {"run.end_time=2.0e-4", "run.checkpoint_every=1.0e-4"}, dir);
  ASSERT_FALSE(r.checkpoints.empty());
  const Checkpoint c = read_checkpoint(r.checkpoints.front());
  ASSERT_EQ(c.domains.size(), 1U);
  EXPECT_EQ(c.domains[0].method, "sph");
  EXPECT_EQ(c.domains[0].extra.size(), 200U);  // one reference position per particle (1D)
  EXPECT_GT(c.clock.t, 0.0);
  EXPECT_GT(c.clock.steps, 0U);
  fs::remove_all(dir);
}

TEST(Checkpoint, KeepsOnlyTheNewestCheckpointKeepFiles) {
  const auto dir = temp_dir("keep");
  const auto r = run_scene("shock_tube_sph.toml",
                           {"run.end_time=2.0e-5", "run.checkpoint_every=2.0e-6", "run.checkpoint_keep=3"}, dir);
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_GE(r.checkpoints.size(), 9U);
  const auto left = list_checkpoints(dir);
  ASSERT_EQ(left.size(), 3U);
  EXPECT_EQ(left.back(), r.checkpoints.back());
  EXPECT_EQ(find_checkpoint(dir), r.checkpoints.back());
  fs::remove_all(dir);
}

TEST(Checkpoint, RestartMayExtendTheEndTimeButNotChangeThePhysics) {
  const auto dir = temp_dir("mismatch");
  const auto r = run_scene("shock_tube_sph.toml", {"run.end_time=1.0e-5", "run.checkpoint_every=5.0e-6"}, dir);
  ASSERT_FALSE(r.checkpoints.empty());
  const Checkpoint c = read_checkpoint(r.checkpoints.front());
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  {
    const Scene longer = Scene::load(kScenes + "shock_tube_sph.toml",
                                     overrides({"run.end_time=3.0e-5", "run.output_every=1e-6"}), reg);
    Simulation sim(longer, reg);
    EXPECT_TRUE(restart_mismatches(c, longer, reg.loaded_plugin_versions()).empty());
  }
  const Scene other = Scene::load(kScenes + "shock_tube_sph.toml",
                                  overrides({"run.end_time=1.0e-5", "domains.sph.particles=900", "run.cfl=0.3"}), reg);
  Simulation sim(other, reg);
  const auto m = restart_mismatches(c, other, reg.loaded_plugin_versions());
  ASSERT_EQ(m.size(), 2U);
  std::string all;
  for (const auto& s : m) all += s + "\n";
  EXPECT_NE(all.find("domains.sph.particles: the checkpoint was made with 1000, the scene says 900"), std::string::npos) << all;
  EXPECT_NE(all.find("run.cfl"), std::string::npos) << all;

  auto plugins = reg.loaded_plugin_versions();
  plugins.front().second = "9.9.9";
  const auto pm = restart_mismatches(c, other, plugins);
  EXPECT_EQ(pm.size(), 3U);
  EXPECT_NE(pm.back().find("version 9.9.9 is loaded"), std::string::npos) << pm.back();
  fs::remove_all(dir);
}

TEST(Checkpoint, DamagedOrForeignFilesAreRefusedWithTheReason) {
  const auto dir = temp_dir("damaged");
  const auto r = run_scene("shock_tube_fv.toml", {"run.checkpoint_every=5.0e-6"}, dir);
  ASSERT_FALSE(r.checkpoints.empty());
  const std::string good = slurp(r.checkpoints.front());
  auto expect_refused = [&](const std::string& bytes, const std::string& why) {
    const auto f = dir / "bad.ckpt";
    std::ofstream(f, std::ios::binary) << bytes;
    try {
      (void)read_checkpoint(f);
      ADD_FAILURE() << "accepted a checkpoint that is " << why;
    } catch (const CheckpointError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(f.string() + ": error: ", 0), 0U) << msg;
      EXPECT_NE(msg.find(why), std::string::npos) << msg;
    }
  };
  expect_refused(good.substr(0, good.size() - 8), "truncated");
  expect_refused(good.substr(0, 40), "truncated");
  std::string flipped = good;
  flipped[flipped.size() - 3] = static_cast<char>(flipped[flipped.size() - 3] ^ 0x10);
  expect_refused(flipped, "checksum");
  expect_refused("[run]\nend_time = 1.0\n", "not a Pelton checkpoint");
  expect_refused("PELTON-CHECKPOINT 99\n3\n{}\n", "format '99' is not supported");
  expect_refused("", "not a Pelton checkpoint");
  EXPECT_THROW((void)read_checkpoint(dir / "absent.ckpt"), CheckpointError);
  EXPECT_THROW((void)find_checkpoint(temp_dir("empty")), CheckpointError);
  fs::remove_all(dir);
}

// A coupled scene whose FV cells are absurdly fine needs ~1e9 FV sub-steps per SPH step:
// run.max_steps must stop it before it starts them, not after days.
TEST(Checkpoint, MaxStepsStopsFvSubcyclesOfAnAbsurdlyFineRegionAtOnce) {
  const auto dir = temp_dir("substeps");
  const auto r = run_scene("shock_tube_coupled.toml", {"domains.fv.region=[0.5, 0.5000000001]", "domains.fv.cells=100"},
                           dir);
  EXPECT_EQ(r.exit_code, 3);
  ASSERT_TRUE(r.failure.has_value());
  EXPECT_NE(r.failure->failure.what.find("run.max_steps"), std::string::npos) << r.failure->failure.what;
  EXPECT_NE(r.failure->failure.what.find("FV sub-cycles"), std::string::npos) << r.failure->failure.what;
  EXPECT_EQ(r.steps, 0U);
  fs::remove_all(dir);
}

}  // namespace
