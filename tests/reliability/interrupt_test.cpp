// Interruption: SIGINT / SIGTERM during `pelton run` loses nothing. The run stops at the
// end of its step (a step over 0.25 s: abandoned at its next stage, back to its start)
// with a checkpoint, final.csv and summary.json (status "interrupted"), exits with
// 128 + signal, and a restart from that checkpoint ends in the same bits as a run that was
// never interrupted.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "run_command.hpp"
#include "test_files.hpp"

namespace fs = std::filesystem;

using pelton::test::slurp;

namespace {

const std::string kScene = std::string(PELTON_SOURCE_DIR) + "/share/scenes/shock_tube_sph.toml";
// 2000 particles to t = 8e-5 s: ~300 steps, about a second of work; the first profile
// (at a tenth of the run) tells the test that the run is under way.
constexpr double kEnd = 8.0e-5;
const std::vector<std::string> kSets = {"domains.sph.particles=2000", "run.end_time=8.0e-5",
                                        "run.output_every=8.0e-6"};

fs::path temp_dir(const std::string& tag) { return pelton::test::temp_dir("sig", tag); }

std::vector<std::string> run_args(const fs::path& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> a = {PELTON_BINARY, "--log-level", "warn", "run", kScene, "--no-progress", "--output", out.string()};
  for (const auto& s : kSets) {
    a.push_back("--set");
    a.push_back(s);
  }
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

pid_t spawn(const std::vector<std::string>& args) { return pelton_test::spawn_process(args); }

/// Exit code, or -signal when the process was killed by a signal.
int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return -WTERMSIG(status);
  return -1000;
}

int run_to_end(const std::vector<std::string>& args) { return wait_exit(spawn(args)); }

bool wait_for(const fs::path& f, std::chrono::seconds limit) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(f)) {
    if (std::chrono::steady_clock::now() - t0 > limit) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

std::string fmt_name(int snapshot) {
  std::array<char, 32> b{};
  std::snprintf(b.data(), b.size(), "profile_%04d.csv", snapshot);
  return b.data();
}

struct SignalCase {
  int sig;
  int code;
  const char* name;
};

void PrintTo(const SignalCase& c, std::ostream* os) { *os << c.name; }

class Interrupt : public ::testing::TestWithParam<SignalCase> {};

TEST_P(Interrupt, SignalWritesCheckpointAndSummaryAndTheRestartLosesNothing) {
  const auto& c = GetParam();
  const auto dir = temp_dir(c.name);
  const auto cut = dir / "interrupted";
  const pid_t pid = spawn(run_args(cut));
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for(cut / "profile_0000.csv", std::chrono::seconds(120))) << "the run never got going";
  ASSERT_EQ(::kill(pid, c.sig), 0);
  ASSERT_EQ(wait_exit(pid), c.code);

  const auto j = nlohmann::json::parse(slurp(cut / "summary.json"));
  EXPECT_EQ(j["status"], "interrupted");
  EXPECT_EQ(j["interrupted"]["name"], c.name);
  EXPECT_EQ(j["interrupted"]["signal"], c.sig);
  const double t_cut = j["end_time"].get<double>();
  EXPECT_GT(t_cut, 0.0);
  EXPECT_LT(t_cut, kEnd) << "the run finished before the signal: make it longer";
  const std::string ckpt = j["interrupted"]["checkpoint"].get<std::string>();
  ASSERT_FALSE(ckpt.empty());
  ASSERT_TRUE(fs::exists(cut / ckpt));
  EXPECT_TRUE(fs::exists(cut / "final.csv"));
  EXPECT_TRUE(fs::exists(cut / "profile_0000.csv"));  // outputs from before the signal survive
  for (const auto& e : fs::directory_iterator(cut))
    EXPECT_EQ(e.path().filename().string().rfind(".tmp.", 0), std::string::npos) << "left behind: " << e.path();

  // Continue in the same folder from the newest checkpoint there, and compare with a run
  // that was never interrupted.
  ASSERT_EQ(run_to_end(run_args(cut, {"--restart", cut.string()})), 0);
  const auto whole = dir / "whole";
  ASSERT_EQ(run_to_end(run_args(whole)), 0);
  EXPECT_EQ(slurp(whole / "final.csv"), slurp(cut / "final.csv"));
  const auto k = nlohmann::json::parse(slurp(cut / "summary.json"));
  EXPECT_EQ(k["status"], "ok");
  EXPECT_EQ(k["segments"], 2);
  EXPECT_EQ(k["steps"], nlohmann::json::parse(slurp(whole / "summary.json"))["steps"]);
  // Snapshots continue their numbering across the restart and match the whole run's.
  for (int s = 0; s < 10; ++s) {
    const auto name = fmt_name(s);
    ASSERT_TRUE(fs::exists(whole / name)) << name;
    EXPECT_EQ(slurp(whole / name), slurp(cut / name)) << name;
  }
  fs::remove_all(dir);
}

