// The command line and its inputs under hostile use, through the real `pelton` binary:
// output paths that cannot take the results, input paths that are not regular files,
// user text with control and bidi characters, absurd OMP_NUM_THREADS, and the provenance
// of a result (summary.json records what produced it; `pelton run summary.json` repeats it).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "../support/run_command.hpp"

namespace {

namespace fs = std::filesystem;
using pelton_test::run_pelton;
using pelton_test::run_shell;

const std::string kScenes = std::string(PELTON_SOURCE_DIR) + "/share/scenes/";
const std::string kSph = "\"" + kScenes + "shock_tube_sph.toml\" --set domains.sph.particles=200";

/// A fresh folder per test and process.
fs::path fresh(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("pelton_cli_input_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// No uncaught exception, no "internal error", and the exit code wanted.
void expect_clean(const pelton_test::CommandResult& r, int code) {
  EXPECT_EQ(r.code, code) << r.out;
  EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("terminate called"), std::string::npos) << r.out;
}

// ---- item 4: output paths ---------------------------------------------------------------

TEST(OutputFolder, WhereFinalCsvIsADirectoryIsRefusedBeforeTheRun) {
  const fs::path d = fresh("final_dir");
  fs::create_directories(d / "out" / "final.csv");
  const auto r = run_pelton("run " + kSph + " --no-progress --output " + q(d / "out"));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("error: --output "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("final.csv in it is a directory"), std::string::npos) << r.out;
  // Refused before the run: nothing was computed, so nothing is lost.
  EXPECT_FALSE(fs::exists(d / "out" / "summary.json"));
  EXPECT_EQ(r.out.find("steps to t ="), std::string::npos) << r.out;
}

TEST(OutputFolder, WhereSummaryJsonIsAFifoIsRefused) {
  const fs::path d = fresh("summary_fifo");
  ASSERT_EQ(::mkfifo((d / "summary.json").c_str(), 0600), 0);
  const auto r = run_shell("timeout 20 env PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" run " + kSph +
                           " --no-progress --output " + q(d));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("summary.json in it is a FIFO"), std::string::npos) << r.out;
}

TEST(OutputFolder, ThatIsARegularFileIsRefused) {
  const fs::path d = fresh("file");
  std::ofstream(d / "plain") << "x\n";
  auto r = run_pelton("run " + kSph + " --no-progress --output " + q(d / "plain"));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("it is a regular file, not a folder"), std::string::npos) << r.out;
  r = run_pelton("run " + kSph + " --no-progress --output " + q(d / "plain" / "sub"));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("is a regular file, not a folder"), std::string::npos) << r.out;
}

TEST(OutputFolder, OverlongPathOrNameIsRefused) {
  const fs::path d = fresh("long");
  auto r = run_pelton("run " + kSph + " --no-progress --output " + q(d / std::string(300, 'n')));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("NAME_MAX"), std::string::npos) << r.out;
  std::string deep = d.string();
  while (deep.size() < 5000) deep += "/abcdefgh";
  r = run_pelton("run " + kSph + " --no-progress --output " + q(deep));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("PATH_MAX"), std::string::npos) << r.out;
}

TEST(OutputFolder, ThatCannotBeCreatedIsRefused) {
  const auto r = run_pelton("run " + kSph + " --no-progress --output /proc/pelton_no_such_folder/out");
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("error: --output /proc/pelton_no_such_folder/out"), std::string::npos) << r.out;
}

TEST(OutputFile, ReferenceOutputThatIsAFolderIsRefused) {
  const fs::path d = fresh("reference");
  const auto r = run_pelton("reference \"" + kScenes + "shock_tube_sph.toml\" --output " + q(d));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("it is a directory; --output names the file to write"), std::string::npos) << r.out;
  const auto ok = run_pelton("reference \"" + kScenes + "shock_tube_sph.toml\" --points 10 --output " + q(d / "ref.csv"));
  expect_clean(ok, 0);
  EXPECT_TRUE(fs::is_regular_file(d / "ref.csv"));
}

TEST(OutputFolder, StudyOutputThatIsAFileIsRefused) {
  const fs::path d = fresh("study");
  std::ofstream(d / "plain") << "x\n";
  const auto r = run_pelton("study \"" + std::string(PELTON_SOURCE_DIR) + "/share/studies/smoke.toml\" --no-plot --output " +
                            q(d / "plain"));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("it is a regular file, not a folder"), std::string::npos) << r.out;
}

TEST(OutputFolder, WriteFailureAtTheEndNamesTheFileAndKeepsTheRest) {
  // A file size limit makes every write past it fail (EFBIG), as a full disk does.
  const fs::path d = fresh("efbig");
  const auto r = run_shell("trap '' XFSZ; ulimit -f 16; exec env PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) +
                           "\" run " + kSph + " --no-progress --output " + q(d));
  expect_clean(r, 4);
  EXPECT_NE(r.out.find("could not write the results: " + (d / "final.csv").string()), std::string::npos) << r.out;
}

// ---- item 11: input files that are not regular files ------------------------------------

