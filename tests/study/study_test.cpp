// `pelton study`: study files are validated with positions, a sweep writes one CSV row per
// run with the columns promised, and a run that fails is recorded while the sweep goes on.
#include "pelton/study.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "study_test_support.hpp"

using namespace pelton_test;  // NOLINT(google-build-using-namespace): the helpers of the study tests

TEST(Study, SmokeStudyWritesOneRowPerRunWithTheColumnsAndFilesOfEveryRun) {
  const fs::path out = temp_dir("smoke");
  const bool python = fs::exists("/usr/bin/python3");
  ASSERT_EQ(pelton::run_study(kSource / "share" / "studies" / "smoke.toml", options(out, python)), 0);

  std::vector<std::string> header;
  const auto rows = read_csv(out / "study.csv", &header);
  for (const char* col : {"label", "method", "points", "L1_rho", "L1_u", "Linf_rho", "wall_time_s", "steps", "scene",
                          "overrides", "exit_code"})
    EXPECT_NE(std::find(header.begin(), header.end(), col), header.end()) << col;
  // The columns of a 1D study keep their order (new columns are appended after min_rho);
  // the velocity components of 2D/3D are there, and empty in 1D.
  const std::vector<std::string> first = {
      "label", "method", "points", "L1_rho", "L1_u", "Linf_rho", "wall_time_s", "steps", "scene", "overrides",
      "exit_code", "value", "L2_rho", "Linf_u", "mass_drift", "repeats", "wall_time_min_s", "pareto", "run_dir",
      "message", "outcome", "expected", "as_expected", "diagnostic", "momentum_drift", "end_time", "tv_rho",
      "max_abs_u", "max_abs_u_initial", "decay_per_period", "finite", "stable", "min_rho"};
  ASSERT_GE(header.size(), first.size());
  EXPECT_EQ(std::vector<std::string>(header.begin(), header.begin() + static_cast<std::ptrdiff_t>(first.size())), first);
  ASSERT_EQ(rows.size(), 3u);
  for (const char* col : {"L1_v", "Linf_v", "L1_w", "Linf_w", "L1_velocity", "L2_velocity", "Linf_velocity"}) {
    EXPECT_NE(std::find(header.begin(), header.end(), col), header.end()) << col;
    for (const auto& r : rows) EXPECT_EQ(r.at(col), "") << col;
  }

  const std::vector<std::string> method = {"sph", "sph", "fv"}, points = {"200", "400", "400"};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& r = rows[k];
    EXPECT_EQ(r.at("exit_code"), "0");
    EXPECT_EQ(r.at("method"), method[k]);
    EXPECT_EQ(r.at("points"), points[k]);
    EXPECT_GT(std::stod(r.at("wall_time_s")), 0.0);
    EXPECT_GT(std::stoul(r.at("steps")), 0u);
    const double l1 = std::stod(r.at("L1_rho")), linf = std::stod(r.at("Linf_rho"));
    EXPECT_TRUE(std::isfinite(l1) && l1 > 0) << l1;
    EXPECT_GE(linf, l1);  // a mean of |e| never exceeds its maximum
    EXPECT_NE(r.at("overrides").find("run.end_time=1.0e-5"), std::string::npos) << r.at("overrides");
    EXPECT_TRUE(fs::is_regular_file(out / r.at("run_dir") / "summary.json")) << r.at("run_dir");
    EXPECT_TRUE(fs::is_regular_file(out / r.at("run_dir") / "final.csv")) << r.at("run_dir");
  }
  EXPECT_EQ(rows[0].at("run_dir"), "runs/SPH-ALE_200");
  EXPECT_NE(rows[1].at("overrides").find("domains.sph.particles=400"), std::string::npos);
  // Twice the particles across the same smeared discontinuity: clearly less L1 error.
  EXPECT_LT(std::stod(rows[1].at("L1_rho")), 0.8 * std::stod(rows[0].at("L1_rho")));

  const std::string report = read(out / "report.md");
  EXPECT_NE(report.find("| SPH-ALE | 400 | sph | 400 |"), std::string::npos) << report;
  if (python) {
    // Drawn by share/plot/plot_study.py: a real PNG, referenced by the report.
    const std::string png = read(out / "work_precision.png");
    ASSERT_GT(png.size(), 1000u);
    EXPECT_EQ(png.substr(1, 3), "PNG");
    EXPECT_NE(report.find("](work_precision.png)"), std::string::npos);
  }
  fs::remove_all(out);
}

