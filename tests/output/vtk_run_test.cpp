// Runs of the real `pelton` with [output] vtk = true: VTK's own Python readers (Debian
// python3-vtk9, through tests/output/read_back.py) read every file back and find the values
// of profile_NNNN.csv and final.csv; a rerun removes stale snapshots, a restart gives the same
// files as one run, and SIGTERM leaves whole snapshots only.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "pelton/vtk.hpp"
#include "run_command.hpp"
#include "test_files.hpp"
#include "vtk_samples.hpp"

namespace fs = std::filesystem;
using pelton::test::slurp;
using pelton_test::run_shell;

namespace {

const std::string kScenes = std::string(PELTON_SOURCE_DIR) + "/share/scenes/";
const std::string kReadBack = std::string(OUTPUT_TEST_DIR) + "/read_back.py";
const std::string kReadOne = std::string(OUTPUT_TEST_DIR) + "/read_one.py";
const std::string kPython = "/usr/bin/python3";

fs::path temp_dir(const std::string& tag) { return pelton::test::temp_dir("vtkrun", tag); }

/// `pelton ARGS` under `timeout 120`: a hang ends as exit 124 and fails the test.
pelton_test::CommandResult run_cmd(const std::string& args) {
  return run_shell(std::string("PELTON_PLUGIN_PATH= timeout -s KILL 120 \"") + PELTON_BINARY + "\" " + args);
}

/// The coupled shock tube, small: 200 particles, 50 cells, a snapshot every 2.5 us.
const std::string kCoupled = kScenes + "shock_tube_coupled.toml --no-progress --set domains.sph.particles=200 "
                                       "--set domains.fv.cells=50 --set run.output_every=2.5e-6 --set output.vtk=true";

/// The scene's own 800 particles and 200 cells: 20 steps instead of 5.
const std::string kFiner = " --set domains.sph.particles=800 --set domains.fv.cells=200";

/// Shock tube along x in a 2D channel, periodic in y (tests/sph), 150 x 15 particles.
const char* const kChannel = R"([run]
end_time = 2.0e-5
dimension = 2
output_every = 5.0e-6
[geometry]
lower = [0.0, 0.0]
upper = [1.0, 0.1]
[boundary]
xmin = "transmissive"
xmax = "transmissive"
ymin = "periodic"
ymax = "periodic"
[initial]
type = "riemann"
x0 = 0.5
left = { rho = 1100.0, u = 1.0 }
right = { rho = 1000.0 }
[domains.sph]
solver = "sph-ale"
particles = 150
renormalise = true
[output]
vtk = true
)";

/// A Python module the test needs (`module`, from the Debian package `package`). In CI (CI
/// set) a missing one fails the test, so that it cannot pass unnoticed; elsewhere the test is
/// skipped, saying why.
#define REQUIRE_PYTHON_MODULE(module, package)                                                                  \
  do {                                                                                                        \
    if (run_shell(kPython + " -c 'import " module "'").code != 0) {                                           \
      const char* ci = std::getenv("CI");                                                                     \
      const std::string why = "Python module " module " is missing: " + kPython + " -c 'import " module      \
                              "' fails. Install Debian's " package " (.ci/install-deps does)";                \
      if (ci && *ci) FAIL() << why;                                                                           \
      GTEST_SKIP() << why;                                                                                    \
    }                                                                                                         \
  } while (false)
#define REQUIRE_PYTHON_VTK() REQUIRE_PYTHON_MODULE("vtk", "python3-vtk9")

/// read_back.py on a run folder: exit 0 and "ok".
void expect_reads_back(const fs::path& dir) {
  const auto r = run_shell(kPython + " \"" + kReadBack + "\" \"" + dir.string() + "\"");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.rfind("ok: ", 0), 0U) << r.out;
}

nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

/// The VTK files (and the collection) of a folder with their bytes.
std::map<std::string, std::string> vtk_files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (pelton::vtk::is_vtk_output(name)) out[name] = slurp(e.path());
  }
  return out;
}

std::vector<std::string> names_of(const std::map<std::string, std::string>& files) {
  std::vector<std::string> n;
  for (const auto& [k, v] : files) n.push_back(k);
  return n;
}

