// The `sph-ale` solver plugin through the whole stack: registry, schema, scene validation
// (positioned errors), Simulation runs of the shipped scenes with the real kernel and
// Riemann plugins.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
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

class SphPlugin : public ::testing::Test {
 protected:
  pelton::RunResult run(const std::string& text, const std::vector<pelton::Override>& sets,
                        std::vector<std::pair<std::string, pelton::Samples>>* samples = nullptr) {
    auto r = run_scene(text, sets, reg_);
    if (samples) *samples = std::move(r.samples);
    return r.result;
  }
  pelton::Registry reg_{{PELTON_TEST_PLUGIN_DIR}};
};

TEST_F(SphPlugin, SchemaDocumentsEveryParameterWithItsDefault) {
  ASSERT_TRUE(reg_.provides(pelton::Category::solver, "sph-ale"));
  const auto& info = reg_.info(pelton::Category::solver, "sph-ale");
  EXPECT_FALSE(info.doc.empty());
  EXPECT_TRUE(info.check);
  for (const char* key :
       {"particles", "transport", "transport_velocity", "kernel", "riemann", "limiter", "renormalise"}) {
    const auto* spec = info.schema.find(key);
    ASSERT_NE(spec, nullptr) << key;
    EXPECT_GT(spec->doc.size(), 30u) << key;
  }
  EXPECT_TRUE(info.schema.find("particles")->required);
  EXPECT_EQ(info.schema.find("kernel")->default_type, "wendland-c2");
  EXPECT_EQ(info.schema.find("riemann")->default_type, "linearized");
  EXPECT_EQ(std::get<std::string>(*info.schema.find("transport")->default_value), "lagrangian");
  EXPECT_EQ(std::get<std::string>(*info.schema.find("limiter")->default_value), "minmod");
  EXPECT_EQ(std::get<bool>(*info.schema.find("renormalise")->default_value), false);
}

TEST_F(SphPlugin, ValidSceneHasNoDiagnostics) {
  const auto d =
      diagnostics(std::string(kBase) + "[domains.sph]\nsolver = \"sph-ale\"\nparticles = 10\n", reg_);
  EXPECT_TRUE(d.empty()) << (d.empty() ? "" : d.front());
}

struct BadCase {
  const char* name;
  const char* domain;    ///< body of [domains.sph] (after solver = "sph-ale")
  const char* position;  ///< expected "test.toml:LINE:COL"
  const char* message;   ///< expected part of the message
};

class SphBadParams : public SphPlugin, public ::testing::WithParamInterface<BadCase> {};

TEST_P(SphBadParams, AreReportedAtTheirPosition) {
  const auto& c = GetParam();
  // kBase: 11 lines; [domains.sph] is line 12, solver line 13, the body from line 14.
  const std::string text = std::string(kBase) + "[domains.sph]\nsolver = \"sph-ale\"\n" + c.domain + "\n";
  const auto d = diagnostics(text, reg_);
  ASSERT_FALSE(d.empty()) << c.name << ": no error";
  bool found = false;
  for (const auto& s : d)
    found |= s.find(c.position) != std::string::npos && s.find(c.message) != std::string::npos;
  EXPECT_TRUE(found) << c.name << ": got '" << d.front() << "'";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, SphBadParams,
    ::testing::Values(
        BadCase{"MissingParticles", "limiter = \"minmod\"", "test.toml:12:1", "domains.sph.particles"},
        BadCase{"OneParticle", "particles = 1", "test.toml:14:13", "domains.sph.particles"},
        BadCase{"MisspeltTransport", "particles = 10\ntransport = \"lagrangain\"", "test.toml:15:13",
                "did you mean 'lagrangian'?"},
        BadCase{"MisspeltLimiter", "particles = 10\nlimiter = \"vanleer\"", "test.toml:15:11",
                "did you mean 'van-leer'?"},
        BadCase{"PrescribedWithoutVelocity", "particles = 10\ntransport = \"prescribed\"", "test.toml:15:13",
                "needs transport_velocity"},
        BadCase{"VelocityOfWrongDimension",
                "particles = 10\ntransport = \"prescribed\"\ntransport_velocity = [1.0, 2.0]",
                "test.toml:16:22", "one entry per dimension (1), got 2"},
        BadCase{"VelocityWithoutPrescribed", "particles = 10\ntransport_velocity = [1.0]", "test.toml:15:22",
                "only used with transport = \"prescribed\""},
        BadCase{"KernelSmoothingLengthOutOfRange",
                "particles = 10\nkernel = { type = \"wendland-c2\", h_over_dx = 0.5 }", "test.toml:15",
                "h_over_dx"},
        BadCase{"UnknownRiemann", "particles = 10\nriemann = \"nonesuch\"", "test.toml:15:11", "nonesuch"},
        BadCase{"UnknownKey", "particles = 10\nparticle = 3", "test.toml:15:1", "domains.sph.particle"},
        BadCase{"MisspeltOpenBoundaries", "particles = 10\nopen_boundaries = \"buffers\"", "test.toml:15:19",
                "did you mean 'buffer'?"},
        BadCase{"ShiftingWithoutLagrangianParticles", "particles = 10\ntransport = \"eulerian\"\nshifting = 0.2",
                "test.toml:16:12", "needs transport = \"lagrangian\""},
        BadCase{"ShiftingOutOfRange", "particles = 10\nshifting = 2.0", "test.toml:15:12", "valid: [0, 1]"},
        BadCase{"OpenBuffersWithoutLagrangianParticles",
                "particles = 10\ntransport = \"eulerian\"\nopen_boundaries = \"buffer\"", "test.toml:16:19",
                "needs transport = \"lagrangian\""}),
    [](const ::testing::TestParamInfo<BadCase>& i) { return std::string(i.param.name); });

