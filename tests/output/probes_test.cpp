// probes.csv ([[output.probes]], output.probe_every; docs/output.md "probes.csv"): runs of
// the real `pelton` (and one Simulation) on the shipped tanks and the dam break, checking
// the rows' times, point probes (Shepard average of particles, FV cell values, nan where no
// particle reaches), front probes, a restart continuing the file byte for byte, a fresh run
// replacing it, and the positioned errors of bad probes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pelton/eos.hpp"
#include "pelton/output.hpp"
#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"
#include "run_command.hpp"
#include "test_files.hpp"

namespace fs = std::filesystem;
using pelton::test::shipped_scene;
using pelton::test::slurp;
using pelton_test::run_shell;

namespace {

const std::string kScenes = std::string(PELTON_SOURCE_DIR) + "/share/scenes/";
const std::string kTank = kScenes + "hydrostatic_tank_2d.toml";
const std::string kCoupledTank = kScenes + "hydrostatic_tank_2d_coupled.toml";
const std::string kDamBreak = kScenes + "dam_break_2d.toml";
const std::string kFvTank = kScenes + "hydrostatic_tank_fv_2d.toml";

fs::path temp_dir(const std::string& tag) { return pelton::test::temp_dir("probes", tag); }

/// `pelton ARGS` under `timeout 120`: a hang ends as exit 124 and fails the test.
pelton_test::CommandResult run_cmd(const std::string& args) {
  return run_shell(std::string("PELTON_PLUGIN_PATH= timeout -s KILL 120 \"") + PELTON_BINARY + "\" " + args);
}

std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << p;
}

/// The lines of a file, without their newlines (a last line without one is kept).
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t eol = text.find('\n', pos);
    out.push_back(text.substr(pos, eol == std::string::npos ? std::string::npos : eol - pos));
    pos = eol == std::string::npos ? text.size() : eol + 1;
  }
  return out;
}

/// A CSV file: its header fields and the fields of each row (as text).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  [[nodiscard]] std::size_t col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << "no column " << name;
    return static_cast<std::size_t>(it - header.begin());
  }
};

Csv read_csv(const fs::path& p) {
  Csv c;
  const auto lines = lines_of(slurp(p));
  EXPECT_FALSE(lines.empty()) << p << " is empty or missing";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i == 0) c.header = pelton::csv_split(lines[i]);
    else c.rows.push_back(pelton::csv_split(lines[i]));
  }
  return c;
}

/// The double a decimal field stands for ("nan" is NaN); fails the test on junk.
double num(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  EXPECT_TRUE(!s.empty() && end == s.c_str() + s.size()) << "not a number: '" << s << "'";
  return v;
}

nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

/// Every row of probes.csv has as many fields as the header.
void expect_rectangular(const Csv& c, const std::string& what) {
  for (std::size_t i = 0; i < c.rows.size(); ++i)
    EXPECT_EQ(c.rows[i].size(), c.header.size()) << what << ": row " << i + 1;
}

const std::string kTankHeader = "t,p_025,p_050,p_075,v_050,surface";

}  // namespace

