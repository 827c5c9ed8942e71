// Whole-scene validation: all problems at once, did-you-mean, the run context, the exact
// reference, component checks and plugin failures.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "config_support.hpp"
#include "pelton/exact.hpp"

using config_test::base_scene;
using config_test::errors;
using config_test::parse;

namespace {

/// base_scene with `from` replaced by `to` (which must occur).
std::string edit(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

const std::string scene_2d = R"([run]
end_time = 1.0
dimension = 2

[fluid]
rho0 = 998.0
c0 = 1400.0
gamma = 7.15
gravity = [0.0, -9.81]

[geometry]
lower = [-1.0, 0.0]
upper = [2.0, 0.5]

[boundary]
xmin = { type = "inlet", u = 1.5, U0 = 0.5, frequency = 20.0 }
xmax = { type = "outlet", p = 1000.0 }
ymin = "periodic"
ymax = "periodic"

[initial]
type = "uniform"
u = 0.25

[domains.sph]
solver = "test-solver"
tolerance = 1e-3
region = [-1.0, 2.0]
)";

}  // namespace

TEST(Scene, ValidSceneGivesItsParameters) {
  const auto scene = parse(base_scene);
  EXPECT_EQ(scene.file(), "scene.toml");
  EXPECT_EQ(scene.dim(), 1);
  EXPECT_DOUBLE_EQ(scene.run().real("end_time"), 1e-4);
  EXPECT_DOUBLE_EQ(scene.run().real("cfl"), 0.4);
  EXPECT_EQ(scene.run().string("integrator"), "ssp-rk2");
  EXPECT_EQ(scene.run().integer("max_steps"), 100000000);
  EXPECT_EQ(scene.domain_names(), std::vector<std::string>{"sph"});
  const auto sph = scene.domain("sph");
  EXPECT_EQ(sph.type(), "test-solver");
  EXPECT_EQ(sph.path(), "domains.sph");
  EXPECT_EQ(sph.integer("particles"), 100);
  EXPECT_EQ(sph.sub("kernel").type(), "test-kernel");
  EXPECT_DOUBLE_EQ(sph.sub("kernel").real("h_over_dx"), 2.0);
  EXPECT_EQ(sph.sub("kernel").path(), "domains.sph.kernel");
  EXPECT_EQ(sph.sub("riemann").type(), "test-riemann");
  EXPECT_EQ(sph.pos("tolerance").str(), "scene.toml:12:13");
  EXPECT_FALSE(scene.has_coupling());
  EXPECT_EQ(scene.root().sub("initial").type(), "riemann");
  EXPECT_EQ(scene.root().sub("boundary").sub("xmin").type(), "wall");
}

TEST(Scene, ReportsAllThreeMistakesWithLineAndColumn) {
  std::string text = edit(base_scene, "end_time = 1.0e-4", "end_time = 1.0e-4\ncfl = 3.0");
  text = edit(text, "x0 = 0.5", "x0 = 'middle'");
  text = edit(text, "tolerance = 1e-6", "tolerance = 1e-6\nparticels = 10");
  EXPECT_EQ(errors(text), (std::vector<std::string>{
                              "scene.toml:3:7: error: run.cfl = 3.0 is out of range; valid: (0, 2]",
                              "scene.toml:7:6: error: initial.x0: expected a real, got string 'middle'",
                              "scene.toml:14:1: error: unknown key domains.sph.particels; did you mean 'particles'? "
                              "valid: cfl_factor, kernel, label, limits, particles, region, riemann, tolerance, "
                              "transport, verbose",
                          }));
}

TEST(Scene, DidYouMeanForKeyChoiceAndComponent) {
  std::string text = edit(base_scene, "end_time = 1.0e-4", "end_tme = 1.0e-4\nintegrator = 'ssp_rk3'");
  text = edit(text, "tolerance = 1e-6", "tolerance = 1e-6\nriemann = { type = 'test-hlll' }");
  const auto e = errors(text);
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[0], "scene.toml:1:1: error: missing required key run.end_time (real: simulated end time (s))");
  EXPECT_EQ(e[1],
            "scene.toml:2:1: error: unknown key run.end_tme; did you mean 'end_time'? valid: abandon_after, cfl, checkpoint_every, "
            "checkpoint_keep, checkpoint_wall_interval, dimension, end_time, "
            "integrator, max_steps, output_every, stop_writes");
  EXPECT_EQ(e[2],
            "scene.toml:3:14: error: invalid choice 'ssp_rk3' for run.integrator; did you mean 'ssp-rk3'? valid: euler, "
            "ssp-rk2, ssp-rk3");
  EXPECT_EQ(e[3],
            "scene.toml:14:20: error: unknown riemann solver 'test-hlll' in domains.sph.riemann.type; did you mean "
            "'test-hll'? valid: test-hll, test-riemann");
}