TEST_F(SphPlugin, PeriodicDomainShorterThanThreeSupportsIsRefusedAtParticles) {
  const std::string text = R"([run]
end_time = 1.0e-5
[boundary]
xmin = "periodic"
xmax = "periodic"
[initial]
type = "uniform"
[domains.sph]
solver = "sph-ale"
particles = 10
)";
  const auto d = diagnostics(text, reg_);
  ASSERT_FALSE(d.empty());
  EXPECT_NE(d.front().find("test.toml:10:13"), std::string::npos) << d.front();
  EXPECT_NE(d.front().find("shorter than 3 kernel supports"), std::string::npos) << d.front();
  EXPECT_TRUE(diagnostics(text + "kernel = { type = \"wendland-c2\", h_over_dx = 1.6 }\n", reg_).empty());
}

// ---- runs ------------------------------------------------------------------------------

// docs/theory.md §2.10: the sinusoidal inlet (share/scenes/sinusoidal_inlet_sph.toml) with
// open-boundary buffers and its outlet open, 200 particles, for 20 periods: the mass in the
// box at whole periods (the waves in the box then hold a whole number of wavelengths) does
// not drift: within 1e-6 of the initial mass from period 5 on (measured -5.0e-7, -7.8e-7,
// -1.18e-6 at 5, 10, 20 periods; 20 periods with the ramp: +9.2e-5 at 50 particles and
// growing), and the particle count stays the lattice's.
TEST_F(SphPlugin, SinusoidalInletWithOpenOutletKeepsItsMassOverTwentyPeriods) {
  const std::string text = read_scene("sinusoidal_inlet_sph.toml");
  std::vector<Real> drift;
  for (int periods : {5, 10, 20}) {
    std::vector<std::pair<std::string, pelton::Samples>> samples;
    const auto r = run(text,
                       {pelton::parse_override("domains.sph.open_boundaries=\"buffer\""),
                        pelton::parse_override("domains.sph.particles=200"),
                        pelton::parse_override("run.end_time=" + std::to_string(periods / 1450.0))},
                       &samples);
    ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
    ASSERT_EQ(samples.size(), 1u);
    EXPECT_EQ(samples[0].second.size(), 200u) << periods;
    drift.push_back(r.mass_drift);
  }
  for (Real d : drift) EXPECT_LT(std::abs(d), 1.5e-6);
  EXPECT_LT(std::abs(drift[2] - drift[0]), 1e-6);
}

// The coupled shock tube (share/scenes/shock_tube_coupled.toml: an FV block on [0.48,
// 0.52]) moving at +200 m/s through transmissive faces: with open-boundary buffers the
// particles stream through the faces and the FV block, the coupling sees a changing
// particle count, and L1(rho) stays near the tube at rest (measured 0.305 against 0.288;
// with the ramp 22.4).
TEST_F(SphPlugin, CoupledShockTubeMovingThroughOpenFacesKeepsTheErrorOfTheTubeAtRest) {
  const std::string text = read_scene("shock_tube_coupled.toml");
  const auto r = run(text, {pelton::parse_override("domains.sph.open_boundaries=\"buffer\""),
                            pelton::parse_override("run.end_time=1e-4"),
                            pelton::parse_override("initial.left={ rho = 1100.0, u = 200.0 }"),
                            pelton::parse_override("initial.right={ rho = 1000.0, u = 200.0 }")});
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  ASSERT_TRUE(r.err_rho);
  EXPECT_LT(r.err_rho->L1, 0.35);
}