// The rows: t = 0, then the first step at or past each multiple of probe_every (checked
// against the every-step file of the same run, whose steps are the same), or every step.
TEST(Probes, ProbeRowsComeAtZeroAndAtTheFirstStepPastEachInterval) {
  const auto every_step = temp_dir("rows_all");
  const auto spaced = temp_dir("rows_005");
  const std::string base = q(kTank) + " --no-progress --set run.end_time=0.2";
  auto r = run_cmd("run " + base + " --set output.probe_every=0 --output " + q(every_step));
  ASSERT_EQ(r.code, 0) << r.out;
  r = run_cmd("run " + base + " --set output.probe_every=0.05 --output " + q(spaced));
  ASSERT_EQ(r.code, 0) << r.out;

  // probe_every = 0: a row per step plus t = 0.
  const std::string all_text = slurp(every_step / "probes.csv");
  const auto all_lines = lines_of(all_text);
  ASSERT_FALSE(all_lines.empty());
  EXPECT_EQ(all_lines.front(), kTankHeader) << "header: t, then the names in scene order";
  EXPECT_EQ(all_text.back(), '\n');
  const Csv all = read_csv(every_step / "probes.csv");
  expect_rectangular(all, "probe_every = 0");
  const auto steps = summary(every_step).at("steps").get<std::size_t>();
  EXPECT_GT(steps, 100U);
  ASSERT_EQ(all.rows.size(), steps + 1) << "probe_every = 0: one row per step and one at t = 0";
  EXPECT_EQ(all.rows.front().front(), "0");
  std::vector<double> ts;
  for (const auto& row : all.rows) ts.push_back(num(row.front()));
  for (std::size_t i = 1; i < ts.size(); ++i) EXPECT_LT(ts[i - 1], ts[i]) << "row " << i;
  EXPECT_EQ(ts.back(), 0.2) << "the last step ends at end_time";

  // probe_every = 0.05: t = 0, then the first step at or past 0.05 k.
  const std::string spaced_text = slurp(spaced / "probes.csv");
  const auto spaced_lines = lines_of(spaced_text);
  ASSERT_FALSE(spaced_lines.empty());
  EXPECT_EQ(spaced_lines.front(), kTankHeader);
  std::vector<std::string> want = {all_lines[0], all_lines[1]};  // header, t = 0
  const double every = 0.05, tol = 1e-12 * 0.2;
  for (int k = 1; k * every <= 0.2 + tol; ++k) {
    const double m = k * every;
    std::size_t i = 0;
    while (i < ts.size() && ts[i] < m - tol) ++i;
    ASSERT_LT(i, ts.size()) << "no step reaches " << m;
    want.push_back(all_lines[i + 1]);  // the same step's row, values and all
    EXPECT_GE(ts[i], m - tol) << "k = " << k;
    EXPECT_LE(ts[i], m + 2e-3) << "k = " << k << ": more than a step (dt ~ 1.15e-3) past the multiple";
    EXPECT_LT(ts[i - 1], m - tol) << "k = " << k << ": not the first step past the multiple";
  }
  EXPECT_EQ(want.size(), 2U + 4U) << "rows at 0.05, 0.1, 0.15, 0.2";
  EXPECT_EQ(spaced_lines, want) << "probe_every = 0.05: rows at t = 0 and at the first step past each 0.05 k, "
                                   "the same bytes as that step's row with probe_every = 0";
  fs::remove_all(every_step);
  fs::remove_all(spaced);
}

// Shepard's average reproduces a constant: a uniform periodic box of particles reads the
// state at a point between lattice points.
TEST(Probes, PointProbeOfAUniformStateIsThatState) {
  const auto dir = temp_dir("uniform");
  const std::string scene = R"([run]
dimension = 2
end_time = 1.0e-3
cfl = 0.5
[fluid]
rho0 = 1000.0
c0 = 20.0
gamma = 7.0
[geometry]
lower = [0.0, 0.0]
upper = [1.0, 1.0]
[boundary]
xmin = "periodic"
xmax = "periodic"
ymin = "periodic"
ymax = "periodic"
[initial]
type = "uniform"
rho = 1010.0
u = [0.5, -0.25]
[domains.sph]
solver = "sph-ale"
particles = 20
[output]
probe_every = 0
[[output.probes]]
name = "p"
quantity = "p"
at = [0.512, 0.487]
[[output.probes]]
name = "rho"
quantity = "rho"
at = [0.512, 0.487]
[[output.probes]]
name = "u"
quantity = "u"
at = [0.512, 0.487]
[[output.probes]]
name = "v"
quantity = "v"
at = [0.512, 0.487]
)";
  write_text(dir / "uniform.toml", scene);
  const auto r = run_cmd("run " + q(dir / "uniform.toml") + " --no-progress --output " + q(dir / "out"));
  ASSERT_EQ(r.code, 0) << r.out;
  const Csv c = read_csv(dir / "out" / "probes.csv");
  ASSERT_GE(c.rows.size(), 2U);
  ASSERT_EQ(c.rows[0].size(), 5U);
  EXPECT_EQ(c.rows[0][0], "0");
  const pelton::Tait eos{1000.0, 20.0, 7.0};
  const double want[] = {eos.pressure(1010.0), 1010.0, 0.5, -0.25};
  const char* names[] = {"p", "rho", "u", "v"};
  for (std::size_t k = 0; k < 4; ++k) {
    const double got = num(c.rows[0][k + 1]);
    EXPECT_NEAR(got, want[k], 1e-12 * std::abs(want[k])) << names[k] << " at t = 0: " << c.rows[0][k + 1];
  }
  fs::remove_all(dir);
}