TEST(Scene, NoSuggestionForFarMisses) {
  const auto e = errors(edit(base_scene, "solver = \"test-solver\"", "solver = \"smoothed\""));
  EXPECT_EQ(e, std::vector<std::string>{
                   "scene.toml:11:10: error: unknown solver 'smoothed' in domains.sph.solver; valid: test-solver"});
}

TEST(Scene, ContextCarriesDimensionFluidGeometryAndBoundaries) {
  const auto scene = parse(scene_2d);
  const auto& ctx = scene.context();
  EXPECT_EQ(ctx.dim, 2);
  EXPECT_DOUBLE_EQ(ctx.eos.rho0, 998.0);
  EXPECT_DOUBLE_EQ(ctx.eos.c0, 1400.0);
  EXPECT_DOUBLE_EQ(ctx.eos.gamma, 7.15);
  EXPECT_DOUBLE_EQ(ctx.gravity[1], -9.81);
  EXPECT_DOUBLE_EQ(ctx.bounds.lower[0], -1.0);
  EXPECT_DOUBLE_EQ(ctx.bounds.upper[1], 0.5);
  EXPECT_EQ(ctx.boundaries[0].type, pelton::BoundaryType::inlet);
  EXPECT_DOUBLE_EQ(ctx.boundaries[0].u, 1.5);
  EXPECT_DOUBLE_EQ(ctx.boundaries[0].U0, 0.5);
  EXPECT_DOUBLE_EQ(ctx.boundaries[0].frequency, 20.0);
  EXPECT_EQ(ctx.boundaries[1].type, pelton::BoundaryType::outlet);
  EXPECT_DOUBLE_EQ(ctx.boundaries[1].p, 1000.0);
  EXPECT_EQ(ctx.boundaries[2].type, pelton::BoundaryType::periodic);
  EXPECT_EQ(ctx.boundaries[3].type, pelton::BoundaryType::periodic);
  ASSERT_TRUE(ctx.initial);
  const double x[2] = {0.3, 0.1};
  double rho = 0, v[2] = {7, 7};
  ctx.initial(x, rho, v);
  EXPECT_DOUBLE_EQ(rho, 998.0);  // uniform rho defaults to fluid.rho0
  EXPECT_DOUBLE_EQ(v[0], 0.25);
  EXPECT_DOUBLE_EQ(v[1], 0.0);
  // An inlet whose mean velocity is not zero is not the simple-wave problem.
  EXPECT_FALSE(scene.reference());
  EXPECT_EQ(scene.reference_name(), "none (inlet into fluid not at rest at rho0)");
}

TEST(Scene, RiemannReferenceIsTheExactSolution) {
  const auto scene = parse(base_scene);
  EXPECT_EQ(scene.reference_name(), "exact-riemann");
  ASSERT_TRUE(scene.reference());
  const pelton::Tait eos;
  const auto exact = pelton::ExactRiemann::solve(eos, {1100.0, 0.0}, {1000.0, 0.0});
  ASSERT_TRUE(exact);
  const double t = 1e-4;
  for (double x : {0.3, 0.45, 0.5, 0.55, 0.7}) {
    double rho = 0, u = 0;
    scene.reference()(&x, t, rho, &u);
    const auto s = exact->sample((x - 0.5) / t);
    EXPECT_DOUBLE_EQ(rho, s.rho) << x;
    EXPECT_DOUBLE_EQ(u, s.u) << x;
  }
  // At t = 0 the reference is the initial state.
  for (double x : {0.49, 0.51}) {
    double rho = 0, u = 1, rho0 = 0, u0 = 1;
    scene.reference()(&x, 0.0, rho, &u);
    scene.context().initial(&x, rho0, &u0);
    EXPECT_DOUBLE_EQ(rho, rho0);
    EXPECT_DOUBLE_EQ(rho, x < 0.5 ? 1100.0 : 1000.0);
    EXPECT_DOUBLE_EQ(u, 0.0);
  }
}