/// What VTK's reader finds in one file (tests/output/read_one.py).
nlohmann::json read_with_vtk(const fs::path& file) {
  const auto r = run_shell(kPython + " \"" + kReadOne + "\" \"" + file.string() + "\"");
  EXPECT_EQ(r.code, 0) << r.out;
  try {
    return nlohmann::json::parse(r.out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what() << "\n" << r.out;
    return {};
  }
}

std::vector<double> padded(const std::vector<double>& v, int dim) {
  std::vector<double> out;
  const auto ud = static_cast<std::size_t>(dim);
  for (std::size_t i = 0; i < v.size() / ud; ++i)
    for (std::size_t d = 0; d < 3; ++d) out.push_back(d < ud ? v[i * ud + d] : 0.0);
  return out;
}

/// One file written through vtk::Series, read by VTK: counts, arrays, values, field data.
void expect_vtk_reads(const pelton::Samples& s, const std::string& what) {
  SCOPED_TRACE(what);
  const auto dir = temp_dir("one");
  pelton::vtk::Series series(dir, {"a", "b"});
  series.begin(7, 0.125);
  series.add(1, s);
  series.commit();
  const bool block = s.is_block();
  const auto j = read_with_vtk(dir / pelton::vtk::snapshot_file_name("b", 7, block ? "vtr" : "vtp"));
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["errors"], "");
  const std::size_t n = s.size();
  EXPECT_EQ(j[block ? "cells" : "points"].get<std::size_t>(), n);
  if (!block) {
    EXPECT_EQ(j["verts"].get<std::size_t>(), n);
  }
  const auto& a = j["arrays"];
  for (const char* name : {"rho", "p", "velocity", "volume", "mass", "weight", "domain"}) EXPECT_TRUE(a.contains(name)) << name;
  EXPECT_EQ(a.size(), 7U);
  EXPECT_EQ(a["rho"]["values"].get<std::vector<double>>(), s.rho);
  EXPECT_EQ(a["p"]["values"].get<std::vector<double>>(), s.p);
  EXPECT_EQ(a["weight"]["values"].get<std::vector<double>>(), s.weight);
  EXPECT_EQ(a["velocity"]["components"], 3);
  EXPECT_EQ(a["velocity"]["values"].get<std::vector<double>>(), padded(s.v, s.dim));
  EXPECT_EQ(a["domain"]["values"].get<std::vector<double>>(), std::vector<double>(n, 1.0));
  EXPECT_EQ(a["volume"]["values"].get<std::vector<double>>(), s.volume.empty() ? s.weight : s.volume);
  EXPECT_EQ(j["field"]["TimeValue"], nlohmann::json::array({0.125}));
  EXPECT_EQ(j["field"]["domain_names"], nlohmann::json::array({"a", "b"}));
  if (block) {
    for (std::size_t d = 0; d < 3; ++d)
      EXPECT_EQ(j["coordinates"][d].get<std::vector<double>>(),
                d < static_cast<std::size_t>(s.dim) ? s.faces[d] : std::vector<double>{0.0})
          << d;
  } else {
    EXPECT_EQ(j["points_xyz"].get<std::vector<double>>(), padded(s.x, s.dim));
  }
  fs::remove_all(dir);
}

}  // namespace

TEST(VtkReadBack, ParticlesAndBlocksOfEveryDimensionReadWithVtksOwnReaders) {
  REQUIRE_PYTHON_VTK();
  using pelton_test::block;
  using pelton_test::points;
  expect_vtk_reads(points(1, 50, false), "1D particles");
  expect_vtk_reads(points(2, 300, true), "2D particles");
  expect_vtk_reads(points(3, 64, true), "3D particles");
  expect_vtk_reads(points(2, 0, false), "no particle");
  expect_vtk_reads(block(1, {{0.0, 0.25, 0.5, 1.0}}), "1D block");
  expect_vtk_reads(block(2, {{0.0, 0.1, 0.25, 0.3}, {1.0, 1.5, 1.75}}), "2D block");
  expect_vtk_reads(block(3, {{0.0, 1.0, 2.0}, {0.0, 0.5, 0.75, 1.0}, {-1.0, 0.0, 2.0, 3.0, 4.0}}), "3D block");
}

