// SPH-ALE, FV and their coupling in 2D and 3D through the whole stack (Scene -> Simulation
// -> CouplingManager with the solver plugins), on scenes written here so that the test
// says everything it depends on. Every measured number is printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"
#include "test_files.hpp"

namespace {

using namespace pelton;

struct Outcome {
  RunResult result;
  std::vector<std::pair<std::string, Samples>> samples;
  Totals initial, final;
  std::size_t fv_cells = 0, particles = 0;
};

Outcome run_text(const std::string& text, const std::vector<Override>& overrides = {}) {
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  const Scene scene = Scene::parse(text, "nd.toml", overrides, reg);
  Simulation sim(scene, reg);
  Outcome o;
  o.initial = sim.totals();
  for (const auto& [name, d] : sim.domains()) (d->method() == "fv" ? o.fv_cells : o.particles) += d->points();
  o.result = sim.run({.output_dir = {}, .progress = false, .write_files = false});
  o.samples = sim.samples();
  o.final = sim.totals();
  return o;
}

std::string periodic_faces(int dim) {
  std::string s = "[boundary]\n";
  static const char* names[] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  for (int f = 0; f < 2 * dim; ++f) s += fmt::format("{} = \"periodic\"\n", names[f]);
  return s;
}

std::string vec(int dim, double a, double b, double c) {
  const double v[3] = {a, b, c};
  std::string s = "[";
  for (int d = 0; d < dim; ++d) s += fmt::format("{}{}", d ? ", " : "", v[d]);
  return s + "]";
}

/// A uniform state on a periodic unit box with an FV block over the centre.
std::string free_stream_scene(int dim, int particles, double h_over_dx, int cells, const std::string& interp,
                              const std::string& stepping, double end_time) {
  return fmt::format(R"(
[run]
dimension = {0}
end_time = {5}
cfl = 0.4
[geometry]
lower = {6}
upper = {7}
{8}
[initial]
type = "uniform"
rho = 1000.0
u = {9}
[domains.sph]
solver = "sph-ale"
particles = {1}
transport = "lagrangian"
kernel = {{ type = "wendland-c2", h_over_dx = {12} }}
[domains.fv]
solver = "fv"
cells = {2}
region = {{ lower = {10}, upper = {11} }}
[coupling]
interpolator = {3}
time_stepping = "{4}"
)",
                     dim, particles, cells, interp, stepping, end_time, vec(dim, 0, 0, 0), vec(dim, 1, 1, 1),
                     periodic_faces(dim), vec(dim, 80, 30, 20), vec(dim, 0.3, 0.3, 0.3), vec(dim, 0.7, 0.7, 0.7),
                     h_over_dx);
}

double max_density_deviation(const Outcome& o, double rho0) {
  double dev = 0;
  for (const auto& [name, s] : o.samples)
    for (double r : s.rho) dev = std::max(dev, std::abs(r - rho0) / rho0);
  return dev;
}

// The free stream: a uniform state must stay uniform to round-off whatever the overlap
// does (cut particles, FV cells as neighbours, interpolated ghosts), in both time-stepping
// modes and with both interpolators (3D: two of the four pairs, for time), over 200 steps
// of the run loop: end_time = 200 dt, dt the SPH-ALE step (sub-cycling) or the FV one
// (global stepping, the smaller).
TEST(CoupledFreeStream, UniformFlowThroughAnFvBlockStaysUniformToRoundOffIn2DAnd3D) {
  struct Case {
    int dim;
    const char* interp;
    const char* stepping;
  };
  const std::vector<Case> cases = {{2, "{ type = \"shepard\" }", "subcycle"}, {2, "{ type = \"shepard\" }", "global"},
                                   {2, "{ type = \"mls\", order = 1 }", "subcycle"},
                                   {2, "{ type = \"mls\", order = 1 }", "global"},
                                   {3, "{ type = \"shepard\" }", "subcycle"}, {3, "{ type = \"mls\", order = 1 }", "global"}};
  for (const Case& k : cases) {
    const int dim = k.dim;
    // 3D: a smaller kernel (h = 1.3 dx) keeps the pair count, and the test, small; free
    // stream preservation does not depend on h.
    const int particles = dim == 2 ? 50 : 13;
    const double h_over_dx = dim == 2 ? 2.0 : 1.3;
    const int cells = dim == 2 ? 40 : 10;  // block 0.4 wide: cells finer than the particles
    const double c = 1450.0, speeds[3] = {80, 30, 20};
    double dt = 0.4 * (h_over_dx / particles) / c;  // Lagrangian: |v - v0| = 0
    if (std::string(k.stepping) == "global") {
      double rate = 0;
      for (int d = 0; d < dim; ++d) rate += (speeds[d] + c) / (0.4 / cells);
      dt = std::min(dt, 0.4 / rate);
    }
    const Outcome o = run_text(free_stream_scene(dim, particles, h_over_dx, cells, k.interp, k.stepping, 200 * dt));
    const double dev = max_density_deviation(o, 1000.0);
    double dv = 0;
    for (const auto& [name, s] : o.samples)
      for (std::size_t i = 0; i < s.size(); ++i)
        for (int d = 0; d < dim; ++d)
          dv = std::max(dv, std::abs(s.v[i * static_cast<std::size_t>(dim) + static_cast<std::size_t>(d)] - speeds[d]));
    std::printf("free stream %dD %-28s %-8s: %zu steps, %zu particles, %zu cells, cut %zu, max |rho - rho0|/rho0 "
                "%.3e, max |v - v0| %.3e m/s, mass drift %.2e\n",
                dim, k.interp, k.stepping, o.result.steps, o.particles, o.fv_cells,
                o.result.coupling ? o.result.coupling->cut : 0, dev, dv, o.result.mass_drift);
    ASSERT_FALSE(o.result.failure) << o.result.failure->failure.what;
    ASSERT_TRUE(o.result.coupling);
    EXPECT_GT(o.result.coupling->cut, 0u) << "the block must cut particles";
    EXPECT_GE(o.result.steps, 199u);
    EXPECT_LT(dev, 1e-9) << dim << "D " << k.interp << " " << k.stepping;
    EXPECT_LT(dv, 1e-9 * c) << dim << "D " << k.interp << " " << k.stepping;
  }
}

