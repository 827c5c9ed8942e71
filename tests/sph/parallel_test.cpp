// OpenMP runs give the same numbers as serial runs, bit for bit: the solvers' parallel
// loops have no races and their sums do not depend on the thread count. Sizes are above
// the solvers' serial cut-off, so the parallel paths run.
#include <gtest/gtest.h>
#include <omp.h>

#include <string>
#include <utility>
#include <vector>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"

namespace {

struct Outcome {
  pelton::RunResult result;
  std::vector<std::pair<std::string, pelton::Samples>> samples;
};

class ParallelRun : public ::testing::Test {
 protected:
  /// `scene`: a shipped scene file name, or scene text.
  pelton::Scene make(const std::string& scene, const std::vector<pelton::Override>& sets) {
    if (scene.ends_with(".toml"))
      return pelton::Scene::load(std::string(PELTON_SOURCE_DIR) + "/share/scenes/" + scene, sets, reg_);
    return pelton::Scene::parse(scene, "test.toml", sets, reg_);
  }

  Outcome run(const std::string& text, const std::vector<pelton::Override>& sets, int threads) {
    const int saved = omp_get_max_threads();
    omp_set_num_threads(threads);
    const auto scene = make(text, sets);
    pelton::Simulation sim(scene, reg_);
    Outcome o;
    o.result = sim.run({.output_dir = {}, .progress = false, .write_files = false});
    o.samples = sim.samples();
    omp_set_num_threads(saved);
    return o;
  }

  /// The run from inside an outer parallel region: nested regions get one thread each
  /// (OpenMP's default of one active level) while omp_get_max_threads() still says
  /// `threads`, so the solver's slices outnumber its team.
  Outcome run_nested(const std::string& text, const std::vector<pelton::Override>& sets, int threads) {
    Outcome o;
#pragma omp parallel num_threads(2)
    {
#pragma omp single
      o = run(text, sets, threads);
    }
    return o;
  }

  /// Serial and `threads`-thread runs agree exactly in every sampled field.
  void expect_identical(const std::string& text, const std::vector<pelton::Override>& sets, int threads = 2,
                        bool nested = false) {
    const Outcome a = run(text, sets, 1);
    const Outcome b = nested ? run_nested(text, sets, threads) : run(text, sets, threads);
    EXPECT_EQ(a.result.exit_code, 0);
    ASSERT_EQ(a.result.steps, b.result.steps);
    ASSERT_GT(a.result.steps, 1);
    ASSERT_EQ(a.samples.size(), b.samples.size());
    for (std::size_t d = 0; d < a.samples.size(); ++d) {
      const pelton::Samples& s = a.samples[d].second;
      const pelton::Samples& t = b.samples[d].second;
      ASSERT_GT(s.rho.size(), 15000u) << "below the serial cut-off: the test would prove nothing";
      EXPECT_EQ(s.x, t.x) << a.samples[d].first;
      EXPECT_EQ(s.weight, t.weight) << a.samples[d].first;
      EXPECT_EQ(s.rho, t.rho) << a.samples[d].first;
      EXPECT_EQ(s.v, t.v) << a.samples[d].first;
    }
    EXPECT_EQ(a.result.mass_drift, b.result.mass_drift);
    EXPECT_EQ(a.result.momentum_drift, b.result.momentum_drift);
  }

  pelton::Registry reg_{{PELTON_TEST_PLUGIN_DIR}};
};

TEST_F(ParallelRun, SphShockTubeWithMusclAndRenormalisationIsIdenticalOnTwoThreads) {
  expect_identical("shock_tube_sph.toml",
                   {{"domains.sph.particles", "20000"}, {"run.end_time", "3e-7"}});
}

TEST_F(ParallelRun, SphShockTubeRunInsideAnOuterParallelRegionIsIdentical) {
  ASSERT_EQ(omp_get_max_active_levels(), 1) << "the test needs nested regions to get one thread";
  expect_identical("shock_tube_sph.toml", {{"domains.sph.particles", "20000"}, {"run.end_time", "3e-7"}}, 2,
                   /*nested=*/true);
}

TEST_F(ParallelRun, SphShockTubeWithoutMusclIsIdenticalOnTwoThreads) {
  expect_identical("shock_tube_sph.toml", {{"domains.sph.particles", "20000"},
                                                       {"run.end_time", "3e-7"},
                                                       {"domains.sph.limiter", "\"none\""},
                                                       {"domains.sph.renormalise", "false"}});
}

/// A 2D channel with walls, 1000 x 16 particles (16,000: above the serial cut-off).
const char* const channel_scene = R"(
[run]
dimension = 2
end_time = 1.5e-6
cfl = 0.4
integrator = "ssp-rk2"
[geometry]
lower = [0.0, 0.0]
upper = [1.0, 0.016]
[boundary]
xmin = "transmissive"
xmax = "transmissive"
ymin = "wall"
ymax = "wall"
[initial]
type = "riemann"
x0 = 0.5
left = { rho = 1100.0, u = 5.0 }
right = { rho = 1000.0, u = 0.0 }
[domains.sph]
solver = "sph-ale"
particles = 1000
transport = "lagrangian"
limiter = "minmod"
renormalise = true
)";

TEST_F(ParallelRun, Sph2dChannelIsIdenticalOnTwoThreads) { expect_identical(channel_scene, {}); }

// Three slices of a 2D lattice: a particle near a slice boundary gets pair terms from its
// own and from the earlier slices' threads (the shared particles of the SPH right-hand
// side), whose sums must still come out in list order.
TEST_F(ParallelRun, Sph2dChannelIsIdenticalOnThreeThreads) {
  expect_identical(channel_scene, {{"run.end_time", "1e-6"}}, 3);
}

TEST_F(ParallelRun, FvShockTubeWithMusclIsIdenticalOnTwoThreads) {
  expect_identical("shock_tube_fv.toml", {{"domains.fv.cells", "40000"}, {"run.end_time", "3e-7"}});
}

}  // namespace
