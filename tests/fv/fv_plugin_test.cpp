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
  EXPECT_TRUE(info.schema.find("cells")->scalar_ok);
  EXPECT_TRUE(info.schema.find("cells")->integral);
  EXPECT_TRUE(info.schema.find("region")->table_form);
  EXPECT_TRUE(info.schema.find("stretching")->scalar_ok);
  EXPECT_EQ(info.schema.find("riemann")->default_type, "linearized");
  EXPECT_EQ(std::get<std::string>(*info.schema.find("limiter")->default_value), "minmod");
  EXPECT_NE(info.schema.find("stretching")->doc.find("default 1"), std::string::npos);
  EXPECT_NE(info.schema.find("stretching")->doc.find("centre"), std::string::npos);
  EXPECT_EQ(info.doc.find("1D finite"), std::string::npos) << info.doc;
  EXPECT_NE(info.doc.find("3D"), std::string::npos) << info.doc;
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

/// A 2D (or 3D) channel along x, periodic across; append the body of [domains.fv].
std::string channel(int dim) {
  const bool three = dim == 3;
  return fmt::format(R"([run]
end_time = 1.0e-5
dimension = {}
[geometry]
lower = [0.0, 0.0{}]
upper = [1.0, 0.2{}]
[boundary]
xmin = "transmissive"
xmax = "transmissive"
ymin = "periodic"
ymax = "periodic"{}
[initial]
type = "riemann"
x0 = 0.5
left = {{ rho = 1100.0 }}
right = {{ rho = 1000.0 }}
[domains.fv]
solver = "fv"
)",
                     dim, three ? ", 0.0" : "", three ? ", 0.1" : "",
                     three ? "\nzmin = \"wall\"\nzmax = \"wall\"" : "");
}

