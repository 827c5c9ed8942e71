// Hostile use of the run loop and its outputs (issue 13, items 1, 5-9, 13): output
// intervals below the spacing of doubles, restarts with nothing to run, failures that
// belong to no point, unstable CFL numbers, reruns into a used folder, and signals in every
// phase. Each case runs the real `pelton` under a time bound, so that a hang fails.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <functional>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pelton/output.hpp"
#include "pelton/simulation.hpp"
#include "run_command.hpp"
#include "test_files.hpp"

namespace fs = std::filesystem;
using pelton::test::slurp;
using pelton_test::run_shell;

namespace {

const std::string kScene = std::string(PELTON_SOURCE_DIR) + "/share/scenes/shock_tube_sph.toml";
const std::string kBase = "--set domains.sph.particles=200";

fs::path temp_dir(const std::string& tag) { return pelton::test::temp_dir("runloop", tag); }

/// `pelton ARGS` under `timeout 60`: a hang ends as exit 124 and fails the test.
pelton_test::CommandResult pelton(const std::string& args) {
  return run_shell(std::string("PELTON_PLUGIN_PATH= timeout -s KILL 60 \"") + PELTON_BINARY + "\" " + args);
}

pelton_test::CommandResult run_sph(const fs::path& out, const std::string& sets) {
  return pelton("run " + kScene + " --no-progress " + kBase + " " + sets + " --output " + out.string());
}

nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::size_t count_files(const fs::path& dir, const std::string& prefix) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind(prefix, 0) == 0) ++n;
  return n;
}

void expect_no_temporaries(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_NE(e.path().filename().string().rfind(".tmp.", 0), 0U) << "left behind: " << e.path();
}

// ---- spawning a run to signal it ----------------------------------------------------------

pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  return pelton_test::spawn_process(args, log.c_str());
}

/// Exit code (-signal when killed by one), or -1000 after `limit` (the child is then killed).
int wait_exit(pid_t pid, std::chrono::duration<double> limit) {
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() - t0 > limit) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1000;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return -WTERMSIG(status);
  return -1001;
}