std::string read_scene(const std::string& file) { return pelton::test::shipped_scene(file); }

// share/scenes/shock_tube_2d_coupled.toml: the paper's tube along x in a strip periodic in
// y, with an FV block that does not span the strip (its corners lie inside the particles).
// The particles alone in the strip match the 1D tube at the same spacing (L1(rho) within
// 1.3x); with the block the error is below theirs, as in 1D.
TEST(Coupled2DShockTube, StripMatches1DAndANonSpanningBlockLowersTheError) {
  const std::string coupled_text = read_scene("shock_tube_2d_coupled.toml");
  const std::string sph_text = coupled_text.substr(0, coupled_text.find("[domains.fv]"));
  const Outcome coupled = run_text(coupled_text), sph = run_text(sph_text);
  // The 1D tube with the same particle settings.
  const Outcome one = run_text(read_scene("shock_tube_sph.toml"),
                               {{"domains.sph.particles", "400"}, {"run.end_time", "1.0e-5"},
                                {"domains.sph.kernel.h_over_dx", "1.97"}, {"domains.sph.renormalise", "true"},
                                {"boundary.xmin", "\"transmissive\""}, {"boundary.xmax", "\"transmissive\""}});
  for (const Outcome* o : {&coupled, &sph, &one}) ASSERT_FALSE(o->result.failure) << o->result.failure->failure.what;
  const double e1 = one.result.err_rho->L1, e2 = sph.result.err_rho->L1, ec = coupled.result.err_rho->L1;
  std::printf("shock tube, 400 particles along x, t = 1e-5: 1D L1(rho) %.4e; 2D strip %.4e (%.3f of 1D, %zu particles); "
              "coupled with the non-spanning block %.4e (%.3f of the strip, %zu cells, cut %zu, mass drift %.2e)\n",
              e1, e2, e2 / e1, sph.particles, ec, ec / e2, coupled.fv_cells, coupled.result.coupling->cut,
              coupled.result.mass_drift);
  EXPECT_LT(e2, 1.3 * e1);
  EXPECT_LT(ec, e2);
}

// SPH-ALE alone in periodic 2D and 3D boxes with a non-trivial flow: mass and momentum are
// conserved to round-off (each pair term is added to one particle and subtracted from the
// other with the same product).
TEST(SphNd, MassAndMomentumAreConservedToRoundOffInPeriodicBoxes) {
  for (int dim : {2, 3}) {
    const std::string text = fmt::format(R"(
[run]
dimension = {0}
end_time = 2.0e-5
[geometry]
lower = {1}
upper = {2}
{3}
[initial]
type = "riemann"
x0 = 0.5
left = {{ rho = 1100.0, u = 30.0 }}
right = {{ rho = 1000.0, u = -20.0 }}
[domains.sph]
solver = "sph-ale"
particles = {4}
)",
                                         dim, vec(dim, 0, 0, 0), vec(dim, 1, 0.5, 0.5), periodic_faces(dim),
                                         dim == 2 ? 60 : 24);
    const Outcome o = run_text(text);
    ASSERT_FALSE(o.result.failure) << o.result.failure->failure.what;
    const double m0 = o.initial.mass, scale = m0 * 1450.0;
    double dp = 0;
    for (int d = 0; d < dim; ++d)
      dp = std::max(dp, std::abs(o.final.momentum[static_cast<std::size_t>(d)] -
                                 o.initial.momentum[static_cast<std::size_t>(d)]) / scale);
    std::printf("SPH-ALE %dD periodic: %zu particles, %zu steps, mass drift %.2e, momentum change / (M c0) %.2e\n",
                dim, o.particles, o.result.steps, (o.final.mass - m0) / m0, dp);
    EXPECT_LT(std::abs(o.final.mass - m0) / m0, 1e-13);
    EXPECT_LT(dp, 1e-13);
  }
}

}  // namespace