TEST(VtkRun, CoupledShockTubeFilesReadBackWithVtkAndMatchTheCsvs) {
  REQUIRE_PYTHON_VTK();
  const auto dir = temp_dir("coupled");
  const auto r = run_cmd("run " + kCoupled + " --output " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  // Snapshots at 2.5, 5, 7.5 and 10 us (profile_0000..0003.csv), the last at the end time.
  // The FV cells are a RectilinearGrid (.vtr) when the solver reports its faces
  // (Samples::faces), else points (.vtp): both are valid in 1D.
  const std::string fv = fs::exists(dir / "fv_final.vtr") ? "vtr" : "vtp";
  const std::vector<std::string> want = {"fv_0000." + fv, "fv_0001." + fv, "fv_0002." + fv, "fv_0003." + fv,
                                         "fv_final." + fv, "snapshots.pvd", "sph_0000.vtp", "sph_0001.vtp",
                                         "sph_0002.vtp", "sph_0003.vtp", "sph_final.vtp"};
  EXPECT_EQ(names_of(vtk_files(dir)), want);
  EXPECT_EQ(summary(dir).value("vtk_collection", ""), "snapshots.pvd");
  expect_reads_back(dir);
  // The final state is the last snapshot's (t = end_time): listed once, not twice.
  const auto listed = pelton::vtk::read_collection(dir / "snapshots.pvd");
  EXPECT_EQ(listed.size(), 8U);
  fs::remove_all(dir);
}

TEST(VtkRun, TwoDimensionalChannelReadsBackWithPaddedVectors) {
  REQUIRE_PYTHON_VTK();
  const auto dir = temp_dir("channel");
  std::ofstream(dir / "channel.toml") << kChannel;
  const auto r = run_cmd("run " + (dir / "channel.toml").string() + " --no-progress --output " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "sph_final.vtp"));
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "sph_0000.vtp"));
  expect_reads_back(dir / "out");
  fs::remove_all(dir);
}

// Open-boundary buffers (docs/theory.md §2.10): particles flow in through xmin, so every
// snapshot has more particles than the one before; each VTK file and CSV has its own
// count, and VTK's readers find the CSVs' values in them.
TEST(VtkRun, SnapshotsOfAGrowingParticleCountReadBackWithVtk) {
  REQUIRE_PYTHON_VTK();
  const auto dir = temp_dir("growing");
  const auto r = run_cmd("run " + kScenes +
                         "shock_tube_sph.toml --no-progress --set run.end_time=1e-4 --set run.output_every=2e-5 "
                         "--set output.vtk=true --set domains.sph.open_boundaries=buffer "
                         "--set 'initial.left={ rho = 1100.0, u = 300.0 }' "
                         "--set 'initial.right={ rho = 1000.0, u = 0.0 }' --output " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  std::size_t last = 0;
  for (const char* f : {"profile_0000.csv", "profile_0001.csv", "profile_0002.csv", "profile_0003.csv"}) {
    const std::string text = slurp(dir / f);
    const auto rows = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) - 1;
    EXPECT_GT(rows, last) << f;  // 1006, 1012, 1018, 1024 measured
    last = rows;
  }
  expect_reads_back(dir);
  fs::remove_all(dir);
}

TEST(VtkRun, NoVtkFileWithoutTheSwitch) {
  const auto dir = temp_dir("off");
  const auto r = run_cmd("run " + kScenes + "shock_tube_sph.toml --no-progress --set domains.sph.particles=100 "
                        "--set run.output_every=5e-6 --output " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::is_regular_file(dir / "profile_0000.csv"));
  EXPECT_TRUE(vtk_files(dir).empty());
  EXPECT_FALSE(summary(dir).contains("vtk_collection"));
  fs::remove_all(dir);
}

TEST(VtkRun, ARerunIntoTheSameFolderRemovesTheEarlierRunsSnapshots) {
  REQUIRE_PYTHON_VTK();
  const auto dir = temp_dir("rerun");
  ASSERT_EQ(run_cmd("run " + kCoupled + kFiner + " --set run.output_every=1e-6 --output " + dir.string()).code, 0);
  EXPECT_TRUE(fs::is_regular_file(dir / "sph_0008.vtp"));
  const std::string fv = fs::exists(dir / "fv_final.vtr") ? "vtr" : "vtp";  // as in the first test
  const auto r = run_cmd("run " + kCoupled + " --output " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("files of an earlier run from " + dir.string() + ": final.csv, fv_0000." + fv + ", fv_0001." + fv),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(dir / "sph_0008.vtp"));
  EXPECT_EQ(vtk_files(dir).size(), 11U);
  expect_reads_back(dir);
  // Without the switch the rerun leaves no VTK file at all.
  ASSERT_EQ(run_cmd("run " + kCoupled + " --set output.vtk=false --output " + dir.string()).code, 0);
  EXPECT_TRUE(vtk_files(dir).empty());
  fs::remove_all(dir);
}