TEST(SceneFile, FifoIsRefusedWithoutBlocking) {
  const fs::path d = fresh("scene_fifo");
  ASSERT_EQ(::mkfifo((d / "scene.toml").c_str(), 0600), 0);
  for (const std::string& cmd : {std::string("check"), "run --output " + q(d / "out")}) {
    const auto r = run_shell("timeout 20 env PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" " + cmd + " " +
                             q(d / "scene.toml"));
    expect_clean(r, 2);
    EXPECT_NE(r.out.find("cannot read the scene file: it is a FIFO (named pipe), not a regular file"), std::string::npos)
        << r.out;
  }
}

TEST(SceneFile, CharacterDeviceIsRefused) {
  const auto r = run_shell("timeout 20 env PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" check /dev/zero");
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("/dev/zero: error: cannot read the scene file: it is a character device"), std::string::npos)
      << r.out;
}

TEST(CheckpointFile, DevZeroIsNamedForWhatItIs) {
  const fs::path d = fresh("ckpt_zero");
  const auto r = run_shell("timeout 20 env PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" run " + kSph +
                           " --no-progress --restart /dev/zero --output " + q(d));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("it is a character device, not a checkpoint file"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("no such checkpoint"), std::string::npos) << r.out;
}

TEST(CheckpointFile, FifoIsRefusedWithoutBlocking) {
  const fs::path d = fresh("ckpt_fifo");
  ASSERT_EQ(::mkfifo((d / "checkpoint_000000001.ckpt").c_str(), 0600), 0);
  const auto r = run_shell("timeout 20 env PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" run " + kSph +
                           " --no-progress --restart " + q(d / "checkpoint_000000001.ckpt") + " --output " + q(d / "o"));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("it is a FIFO (named pipe)"), std::string::npos) << r.out;
}

TEST(CheckpointFile, TextFileSaysItIsNotACheckpoint) {
  const fs::path d = fresh("ckpt_text");
  std::ofstream(d / "notes.ckpt") << "hello\n";
  const auto r = run_pelton("run " + kSph + " --no-progress --restart " + q(d / "notes.ckpt") + " --output " + q(d / "o"));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("not a Pelton checkpoint"), std::string::npos) << r.out;
}

TEST(StudyFile, FifoIsRefusedWithoutBlocking) {
  const fs::path d = fresh("study_fifo");
  ASSERT_EQ(::mkfifo((d / "study.toml").c_str(), 0600), 0);
  const auto r = run_shell("timeout 20 env PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" study " +
                           q(d / "study.toml") + " --no-plot --output " + q(d / "out"));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("cannot read the study file: it is a FIFO (named pipe), not a regular file"), std::string::npos)
      << r.out;
}

// ---- item 10: user text in diagnostics --------------------------------------------------

