// `pelton study` for hard cases: expected outcomes (a run expected to stop counts as a
// success, an unexpected outcome gives exit 3), bisection of run.cfl for the largest stable
// value with the documented criterion, particle jitter, and the amplitude per period.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "pelton/study.hpp"
#include "study_test_support.hpp"

using namespace pelton_test;  // NOLINT(google-build-using-namespace): the helpers of the study tests

namespace {

const fs::path kStability = kScenes / "stability";

/// Writes a study file next to the scenes (paths relative to it) and runs it.
int run(const fs::path& dir, const std::string& text) {
  write(dir / "study.toml", text);
  return pelton::run_study(dir / "study.toml", options(dir / "out"));
}

std::string scene(const std::string& name) { return (kStability / name).string(); }

double number(const CsvRow& r, const std::string& col) {
  const std::string& s = r.at(col);
  return s.empty() ? std::numeric_limits<double>::quiet_NaN() : std::stod(s);
}

}  // namespace

TEST(StudyOutcomes, RunsThatStopAsExpectedCountAsSuccessAndTheTableNamesEachOutcome) {
  const fs::path dir = temp_dir("outcomes");
  const std::string text = "[[series]]\nlabel = \"shock\"\nscene = \"" + scene("strong_shock_1_5_fv.toml") +
                           "\"\nset = [\"domains.fv.cells=100\"]\n"
                           "[[series]]\nlabel = \"cavitation\"\nscene = \"" + scene("cavitation_fv.toml") +
                           "\"\nset = [\"domains.fv.riemann.type=exact\"]\nexpect = \"failure\"\ndiagnostic = \"vacuum in Riemann problem\"\n"
                           "[[series]]\nlabel = \"near vacuum\"\nscene = \"" + scene("rarefaction_90_fv.toml") +
                           "\"\nset = [\"domains.fv.cells=100\"]\nexpect = \"any\"\n"
                           "sweep = { key = \"domains.fv.riemann.type\", values = [\"exact\", \"hll\"] }\n";
  ASSERT_EQ(run(dir, text), 0);
  const auto rows = read_csv(dir / "out" / "study.csv");
  ASSERT_EQ(rows.size(), 4u);
  const std::vector<std::string> outcome = {"completed", "stopped as expected", "stopped with a diagnostic", "completed"};
  const std::vector<std::string> expected = {"success", "failure", "any", "any"};
  const std::vector<std::string> exit_code = {"0", "3", "3", "0"};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k].at("outcome"), outcome[k]) << k;
    EXPECT_EQ(rows[k].at("expected"), expected[k]) << k;
    EXPECT_EQ(rows[k].at("exit_code"), exit_code[k]) << k;
    EXPECT_EQ(rows[k].at("as_expected"), "1") << k;
    EXPECT_EQ(rows[k].at("finite"), "1") << k;  // the last good state on failure
  }
  // The diagnostic names the failure, the domain, step, time, point, position and state.
  const std::string& d = rows[1].at("diagnostic");
  for (const char* part : {"vacuum in Riemann problem", "domain 'fv'", "step 0", "t = 0 s", "point 200", "x = 0.5",
                           "rho = 1000", "u = "})
    EXPECT_NE(d.find(part), std::string::npos) << part << " in " << d;
  // A strong shock between fluid at rest: no mass through the ends.
  EXPECT_LT(std::abs(number(rows[0], "mass_drift")), 1e-12);
  EXPECT_GT(number(rows[0], "momentum_drift"), 0.0);  // the pressure impulse at the left end
  // The positivity-preserving HLL keeps every density above the exact rho* = 464 minus smearing.
  EXPECT_GT(number(rows[3], "min_rho"), 300.0);
  EXPECT_LT(number(rows[3], "min_rho"), 1000.0);
  const std::string md = read(dir / "out" / "report.md");
  EXPECT_NE(md.find("## Outcomes"), std::string::npos);
  EXPECT_NE(md.find("| cavitation | failure | stopped as expected |"), std::string::npos) << md;
  // Every line of the outcomes table has as many cells as its header.
  std::istringstream lines(md.substr(md.find("## Outcomes")));
  std::string line;
  std::ptrdiff_t cells = -1;
  int table_lines = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("| ", 0) != 0 && line.rfind("|-", 0) != 0) {
      if (table_lines > 0) break;
      continue;
    }
    const auto n = std::count(line.begin(), line.end(), '|');
    if (cells < 0) cells = n;
    EXPECT_EQ(n, cells) << line;
    ++table_lines;
  }
  EXPECT_EQ(table_lines, 2 + 4);
}