TEST_F(SphPlugin, ShippedShockTubeSceneRunsAndConservesMass) {
  const auto r = run(read_scene("shock_tube_sph.toml"), {});
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  ASSERT_TRUE(r.err_rho);
  EXPECT_EQ(r.points, 1000u);
  EXPECT_LT(r.err_rho->L1, 0.3);  // measured 0.199 (linearized)
  EXPECT_GT(r.err_rho->L1, 0.01);
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);
}

TEST_F(SphPlugin, ShockTubeConvergesWithEveryShippedPairSolver) {
  // t = 2e-4 as in the seed; the star plateau must be within 0.1 % of rho*.
  const std::string scene = read_scene("shock_tube_sph.toml");
  for (const char* solver : {"linearized", "exact"}) {
    std::vector<Real> l1;
    for (int n : {250, 500, 1000}) {
      std::vector<std::pair<std::string, pelton::Samples>> s;
      const auto r = run(scene,
                         {{"run.end_time", "2.0e-4"},
                          {"domains.sph.particles", std::to_string(n)},
                          {"domains.sph.riemann.type", std::string("\"") + solver + "\""}},
                         &s);
      ASSERT_EQ(r.exit_code, 0) << solver << " " << n;
      l1.push_back(r.err_rho->L1);
      if (n == 1000) {
        Real dev = 0;
        const auto& smp = s.front().second;
        for (std::size_t i = 0; i < smp.size(); ++i)
          if (smp.x[i] > 0.3 && smp.x[i] < 0.7)
            dev = std::max(dev, std::abs(smp.rho[i] - kRhoStar) / kRhoStar);
        EXPECT_LT(dev, 1e-3) << solver;
      }
    }
    EXPECT_GT(std::log2(l1[0] / l1[2]) / 2.0, 0.8) << solver << ": " << l1[0] << " " << l1[1] << " " << l1[2];
  }
}

TEST_F(SphPlugin, LagrangianParticlesCrossTheFvRegionOfTheCoupledShockTube) {
  // Particles move at u* = 80 m/s through the fixed FV region [0.48, 0.52]. External
  // points (cells) take the particles' transport rule (v0 = v); with v0 = 0 instead the
  // particles next to the region see a spurious transport divergence: measured L1(rho)
  // 5.04 and mass drift 2e-2, against 0.457 and 8.5e-5 (SPH alone: 0.335).
  const auto r = run(read_scene("shock_tube_coupled.toml"), {{"run.end_time", "2.0e-4"}});
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  ASSERT_TRUE(r.err_rho);
  EXPECT_LT(r.err_rho->L1, 0.6);
  EXPECT_LT(std::abs(r.mass_drift), 1e-3);
}

TEST_F(SphPlugin, AcousticWaveSceneConvergesAtSecondOrder) {
  const std::string scene = read_scene("acoustic_wave_sph.toml");
  std::vector<Real> l1;
  for (int n : {100, 200, 400}) {
    const auto r = run(scene, {{"domains.sph.particles", std::to_string(n)}});
    ASSERT_EQ(r.exit_code, 0);
    ASSERT_TRUE(r.err_rho);
    EXPECT_LT(std::abs(r.mass_drift), 1e-13);
    l1.push_back(r.err_rho->L1);
  }
  EXPECT_GT(std::log2(l1[0] / l1[1]), 1.8) << l1[0] << " " << l1[1];
  EXPECT_GT(std::log2(l1[1] / l1[2]), 1.8) << l1[1] << " " << l1[2];
}

