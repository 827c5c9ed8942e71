// The validator's cost and meaning checks (issue: "refuse any setting whose cost or meaning
// is absurd, with the number that makes it absurd"), through the real `pelton` binary:
// --set cases on the seed scenes and studies (the scene-file cases are in cases.txt).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "../support/run_command.hpp"

namespace {

namespace fs = std::filesystem;
using pelton_test::run_pelton;

const std::string kScenes = std::string(PELTON_SOURCE_DIR) + "/share/scenes/";
const std::string kSph = "\"" + kScenes + "shock_tube_sph.toml\" --set domains.sph.particles=200";
const std::string kCoupled = "\"" + kScenes + "shock_tube_coupled.toml\"";

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pelton_validation_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// `pelton check` and `pelton run` both refuse (exit 2, nothing run) with `expected`.
void expect_refused(const std::string& args, const std::string& expected) {
  const fs::path out = temp_dir("refused");
  for (const std::string& cmd : {"check " + args, "run --no-progress -o \"" + (out / "o").string() + "\" " + args}) {
    const auto r = run_pelton(cmd);
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.out;
    EXPECT_NE(r.out.find(expected), std::string::npos) << cmd << ": expected\n  " << expected << "\ngot\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(out / "o" / "final.csv"));
  fs::remove_all(out);
}

TEST(Validation, OutputEveryAskingForMoreSnapshotsThanTheLimitIsRefusedWithTheFileCount) {
  expect_refused(kSph + " --set run.output_every=1e-300",
                 "run.output_every = 1e-300 asks for 1e+295 profile snapshots (profile_NNNN.csv files)");
}

TEST(Validation, CheckpointEveryAskingForMoreCheckpointsThanTheLimitIsRefusedWithTheCount) {
  expect_refused(kSph + " --set run.checkpoint_every=1e-300", "run.checkpoint_every = 1e-300 asks for 1e+295 checkpoints");
  expect_refused(kSph + " --set run.checkpoint_every=1e-16", "run.checkpoint_every = 1e-16 asks for 1e+11 checkpoints");
}

TEST(Validation, IntervalsAtTheLimitAreAccepted) {
  const auto r = run_pelton("check " + kSph + " --set run.output_every=1e-10 --set run.checkpoint_every=1e-10");
  EXPECT_EQ(r.code, 0) << r.out;
}

TEST(Validation, TinyGeometryIsRefusedWithItsLength) {
  expect_refused(kSph + " --set 'geometry.upper=[1e-300]' --set initial.x0=5e-301",
                 "geometry: the length upper[0] - lower[0] = 1e-300 m is below 1e-09 m");
}

TEST(Validation, TinyCflIsRefusedWithTheEstimatedStepsAndPointSteps) {
  expect_refused(kSph + " --set run.cfl=1e-300",
                 "run.end_time = 1e-05 needs about 1.96e+300 time steps (end_time / dt = 1e-05 / 5.1e-306 s; dt = cfl "
                 "1e-300 x h = 0.00985 m / signal speed 1930 m/s in domains.sph) and 3.92e+302 point-steps");
}

TEST(Validation, RunPastTheDefaultMaxStepsIsRefusedSayingItWouldStopThere) {
  expect_refused(kSph + " --set run.end_time=300.0", "the run would stop at run.max_steps = 100000000 before end_time");
}

TEST(Validation, MaxStepsSetBelowTheEstimateIsADeliberateStopAndOnlyWarns) {
  const auto r = run_pelton("check " + kSph + " --set run.max_steps=1");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("the run will stop at run.max_steps = 1 before end_time"), std::string::npos) << r.out;
}

TEST(Validation, InletFasterThanASoundSpeedSetTooSmallIsRefusedWithItsMachNumber) {
  expect_refused("\"" + kScenes + "sinusoidal_inlet_sph.toml\" --set fluid.c0=0.5",
                 "boundary.xmin |u| + |U0| = 1.0 m/s is supersonic: Mach 2 (|u| / c = 1.0 / 0.5 m/s");
}

TEST(Validation, SupersonicRiemannDataAreLeftToTheRunWhichFailsOnTheVacuum) {
  // Cavitating data are a legitimate scene (exit 3 at the run, not a refusal).
  const auto r = run_pelton("check " + kSph + " --set initial.left.u=-3000.0 --set initial.right.u=3000.0");
  EXPECT_EQ(r.code, 0) << r.out;
}

TEST(Validation, CoupledFvCellsCoarserThanTwoParticleSpacingsAreRefusedWithTheLimit) {
  expect_refused(kCoupled + " --set domains.fv.cells=2", "domains.fv: cells of 0.02 m are coarser than the particle "
                                                          "spacing 0.00125 m of domains.sph; the coupling needs dx_FV <= "
                                                          "2 dx_SPH = 0.0025 m");
  expect_refused(kCoupled + " --set domains.fv.cells=8", "cells of 0.005 m are coarser than the particle spacing 0.00125 m");
  // 16 cells of 0.0025 m are exactly at the limit, and were measured as good as the particles alone.
  EXPECT_EQ(run_pelton("check " + kCoupled + " --set domains.fv.cells=16").code, 0);
}

TEST(Validation, StretchedCoupledMeshIsJudgedByItsLargestCell) {
  // 20 cells of 0.002 m pass; stretching 1.2 makes the outer ones 0.00398 m.
  EXPECT_EQ(run_pelton("check " + kCoupled + " --set domains.fv.cells=20").code, 0);
  expect_refused(kCoupled + " --set domains.fv.cells=20 --set domains.fv.stretching=1.2",
                 "domains.fv: the largest cell of 0.00398 m is coarser than the particle spacing 0.00125 m");
}

TEST(Validation, SinusoidalInletSceneRefusesCoarseCellsToo) {
  expect_refused("\"" + kScenes + "sinusoidal_inlet.toml\" --set domains.fv.cells=2",
                 "domains.fv: cells of 0.05 m are coarser than the particle spacing 0.02 m of domains.sph");
}

TEST(Validation, EverySeedSceneStillPasses) {
  for (const auto& e : fs::recursive_directory_iterator(kScenes)) {
    if (e.path().extension() != ".toml") continue;
    const auto r = run_pelton("check \"" + e.path().string() + "\"");
    EXPECT_EQ(r.code, 0) << e.path() << "\n" << r.out;
  }
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

TEST(Validation, BisectionToleranceBelowWhatDoublesResolveIsRefusedWithTheProbesItWouldNeed) {
  const fs::path dir = temp_dir("bisect");
  write(dir / "study.toml", "[[series]]\nlabel = \"cfl\"\nscene = \"" + kScenes +
                                "shock_tube_sph.toml\"\nset = [\"domains.sph.particles=200\"]\n"
                                "bisect = { key = \"run.cfl\", lo = 0.1, hi = 2, tol = 1e-300 }\n");
  const auto r = run_pelton("study --no-plot -o \"" + (dir / "out").string() + "\" \"" + (dir / "study.toml").string() + "\"");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("series[1].bisect: tol = 1e-300 needs 998 halvings of [0.1, 2.0] (1000 probes); doubles near "
                       "2.0 resolve only 1.78e-15 (4 ulps) and a bisection is limited to 60 halvings; use tol >= 1.78e-15"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(dir / "out" / "study.csv"));
  fs::remove_all(dir);
}

TEST(Validation, BisectionAtTheFinestToleranceStopsAfterAboutFiftyProbes) {
  // tol = 2e-15 on [0.1, 2]: 50 halvings, 52 probes of 200 particles (the study ran
  // 2748 probes at tol = 1e-300, all at 0.904949); the bisection must end.
  const fs::path dir = temp_dir("bisect_fine");
  write(dir / "study.toml", "[[series]]\nlabel = \"cfl\"\nscene = \"" + kScenes +
                                "shock_tube_sph.toml\"\nset = [\"domains.sph.particles=200\"]\n"
                                "bisect = { key = \"run.cfl\", lo = 0.1, hi = 2, tol = 2e-15 }\n");
  const auto r = run_pelton("study --no-plot -o \"" + (dir / "out").string() + "\" \"" + (dir / "study.toml").string() + "\"");
  EXPECT_TRUE(r.code == 0 || r.code == 3) << r.out;
  std::ifstream csv(dir / "out" / "study.csv");
  std::string line;
  int rows = -1;  // the header
  while (std::getline(csv, line)) ++rows;
  EXPECT_GT(rows, 40);
  EXPECT_LE(rows, 62);
  fs::remove_all(dir);
}

}  // namespace
