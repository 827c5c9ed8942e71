// The `fv` solver plugin through the whole stack: registry, schema, scene validation
// (positioned errors), Simulation runs of the shipped scenes and convergence with the
// Riemann plugins.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"
#include "solver_test_support.hpp"

namespace {

using pelton::Real;
using pelton::test::diagnostics;
using pelton::test::kBase;
using pelton::test::kRhoStar;
using pelton::test::read_scene;
using pelton::test::run_scene;

class FvPlugin : public ::testing::Test {
 protected:
  pelton::Registry reg_{{PELTON_TEST_PLUGIN_DIR}};
};

TEST_F(FvPlugin, SchemaDocumentsEveryParameterWithItsDefault) {
  ASSERT_TRUE(reg_.provides(pelton::Category::solver, "fv"));
  const auto& info = reg_.info(pelton::Category::solver, "fv");
  EXPECT_FALSE(info.doc.empty());
  EXPECT_TRUE(info.check);
  for (const char* key : {"cells", "region", "stretching", "riemann", "limiter"}) {
    const auto* spec = info.schema.find(key);
    ASSERT_NE(spec, nullptr) << key;
    EXPECT_GT(spec->doc.size(), 20u) << key;
  }
  EXPECT_TRUE(info.schema.find("cells")->required);
  EXPECT_EQ(info.schema.find("riemann")->default_type, "linearized");
  EXPECT_EQ(std::get<std::string>(*info.schema.find("limiter")->default_value), "minmod");
  EXPECT_EQ(std::get<Real>(*info.schema.find("stretching")->default_value), 1.0);
  EXPECT_NE(info.schema.find("stretching")->doc.find("centre"), std::string::npos);
}

TEST_F(FvPlugin, ValidSceneHasNoDiagnostics) {
  const auto d = diagnostics(std::string(kBase) + "[domains.fv]\nsolver = \"fv\"\ncells = 10\n", reg_);
  EXPECT_TRUE(d.empty()) << (d.empty() ? "" : d.front());
}

struct BadCase {
  const char* name;
  const char* domain;   ///< body of [domains.fv] (after solver = "fv")
  int line;             ///< expected line, relative to the [domains.fv] header (0)
  int column;           ///< expected column
  const char* message;  ///< expected part of the message
};

int lines_of(const char* text) { return static_cast<int>(std::count(text, text + std::strlen(text), '\n')); }

class FvBadParams : public FvPlugin, public ::testing::WithParamInterface<BadCase> {};

TEST_P(FvBadParams, AreReportedAtTheirPosition) {
  const auto& c = GetParam();
  const std::string text = std::string(kBase) + "[domains.fv]\nsolver = \"fv\"\n" + c.domain + "\n";
  const std::string position = fmt::format("test.toml:{}:{}:", lines_of(kBase) + 1 + c.line, c.column);
  const auto d = diagnostics(text, reg_);
  ASSERT_FALSE(d.empty()) << c.name << ": no error";
  bool found = false;
  for (const auto& s : d) found |= s.find(position) != std::string::npos && s.find(c.message) != std::string::npos;
  EXPECT_TRUE(found) << c.name << ": expected " << position << " ... " << c.message << "; got '" << d.front() << "'";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, FvBadParams,
    ::testing::Values(
        BadCase{"RegionOutsideTheDomain", "cells = 10\nregion = [0.5, 1.5]", 3, 10,
                "domains.fv.region = [0.5, 1.5] must lie inside the global domain [0, 1]"},
        BadCase{"RegionReversed", "cells = 10\nregion = [0.7, 0.2]", 3, 10, "must have lower < upper"},
        BadCase{"RegionWithOneEntry", "cells = 10\nregion = [0.7]", 3, 10, "domains.fv.region"},
        BadCase{"ZeroCells", "cells = 0", 2, 9, "domains.fv.cells = 0 is out of range"},
        BadCase{"MissingCells", "limiter = \"minmod\"", 0, 1, "missing required key domains.fv.cells"},
        BadCase{"UnknownLimiter", "cells = 10\nlimiter = \"vanleer\"", 3, 11,
                "invalid choice 'vanleer' for domains.fv.limiter; did you mean 'van-leer'?"},
        BadCase{"NonPositiveStretching", "cells = 10\nstretching = 0.0", 3, 14, "domains.fv.stretching"},
        BadCase{"ExtremeStretching", "cells = 1000\nstretching = 1.5", 3, 14, "largest/smallest cell size ratio"},
        BadCase{"UnknownRiemann", "cells = 10\nriemann = \"nonesuch\"", 3, 11, "unknown riemann solver 'nonesuch'"},
        BadCase{"UnknownKey", "cells = 10\ncell = 3", 3, 1, "unknown key domains.fv.cell"}),
    [](const auto& p) { return std::string(p.param.name); });

TEST_F(FvPlugin, TwoDimensionalSceneIsRefusedAtTheSolverKey) {
  const std::string text = R"([run]
end_time = 1.0e-5
dimension = 2
[geometry]
lower = [0.0, 0.0]
upper = [1.0, 1.0]
[initial]
type = "uniform"
[domains.fv]
solver = "fv"
cells = 10
)";
  const auto d = diagnostics(text, reg_);
  ASSERT_FALSE(d.empty());
  bool found = false;
  for (const auto& s : d) found |= s.find("test.toml:9:") != std::string::npos &&
                                  s.find("domains.fv.solver: fv supports dimension 1 only") != std::string::npos;
  EXPECT_TRUE(found) << d.front();
}