// The front probe is the largest particle coordinate: the last row (every step, so the final
// state) against final.csv's x column, as doubles.
TEST(Probes, FrontProbeIsTheLargestParticleCoordinate) {
  const auto dir = temp_dir("front");
  const auto r = run_cmd("run " + q(kDamBreak) +
                         " --no-progress --set domains.water.particles=40 --set run.end_time=0.05 "
                         "--set output.probe_every=0 --output " + q(dir));
  ASSERT_EQ(r.code, 0) << r.out;
  const Csv probes = read_csv(dir / "probes.csv");
  ASSERT_GE(probes.rows.size(), 3U);
  EXPECT_EQ(probes.rows.back()[probes.col("t")], "0.05");
  const Csv fin = read_csv(dir / "final.csv");
  const std::size_t xc = fin.col("x");
  double xmax = -std::numeric_limits<double>::infinity();
  for (const auto& row : fin.rows) xmax = std::max(xmax, num(row[xc]));
  const double front = num(probes.rows.back()[probes.col("front")]);
  EXPECT_EQ(front, xmax) << "front " << probes.rows.back()[probes.col("front")] << ", max x of final.csv " << xmax;
  // The column at rest at t = 0 has its right-most particles half a spacing inside x = a,
  // and the surge then moves the front right.
  const double front0 = num(probes.rows.front()[probes.col("front")]);
  EXPECT_NEAR(front0, 0.146 - 0.5 * 0.584 / 40, 1e-12);
  EXPECT_GT(front, front0);
  fs::remove_all(dir);
}

// A point inside an FV block reads the cell that holds it (the coupled tank: p, rho, v at a
// cell centre, and on the block's upper face y = 0.5, which belongs to the top cell).
TEST(Probes, PointProbeInsideAnFvBlockTakesTheCellValue) {
  const auto dir = temp_dir("fvcell");
  std::string scene = shipped_scene("hydrostatic_tank_2d_coupled.toml");
  scene += R"(
[[output.probes]]
name = "p_cell"
quantity = "p"
at = [0.5125, 0.2625]

[[output.probes]]
name = "rho_cell"
quantity = "rho"
at = [0.5125, 0.2625]

[[output.probes]]
name = "v_cell"
quantity = "v"
at = [0.5125, 0.2625]

[[output.probes]]
name = "p_top_face"
quantity = "p"
at = [0.5125, 0.5]
)";
  write_text(dir / "coupled.toml", scene);
  const auto r = run_cmd("run " + q(dir / "coupled.toml") +
                         " --no-progress --set run.end_time=0.05 --set output.probe_every=0 --output " + q(dir / "out"));
  ASSERT_EQ(r.code, 0) << r.out;
  const Csv probes = read_csv(dir / "out" / "probes.csv");
  ASSERT_GE(probes.rows.size(), 3U);
  const auto& last = probes.rows.back();
  EXPECT_EQ(last[probes.col("t")], "0.05");
  const Csv fin = read_csv(dir / "out" / "final.csv");
  const std::size_t xc = fin.col("x"), yc = fin.col("y"), dc = fin.col("domain");
  // The block's cell with the centre nearest a point.
  auto cell = [&](double x, double y) -> const std::vector<std::string>* {
    const std::vector<std::string>* best = nullptr;
    double bd = std::numeric_limits<double>::infinity();
    for (const auto& row : fin.rows) {
      if (row[dc] != "block") continue;
      const double d = std::hypot(num(row[xc]) - x, num(row[yc]) - y);
      if (d < bd) bd = d, best = &row;
    }
    EXPECT_LT(bd, 1e-9) << "no cell centre at (" << x << ", " << y << ")";
    return best;
  };
  const auto* c = cell(0.5125, 0.2625);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(num(last[probes.col("p_cell")]), num((*c)[fin.col("p")]));
  EXPECT_EQ(num(last[probes.col("rho_cell")]), num((*c)[fin.col("rho")]));
  EXPECT_EQ(num(last[probes.col("v_cell")]), num((*c)[fin.col("v")]));
  const auto* top = cell(0.5125, 0.4875);
  ASSERT_NE(top, nullptr);
  EXPECT_EQ(num(last[probes.col("p_top_face")]), num((*top)[fin.col("p")]))
      << "a probe on the block's upper face takes the top cell";
  fs::remove_all(dir);
}