TEST(Study, BadStudyFileGivesEveryProblemPositionedAndRunsNothing) {
  const std::string text =
      "[study]\n"                                                               // 1
      "repeat = 0\n"                                                            // 2
      "[[series]]\n"                                                            // 3
      "lable = \"SPH\"\n"                                                       // 4
      "scene = \"shock_tube_sph.toml\"\n"                                       // 5
      "set = [\"run.end_time\", 3]\n"                                           // 6
      "sweep = { key = \"domains.sph.particles\", values = [] }\n"              // 7
      "[[series]]\n"                                                            // 8
      "label = \"FV\"\n"                                                        // 9
      "scene = \"no_such_scene.toml\"\n"                                        // 10
      "sweep = { key = [\"domains.fv.cells\", \"run.cfl\"], values = [[100, 0.4], 200] }\n"  // 11
      "[[series]]\n"                                                            // 12
      "label = \"FV\"\n"                                                        // 13
      "scene = \"shock_tube_fv.toml\"\n";                                       // 14
  const auto d = diagnostics_of(text);
  EXPECT_TRUE(has(d, 2, 10, "study.repeat = 0 is out of range; valid: >= 1")) << all(d);
  EXPECT_TRUE(has(d, 4, 1, "unknown key series[1].lable; did you mean 'label'?")) << all(d);
  EXPECT_TRUE(has(d, 3, 1, "missing required key series[1].label")) << all(d);
  EXPECT_TRUE(has(d, 6, 8, "series[1].set[1]: override 'run.end_time' has no '='")) << all(d);
  EXPECT_TRUE(has(d, 6, 24, "series[1].set[2]: expected a string KEY=VALUE, got integer 3")) << all(d);
  EXPECT_TRUE(has(d, 7, 51, "series[1].sweep.values: expected a non-empty array")) << all(d);
  EXPECT_TRUE(has(d, 10, 9, "series[2].scene: no such file")) << all(d);
  EXPECT_TRUE(has(d, 11, 72, "series[2].sweep.values[2]: expected an array of 2 values (one per key)")) << all(d);
  EXPECT_TRUE(has(d, 13, 9, "series[3].label 'FV' is already used by the series at study.toml:9:9")) << all(d);
  EXPECT_EQ(d.size(), 9u) << all(d);

  // A TOML syntax error is positioned too; a study without series is an error.
  EXPECT_TRUE(has(diagnostics_of("[study]\ntitle = \"x\n"), 2, 11, "TOML syntax error")) << all(diagnostics_of("[study]\ntitle = \"x\n"));
  EXPECT_TRUE(has(diagnostics_of("[studdy]\n"), 1, 2, "unknown key studdy; did you mean 'study'?")) << all(diagnostics_of("[studdy]\n"));
  EXPECT_TRUE(has(diagnostics_of("[study]\n"), 1, 1, "the study has no series")) << all(diagnostics_of("[study]\n"));

  // Through run_study: exit 2 and no output folder at all.
  const fs::path dir = temp_dir("bad");
  write(dir / "bad.toml", text);
  testing::internal::CaptureStderr();
  EXPECT_EQ(pelton::run_study(dir / "bad.toml", options(dir / "out")), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("bad.toml:4:1: error: unknown key series[1].lable"), std::string::npos) << err;
  EXPECT_NE(err.find("errors in study file; nothing was run"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(Study, FailingRunIsRecordedWithItsExitCodeAndTheSweepGoesOn) {
  const fs::path dir = temp_dir("failing");
  const std::string sph = (kScenes / "shock_tube_sph.toml").string(), fv = (kScenes / "shock_tube_fv.toml").string();
  // run.max_steps = 1 stops the first run after one step: a numerical failure (exit 3).
  write(dir / "numerical.toml",
        "[[series]]\nlabel = \"steps\"\nscene = \"" + sph +
            "\"\nset = [\"run.end_time=2e-6\", \"domains.sph.particles=1000\"]\n"
            "sweep = { key = \"run.max_steps\", values = [1, 100000] }\n");
  ASSERT_EQ(pelton::run_study(dir / "numerical.toml", options(dir / "numerical")), 3);
  auto rows = read_csv(dir / "numerical" / "study.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("exit_code"), "3");
  EXPECT_NE(rows[0].at("message").find("max_steps"), std::string::npos) << rows[0].at("message");
  EXPECT_EQ(rows[0].at("steps"), "1");
  EXPECT_TRUE(fs::is_regular_file(dir / "numerical" / "runs" / "steps_1" / "summary.json"));
  EXPECT_EQ(rows[1].at("exit_code"), "0");
  EXPECT_GT(std::stoul(rows[1].at("steps")), 1u);
  EXPECT_FALSE(rows[1].at("L1_rho").empty());

  // An override the scene rejects (line 5 of the study): that run is exit 2, positioned at
  // the study line that gave the value; the runs after it still happen; the study is exit 2.
  write(dir / "scene_error.toml",
        "[[series]]\n"
        "label = \"sph\"\n"
        "scene = \"" + sph + "\"\n"
        "set = [\"run.end_time=2e-6\"]\n"
        "sweep = { key = \"domains.sph.particles\", values = [\"many\", 100] }\n"
        "[[series]]\n"
        "label = \"fv\"\n"
        "scene = \"" + fv + "\"\n"
        "set = [\"run.end_time=2e-6\", \"domains.fv.cells=100\"]\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(pelton::run_study(dir / "scene_error.toml", options(dir / "scene_error")), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("scene_error.toml:5:52: error: domains.sph.particles: expected an integer"), std::string::npos) << err;
  rows = read_csv(dir / "scene_error" / "study.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].at("exit_code"), "2");
  EXPECT_TRUE(rows[0].at("wall_time_s").empty());
  EXPECT_NE(rows[0].at("message").find("expected an integer"), std::string::npos) << rows[0].at("message");
  EXPECT_EQ(rows[1].at("exit_code"), "0");
  EXPECT_EQ(rows[1].at("points"), "100");
  EXPECT_EQ(rows[2].at("exit_code"), "0");
  EXPECT_EQ(rows[2].at("method"), "fv");
  const std::string report = read(dir / "scene_error" / "report.md");
  EXPECT_NE(report.find("## Failed runs"), std::string::npos) << report;
  fs::remove_all(dir);
}

TEST(Study, SweepOfSeveralKeysRunsThemInStepWithTomlValuesAndSafeFolderNames) {
  const auto study = pelton::parse_study(
      "[study]\ntitle = \"t\"\nrepeat = 3\n"                                                    // 1-3
      "[[series]]\nlabel = \"coupled / MLS\"\nscene = \"shock_tube_coupled.toml\"\n"            // 4-6
      "set = [\"run.end_time=1e-5\"]\n"                                                          // 7
      "[series.sweep]\nkey = [\"domains.sph.particles\", \"domains.fv.cells\", \"coupling.interpolator.type\"]\n"
      "values = [[400, 100, \"mls\"], [800, 200.0, \"shepard\"]]\n"                              // 10
      "[[series]]\nlabel = \"single\"\nscene = \"shock_tube_fv.toml\"\n"                        // 11-13
      "[[series]]\nlabel = \"dup\"\nscene = \"shock_tube_fv.toml\"\n"
      "sweep = { key = \"domains.fv.cells\", values = [100, 100] }\n",
      "study.toml", kScenes);
  EXPECT_EQ(study.title, "t");
  EXPECT_EQ(study.repeat, 3);
  const auto runs = study.runs();
  ASSERT_EQ(runs.size(), 5u);
  EXPECT_EQ(runs[0].label, "coupled / MLS");
  EXPECT_EQ(runs[0].value, "400/100/mls");
  EXPECT_EQ(runs[0].name, "coupled_MLS_400_100_mls");
  EXPECT_EQ(runs[0].scene, (kScenes / "shock_tube_coupled.toml").lexically_normal());
  ASSERT_EQ(runs[1].overrides.size(), 4u);
  EXPECT_EQ(runs[1].overrides[0].key, "run.end_time");
  EXPECT_EQ(runs[1].overrides[0].value, "1e-5");
  EXPECT_EQ(runs[1].overrides[1].key, "domains.sph.particles");
  EXPECT_EQ(runs[1].overrides[1].value, "800");      // integers stay integers
  EXPECT_EQ(runs[1].overrides[2].value, "200.0");    // reals stay reals
  EXPECT_EQ(runs[1].overrides[3].value, "\"shepard\"");
  EXPECT_EQ(runs[1].overrides[3].pos.line, 10);
  EXPECT_EQ(runs[2].name, "single");
  EXPECT_EQ(runs[2].value, "");
  EXPECT_TRUE(runs[2].overrides.empty());
  EXPECT_EQ(runs[3].name, "dup_100");
  EXPECT_EQ(runs[4].name, "dup_100_2");  // run folders never collide
}

TEST(Study, TwoDimensionalRunsCarryTheErrorsOfEveryVelocityComponent) {
  const fs::path out = temp_dir("2d");
  const fs::path file = out / "study_2d.toml";
  const std::string scenes = kScenes.string();
  write(file, "[study]\n"
              "[[series]]\nlabel = \"SPH\"\nscene = \"" + scenes + "/shock_tube_2d_sph.toml\"\n"
              "set = [\"domains.sph.particles=100\"]\n"
              "[[series]]\nlabel = \"coupled\"\nscene = \"" + scenes + "/shock_tube_2d_coupled.toml\"\n"
              "set = [\"domains.sph.particles=100\", \"domains.fv.cells=16\"]\n");
  ASSERT_EQ(pelton::run_study(file, options(out / "out")), 0);
  const auto rows = read_csv(out / "out" / "study.csv");
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& r : rows) {
    EXPECT_EQ(r.at("L1_w"), "");  // no z component in 2D
    EXPECT_EQ(r.at("Linf_w"), "");
    const double l1_u = std::stod(r.at("L1_u")), l1_v = std::stod(r.at("L1_v"));
    const double l1_vel = std::stod(r.at("L1_velocity")), l2_vel = std::stod(r.at("L2_velocity"));
    const double linf_v = std::stod(r.at("Linf_v")), linf_vel = std::stod(r.at("Linf_velocity"));
    // |v - v_ref| bounds each component pointwise, and the weighted means keep that order.
    EXPECT_GE(l1_vel, l1_u * (1 - 1e-12)) << r.at("label");
    EXPECT_GE(l1_vel, l1_v * (1 - 1e-12)) << r.at("label");
    EXPECT_LE(l1_vel, (l1_u + l1_v) * (1 + 1e-12)) << r.at("label");
    EXPECT_GE(linf_vel, linf_v) << r.at("label");
    EXPECT_GE(l2_vel, l1_vel * (1 - 1e-12)) << r.at("label");  // L2 >= L1 for a normalised weight
    EXPECT_GE(linf_v, l1_v) << r.at("label");
    // The values of the run's summary.json.
    const std::string summary = read(out / "out" / r.at("run_dir") / "summary.json");
    EXPECT_NE(summary.find("\"velocity\""), std::string::npos) << r.at("label");
  }
  // The particles alone keep v at round-off; the FV block's faces at y = 0.05 and 0.15 give it
  // a velocity across the strip.
  EXPECT_LT(std::stod(rows[0].at("L1_v")), 1e-9);
  EXPECT_GT(std::stod(rows[1].at("L1_v")), 1e-3);
  fs::remove_all(out);
}