TEST_F(FvPlugin, PeriodicAxisNeedsTheWholeAxis) {
  const std::string text = R"([run]
end_time = 1.0e-5
[boundary]
xmin = "periodic"
xmax = "periodic"
[initial]
type = "acoustic-wave"
[domains.fv]
solver = "fv"
cells = 10
region = [0.2, 1.0]
)";
  const auto d = diagnostics(text, reg_);
  ASSERT_FALSE(d.empty());
  EXPECT_NE(d.front().find("test.toml:11:10"), std::string::npos) << d.front();
  EXPECT_NE(d.front().find("periodic"), std::string::npos) << d.front();
}

// ---- full stack --------------------------------------------------------------------------

Real plateau_deviation(const pelton::Samples& s, Real t) {
  // Between the rarefaction tail and the shock (docs/theory.md §9.1 values), 0.05 m inside.
  const Real xa = 0.5 - 1609.7062 * t + 0.05, xb = 0.5 + 1609.9141 * t - 0.05;
  Real dev = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.x[i] > xa && s.x[i] < xb) {
      dev = std::max(dev, std::abs(s.rho[i] - kRhoStar) / kRhoStar);
      ++n;
    }
  EXPECT_GT(n, 10u);
  return dev;
}

TEST_F(FvPlugin, ShippedShockTubeSceneRunsAndMatchesTheExactSolution) {
  const auto r = run_scene(read_scene("shock_tube_fv.toml"), {}, reg_);
  ASSERT_EQ(r.result.exit_code, 0);
  ASSERT_TRUE(r.result.err_rho);
  EXPECT_EQ(r.result.points, 1000u);
  std::printf("[ shock_tube_fv.toml ] steps %zu  L1(rho) %.4e  Linf %.4e  mass drift %.2e  wall %.3f s\n",
              r.result.steps, r.result.err_rho->L1, r.result.err_rho->Linf, r.result.mass_drift,
              r.result.wall_time_s);
  // At t = 1e-5 the waves are only ~0.02 m apart: L1 is dominated by the smeared fronts.
  EXPECT_LT(r.result.err_rho->L1, 0.5);
  EXPECT_LT(std::abs(r.result.mass_drift), 1e-13);
}

class FvShockTubeRiemann : public FvPlugin, public ::testing::WithParamInterface<const char*> {};

TEST_P(FvShockTubeRiemann, ConvergesAndHitsThePlateauAt2e4) {
  const std::string riemann = GetParam();
  if (!reg_.provides(pelton::Category::riemann, riemann)) GTEST_SKIP() << "no Riemann plugin " << riemann;
  const std::string text = read_scene("shock_tube_fv.toml");
  // The scene's default solver gets the whole series; the others two meshes (time budget).
  const bool full = riemann == "linearized";
  const std::vector<int> meshes = full ? std::vector<int>{250, 500, 1000, 2000} : std::vector<int>{500, 1000};
  std::vector<Real> h, e;
  for (int n : meshes) {
    const auto r = run_scene(text,
                             {{"run.end_time", "2.0e-4"},
                              {"domains.fv.cells", std::to_string(n)},
                              {"domains.fv.riemann.type", "\"" + riemann + "\""}},
                             reg_);
    ASSERT_EQ(r.result.exit_code, 0) << riemann << " " << n;
    const Real dev = plateau_deviation(r.samples.front().second, 2e-4);
    std::printf("[ shock tube %s ] cells %4d  L1(rho) %.4e  plateau dev %.2e  steps %zu\n", riemann.c_str(), n,
                r.result.err_rho->L1, dev, r.result.steps);
    EXPECT_LT(dev, 1e-3) << riemann << " " << n;
    h.push_back(1.0 / n);
    e.push_back(r.result.err_rho->L1);
  }
  Real sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Real x = std::log(h[i]), y = std::log(e[i]);
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const Real k = static_cast<Real>(h.size());
  const Real order = (k * sxy - sx * sy) / (k * sxx - sx * sx);
  std::printf("[ shock tube %s ] observed L1(rho) order %.3f\n", riemann.c_str(), order);
  EXPECT_GE(order, 0.8);
}