// docs/output.md: "A point probe takes the value of the FV cell that holds the point ...
// (cells half-open, a block's upper face included)". A point on an interior face, y =
// 0.25 between the cells centred at y = 0.2375 and 0.2625 of the coupled tank's block, so
// belongs to the upper cell [0.25, 0.275). (The face is exactly 0.25: checked below on
// the block's faces.)
TEST(Probes, PointProbeOnAnInteriorCellFaceTakesTheHalfOpenCellAbove) {
  std::string scene = shipped_scene("hydrostatic_tank_2d_coupled.toml");
  scene += R"(
[[output.probes]]
name = "on_face"
quantity = "p"
at = [0.5125, 0.25]
)";
  pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  const auto sc = pelton::Scene::parse(scene, "coupled.toml", {{"run.end_time", "0.002"}}, reg);
  pelton::Simulation sim(sc, reg);
  const auto before = sim.samples();
  const pelton::Samples* block = nullptr;
  for (const auto& [n, s] : before)
    if (n == "block") block = &s;
  ASSERT_NE(block, nullptr);
  ASSERT_EQ(block->faces[1].size(), 21U);
  ASSERT_EQ(block->faces[1][10], 0.25) << "the face between the cell rows 9 and 10";
  const auto dir = temp_dir("facecell");
  const auto r = sim.run({.output_dir = dir, .progress = false, .write_files = true});
  ASSERT_FALSE(r.failure);
  const Csv probes = read_csv(dir / "probes.csv");
  ASSERT_GE(probes.rows.size(), 1U);
  // Cell (20, 10), centre (0.5125, 0.2625), and cell (20, 9) below it, at t = 0 (the
  // initial state: the samples taken before the run).
  double above = NAN, below = NAN;
  for (std::size_t i = 0; i < block->size(); ++i) {
    const double x = block->x[2 * i], y = block->x[2 * i + 1];
    if (std::abs(x - 0.5125) < 1e-9 && std::abs(y - 0.2625) < 1e-9) above = block->p[i];
    if (std::abs(x - 0.5125) < 1e-9 && std::abs(y - 0.2375) < 1e-9) below = block->p[i];
  }
  ASSERT_FALSE(std::isnan(above) || std::isnan(below));
  const double got = num(probes.rows[0][probes.col("on_face")]);
  EXPECT_EQ(got, above) << "a probe on the interior face y = 0.25 read " << got << " Pa: the cell below (" << below
                        << " Pa) instead of the half-open cell above it (" << above << " Pa)";
  fs::remove_all(dir);
}

// Above the free surface no particle's support reaches: the column reads nan.
TEST(Probes, PointProbeWhereNoParticleReachesIsNan) {
  const auto dir = temp_dir("nan");
  std::string scene = shipped_scene("hydrostatic_tank_2d.toml");
  scene += R"(
[[output.probes]]
name = "air"
quantity = "p"
at = [0.5, 1.15]
)";
  write_text(dir / "tank.toml", scene);
  const auto r =
      run_cmd("run " + q(dir / "tank.toml") + " --no-progress --set run.end_time=0.05 --output " + q(dir / "out"));
  ASSERT_EQ(r.code, 0) << r.out;
  const Csv c = read_csv(dir / "out" / "probes.csv");
  ASSERT_GE(c.rows.size(), 5U);
  expect_rectangular(c, "probes.csv");
  const std::size_t air = c.col("air"), p50 = c.col("p_050");
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    EXPECT_EQ(c.rows[i][air], "nan") << "row " << i + 1 << " (t = " << c.rows[i][0] << ")";
    EXPECT_TRUE(std::isfinite(num(c.rows[i][p50]))) << "row " << i + 1;
  }
  fs::remove_all(dir);
}

