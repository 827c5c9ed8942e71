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

namespace fs = std::filesystem;

namespace {

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr together
};

Result pelton(const std::string& args) {
  const std::string cmd = std::string("PELTON_PLUGIN_PATH= \"") + PELTON_BINARY + "\" " + args + " 2>&1";
  Result r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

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
                        "cut particles", "MUSCL divided differences (limiter = minmod (MUSCL))"})
    EXPECT_NE(c.out.find(s), std::string::npos) << s << "\n" << c.out;
  fs::remove_all(dir);
}