TEST(Diagnostics, ControlAndBidiCharactersAreEscaped) {
  // U+202E RIGHT-TO-LEFT OVERRIDE and a newline in a value, ESC in a key, a bidi isolate
  // in a file name: each is shown as an escape, never raw.
  const auto r = run_pelton("check " + kSph + " --set \"run.integrator=ab$(printf '\\342\\200\\256')cd\"" +
                            " --set \"run.cfl=$(printf 'x\\ny')\"");
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("ab\\u202Ecd"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("x\\ny"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("\xE2\x80\xAE"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("x\ny"), std::string::npos) << r.out;

  const auto k = run_pelton("check " + kSph + " --set \"run.x$(printf '\\033')y=1\"");
  expect_clean(k, 2);
  EXPECT_NE(k.out.find("run.x\\x1By"), std::string::npos) << k.out;
  EXPECT_EQ(k.out.find('\x1B'), std::string::npos) << k.out;

  const auto f = run_pelton("check \"/nonexistent/a$(printf '\\342\\201\\246')b.toml\"");
  expect_clean(f, 2);
  EXPECT_NE(f.out.find("a\\u2066b.toml"), std::string::npos) << f.out;
  EXPECT_EQ(f.out.find("\xE2\x81\xA6"), std::string::npos) << f.out;
}

TEST(Diagnostics, UnicodeLookAlikesGetDidYouMean) {
  // U+2010 HYPHEN in a solver name, fullwidth letters and U+2212 MINUS in an integrator.
  const auto r = run_pelton("check " + kSph + " --set \"domains.sph.solver=sph$(printf '\\342\\200\\220')ale\"" +
                            " --set \"run.integrator=$(printf '\\357\\274\\263\\357\\274\\263\\357\\274\\260')\342\210\222rk3\"");
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("did you mean 'sph-ale'?"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("non-ASCII look-alike (U+2010 HYPHEN for '-')"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("did you mean 'ssp-rk3'?"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("U+2212 MINUS SIGN for '-'"), std::string::npos) << r.out;
}

// ---- item 12: threads -------------------------------------------------------------------

nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

TEST(Threads, AbsurdOmpNumThreadsIsClamped) {
  const fs::path d = fresh("omp_5000");
  const auto r = run_shell("OMP_NUM_THREADS=5000 PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" run " + kSph +
                           " --no-progress --output " + q(d));
  expect_clean(r, 0);
  EXPECT_EQ(r.out.find("Thread creation failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("OMP_NUM_THREADS=5000 is more than this machine can use: using "), std::string::npos) << r.out;
  const auto j = summary(d);
  EXPECT_LE(j["provenance"]["threads"].get<int>(), 256);
}

TEST(Threads, GarbageOmpNumThreadsRunsOnOneThread) {
  for (const std::string bad : {"lots", "-3", "0", "2x"}) {
    const fs::path d = fresh("omp_garbage");
    const auto r = run_shell("OMP_NUM_THREADS=" + bad + " PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" run " +
                             kSph + " --no-progress --output " + q(d));
    expect_clean(r, 0);
    EXPECT_NE(r.out.find("OMP_NUM_THREADS='" + bad + "' is not a positive whole number; using 1 thread"), std::string::npos)
        << r.out;
    EXPECT_EQ(summary(d)["provenance"]["threads"].get<int>(), 1);
  }
}

TEST(Threads, MoreThanOneThreadWaitsPassivelyUnlessTheUserChose) {
  const fs::path d = fresh("omp_policy");
  auto r = run_shell("OMP_NUM_THREADS=2 PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" run " + kSph +
                     " --no-progress --output " + q(d));
  expect_clean(r, 0);
  EXPECT_EQ(summary(d)["provenance"]["environment"]["OMP_WAIT_POLICY"], "passive");
  r = run_shell("OMP_NUM_THREADS=2 OMP_WAIT_POLICY=active PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" run " +
                kSph + " --no-progress --output " + q(d));
  expect_clean(r, 0);
  EXPECT_EQ(summary(d)["provenance"]["environment"]["OMP_WAIT_POLICY"], "active");
  r = run_shell("OMP_NUM_THREADS=1 PELTON_PLUGIN_PATH= \"" + std::string(PELTON_BINARY) + "\" run " + kSph +
                " --no-progress --output " + q(d));
  expect_clean(r, 0);
  EXPECT_TRUE(summary(d)["provenance"]["environment"]["OMP_WAIT_POLICY"].is_null());
}

// ---- provenance -------------------------------------------------------------------------

TEST(Provenance, SummaryRecordsTheValidatedSceneOverridesVersionsAndUnits) {
  const fs::path d = fresh("provenance");
  const auto r = run_pelton("run " + kSph + " --set run.cfl=0.3 --no-progress --output " + q(d));
  expect_clean(r, 0);
  const auto j = summary(d);
  const auto& p = j["provenance"];
  EXPECT_EQ(p["overrides"], nlohmann::json({"domains.sph.particles=200", "run.cfl=0.3"}));
  EXPECT_EQ(p["scene"]["domains.sph.particles"], "200");
  EXPECT_EQ(std::stod(p["scene"]["run.cfl"].get<std::string>()), 0.3);
  EXPECT_TRUE(p["scene"].contains("run.integrator"));  // a default, filled in
  EXPECT_EQ(p["scene_text"], slurp(kScenes + "shock_tube_sph.toml"));
  EXPECT_FALSE(p["plugins"].empty());
  EXPECT_FALSE(p["pelton_version"].get<std::string>().empty());
  EXPECT_FALSE(p["command_line"].empty());
  EXPECT_EQ(j["units"]["end_time"], "s");
  EXPECT_EQ(j["units"]["errors.rho"], "kg/m^3");
}

TEST(Provenance, RunFromItsSummaryGivesTheSameFinalCsvByteForByte) {
  const fs::path d = fresh("rerun");
  const auto a = run_pelton("run " + kSph + " --set run.cfl=0.3 --no-progress --output " + q(d / "a"));
  expect_clean(a, 0);
  const auto b = run_pelton("run " + q(d / "a" / "summary.json") + " --no-progress --output " + q(d / "b"));
  expect_clean(b, 0);
  ASSERT_TRUE(fs::exists(d / "b" / "final.csv")) << b.out;
  EXPECT_EQ(run_shell("cmp " + q(d / "a" / "final.csv") + " " + q(d / "b" / "final.csv")).code, 0);
  EXPECT_EQ(summary(d / "b")["provenance"]["overrides"], summary(d / "a")["provenance"]["overrides"]);
}

TEST(Provenance, SummaryWhoseSceneThisBuildReadsDifferentlyIsRefused) {
  const fs::path d = fresh("rerun_changed");
  expect_clean(run_pelton("run " + kSph + " --no-progress --output " + q(d / "a")), 0);
  auto j = summary(d / "a");
  j["provenance"]["scene"]["run.cfl"] = "0.123";
  std::ofstream(d / "edited.json") << j.dump(2);
  const auto r = run_pelton("run " + q(d / "edited.json") + " --no-progress --output " + q(d / "b"));
  expect_clean(r, 2);
  EXPECT_NE(r.out.find("run.cfl = 0.123 then"), std::string::npos) << r.out;
  std::ofstream(d / "other.json") << "{\"status\": \"ok\"}";
  const auto o = run_pelton("run " + q(d / "other.json") + " --no-progress --output " + q(d / "c"));
  expect_clean(o, 2);
  EXPECT_NE(o.out.find("not a Pelton summary with its inputs"), std::string::npos) << o.out;
}

}  // namespace