bool wait_for(const std::function<bool()>& cond, std::chrono::seconds limit) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!cond()) {
    if (std::chrono::steady_clock::now() - t0 > limit) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

std::vector<std::string> run_args(const fs::path& out, const std::vector<std::string>& sets) {
  std::vector<std::string> a = {PELTON_BINARY, "run", kScene, "--no-progress", "--output", out.string()};
  for (const auto& s : sets) a.insert(a.end(), {"--set", s});
  return a;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// ---- item 1: the output schedule ------------------------------------------------------------

TEST(RunLoop, NextOutputTimeAdvancesPastNowForAnyIntervalInOneCall) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  // The usual case is one addition, as before.
  EXPECT_EQ(pelton::next_scheduled_time(2e-6, 2e-6, 2.0000001e-6), 2e-6 + 2e-6);
  // Several intervals passed in one step: the first one after now, not one per call.
  const double n = pelton::next_scheduled_time(1e-6, 1e-6, 5.5e-6);
  EXPECT_GT(n, 5.5e-6);
  EXPECT_LE(n, 6.0000001e-6);
  // Intervals below the spacing of doubles at now: adding them changes nothing, so the
  // answer is the next double, and an output is due at every step (never more than one).
  for (const double every : {1e-300, 1e-16, 1e-22, 5e-324}) {
    for (const double now : {1e-5, 1.0, 1e6}) {
      const double next = pelton::next_scheduled_time(now * 0.5, every, now);
      EXPECT_GT(next, now) << every << " at " << now;
      EXPECT_TRUE(std::isfinite(next));
    }
  }
  EXPECT_GT(pelton::next_scheduled_time(0.0, 1e-300, 1e300), 1e300);
  EXPECT_EQ(pelton::next_scheduled_time(0.0, 1.0, inf), inf);  // never: stays never, no loop
}

TEST(RunLoop, TinyOutputIntervalWritesAtMostOneProfileAndCheckpointPerStep) {
  const auto dir = temp_dir("tiny");
  // The smallest intervals validation lets through: ~2.7e4 of them per step.
  const auto r = run_sph(dir, "--set run.output_every=1e-10 --set run.checkpoint_every=1e-10 --set run.checkpoint_keep=100");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = summary(dir);
  const auto steps = j["steps"].get<std::size_t>();
  EXPECT_EQ(count_files(dir, "profile_"), steps);
  EXPECT_EQ(count_files(dir, "checkpoint_"), steps);
  EXPECT_EQ(lines(slurp(dir / "profiles.csv")).size(), steps + 1);
  fs::remove_all(dir);
}

// ---- item 5: restart with nothing to run -------------------------------------------------------

TEST(Restart, EndTimeAtOrBeforeTheCheckpointIsAnErrorNamingBothTimes) {
  const auto dir = temp_dir("restart_end");
  ASSERT_EQ(run_sph(dir, "--set run.end_time=6e-4 --set run.checkpoint_every=3e-4").code, 0);
  const std::string before = slurp(dir / "final.csv");
  for (const std::string end : {"1e-4", "6e-4"}) {
    const auto r = pelton("run " + kScene + " --no-progress " + kBase + " --set run.end_time=6e-4 --set run.checkpoint_every=3e-4 --restart " +
                          dir.string() + " --set run.end_time=" + end);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("at or before the checkpoint's time t = 0.0006 s"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(end == "1e-4" ? "run.end_time = 0.0001 s" : "run.end_time = 0.0006 s"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("point-steps"), std::string::npos) << "nothing may run: " << r.out;
  }
  EXPECT_EQ(slurp(dir / "final.csv"), before) << "a refused restart must not touch the folder";
  fs::remove_all(dir);
}

// ---- item 6: failures without a domain or a point -----------------------------------------------

TEST(Failures, RunWideFailurePrintsNoEmptyDomainAndNoPoint) {
  const auto dir = temp_dir("maxsteps");
  const auto r = run_sph(dir, "--set run.max_steps=1");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("run.max_steps = 1 reached before end_time at step 1"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("domain ''"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("x = (0, 0, 0)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("rho = 0"), std::string::npos) << r.out;
  const auto f = summary(dir)["failure"];
  EXPECT_FALSE(f.contains("domain"));
  EXPECT_FALSE(f.contains("x"));
  EXPECT_FALSE(f.contains("rho"));
  EXPECT_FALSE(f.contains("likely_cause")) << "a step budget is not a blow-up";
  EXPECT_EQ(f["what"], "run.max_steps = 1 reached before end_time");
  fs::remove_all(dir);
}

TEST(Failures, PointFailureStillNamesDomainPointAndState) {
  const auto dir = temp_dir("pointfail");
  const auto r = run_sph(dir, "--set run.cfl=2 --set run.integrator=euler --set run.end_time=2e-4");
  ASSERT_EQ(r.code, 3) << r.out;
  const auto f = summary(dir)["failure"];
  EXPECT_EQ(f["domain"], "sph");
  EXPECT_TRUE(f.contains("x") && f.contains("rho") && f.contains("v") && f.contains("index"));
  fs::remove_all(dir);
}

// ---- item 9: the likely cause of a CFL blow-up -------------------------------------------------

TEST(Failures, CflAboveTheStableLimitIsNamedAsTheLikelyCause) {
  const auto dir = temp_dir("cfl");
  const auto r = run_sph(dir, "--set run.cfl=2 --set run.integrator=euler --set run.end_time=2e-4");
  ASSERT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("likely cause: the time step is above the stable limit: run.cfl = 2 exceeds 0.1742"),
            std::string::npos)
      << r.out;
  const auto f = summary(dir)["failure"];
  ASSERT_TRUE(f.contains("likely_cause"));
  EXPECT_NE(f["likely_cause"].get<std::string>().find("docs/stability.md"), std::string::npos);
  EXPECT_NE(f["message"].get<std::string>().find("likely cause"), std::string::npos);
  // A stable CFL number that fails for another reason gets no such guess.
  const auto ok = run_sph(dir, "--set run.max_steps=2");
  EXPECT_EQ(ok.out.find("likely cause"), std::string::npos) << ok.out;
  fs::remove_all(dir);
}

// ---- item 7: the progress line ------------------------------------------------------------------

TEST(RunLoop, ProgressDurationsHaveBoundedWidthWhateverTheValue) {
  EXPECT_EQ(pelton::progress_duration_text(5.0), "5.0 s");
  EXPECT_EQ(pelton::progress_duration_text(600.0), "10.0 min");
  EXPECT_EQ(pelton::progress_duration_text(7200.0), "2.0 h");
  EXPECT_EQ(pelton::progress_duration_text(3 * 86400.0), "3.0 days");
  for (const double s : {1e7, 1e300, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()})
    EXPECT_EQ(pelton::progress_duration_text(s), "> 1e6 s") << s;
  EXPECT_EQ(pelton::progress_duration_text(-1.0), "0.0 s");
}

// ---- item 8: one run's files per folder, and the snapshot index ----------------------------------

TEST(Outputs, FreshRunRemovesThePreviousRunsOwnFilesOnly) {
  const auto dir = temp_dir("rerun");
  ASSERT_EQ(run_sph(dir, "--set run.output_every=2e-6 --set run.checkpoint_every=4e-6").code, 0);
  ASSERT_GT(count_files(dir, "profile_"), 2U);
  ASSERT_GT(count_files(dir, "checkpoint_"), 0U);
  for (const char* mine : {"notes.txt", "profile_plot.png", "final.csv.bak"}) std::ofstream(dir / mine) << "user file\n";
  std::ofstream(dir / "failed_state.csv") << "stale\n";
  const auto r = run_sph(dir, "");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("of an earlier run from"), std::string::npos) << r.out;
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"final.csv", "final.csv.bak", "notes.txt", "profile_plot.png", "summary.json"}));
  fs::remove_all(dir);
}