// The shock tube as a 3D box of 100 x 10 x 10 particles: steps of 0.2 to 0.5 s on one
// core, eleven in all. run.abandon_after = 0 keeps each step's start as an in-memory
// checkpoint whatever the machine's speed (by default from steps of 0.25 s on).
const std::vector<std::string> kLongSteps = {"--set", "run.dimension=3",          "--set", "geometry.lower=[0, 0, 0]",
                                             "--set", "geometry.upper=[1, 0.1, 0.1]", "--set", "domains.sph.particles=100",
                                             "--set", "run.end_time=4.4e-5",       "--set", "run.output_every=1e-5",
                                             "--set", "run.abandon_after=0"};

std::vector<std::string> long_step_args(const fs::path& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> a = {PELTON_BINARY, "--log-level", "warn", "run", kScene, "--no-progress", "--output", out.string()};
  a.insert(a.end(), kLongSteps.begin(), kLongSteps.end());
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST(InterruptLongStep, SignalAbandonsTheStepInProgressAndTheRestartLosesNothing) {
  const auto dir = temp_dir("long_step");
  const auto cut = dir / "interrupted";
  const pid_t run = spawn(long_step_args(cut));
  ASSERT_GT(run, 0);
  // profile_0001 is renamed into place at the end of step 3. 30 ms later the run is in the
  // first stage of step 4 (past the step boundary, where a signal ends the run without
  // abandoning anything; a stage takes 0.1 s or more), and the signal abandons the step.
  ASSERT_TRUE(wait_for(cut / "profile_0001.csv", std::chrono::seconds(300))) << "the run never got going";
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(::kill(run, SIGTERM), 0);
  ASSERT_EQ(wait_exit(run), 143);
  const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(stop_s, 5.0);

  const auto j = nlohmann::json::parse(slurp(cut / "summary.json"));
  EXPECT_EQ(j["status"], "interrupted");
  EXPECT_EQ(j["interrupted"]["abandoned_step"], true) << "the signal came between two steps: make them longer";
  const std::string ckpt = j["interrupted"]["checkpoint"].get<std::string>();
  ASSERT_FALSE(ckpt.empty());
  EXPECT_TRUE(fs::exists(cut / "final.csv"));
  for (const auto& e : fs::directory_iterator(cut))
    EXPECT_EQ(e.path().filename().string().rfind(".tmp.", 0), std::string::npos) << "left behind: " << e.path();

  // The abandoned step is redone from the checkpoint of its start: the same bits as a run
  // that was never interrupted.
  ASSERT_EQ(run_to_end(long_step_args(cut, {"--restart", cut.string()})), 0);
  const auto whole = dir / "whole";
  ASSERT_EQ(run_to_end(long_step_args(whole)), 0);
  EXPECT_EQ(slurp(whole / "final.csv"), slurp(cut / "final.csv"));
  EXPECT_EQ(nlohmann::json::parse(slurp(cut / "summary.json"))["steps"],
            nlohmann::json::parse(slurp(whole / "summary.json"))["steps"]);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Signals, Interrupt,
                         ::testing::Values(SignalCase{SIGINT, 130, "SIGINT"}, SignalCase{SIGTERM, 143, "SIGTERM"}),
                         [](const auto& p) { return std::string(p.param.name); });

}  // namespace