TEST(StudyOutcomes, UnexpectedOutcomesGiveExitThree) {
  const fs::path dir = temp_dir("unexpected");
  // HLL runs through the cavitating data (a known solver problem), and the exact
  // solver stops with another diagnostic than the one the series asks for.
  const std::string text = "[[series]]\nlabel = \"hll\"\nscene = \"" + scene("cavitation_fv.toml") +
                           "\"\nset = [\"domains.fv.cells=100\", \"domains.fv.riemann.type=hll\"]\nexpect = \"failure\"\n"
                           "[[series]]\nlabel = \"other diagnostic\"\nscene = \"" + scene("cavitation_fv.toml") +
                           "\"\nset = [\"domains.fv.riemann.type=exact\"]\nexpect = \"failure\"\ndiagnostic = \"non-positive volume\"\n";
  EXPECT_EQ(run(dir, text), 3);
  const auto rows = read_csv(dir / "out" / "study.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("outcome"), "completed, but a failure was expected");
  EXPECT_EQ(rows[0].at("as_expected"), "0");
  EXPECT_EQ(rows[1].at("outcome"), "stopped, without the expected diagnostic");
  EXPECT_EQ(rows[1].at("as_expected"), "0");
}

// Forward Euler with MUSCL-minmod is TVD for CFL <= 1/2 (docs/theory.md §6.1), and visibly unstable
// at 1: the bisection, on the total variation of rho and the L1 error against the run at
// lo, must land in between, to within tol, with every probe judged by the criterion.
TEST(StudyBisection, FindsTheForwardEulerMusclLimitOnTheShockTubeToWithinTol) {
  const fs::path dir = temp_dir("bisect");
  const double tol = 0.05, error_ratio = 2.0, tv_ratio = 1.1;
  const std::string text =
      "[[series]]\nlabel = \"euler\"\nscene = \"" + (kScenes / "shock_tube_fv.toml").string() +
      "\"\nset = [\"domains.fv.cells=100\", \"run.end_time=2.0e-4\", \"run.integrator=euler\"]\n"
      "bisect = { key = \"run.cfl\", lo = 0.1, hi = 2.0, tol = 0.05, max_error_ratio = 2.0, max_tv_ratio = 1.1 }\n";
  ASSERT_EQ(run(dir, text), 0) << "unstable probes are outcomes of a bisection, not failures";
  const auto rows = read_csv(dir / "out" / "study.csv");
  ASSERT_GE(rows.size(), 4u);
  EXPECT_LE(rows.size(), 2u + 6u);  // lo, hi, then halving 1.9 down to 0.05
  EXPECT_EQ(number(rows[0], "value"), 0.1);
  EXPECT_EQ(number(rows[1], "value"), 2.0);
  const CsvRow& ref = rows[0];
  ASSERT_EQ(ref.at("stable"), "1");
  double stable = -1, unstable = 1e9;
  for (const auto& r : rows) {
    EXPECT_EQ(r.at("expected"), "probe");
    const bool ok = r.at("exit_code") == "0" && r.at("finite") == "1" &&
                    number(r, "L1_rho") <= error_ratio * number(ref, "L1_rho") &&
                    number(r, "tv_rho") <= tv_ratio * number(ref, "tv_rho");
    EXPECT_EQ(r.at("stable"), ok ? "1" : "0") << r.at("value");
    if (ok) stable = std::max(stable, number(r, "value"));
    else unstable = std::min(unstable, number(r, "value"));
  }
  EXPECT_LT(stable, unstable);
  EXPECT_LE(unstable - stable, tol);
  EXPECT_GE(stable, 0.45);
  EXPECT_LT(unstable, 1.0);
  const std::string md = read(dir / "out" / "report.md");
  EXPECT_NE(md.find("## Bisection"), std::string::npos);
  EXPECT_NE(md.find("| euler | run.cfl |"), std::string::npos) << md;
}

// The two ends of a bisection: a stable hi ends it at once ("> hi"), and a lo that does not
// complete leaves nothing to compare with ("none").
TEST(StudyBisection, StopsAfterTwoProbesWhenHiIsStableOrLoFails) {
  const fs::path dir = temp_dir("bisect_ends");
  const std::string head = "[[series]]\nlabel = \"LABEL\"\nscene = \"" + (kScenes / "shock_tube_fv.toml").string() +
                           "\"\nset = [\"domains.fv.cells=100\", \"run.end_time=2.0e-4\", \"run.integrator=INTEGRATOR\"]\n";
  const auto series = [&](const std::string& label, const std::string& integrator, const std::string& range) {
    std::string t = head;
    t.replace(t.find("LABEL"), 5, label);
    t.replace(t.find("INTEGRATOR"), 10, integrator);
    return t + "bisect = { key = \"run.cfl\", " + range + ", tol = 0.01 }\n";
  };
  ASSERT_EQ(run(dir, series("all stable", "ssp-rk2", "lo = 0.1, hi = 0.3") +
                         series("lo fails", "euler", "lo = 1.95, hi = 2.0")),
            0);
  const auto rows = read_csv(dir / "out" / "study.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].at("stable"), "1");
  EXPECT_EQ(rows[1].at("stable"), "1");
  EXPECT_EQ(rows[2].at("exit_code"), "3");  // forward Euler at CFL 1.95 blows up
  EXPECT_EQ(rows[2].at("stable"), "0");
  const std::string md = read(dir / "out" / "report.md");
  EXPECT_NE(md.find("| all stable | run.cfl | 0.3 | > 0.3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| lo fails | run.cfl | none |"), std::string::npos) << md;
}

TEST(StudyBisection, BadCaseOptionsAreReportedWithTheirPositions) {
  struct Case {
    std::string text;
    int line, column;
    std::string message;
  };
  const std::string bisect = "bisect = { key = \"run.cfl\", lo = 0.1, hi = 1.0, tol = 0.1 }\n";
  const std::vector<Case> cases = {
      {"bisect = { key = \"run.cfl\", lo = 0.5, hi = 0.1, tol = 0.01 }\n", 4, 44,
       "series[1].bisect: hi = 0.1 must be greater than lo = 0.5"},
      {"bisect = { key = \"run.cfl\", lo = 0.1, hi = 1.0 }\n", 4, 10, "missing required key series[1].bisect.tol"},
      {"bisect = { key = \"run.cfl\", lo = 0.1, hi = 1.0, tol = 0.0 }\n", 4, 55,
       "series[1].bisect.tol = 0.0 is out of range"},
      {"bisect = { key = \"run..cfl\", lo = 0.1, hi = 1.0, tol = 0.1 }\n", 4, 18, "series[1].bisect.key"},
      {"sweep = { key = \"run.cfl\", values = [0.1] }\n" + bisect, 5, 10, "either a sweep or a bisection"},
      {"expect = \"failure\"\n" + bisect, 5, 10, "cannot expect = \"failure\""},
      {"expect = \"failur\"\n", 4, 10, "did you mean 'failure'"},
      {"diagnostic = \"vacuum\"\n", 4, 14, "series[1].diagnostic needs expect = \"failure\""},
      {"jitter = 0.9\n", 4, 10, "series[1].jitter = 0.9 is out of range"},
      {"periods = -1.0\n", 4, 11, "series[1].periods = -1.0 is out of range"},
  };
  for (const Case& c : cases) {
    const auto d = diagnostics_of("[[series]]\nlabel = \"a\"\nscene = \"shock_tube_fv.toml\"\n" + c.text);
    EXPECT_TRUE(has(d, c.line, c.column, c.message)) << c.text << "gave\n" << all(d);
  }
}

// jitter = 0.2 moves each particle by at most 0.2 spacings, differently for another seed and
// identically for the same one; on a scene without particles it is a scene error (exit 2).
TEST(StudyJitter, MovesParticlesByAtMostTheFractionDeterministicallyAndNeedsParticles) {
  const fs::path dir = temp_dir("jitter");
  const std::string sph = (kScenes / "shock_tube_sph.toml").string();
  const std::string set = "set = [\"domains.sph.particles=200\", \"run.end_time=1.0e-9\"]\n";
  std::string text;
  for (const auto& [label, extra] : std::vector<std::pair<std::string, std::string>>{
           {"ordered", ""}, {"seed 3", "jitter = 0.2\nseed = 3\n"}, {"seed 3 again", "jitter = 0.2\nseed = 3\n"},
           {"seed 4", "jitter = 0.2\nseed = 4\n"}})
    text += "[[series]]\nlabel = \"" + label + "\"\nscene = \"" + sph + "\"\n" + set + extra;
  text += "[[series]]\nlabel = \"fv\"\nscene = \"" + (kScenes / "shock_tube_fv.toml").string() + "\"\njitter = 0.2\n";
  EXPECT_EQ(run(dir, text), 2);
  const auto rows = read_csv(dir / "out" / "study.csv");
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[4].at("exit_code"), "2");
  EXPECT_NE(rows[4].at("message").find("needs a particle domain"), std::string::npos) << rows[4].at("message");

  // Positions after 1e-9 s (u dt ~ 1e-7 spacings) are the initial ones.
  const auto positions = [&](const std::string& name) {
    std::vector<double> x;
    for (const auto& r : read_csv(dir / "out" / "runs" / name / "final.csv")) x.push_back(std::stod(r.at("x")));
    return x;
  };
  const auto ordered = positions("ordered"), a = positions("seed_3"), b = positions("seed_3_again"),
             c = positions("seed_4");
  ASSERT_EQ(ordered.size(), 200u);
  ASSERT_EQ(a.size(), 200u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  const double dx = 1.0 / 200;
  double max_shift = 0;
  for (std::size_t i = 0; i < a.size(); ++i) max_shift = std::max(max_shift, std::abs(a[i] - ordered[i]) / dx);
  EXPECT_LE(max_shift, 0.2 + 1e-6);
  EXPECT_GT(max_shift, 0.15);  // 200 uniform draws in [-0.2, 0.2]: the largest is close to 0.2
}

TEST(StudyOutcomes, AmplitudePerPeriodIsTheRatioOfFinalToInitialMaxVelocityPerPeriod) {
  const fs::path dir = temp_dir("periods");
  const std::string text = "[[series]]\nlabel = \"wave\"\nscene = \"" + scene("low_mach_acoustic_fv.toml") +
                           "\"\nset = [\"domains.fv.cells=50\", \"run.end_time=3.4482758620689655e-3\"]\nperiods = 5\n";
  ASSERT_EQ(run(dir, text), 0);
  const auto rows = read_csv(dir / "out" / "study.csv");
  ASSERT_EQ(rows.size(), 1u);
  const double u0 = number(rows[0], "max_abs_u_initial"), u1 = number(rows[0], "max_abs_u");
  EXPECT_NEAR(u0, 1e-3, 1e-5);
  const double per_period = number(rows[0], "decay_per_period");
  EXPECT_NEAR(per_period, std::pow(u1 / u0, 1.0 / 5), 1e-8);
  EXPECT_GT(per_period, 0.9);  // 50 cells per wavelength with van Leer: a few % per period at most
  EXPECT_LT(per_period, 1.0);
}