TEST(Outputs, ProfileIndexListsEverySnapshotWithItsTimeAndStep) {
  const auto dir = temp_dir("index");
  ASSERT_EQ(run_sph(dir, "--set run.output_every=2e-6").code, 0);
  const auto rows = lines(slurp(dir / "profiles.csv"));
  ASSERT_EQ(rows.front(), "snapshot,file,t,step");
  ASSERT_EQ(rows.size() - 1, count_files(dir, "profile_"));
  double t_prev = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    std::istringstream in(rows[i]);
    std::string snap, file, t, step;
    std::getline(in, snap, ',');
    std::getline(in, file, ',');
    std::getline(in, t, ',');
    std::getline(in, step, ',');
    EXPECT_EQ(std::stoul(snap), i - 1);
    EXPECT_EQ(file, fmt::format("profile_{:04d}.csv", i - 1));
    EXPECT_TRUE(fs::exists(dir / file));
    EXPECT_GT(std::stod(t), t_prev);
    EXPECT_GE(std::stod(t), 2e-6 * static_cast<double>(i) * (1 - 1e-9));
    t_prev = std::stod(t);
  }
  fs::remove_all(dir);
}

TEST(Restart, KeepsTheCheckpointsAndSnapshotsItContinuesFromAndEndsLikeOneRun) {
  const auto whole = temp_dir("restart_whole"), cut = temp_dir("restart_cut");
  const std::string sets = "--set run.end_time=6e-5 --set run.output_every=1e-5 --set run.checkpoint_every=2e-5 --set run.checkpoint_keep=10";
  ASSERT_EQ(run_sph(whole, sets).code, 0);
  ASSERT_EQ(run_sph(cut, sets).code, 0);
  // Restart from the first checkpoint: the later checkpoints and snapshots are the old run's.
  std::vector<fs::path> ckpts;
  for (const auto& e : fs::directory_iterator(cut))
    if (e.path().extension() == ".ckpt") ckpts.push_back(e.path());
  std::sort(ckpts.begin(), ckpts.end());
  ASSERT_GE(ckpts.size(), 2U);
  const auto r = pelton("run " + kScene + " --no-progress " + kBase + " " + sets + " --restart " + ckpts.front().string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(ckpts.front()));
  EXPECT_EQ(slurp(whole / "final.csv"), slurp(cut / "final.csv"));
  EXPECT_EQ(slurp(whole / "profiles.csv"), slurp(cut / "profiles.csv")) << "one row per snapshot, as in one run";
  for (const auto& e : fs::directory_iterator(whole)) {
    const auto name = e.path().filename().string();
    if (name.rfind("profile_", 0) == 0) {
      EXPECT_EQ(slurp(e.path()), slurp(cut / name)) << name;
    }
  }
  fs::remove_all(whole);
  fs::remove_all(cut);
}