INSTANTIATE_TEST_SUITE_P(Plugins, FvShockTubeRiemann, ::testing::Values("linearized", "exact", "hll", "rusanov", "roe"),
                         [](const auto& p) { return std::string(p.param); });

struct WaveRun {
  const char* integrator;
  const char* limiter;
  Real min_order;
};
class FvAcousticScene : public FvPlugin, public ::testing::WithParamInterface<WaveRun> {};

TEST_P(FvAcousticScene, ConvergesAtSecondOrderAgainstTheScenesExactWave) {
  const auto c = GetParam();
  const std::string text = read_scene("acoustic_wave_fv.toml");
  std::vector<Real> e;
  for (int n : {50, 100, 200, 400}) {
    const auto r = run_scene(text,
                             {{"domains.fv.cells", std::to_string(n)},
                              {"run.integrator", std::string("\"") + c.integrator + "\""},
                              {"domains.fv.limiter", std::string("\"") + c.limiter + "\""}},
                             reg_);
    ASSERT_EQ(r.result.exit_code, 0);
    ASSERT_TRUE(r.result.err_rho) << "the acoustic-wave scene has an exact reference";
    EXPECT_LT(std::abs(r.result.mass_drift), 1e-13);
    e.push_back(r.result.err_rho->L1);
    std::printf("[ acoustic_wave_fv.toml %s %s ] cells %3d  L1(rho) %.4e  L1(u) %.4e\n", c.integrator, c.limiter, n,
                r.result.err_rho->L1, r.result.err_u->L1);
  }
  const Real fine = std::log2(e[2] / e[3]);
  const Real mid = std::log2(e[1] / e[2]);
  std::printf("[ acoustic_wave_fv.toml %s %s ] observed order %.3f (100->200), %.3f (200->400)\n", c.integrator,
              c.limiter, mid, fine);
  EXPECT_GE(fine, c.min_order);
}

INSTANTIATE_TEST_SUITE_P(MusclSsp, FvAcousticScene,
                         ::testing::Values(WaveRun{"ssp-rk2", "minmod", 1.8}, WaveRun{"ssp-rk3", "minmod", 1.8},
                                           WaveRun{"ssp-rk2", "van-leer", 1.9}, WaveRun{"ssp-rk3", "van-leer", 1.9}),
                         [](const auto& p) {
                           std::string s = std::string(p.param.integrator) + "_" + p.param.limiter;
                           for (auto& ch : s)
                             if (ch == '-') ch = '_';
                           return s;
                         });

TEST_F(FvPlugin, ThroughputWithTheLinearizedPlugin) {
  const std::string text = read_scene("acoustic_wave_fv.toml");
  const int n = 10000;
  const auto scene = pelton::Scene::parse(text, "test.toml",
                                          {{"domains.fv.cells", std::to_string(n)},
                                           {"domains.fv.limiter", "\"minmod\""},
                                           {"run.integrator", "\"ssp-rk2\""},
                                           {"run.end_time", "1.0e-5"}},
                                          reg_);
  pelton::Simulation sim(scene, reg_);
  const std::clock_t c0 = std::clock();
  const auto r = sim.run({.output_dir = {}, .progress = false, .write_files = false});
  const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  ASSERT_EQ(r.exit_code, 0);
  const double rate = static_cast<double>(n) * static_cast<double>(r.steps) / cpu;
  std::printf("[ performance ] full run loop, MUSCL minmod + SSP-RK2 + linearized plugin: %zu steps x %d cells, "
              "%.3g cell-steps/s (CPU), wall %.3f s\n",
              r.steps, n, rate, r.wall_time_s);
  RecordProperty("cell_steps_per_second", std::to_string(rate));
  EXPECT_GT(rate, 1e6);  // loose: the number is reported, the machine is shared
}

}  // namespace
