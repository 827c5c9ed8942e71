// The `pelton` command as a user meets it: exit codes, messages on stderr, outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "run_command.hpp"

namespace fs = std::filesystem;

namespace {

namespace cmd = ::pelton_test;
using Result = cmd::CommandResult;
Result pelton(const std::string& args) { return cmd::run_pelton(args); }
Result shell(const std::string& command) { return cmd::run_shell(command); }

const std::string kScenes = std::string(PELTON_SOURCE_DIR) + "/share/scenes/";

fs::path temp_dir(const std::string& tag) {
  const auto d = fs::temp_directory_path() / ("pelton_cli_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(Cli, HelpAndVersionExitZero) {
  const auto h = pelton("--help");
  EXPECT_EQ(h.code, 0);
  for (const char* sub : {"run", "check", "plugins", "selftest", "study", "reference"}) EXPECT_NE(h.out.find(sub), std::string::npos) << sub;
  const auto v = pelton("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find("pelton 0."), std::string::npos) << v.out;
}

TEST(Cli, UnknownSubcommandOrMissingSceneIsExitTwo) {
  EXPECT_EQ(pelton("frobnicate").code, 2);
  EXPECT_EQ(pelton("run").code, 2);
  EXPECT_EQ(pelton("--log-level loud plugins").code, 2);
}

TEST(Cli, MissingSceneFileIsAPositionedErrorExitTwo) {
  const auto r = pelton("check /nonexistent/scene.toml");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("/nonexistent/scene.toml"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("error:"), std::string::npos) << r.out;
}

TEST(Cli, PluginsListsEveryCategoryFromSeparateLibraries) {
  const auto r = pelton("plugins");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* s : {"solver:", "kernel:", "riemann:", "interpolator:", "sph-ale", "fv", "wendland-c2",
                        "cubic-spline", "linearized", "exact", "hll", "rusanov", "shepard", "mls"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  EXPECT_NE(r.out.find("libpelton_solver_fv.so"), std::string::npos) << r.out;
}

TEST(Cli, PluginsNameShowsTheSchemaDocs) {
  const auto r = pelton("plugins sph-ale");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("particles"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("limiter"), std::string::npos) << r.out;
  EXPECT_EQ(pelton("plugins no-such-thing").code, 2);
}

TEST(Cli, CheckReportsThreeMistakesWithLineAndColumn) {
  const auto dir = temp_dir("three");
  const auto scene = dir / "three.toml";
  std::ofstream(scene) << "[run]\n"
                          "end_time = 1.0e-5\n"
                          "cfl = 7.0\n"                            // line 3: out of range
                          "[initial]\n"
                          "type = \"riemann\"\n"
                          "x0 = 0.5\n"
                          "left = { rho = 1100.0 }\n"
                          "right = { rho = 1000.0 }\n"
                          "[domains.sph]\n"
                          "solver = \"sph-ale\"\n"
                          "particles = 100\n"
                          "partcles = 100\n"                       // line 12: unknown key
                          "riemann = { type = \"hlll\" }\n";       // line 13: unknown solver
  const auto r = pelton("check " + scene.string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("three.toml:3:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("three.toml:12:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("three.toml:13:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("did you mean 'particles'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("did you mean 'hll'"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

TEST(Cli, RunWritesSummaryAndFinalCsv) {
  const auto dir = temp_dir("run");
  const auto r = pelton("--log-level warn run " + kScenes + "shock_tube_sph.toml --no-progress --set domains.sph.particles=200 --output " +
                        dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir / "summary.json");
  const auto j = nlohmann::json::parse(in);
  for (const char* k : {"wall_time_s", "steps", "end_time", "plugins_loaded", "errors", "conservation"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* v : {"rho", "u", "p"})
    for (const char* n : {"L1", "L2", "Linf"}) EXPECT_GE(j["errors"][v][n].get<double>(), 0.0) << v << n;
  EXPECT_TRUE(j["conservation"].contains("mass_drift"));
  EXPECT_TRUE(j["conservation"].contains("momentum_drift"));
  EXPECT_DOUBLE_EQ(j["end_time"].get<double>(), 1.0e-5);
  std::ifstream csv(dir / "final.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("x,rho,u,p,domain", 0), 0u) << header;
  fs::remove_all(dir);
}

TEST(Cli, SetOverrideOfUnknownKeyIsExitTwo) {
  const auto r = pelton("check " + kScenes + "shock_tube_sph.toml --set domains.sph.particels=5000");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("particles"), std::string::npos) << r.out;
}

TEST(Cli, ExplainNamesWhatIsLoadedAndWhyAndRunsNothing) {
  const auto dir = temp_dir("explain");
  const auto r = pelton("run " + kScenes + "shock_tube_sph.toml --explain --output " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* s : {"plugins loaded (3 of", "sph-ale", "because domains.sph.solver = \"sph-ale\"",
                        "because domains.sph.kernel.type = \"wendland-c2\"", "not loaded", "coupling: none"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  // What an SPH-only scene leaves out.
  const auto skipped = r.out.substr(r.out.find("not loaded"));
  for (const char* s : {"fv", "mls", "shepard", "hll"}) EXPECT_NE(skipped.find(s), std::string::npos) << s;
  EXPECT_FALSE(fs::exists(dir / "out")) << "--explain must not run or write anything";
  EXPECT_NE(r.out.find("overlap: w_bar, x_bar, cells, pressure difference terms (not allocated: no overlap)"),
            std::string::npos)
      << r.out;
  // First order: no gradient arrays, and --explain says why.
  const auto first = pelton("run " + kScenes + "shock_tube_sph.toml --explain --set domains.sph.limiter=\"none\"");
  ASSERT_EQ(first.code, 0) << first.out;
  EXPECT_NE(first.out.find("-  MUSCL gradients of rho and v (not allocated: limiter = none)"), std::string::npos)
      << first.out;

  const auto c = pelton("run " + kScenes + "shock_tube_coupled.toml --explain");
  ASSERT_EQ(c.code, 0) << c.out;
  for (const char* s : {"because coupling.interpolator.type = \"mls\"", "interpolation weights particles -> fv ghosts",
                        "cut particles", "MUSCL differences per thread batch (limiter = minmod (MUSCL))"})
    EXPECT_NE(c.out.find(s), std::string::npos) << s << "\n" << c.out;
  fs::remove_all(dir);
}

// ---- the plot script of `pelton study`, found next to the binary ------------------------

namespace {

/// share/studies/smoke.toml copied into `dir`, its scene paths made absolute.
fs::path copy_smoke_study(const fs::path& dir) {
  std::ifstream in(std::string(PELTON_SOURCE_DIR) + "/share/studies/smoke.toml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  for (std::size_t at = 0; (at = s.find("\"../scenes/", at)) != std::string::npos;)
    s.replace(at, 11, "\"" + kScenes);
  const fs::path study = dir / "smoke.toml";
  std::ofstream(study) << s;
  return study;
}

bool have_matplotlib() { return shell("/usr/bin/python3 -c 'import matplotlib'").code == 0; }

}  // namespace

TEST(Cli, StudyOutsideTheSourceTreeDrawsThePlotWithTheScriptNextToTheBuiltBinary) {
  if (!have_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib is needed to draw the plot";
  const auto dir = temp_dir("study_plot");
  const fs::path study = copy_smoke_study(dir);
  const auto r = shell("cd \"" + dir.string() + "\" && PELTON_PLUGIN_PATH= PELTON_PLOT_DIR= \"" + PELTON_BINARY +
                       "\" study smoke.toml -o out");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.find("not found"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "work_precision.png")) << r.out;
  // The build tree mirrors the install tree: <build>/share/pelton/plot/ beside <build>/bin/.
  EXPECT_TRUE(fs::is_regular_file(fs::path(PELTON_BINARY).parent_path() / ".." / "share" / "pelton" / "plot" /
                                  "plot_study.py"));
  fs::remove_all(dir);
}

TEST(Cli, InstalledStudyFindsTheInstalledPlotScriptOrSaysWhereItLooked) {
  const auto dir = temp_dir("install");
  const fs::path prefix = dir / "prefix";
  const auto install = shell("\"" PELTON_CMAKE_COMMAND "\" --install \"" PELTON_BUILD_DIR "\" --prefix \"" +
                             prefix.string() + "\"");
  ASSERT_EQ(install.code, 0) << install.out;
  const fs::path bin = prefix / "bin" / "pelton";
  const fs::path script = prefix / PELTON_DATA_INSTALL_DIR / "plot" / "plot_study.py";
  ASSERT_TRUE(fs::is_regular_file(script)) << script;
  const fs::path study = copy_smoke_study(dir);
  const std::string run = "cd \"" + dir.string() + "\" && PELTON_PLUGIN_PATH= ";

  if (have_matplotlib()) {
    const auto r = shell(run + "PELTON_PLOT_DIR= \"" + bin.string() + "\" study smoke.toml -o out");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(r.out.find("not found"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / "work_precision.png")) << r.out;
  }

  // Without the installed script: the study still succeeds, and the warning lists every path tried.
  fs::remove(script);
  const auto missing = shell(run + "PELTON_PLOT_DIR=/nonexistent/plots \"" + bin.string() + "\" study smoke.toml -o out2");
  EXPECT_EQ(missing.code, 0) << missing.out;
  EXPECT_FALSE(fs::exists(dir / "out2" / "work_precision.png"));
  for (const std::string& tried : {std::string("/nonexistent/plots/plot_study.py"),
                                   (dir / "share" / "plot" / "plot_study.py").string(), script.string()})
    EXPECT_NE(missing.out.find("\n  " + tried), std::string::npos) << tried << "\n" << missing.out;
  EXPECT_NE(missing.out.find("PELTON_PLOT_DIR"), std::string::npos) << missing.out;

  // PELTON_PLOT_DIR names the folder that has it.
  if (have_matplotlib()) {
    const auto r = shell(run + "PELTON_PLOT_DIR=\"" PELTON_SOURCE_DIR "/share/plot\" \"" + bin.string() +
                         "\" study smoke.toml -o out3");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::is_regular_file(dir / "out3" / "work_precision.png")) << r.out;
  }
  fs::remove_all(dir);
}