// ---- CSV bytes --------------------------------------------------------------------------------

TEST(Outputs, SamplesCsvWritesEveryRealAsPrintfSeventeenDigits) {
  std::mt19937_64 gen(7);
  pelton::Samples s;
  s.dim = 2;
  std::vector<double> special = {0.0, -0.0, 1e-320, 5e-324, 1.7976931348623157e308, 0.1, 1e21, 1e-5, 1000.0, -2.5e-7,
                                 std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                                 std::numeric_limits<double>::quiet_NaN()};
  auto next = [&, k = std::size_t{0}]() mutable {
    if (k < special.size()) return special[k++];
    return std::bit_cast<double>(gen());
  };
  for (int i = 0; i < 20000; ++i) {
    for (int d = 0; d < 2; ++d) s.x.push_back(next()), s.v.push_back(next());
    s.rho.push_back(next()), s.p.push_back(next()), s.weight.push_back(next());
  }
  std::string expect = "x,y,rho,u,v,p,domain,weight\n";
  for (std::size_t i = 0; i < s.size(); ++i)
    expect += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},dom,{:.17g}\n", s.x[2 * i], s.x[2 * i + 1],
                          s.rho[i], s.v[2 * i], s.v[2 * i + 1], s.p[i], s.weight[i]);
  EXPECT_EQ(pelton::samples_csv({{"dom", s}}, pelton::Tait{}), expect);
  const auto dir = temp_dir("csv");
  pelton::SamplesCsvWriter w(dir / "streamed.csv");
  w.add("dom", s);
  w.commit();
  EXPECT_EQ(slurp(dir / "streamed.csv"), expect);
  fs::remove_all(dir);
}

// ---- item 13 and signals ----------------------------------------------------------------------

TEST(Signals, StartupLogSaysWhatAStopWritesAndHowLarge) {
  const auto dir = temp_dir("stoplog");
  auto r = run_sph(dir, "");
  EXPECT_NE(r.out.find("a stop by SIGINT/SIGTERM ends the current step (abandons it at its next stage if steps take over 0.25 s) and writes a checkpoint (~"), std::string::npos) << r.out;
  r = run_sph(dir, "--set run.stop_writes='summary'");
  EXPECT_NE(r.out.find("writes summary.json only"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

struct StopCase {
  const char* writes;
  bool checkpoint, final_csv;
};

class StopWrites : public ::testing::TestWithParam<StopCase> {};

TEST_P(StopWrites, TermWhileSteppingEndsWithinFiveSecondsWithTheChosenFiles) {
  const auto& c = GetParam();
  const auto dir = temp_dir(std::string("stop_") + c.writes);
  const auto log = dir.parent_path() / (dir.filename().string() + ".log");
  const auto out = dir / "run";
  const pid_t pid = spawn(run_args(out, {"domains.sph.particles=20000", "run.end_time=1e-3", "run.output_every=1e-6",
                                         std::string("run.stop_writes='") + c.writes + "'"}),
                          log);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for([&] { return fs::exists(out / "profile_0001.csv"); }, std::chrono::seconds(60)));
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(30)), 143) << slurp(log);
  EXPECT_LT(seconds_since(t0), 5.0);
  const auto j = summary(out);
  EXPECT_EQ(j["status"], "interrupted");
  EXPECT_EQ(count_files(out, "checkpoint_") > 0, c.checkpoint);
  EXPECT_EQ(fs::exists(out / "final.csv"), c.final_csv);
  if (c.final_csv) {
    EXPECT_EQ(lines(slurp(out / "final.csv")).size(), 20001U);
  }
  expect_no_temporaries(out);
  // Every snapshot in the index exists and is whole.
  const auto rows = lines(slurp(out / "profiles.csv"));
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto file = rows[i].substr(rows[i].find(',') + 1, 16);
    EXPECT_EQ(lines(slurp(out / file)).size(), 20001U) << file;
  }
  fs::remove_all(dir);
  fs::remove(log);
}