TEST(Scene, CavitatingRiemannDataAreValidWithoutReference) {
  // u_R - u_L = 1000 m/s > 2 (c_L + c_R) / (gamma - 1) = 967 m/s: vacuum forms.
  const auto scene = parse(edit(edit(base_scene, "left = { rho = 1100.0 }", "left = { rho = 1000.0, u = -500.0 }"),
                                "right = { rho = 1000.0 }", "right = { rho = 1000.0, u = 500.0 }"));
  EXPECT_FALSE(scene.reference());
  EXPECT_EQ(scene.reference_name(), "none (vacuum)");
  ASSERT_TRUE(scene.context().initial);
  const double x = 0.9;
  double rho = 0, u = 0;
  scene.context().initial(&x, rho, &u);
  EXPECT_DOUBLE_EQ(u, 500.0);
}

TEST(Scene, SinusoidalInletIntoRestGivesTheSimpleWave) {
  const std::string text = edit(edit(base_scene, "type = \"riemann\"\nx0 = 0.5\nleft = { rho = 1100.0 }\nright = { rho = 1000.0 }",
                                     "type = \"uniform\""),
                                "[initial]", "[boundary]\nxmin = { type = 'inlet', U0 = 2.0, frequency = 1000.0 }\n\n[initial]");
  const auto scene = parse(text);
  EXPECT_EQ(scene.reference_name(), "simple-wave-inlet");
  ASSERT_TRUE(scene.reference());
  const pelton::SimpleWaveInlet wave(pelton::Tait{}, 2.0, 1000.0);
  for (double x : {0.01, 0.1, 0.3}) {
    double rho = 0, u = 0;
    scene.reference()(&x, 2e-4, rho, &u);
    const auto s = wave.sample(x, 2e-4);
    EXPECT_DOUBLE_EQ(rho, s.rho);
    EXPECT_DOUBLE_EQ(u, s.u);
  }
}

TEST(Scene, UniformWithoutInletHasTheConstantReference) {
  const auto scene = parse(edit(base_scene, "type = \"riemann\"\nx0 = 0.5\nleft = { rho = 1100.0 }\nright = { rho = 1000.0 }",
                                "type = \"uniform\"\nrho = 1010.0"));
  EXPECT_EQ(scene.reference_name(), "uniform");
  const double x = 0.2;
  double rho = 0, u = 1;
  scene.reference()(&x, 5.0, rho, &u);
  EXPECT_DOUBLE_EQ(rho, 1010.0);
  EXPECT_DOUBLE_EQ(u, 0.0);
}

TEST(Scene, AcousticWaveOnAPeriodicDomain) {
  const std::string text =
      edit(edit(base_scene, "type = \"riemann\"\nx0 = 0.5\nleft = { rho = 1100.0 }\nright = { rho = 1000.0 }",
                "type = \"acoustic-wave\"\namplitude = 0.5\nwavelength = 0.5"),
           "[initial]", "[geometry]\nlower = [1.0]\nupper = [2.0]\n[boundary]\nxmin = 'periodic'\nxmax = 'periodic'\n\n[initial]");
  const auto scene = parse(text);
  EXPECT_EQ(scene.reference_name(), "periodic-simple-wave");
  ASSERT_TRUE(scene.reference());
  const pelton::PeriodicSimpleWave wave(pelton::Tait{}, 0.5, 0.5, 1000.0, 0.0, 1.0);
  for (double x : {1.1, 1.37, 1.8}) {
    double rho = 0, u = 0, rho0 = 0, u0 = 0;
    scene.reference()(&x, 3e-5, rho, &u);
    EXPECT_DOUBLE_EQ(rho, wave.sample(x, 3e-5).rho);
    EXPECT_DOUBLE_EQ(u, wave.sample(x, 3e-5).u);
    scene.context().initial(&x, rho0, &u0);
    EXPECT_DOUBLE_EQ(u0, wave.sample(x, 0.0).u);
  }
  // The wavelength must tile the periodic domain.
  EXPECT_EQ(errors(edit(text, "wavelength = 0.5", "wavelength = 0.3")),
            std::vector<std::string>{"scene.toml:14:14: error: initial.wavelength = 0.3 does not fit the periodic "
                                     "domain: its length 1.0 must be a whole number of wavelengths"});
}

TEST(Scene, DomainsKeepTheOrderOfTheFile) {
  const std::string text = base_scene + "\n[domains.alpha]\nsolver = 'test-solver'\ntolerance = 1.0\n" +
                           "[coupling]\ninterpolator = { type = 'test-interp', order = 2 }\n";
  const auto scene = parse(edit(text, "[domains.sph]", "[domains.zeta]"));
  EXPECT_EQ(scene.domain_names(), (std::vector<std::string>{"zeta", "alpha"}));
  EXPECT_TRUE(scene.has_coupling());
  EXPECT_EQ(scene.coupling().sub("interpolator").integer("order"), 2);
  EXPECT_EQ(scene.coupling().string("time_stepping"), "subcycle");
}