TEST_F(SphPlugin, VacuumStopsTheRunWithTheParticle) {
  std::string text = kBase;
  text.replace(text.find("left = { rho = 1100.0 }"), 23, "left = { rho = 1000.0, u = -3000.0 }");
  text.replace(text.find("right = { rho = 1000.0 }"), 24, "right = { rho = 1000.0, u = 3000.0 }");
  text += "[domains.sph]\nsolver = \"sph-ale\"\nparticles = 100\nriemann = \"exact\"\n";
  const auto r = run(text, {});
  EXPECT_EQ(r.exit_code, 3);
  ASSERT_TRUE(r.failure);
  EXPECT_EQ(r.failure->domain, "sph");
  EXPECT_EQ(r.failure->failure.what, "vacuum in Riemann problem");
  EXPECT_NEAR(r.failure->failure.x[0], 0.5, 0.05);
}

TEST_F(SphPlugin, TwoDimensionalChannelRunsThroughTheStack) {
  // Shock tube along x in a channel periodic in y: the 1D reference holds, mass is kept.
  const std::string text = R"([run]
end_time = 5.0e-5
dimension = 2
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
left = { rho = 1100.0 }
right = { rho = 1000.0 }
[domains.sph]
solver = "sph-ale"
particles = 150
renormalise = true
)";
  std::vector<std::pair<std::string, pelton::Samples>> s;
  const auto r = run(text, {}, &s);
  ASSERT_EQ(r.exit_code, 0) << (r.failure ? r.failure->failure.what : "");
  EXPECT_EQ(r.points, 150u * 15u);
  EXPECT_LT(std::abs(r.mass_drift), 1e-13);
  ASSERT_TRUE(r.err_rho);
  EXPECT_LT(r.err_rho->L1, 1.5);
  // No transverse motion develops.
  Real vy = 0;
  const auto& smp = s.front().second;
  for (std::size_t i = 0; i < smp.size(); ++i) vy = std::max(vy, std::abs(smp.v[2 * i + 1]));
  EXPECT_LT(vy, 1e-8);
}

}  // namespace

// A stop request during a long step (Context::stop_requested, docs/checkpoints.md): the
// right-hand side returns a failure instead of finishing its pair loops, a state change
// skips its neighbour search, and once the request is gone the same right-hand side comes
// out to the bit, in 1D and 2D.
TEST_F(SphPlugin, StopRequestEndsTheRightHandSideEarlyAndLeavesNothingBehind) {
  for (const bool two_d : {false, true}) {
    const std::string text = read_scene("shock_tube_sph.toml");
    std::vector<pelton::Override> ov;
    if (two_d)  // 300 x 60 particles: enough pairs for the pair loops to poll the request
      ov = {pelton::parse_override("run.dimension=2"), pelton::parse_override("geometry.lower=[0, 0]"),
            pelton::parse_override("geometry.upper=[1, 0.2]"), pelton::parse_override("domains.sph.particles=300")};
    const pelton::Scene scene = pelton::Scene::parse(text, "test.toml", ov, reg_);
    pelton::Context ctx = scene.context();
    bool request = false;
    std::size_t ctx_stop_after = 0, asks = 0;  // a request is seen from ask ctx_stop_after + 1 on
    ctx.stop_requested = [&] { return request && ++asks > ctx_stop_after; };
    ctx.create = [&](pelton::Category c, const pelton::Params& p) { return reg_.create(c, p, ctx); };
    auto d = reg_.create<pelton::Domain>(scene.domain("sph"), ctx);
    const std::size_t n = d->state().size();
    std::vector<pelton::Real> ref(n), k(n, 0.0);
    ASSERT_FALSE(d->rhs(0.0, ref));
    request = true;
    const auto f = d->rhs(0.0, k);
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->what, "stopped at a stop request");
    d->state_changed(0.0);  // skips the search: the step would be rolled back
    request = false;
    ASSERT_FALSE(d->rhs(0.0, k));
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(k[i], ref[i]) << i << (two_d ? " (2D)" : " (1D)");
    if (!two_d) continue;
    // A request that comes while a pair loop runs (it answers no at the rhs' entry, yes at
    // the loop's first poll): the loop ends early; the rollback's state change, asked no
    // more, rebuilds the geometry, and the next rhs is the one of a run never stopped.
    asks = 0;
    ctx_stop_after = 1;
    request = true;
    const auto g = d->rhs(0.0, k);
    ASSERT_TRUE(g.has_value());
    EXPECT_EQ(g->what, "stopped at a stop request");
    request = false;
    d->state_changed(0.0);
    ASSERT_FALSE(d->rhs(0.0, k)) << "a loop stopped earlier must not stop later ones";
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(k[i], ref[i]) << i << " (2D, stopped inside a pair loop)";
    ctx_stop_after = 0;
  }
}
