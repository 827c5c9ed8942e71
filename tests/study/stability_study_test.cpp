// The stability suite (share/studies/stability.toml, docs/stability.md) end to end: every
// case has its expected outcome (exit 0), every case either completes with finite values or
// stops with a diagnostic, and every bisection brackets a largest stable CFL number.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "pelton/study.hpp"
#include "study_test_support.hpp"

using namespace pelton_test;  // NOLINT(google-build-using-namespace): the helpers of the study tests

TEST(StabilityStudy, EveryCaseCompletesOrStopsWithItsDiagnosticAndEveryBisectionBracketsALimit) {
  const fs::path out = temp_dir("stability");
  ASSERT_EQ(pelton::run_study(kSource / "share" / "studies" / "stability.toml", options(out)), 0);
  const auto rows = read_csv(out / "study.csv");
  ASSERT_GT(rows.size(), 100u);
  std::set<std::string> bisected, cavitation_stopped;
  for (const auto& r : rows) {
    const std::string what = r.at("label") + " " + r.at("value");
    EXPECT_EQ(r.at("as_expected"), "1") << what << ": " << r.at("outcome");
    ASSERT_TRUE(r.at("exit_code") == "0" || r.at("exit_code") == "3") << what;
    EXPECT_EQ(r.at("finite"), "1") << what;  // final.csv is finite, also after a failure
    if (r.at("exit_code") == "3") {
      EXPECT_NE(r.at("diagnostic").find(" at x = "), std::string::npos) << what;
    }
    if (r.at("expected") == "probe") bisected.insert(r.at("label"));
    if (r.at("label").find("cavitation") != std::string::npos && r.at("exit_code") == "3")
      cavitation_stopped.insert(r.at("label"));
  }
  EXPECT_EQ(bisected.size(), 30u);  // 2 methods x 3 integrators x 5 Riemann solvers
  EXPECT_EQ(cavitation_stopped.size(), 2u);  // FV and SPH
  const std::string md = read(out / "report.md");
  for (const auto& label : bisected) EXPECT_NE(md.find("| " + label + " | run.cfl | "), std::string::npos) << label;
  EXPECT_EQ(md.find("| none |"), std::string::npos) << "a bisection without a stable value";
}