TEST(Scene, CouplingIsDefaultedWithTwoDomains) {
  // The default interpolator is "mls", which the fixture folder does not provide: the
  // defaulted table is validated like a written one.
  const std::string text = base_scene + "[domains.fv]\nsolver = 'test-solver'\ntolerance = 1.0\n";
  EXPECT_EQ(errors(text), std::vector<std::string>{"scene.toml:1:1: error: unknown interpolator 'mls' in "
                                                   "coupling.interpolator (its default); valid: test-interp"});
}

TEST(Scene, ComponentCheckRunsWithTheContext) {
  // region lies inside [0, 1] (the default geometry), then outside.
  EXPECT_NO_THROW(parse(edit(base_scene, "tolerance = 1e-6", "tolerance = 1e-6\nregion = [0.2, 0.8]")));
  const std::string outside = edit(base_scene, "tolerance = 1e-6", "tolerance = 1e-6\nregion = [0.2, 1.8]");
  EXPECT_EQ(errors(outside), std::vector<std::string>{"scene.toml:13:10: error: domains.sph.region must be an "
                                                      "increasing interval inside the domain"});
  // The same region is fine in a longer domain: the check sees the scene's geometry.
  EXPECT_NO_THROW(parse(edit(outside, "[initial]", "[geometry]\nupper = [2.0]\n[initial]")));
}

TEST(Scene, ComponentCheckDoesNotRunOnInvalidParameters) {
  // rho_max is out of range (it must be > 0); the check would also complain that it is not
  // greater than rho_min, which would only repeat the same mistake.
  const auto e = errors(edit(base_scene, "tolerance = 1e-6", "tolerance = 1e-6\nlimits = { rho_max = -1.0 }"));
  EXPECT_EQ(e, std::vector<std::string>{
                   "scene.toml:13:22: error: domains.sph.limits.rho_max = -1.0 is out of range; valid: > 0"});
  const auto checked = errors(edit(base_scene, "tolerance = 1e-6", "tolerance = 1e-6\nlimits = { rho_max = 0.5 }"));
  EXPECT_EQ(checked, std::vector<std::string>{
                         "scene.toml:13:22: error: limits.rho_max must be greater than limits.rho_min"});
}

TEST(Scene, PluginLoadFailureIsAPositionedDiagnostic) {
  pelton::Registry reg({PELTON_TEST_FIXTURE_DIR "/config", CONFIG_BROKEN_FIXTURE_DIR});
  const auto e = errors(edit(base_scene, "tolerance = 1e-6", "tolerance = 1e-6\nriemann = 'test-missing'"), {},
                        "scene.toml", &reg);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].rfind("scene.toml:13:11: error: cannot load riemann solver 'test-missing' for domains.sph.riemann: ", 0),
            0u)
      << e[0];
  EXPECT_NE(e[0].find("libpelton_test_config_missing.so"), std::string::npos) << e[0];
}

TEST(Scene, LoadReadsAFileAndReportsAMissingOne) {
  const auto dir = std::filesystem::temp_directory_path() / "pelton_config_test";
  std::filesystem::create_directories(dir);
  const auto file = dir / "ok.toml";
  {
    std::ofstream(file) << base_scene;
  }
  const auto scene = pelton::Scene::load(file, {}, config_test::fixture_registry());
  EXPECT_EQ(scene.file(), file.string());
  EXPECT_EQ(scene.domain_names(), std::vector<std::string>{"sph"});
  try {
    (void)pelton::Scene::load(dir / "absent.toml", {}, config_test::fixture_registry());
    FAIL() << "a missing file was accepted";
  } catch (const pelton::SceneError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "absent.toml").string() + ": error: cannot read the scene file: No such file or directory");
  }
  std::filesystem::remove_all(dir);
}

TEST(Scene, ShippedScenesValidateAgainstTheRealPlugins) {
  const std::filesystem::path dir = PELTON_SOURCE_DIR "/share/scenes";
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(dir))
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".toml") files.push_back(e.path());
  if (files.empty()) GTEST_SKIP() << "no scenes in " << dir;
  pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  for (const auto& f : files) {
    try {
      (void)pelton::Scene::load(f, {}, reg);
    } catch (const pelton::SceneError& e) {
      ADD_FAILURE() << e.what();
    }
  }
}