TEST(VtkRun, ARestartFromACheckpointWritesTheSameFilesAsOneRun) {
  const auto dir = temp_dir("restart");
  const std::string sets = kFiner + " --set run.checkpoint_every=2e-6 --set run.checkpoint_keep=10 --set run.output_every=1.5e-6";
  ASSERT_EQ(run_cmd("run " + kCoupled + sets + " --output " + dir.string()).code, 0);
  const auto whole = vtk_files(dir);
  ASSERT_EQ(whole.count("sph_0005.vtp"), 1U);
  // Continue from the checkpoint at 4 us: snapshots 0 and 1 (1.5, 3 us) are kept, the rest
  // and the final state are removed, and written again with the same bytes.
  std::string ck;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".ckpt" && (ck.empty() || e.path().string() < ck)) ck = e.path().string();
  ASSERT_FALSE(ck.empty());
  std::string second;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".ckpt" && e.path().string() > ck && (second.empty() || e.path().string() < second))
      second = e.path().string();
  ASSERT_FALSE(second.empty());
  const auto r = run_cmd("run " + kCoupled + sets + " --restart " + second + " --output " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto again = vtk_files(dir);
  EXPECT_EQ(names_of(again), names_of(whole));
  for (const auto& [name, bytes] : whole) EXPECT_TRUE(again.at(name) == bytes) << name << " differs after the restart";
  fs::remove_all(dir);
}

TEST(VtkRun, SigtermLeavesWholeSnapshotsOnly) {
  REQUIRE_PYTHON_VTK();
  const auto dir = temp_dir("sigterm");
  // Long enough to be stopped while it writes snapshots (one every step or so).
  const std::vector<std::string> args = {PELTON_BINARY, "run", kScenes + "shock_tube_coupled.toml", "--no-progress",
                                         "--set", "domains.sph.particles=20000", "--set", "domains.fv.cells=2000",
                                         "--set", "run.end_time=1e-4", "--set", "run.output_every=1e-8",
                                         "--set", "output.vtk=true", "--output", dir.string()};
  const pid_t pid = pelton_test::spawn_process(args, (dir.string() + ".log").c_str());
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(dir / "sph_0002.vtp") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_TRUE(fs::exists(dir / "sph_0002.vtp"));
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << slurp(dir.string() + ".log");
  EXPECT_EQ(WEXITSTATUS(status), 143) << slurp(dir.string() + ".log");
  EXPECT_EQ(summary(dir).value("status", ""), "interrupted");
  // Every numbered snapshot has both domains' files and a row of profiles.csv; no temporary.
  expect_reads_back(dir);
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
}

// ---- share/plot/plot_fields.py ------------------------------------------------------------

TEST(PlotFields, DrawsATwoDimensionalRunAndAOneDimensionalOneAndRefusesThreeDimensions) {
  REQUIRE_PYTHON_MODULE("matplotlib", "python3-matplotlib");
  const auto dir = temp_dir("plot");
  std::ofstream(dir / "channel.toml") << kChannel;
  ASSERT_EQ(run_cmd("run " + (dir / "channel.toml").string() + " --no-progress --output " + (dir / "2d").string()).code, 0);
  ASSERT_EQ(run_cmd("run " + kCoupled + " --output " + (dir / "1d").string()).code, 0);
  const std::string script = kPython + " \"" + PELTON_SOURCE_DIR + "/share/plot/plot_fields.py\" ";
  for (const char* run : {"2d", "1d"}) {
    const fs::path png = dir / (std::string(run) + ".png");
    const auto r = run_shell(script + "\"" + (dir / run).string() + "\" --title T --output \"" + png.string() + "\"");
    EXPECT_EQ(r.code, 0) << r.out;
    const std::string bytes = slurp(png);
    EXPECT_GT(bytes.size(), 1000U) << run;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << run;
  }
  const auto v = run_shell(script + "\"" + (dir / "2d").string() + "\" --velocity v --output \"" + (dir / "v.png").string() + "\"");
  EXPECT_EQ(v.code, 0) << v.out;
  std::ofstream(dir / "three.csv") << "x,y,z,rho,u,v,w,p,domain,weight\n0,0,0,1000,0,0,0,0,sph,1\n";
  const auto r3 = run_shell(script + "\"" + (dir / "three.csv").string() + "\" --output \"" + (dir / "3d.png").string() + "\"");
  EXPECT_NE(r3.code, 0);
  EXPECT_NE(r3.out.find("a 3D run; plot_fields.py draws 1D and 2D runs only"), std::string::npos) << r3.out;
  EXPECT_FALSE(fs::exists(dir / "3d.png"));
  fs::remove_all(dir);
}