INSTANTIATE_TEST_SUITE_P(Signals, StopWrites,
                         ::testing::Values(StopCase{"all", true, true}, StopCase{"checkpoint", true, false},
                                           StopCase{"summary", false, false}),
                         [](const auto& p) { return std::string(p.param.writes); });

TEST(Signals, TermDuringProfileWritesEndsWithinFiveSecondsWithoutPartialFiles) {
  // 200000 particles and a profile every step (dt is about 2e-9 s): most of the time goes
  // to writing profiles.
  const auto dir = temp_dir("term_write");
  const auto log = dir.parent_path() / (dir.filename().string() + ".log");
  const auto out = dir / "run";
  const pid_t pid = spawn(run_args(out, {"domains.sph.particles=200000", "run.end_time=1e-4", "run.output_every=1e-9"}), log);
  ASSERT_GT(pid, 0);
  // Signal while a profile is being written (its temporary exists).
  ASSERT_TRUE(wait_for(
      [&] {
        std::error_code ec;
        if (!fs::exists(out / "profile_0000.csv", ec)) return false;
        for (const auto& e : fs::directory_iterator(out, ec))
          if (e.path().filename().string().rfind(".tmp.profile_", 0) == 0) return true;
        return false;
      },
      std::chrono::seconds(120)));
  const auto t0 = std::chrono::steady_clock::now();
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(30)), 143) << slurp(log);
  EXPECT_LT(seconds_since(t0), 5.0);
  expect_no_temporaries(out);
  EXPECT_EQ(summary(out)["status"], "interrupted");
  EXPECT_EQ(lines(slurp(out / "final.csv")).size(), 200001U);
  const auto rows = lines(slurp(out / "profiles.csv"));
  EXPECT_EQ(rows.size() - 1, count_files(out, "profile_")) << "the index names exactly the snapshots on disk";
  for (std::size_t i = 1; i < rows.size(); ++i)
    EXPECT_EQ(lines(slurp(out / fmt::format("profile_{:04d}.csv", i - 1))).size(), 200001U);
  // The abandoned snapshot is still due in the checkpoint: a restart writes it first, so the
  // numbering has no gap.
  const double t_cut = summary(out)["end_time"].get<double>();
  const auto r = pelton(fmt::format("run {} --no-progress --set domains.sph.particles=200000 --set run.output_every=1e-9 "
                                    "--set run.end_time={:.17g} --restart {}",
                                    kScene, t_cut + 5e-9, out.string()));
  ASSERT_EQ(r.code, 0) << r.out;
  const auto after = lines(slurp(out / "profiles.csv"));
  ASSERT_GT(after.size(), rows.size());
  for (std::size_t i = 1; i < after.size(); ++i)
    EXPECT_EQ(after[i].rfind(fmt::format("{},profile_{:04d}.csv,", i - 1, i - 1), 0), 0U) << after[i];
  EXPECT_EQ(after.size() - 1, count_files(out, "profile_"));
  fs::remove_all(dir);
  fs::remove(log);
}

TEST(Signals, TermDuringStartUpEndsWithinFiveSeconds) {
  const auto dir = temp_dir("term_start");
  const auto log = dir.parent_path() / (dir.filename().string() + ".log");
  for (const int delay_ms : {1, 50, 300}) {
    const pid_t pid = spawn(run_args(dir / "run", {"domains.sph.particles=1000000", "run.end_time=1e-5"}), log);
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    const auto t0 = std::chrono::steady_clock::now();
    ::kill(pid, SIGTERM);
    const int code = wait_exit(pid, std::chrono::seconds(30));
    EXPECT_TRUE(code == 143 || code == -SIGTERM) << code << "\n" << slurp(log);
    EXPECT_LT(seconds_since(t0), 5.0) << "delay " << delay_ms << " ms";
    if (fs::exists(dir / "run")) {
      expect_no_temporaries(dir / "run");
    }
  }
  fs::remove_all(dir);
  fs::remove(log);
}

}  // namespace