// A restart trims the rows after its checkpoint and writes them again: the same bytes as one
// run. A restart that changes the probes is refused.
TEST(Probes, ARestartContinuesProbesCsvWithTheSameBytes) {
  const auto a = temp_dir("restart_a");
  const auto b = temp_dir("restart_b");
  const std::string base = q(kTank) + " --no-progress --set run.end_time=0.2 --set run.checkpoint_every=0.05 "
                                      "--set run.checkpoint_keep=10";
  auto r = run_cmd("run " + base + " --output " + q(a));
  ASSERT_EQ(r.code, 0) << r.out;
  r = run_cmd("run " + base + " --output " + q(b));
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string want = slurp(a / "probes.csv");
  ASSERT_EQ(lines_of(want).size(), 22U) << "header, t = 0 and 20 rows every 0.01 s";
  ASSERT_EQ(slurp(b / "probes.csv"), want) << "two runs of the same scene";
  const auto cks = summary(b).at("checkpoints").get<std::vector<std::string>>();
  ASSERT_GE(cks.size(), 3U);
  const fs::path ck = b / cks[1];  // t ~ 0.1
  ASSERT_TRUE(fs::exists(ck)) << ck;

  // Refused: other probe times, or another probe. Nothing is written then.
  r = run_cmd("run " + base + " --set output.probe_every=0.02 --output " + q(b) + " --restart " + q(ck));
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("output.probe_every"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(b / "probes.csv"), want) << "a refused restart left probes.csv alone";
  std::string more = shipped_scene("hydrostatic_tank_2d.toml");
  more += "\n[[output.probes]]\nname = \"extra\"\nat = [0.25, 0.25]\n";
  write_text(b / "more.toml", more);
  r = run_cmd("run " + q(b / "more.toml") +
              " --no-progress --set run.end_time=0.2 --set run.checkpoint_every=0.05 --set run.checkpoint_keep=10"
              " --output " + q(b) + " --restart " + q(ck));
  EXPECT_NE(r.code, 0) << "a restart that adds a probe: " << r.out;
  EXPECT_NE(r.out.find("output.probes"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(b / "probes.csv"), want) << "a refused restart left probes.csv alone";

  // The restart: rows after t ~ 0.1 are dropped and written again.
  r = run_cmd("run " + base + " --output " + q(b) + " --restart " + q(ck));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(summary(b).at("segments").get<int>(), 2) << "the restart ran";
  EXPECT_NE(r.out.find("probes.csv ("), std::string::npos) << "the restart reports the rows it dropped:\n" << r.out;
  EXPECT_EQ(slurp(b / "probes.csv"), want) << "restarted probes.csv differs from the uninterrupted run's";
  fs::remove_all(a);
  fs::remove_all(b);
}

// Positioned errors (file:line:col) for the probes a scene check refuses, exit 2.
TEST(Probes, BadProbesArePositionedErrors) {
  const auto dir = temp_dir("bad");
  const std::string tank = shipped_scene("hydrostatic_tank_2d.toml");
  struct Case {
    std::string tag, base, extra, message;
    int line = 0, col = 0;  ///< where the error points: 0-based line of `extra`, 1-based column
  };
  const std::string fv = shipped_scene("hydrostatic_tank_fv_2d.toml");
  const std::vector<Case> cases = {
      {"duplicate", tank, "[[output.probes]]\nname = \"p_050\"\nat = [0.1, 0.1]\n", "is used by an earlier probe", 1, 8},
      {"t", tank, "[[output.probes]]\nname = \"t\"\nat = [0.1, 0.1]\n", "is the time column", 1, 8},
      {"empty", tank, "[[output.probes]]\nname = \"\"\nat = [0.1, 0.1]\n", "name is empty", 1, 8},
      {"outside", tank, "[[output.probes]]\nname = \"out\"\nat = [0.5, 1.3]\n", "is outside the box", 2, 6},
      {"count", tank, "[[output.probes]]\nname = \"three\"\nat = [0.5, 0.5, 0.5]\n", "needs 2 entries", 2, 6},
      {"axis_z", tank, "[[output.probes]]\nname = \"fz\"\ntype = \"front\"\naxis = \"z\"\n", "no z axis", 3, 8},
      {"quantity_w", tank, "[[output.probes]]\nname = \"pw\"\nquantity = \"w\"\nat = [0.5, 0.5]\n",
       "does not exist in 2D", 2, 12},
      {"no_at", tank, "[[output.probes]]\nname = \"lost\"\nquantity = \"p\"\n", "a point probe needs `at`", 0, 1},
      {"front_at", tank, "[[output.probes]]\nname = \"fa\"\ntype = \"front\"\nat = [0.5, 0.5]\n",
       "is for point probes", 3, 6},
      // Refused when the Simulation is built (the scene alone is valid).
      {"front_fv", fv, "[[output.probes]]\nname = \"fr\"\ntype = \"front\"\naxis = \"y\"\n",
       "a front probe follows particles", 2, 8},
  };
  int positioned = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.tag);
    const std::string file = "bad_" + c.tag + ".toml";
    std::string text = c.base;
    if (!text.empty() && text.back() != '\n') text += '\n';
    text += "\n" + c.extra;
    write_text(dir / file, text);
    const auto r = run_cmd("run " + q(dir / file) + " --no-progress --output " + q(dir / ("out_" + c.tag)));
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find(c.message), std::string::npos) << "want '" << c.message << "' in:\n" << r.out;
    EXPECT_NE(r.out.find("output.probes["), std::string::npos) << "the message names the table:\n" << r.out;
    EXPECT_EQ(r.out.find("error:", r.out.find("error:") + 1), std::string::npos) << "one error only:\n" << r.out;
    EXPECT_FALSE(fs::exists(dir / ("out_" + c.tag) / "probes.csv")) << "a refused scene wrote probes.csv";
    const std::size_t line = lines_of(c.base).size() + 2 + static_cast<std::size_t>(c.line);
    const std::string prefix = file + ":" + std::to_string(line) + ":" + std::to_string(c.col) + ": error: ";
    EXPECT_NE(r.out.find(prefix), std::string::npos) << "want '" << prefix << "' in:\n" << r.out;
    if (r.out.find(prefix) != std::string::npos) ++positioned;
  }
  EXPECT_GE(positioned, 2);
  fs::remove_all(dir);
}

