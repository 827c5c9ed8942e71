#pragma once
// What the free-surface and obstacle tests share: the registry, running a scene text into a
// fresh folder, probes.csv by column name, the exact Tait column of the shipped tanks, and
// a guard for the Python modules a script test needs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "pelton/output.hpp"
#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"
#include "run_command.hpp"
#include "test_files.hpp"

namespace free_surface_test {

using pelton::Real;
using pelton_test::run_shell;

inline const std::string kPython = "/usr/bin/python3";

/// A Python module a script test needs (Debian package `package`): in CI (CI set) its absence
/// fails the test, elsewhere it skips, saying why.
#define REQUIRE_PYTHON_MODULE(module, package)                                                    \
  do {                                                                                          \
    const std::string import_cmd = free_surface_test::kPython + " -c 'import " module "'";      \
    if (pelton_test::run_shell(import_cmd).code != 0) {                                         \
      const char* ci = std::getenv("CI");                                                       \
      const std::string why = "Python module " module " is missing; install Debian's " package  \
                              " (.ci/install-deps does)";                                       \
      if (ci && *ci) FAIL() << why;                                                             \
      GTEST_SKIP() << why;                                                                      \
    }                                                                                           \
  } while (false)

inline pelton::Registry& registry() {
  static pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

/// probes.csv as columns by name.
struct Probes {
  std::vector<std::string> names;
  std::vector<std::vector<Real>> rows;
  [[nodiscard]] std::size_t col(const std::string& n) const {
    const auto it = std::find(names.begin(), names.end(), n);
    EXPECT_NE(it, names.end()) << n;
    return static_cast<std::size_t>(it - names.begin());
  }
  [[nodiscard]] Real at(std::size_t row, const std::string& n) const { return rows[row][col(n)]; }
};

inline Probes read_probes(const std::filesystem::path& file) {
  Probes p;
  std::ifstream in(file);
  std::string line;
  EXPECT_TRUE(std::getline(in, line)) << file;
  p.names = pelton::csv_split(line);
  while (std::getline(in, line)) {
    std::vector<Real> r;
    for (const auto& f : pelton::csv_split(line)) r.push_back(f == "nan" ? std::nan("") : std::stod(f));
    p.rows.push_back(r);
  }
  return p;
}

/// Runs `text` (with overrides) into a fresh folder; the folder.
inline std::filesystem::path run_into(const std::string& tag, const std::string& text,
                               const std::vector<pelton::Override>& sets, pelton::RunResult& out) {
  const auto dir = pelton::test::temp_dir("free_surface", tag);  // tags are unique across both suites
  const auto scene = pelton::Scene::parse(text, tag + ".toml", sets, registry());
  pelton::Simulation sim(scene, registry());
  out = sim.run({.output_dir = dir, .progress = false, .write_files = true});
  return dir;
}

/// The exact Tait column of the shipped tanks (docs/theory.md §9.8): p at depth H - y.
inline Real tait_column_pressure(Real depth) {
  const pelton::Tait eos{1000.0, 20.0, 7.0};
  const Real q = 1.0 + (eos.gamma - 1.0) * 9.81 * depth / (eos.c0 * eos.c0);
  return eos.pressure(eos.rho0 * std::pow(q, 1.0 / (eos.gamma - 1.0)));
}

/// A 1 x 0.6 m box (spacing 1 / particles, 0.05 by default) with water at hydrostatic rest to
/// 0.5 m, default boundary faces; `extra` goes into [domains.water].
inline std::string box_scene(const std::string& extra, int particles = 20) {
  return "[run]\ndimension = 2\nend_time = 0.01\n\n[fluid]\nc0 = 20.0\ngravity = [0.0, -9.81]\n\n"
         "[geometry]\nlower = [0.0, 0.0]\nupper = [1.0, 0.6]\n\n[initial]\ntype = \"hydrostatic\"\nsurface = 0.5\n\n"
         "[domains.water]\nsolver = \"sph-ale\"\nparticles = " +
         std::to_string(particles) + "\n" + extra;
}

/// A 1 x 0.5 x 1.2 m tank filled to 1 m (20 x 10 x 20 particles, dx = 0.05 m), walls on every
/// face, g along -z, at hydrostatic rest, run to `end_time` seconds.
inline std::string tank_3d_scene(const std::string& end_time) {
  return R"([run]
dimension = 3
end_time = )" + end_time + R"(
cfl = 0.5
integrator = "ssp-rk2"
[fluid]
c0 = 20.0
gravity = [0.0, 0.0, -9.81]
[geometry]
lower = [0.0, 0.0, 0.0]
upper = [1.0, 0.5, 1.2]
[boundary]
xmin = "wall"
xmax = "wall"
ymin = "wall"
ymax = "wall"
zmin = "wall"
zmax = "wall"
[initial]
type = "hydrostatic"
surface = 1.0
[domains.water]
solver = "sph-ale"
particles = 20
[[domains.water.fluid]]
lower = [0.0, 0.0, 0.0]
upper = [1.0, 0.5, 1.0]
)";
}

/// final.csv (or a profile) of a run in `dim` dimensions, as Samples (x, rho, v, p).
inline pelton::Samples read_samples(const std::filesystem::path& file, int dim) {
  pelton::Samples s;
  s.dim = dim;
  std::ifstream in(file);
  std::string line;
  EXPECT_TRUE(std::getline(in, line)) << file;
  const std::vector<std::string> names = pelton::csv_split(line);
  const auto col = [&](const std::string& n) {
    const auto it = std::find(names.begin(), names.end(), n);
    EXPECT_NE(it, names.end()) << file << ": no column " << n;
    return static_cast<std::size_t>(it - names.begin());
  };
  static const char* xs[] = {"x", "y", "z"};
  static const char* vs[] = {"u", "v", "w"};
  std::vector<std::size_t> cx, cv;
  for (int d = 0; d < dim; ++d) cx.push_back(col(xs[d])), cv.push_back(col(vs[d]));
  const std::size_t crho = col("rho"), cp = col("p");
  while (std::getline(in, line)) {
    const std::vector<std::string> f = pelton::csv_split(line);
    for (int d = 0; d < dim; ++d) {
      s.x.push_back(std::stod(f[cx[static_cast<std::size_t>(d)]]));
      s.v.push_back(std::stod(f[cv[static_cast<std::size_t>(d)]]));
    }
    s.rho.push_back(std::stod(f[crho]));
    s.p.push_back(std::stod(f[cp]));
  }
  return s;
}

}  // namespace free_surface_test