/// Lines of channel(dim) before the body of [domains.fv] (its keys start on the next line).
int channel_lines(int dim) {
  const std::string text = channel(dim);
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST_F(FvPlugin, TwoAndThreeDimensionalBlocksAreValid) {
  // The last block lies inside the periodic y axis, touching neither face: coupled on all sides.
  for (const char* body : {"cells = 50", "cells = [50, 10]", "cells = 40\nstretching = 1.01",
                           "cells = [40, 8]\nstretching = [1.01, 1.0]",
                           "cells = 20\nregion = { lower = [0.2, 0.0], upper = [0.6, 0.2] }",
                           "cells = 20\nregion = { lower = [0.2, 0.05], upper = [0.6, 0.15] }"}) {
    const auto d = diagnostics(channel(2) + body + "\n", reg_);
    EXPECT_TRUE(d.empty()) << body << ": " << (d.empty() ? "" : d.front());
  }
  const auto d3 = diagnostics(channel(3) + "cells = [20, 4, 2]\nstretching = [1.0, 1.0, 1.1]\n", reg_);
  EXPECT_TRUE(d3.empty()) << (d3.empty() ? "" : d3.front());
}

struct BadBlock {
  const char* name;
  int dim;
  const char* domain;   ///< body of [domains.fv] (after solver = "fv")
  int line;             ///< expected line, relative to the first line of the body (1)
  int column;           ///< expected column
  const char* message;  ///< expected part of the message
};

class FvBadBlocks : public FvPlugin, public ::testing::WithParamInterface<BadBlock> {};

TEST_P(FvBadBlocks, AreReportedAtTheirPositionWithTheValueAndTheValidRange) {
  const auto& c = GetParam();
  const std::string text = channel(c.dim) + c.domain + "\n";
  const std::string position = fmt::format("test.toml:{}:{}:", channel_lines(c.dim) + c.line, c.column);
  const auto d = diagnostics(text, reg_);
  ASSERT_FALSE(d.empty()) << c.name << ": no error";
  bool found = false;
  for (const auto& s : d) found |= s.find(position) != std::string::npos && s.find(c.message) != std::string::npos;
  std::string all;
  for (const auto& s : d) all += "\n  " + s;
  EXPECT_TRUE(found) << c.name << ": expected " << position << " ... " << c.message << "; got" << all;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, FvBadBlocks,
    ::testing::Values(
        BadBlock{"CellsForAnAxisThatDoesNotExist", 2, "cells = [50, 10, 10]", 1, 9,
                 "domains.fv.cells = [50, 10, 10] has 3 entries, but the scene is 2D: there is no axis after y; give "
                 "one entry per axis (x, y) or a single number"},
        BadBlock{"CellsMissingAnAxis", 3, "cells = [50, 10]", 1, 9,
                 "domains.fv.cells = [50, 10] has 2 entries, so axis z is missing (the scene is 3D)"},
        BadBlock{"CellsNotIntegers", 2, "cells = [50, 10.5]", 1, 14, "expected an integer"},
        BadBlock{"CellsZeroAlongY", 2, "cells = [50, 0]", 1, 14, "is out of range"},
        BadBlock{"StretchingForAnAxisThatDoesNotExist", 2, "cells = 50\nstretching = [1.0, 1.0, 1.1]", 2, 14,
                 "domains.fv.stretching = [1, 1, 1.1] has 3 entries, but the scene is 2D"},
        BadBlock{"StretchingMissingAnAxis", 3, "cells = 20\nstretching = [1.1]", 2, 14,
                 "domains.fv.stretching = [1.1] has 1 entry, so axis y is missing (the scene is 3D)"},
        BadBlock{"AbsurdGradingAlongY", 2, "cells = [10, 1000]\nstretching = [1.0, 1.5]", 2, 14,
                 "over 1000 cells along y gives a largest/smallest cell size ratio"},
        BadBlock{"OneDimensionalRegionIn2D", 2, "cells = 50\nregion = [0.2, 0.6]", 2, 10,
                 "domains.fv.region = [0.2, 0.6] is the 1D form; in 2D give the block as a table"},
        BadBlock{"BlockOutsideTheDomain", 2,
                 "cells = 20\nregion = { lower = [0.2, 0.0], upper = [1.2, 0.2] }", 2, 40,
                 "domains.fv.region.upper = [1.2, 0.2] lies outside the global domain along x: it must be within [0, 1]"},
        BadBlock{"BlockOfZeroSize", 2, "cells = 20\nregion = { lower = [0.4, 0.0], upper = [0.4, 0.2] }", 2, 40,
                 "domains.fv.region.upper = [0.4, 0.2] must be above lower = [0.4, 0] along x (the block would have "
                 "zero size)"},
        BadBlock{"RegionCornerMissingAnAxis", 2, "cells = 20\nregion = { lower = [0.2], upper = [0.6, 0.2] }", 2, 20,
                 "domains.fv.region.lower = [0.2] has 1 entry, so axis y is missing"},
        BadBlock{"PeriodicAxisReachedButNotSpanned", 2,
                 "cells = 20\nregion = { lower = [0.0, 0.05], upper = [1.0, 0.2] }", 2, 20,
                 "the y axis is periodic and the FV region reaches its upper face, so it must span the whole axis "
                 "[0, 0.2] (it covers [0.05, 0.2])"},
        BadBlock{"RegionTableWithUnknownKey", 2, "cells = 20\nregion = { lower = [0.0, 0.0], uper = [1.0, 0.2] }", 2,
                 32, "unknown key domains.fv.region.uper; did you mean 'upper'?"}),
    [](const auto& p) { return std::string(p.param.name); });

TEST_F(FvPlugin, RegionReachingOneEndOfAPeriodicAxisMustSpanIt) {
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

TEST_F(FvPlugin, ChannelIn2DAnd3DRunsAndEveryRowIsTheShockTube) {
  for (int dim : {2, 3}) {
    const std::string body = dim == 2 ? "cells = 400\n" : "cells = [200, 4, 2]\n";
    const auto r = run_scene(channel(dim) + body, {{"run.end_time", "1.0e-4"}}, reg_);
    ASSERT_EQ(r.result.exit_code, 0) << dim << "D";
    const auto& s = r.samples.front().second;
    const std::size_t nx = dim == 2 ? 400 : 200, rows = dim == 2 ? 80 : 8;
    ASSERT_EQ(s.size(), nx * rows);
    ASSERT_TRUE(s.is_block());
    EXPECT_EQ(s.faces[0].size(), nx + 1);
    EXPECT_EQ(s.faces[1].size(), (dim == 2 ? rows : 4) + 1);
    // Every row is the same tube (the initial state does not depend on y or z), and its
    // plateau is the exact star state.
    const auto D = static_cast<std::size_t>(dim);
    Real dev = 0, across = 0;
    for (std::size_t l = 0; l < s.size(); ++l) {
      const std::size_t i = l % nx;
      across = std::max(across, std::abs(s.rho[l] - s.rho[i]));
      for (std::size_t k = 1; k < D; ++k) across = std::max(across, std::abs(s.v[l * D + k]));
      const Real x = s.x[l * D];
      if (x > 0.5 - 1609.7 * 1e-4 + 0.05 && x < 0.5 + 1609.9 * 1e-4 - 0.05)
        dev = std::max(dev, std::abs(s.rho[l] - kRhoStar) / kRhoStar);
    }
    std::printf("[ %dD channel ] %zu cells, %zu steps: plateau dev %.2e, rows differ by %.2e, mass drift %.1e\n", dim,
                s.size(), r.result.steps, dev, across, r.result.mass_drift);
    EXPECT_LT(dev, 1e-3);
    EXPECT_EQ(across, 0.0);
    EXPECT_LT(std::abs(r.result.mass_drift), 1e-10);
  }
}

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