// A fresh run into a folder that holds an earlier run's probes.csv replaces it: its own
// header and rows only.
TEST(Probes, FreshRunRemovesAnEarlierProbesCsv) {
  const auto dir = temp_dir("fresh");
  auto r = run_cmd("run " + q(kTank) + " --no-progress --set run.end_time=0.05 --output " + q(dir / "out"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(lines_of(slurp(dir / "out" / "probes.csv")).size(), 7U) << "header, t = 0, 0.01 .. 0.05";
  std::string scene = shipped_scene("hydrostatic_tank_2d.toml");
  scene += "\n[[output.probes]]\nname = \"late\"\nat = [0.25, 0.25]\n";
  write_text(dir / "tank.toml", scene);
  r = run_cmd("run " + q(dir / "tank.toml") + " --no-progress --set run.end_time=0.02 --output " + q(dir / "out"));
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string text = slurp(dir / "out" / "probes.csv");
  const auto lines = lines_of(text);
  ASSERT_EQ(lines.size(), 4U) << "header, t = 0, 0.01, 0.02 of the second run only:\n" << text;
  EXPECT_EQ(lines[0], kTankHeader + ",late");
  EXPECT_EQ(lines[1].substr(0, 2), "0,");
  EXPECT_EQ(lines[3].substr(0, 5), "0.02,");
  fs::remove_all(dir);
}

// A full disk while probes.csv is appended (here: the file is /dev/full) is an output error
// (exit 4) that names the file and the time, not an unexpected one.
TEST(Probes, FullDiskWhileAppendingIsAnOutputErrorNamingTheFile) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this system";
  const auto dir = temp_dir("full");
  fs::create_directories(dir / "out");
  fs::create_symlink("/dev/full", dir / "out" / "probes.csv");
  const auto r = run_cmd("run " + q(kTank) + " --no-progress --set run.end_time=0.05 --output " + q(dir / "out"));
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("probes.csv: No space left on device (at t = 0 s, step 0); the files written before it are "
                       "kept"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("unexpected"), std::string::npos) << r.out;
  fs::remove_all(dir);
}
