// The scene contract of 2D/3D runs (docs/scenes.md): riemann with a normal, uniform velocity
// arrays, taylor-green, acoustic-pulse, and the dimension-aware region, memory and cost
// checks. Bad inputs of the initial types are in the corpus (bad/*.toml); region checks use
// a block fixture without a check of its own (fixture/block_fixture.cpp), cost checks the
// real sph-ale and fv plugins.
#include <gtest/gtest.h>

#include <spdlog/sinks/ostream_sink.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "config_support.hpp"
#include "pelton/exact.hpp"
#include "pelton/log.hpp"

namespace {

using config_test::errors;
using pelton::Real;

pelton::Registry& block_registry() {
  static pelton::Registry reg({PELTON_TEST_FIXTURE_DIR "/config", CONFIG_BLOCK_FIXTURE_DIR});
  return reg;
}

pelton::Registry& real_registry() {
  static pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

pelton::Scene parse(const std::string& text, pelton::Registry& reg = config_test::fixture_registry()) {
  return pelton::Scene::parse(text, "scene.toml", {}, reg);
}

/// A 2D scene on [0, 1] x [0, 1] (or `upper`) with the given [initial] body and extra tables.
std::string scene_2d(const std::string& initial, const std::string& extra = "",
                     const std::string& upper = "[1.0, 1.0]") {
  return "[run]\nend_time = 1.0e-4\ndimension = 2\n\n[geometry]\nlower = [0.0, 0.0]\nupper = " + upper +
         "\n\n[initial]\n" + initial + "\n" + extra +
         "\n[domains.sph]\nsolver = \"test-solver\"\ntolerance = 1e-6\n";
}

const std::string kPeriodic2d =
    "[boundary]\nxmin = \"periodic\"\nxmax = \"periodic\"\nymin = \"periodic\"\nymax = \"periodic\"\n";

/// Lines of the pelton logger while it is alive.
class LogCapture {
 public:
  LogCapture() : sink_(std::make_shared<spdlog::sinks::ostream_sink_mt>(text_)) {
    sink_->set_pattern("%l %v");
    pelton::log().sinks().push_back(sink_);
  }
  ~LogCapture() {
    auto& sinks = pelton::log().sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;
  [[nodiscard]] std::string str() const { return text_.str(); }

 private:
  std::ostringstream text_;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink_;
};

// ---- faces -------------------------------------------------------------------------------------

TEST(SceneDimensions, EveryFaceOfA3DBoxTakesItsOwnBoundary) {
  const std::string head =
      "[run]\nend_time = 1.0e-4\ndimension = 3\n\n[geometry]\nlower = [0.0, 0.0, 0.0]\nupper = [1.0, 2.0, 3.0]\n\n";
  const std::string tail = "\n[initial]\ntype = \"uniform\"\n\n[domains.sph]\nsolver = \"test-solver\"\ntolerance = 1e-6\n";
  const auto scene = parse(head +
                           "[boundary]\nxmin = \"transmissive\"\nymin = \"periodic\"\nymax = \"periodic\"\n"
                           "zmin = { type = \"outlet\", p = 5.0 }\nzmax = \"transmissive\"\n" +
                           tail);
  const auto& b = scene.context().boundaries;
  EXPECT_EQ(b[0].type, pelton::BoundaryType::transmissive);
  EXPECT_EQ(b[1].type, pelton::BoundaryType::wall);  // the default
  EXPECT_EQ(b[2].type, pelton::BoundaryType::periodic);
  EXPECT_EQ(b[3].type, pelton::BoundaryType::periodic);
  EXPECT_EQ(b[4].type, pelton::BoundaryType::outlet);
  EXPECT_EQ(b[4].p, 5.0);
  EXPECT_EQ(b[5].type, pelton::BoundaryType::transmissive);
  EXPECT_EQ(scene.context().bounds.upper[2], 3.0);
  EXPECT_EQ(errors(head + "[boundary]\nzmax = \"periodic\"\n" + tail),
            std::vector<std::string>{"scene.toml:10:8: error: boundary.zmax is periodic but boundary.zmin is 'wall'; "
                                     "periodic must be set on both faces of the z axis"});
  EXPECT_EQ(errors(scene_2d("type = \"uniform\"", "[boundary]\nzmin = \"wall\"\n")),
            std::vector<std::string>{"scene.toml:12:1: error: boundary.zmin: the scene is 2D (run.dimension = 2); its "
                                     "faces are xmin, xmax, ymin, ymax"});
}

// ---- riemann with a normal --------------------------------------------------------------------

TEST(SceneDimensions, RiemannAlongANormalSamplesTheExactSolutionAlongIt) {
  const auto scene = parse(scene_2d(
      "type = \"riemann\"\nx0 = 0.7\nnormal = [0.6, 0.8]\nleft = { rho = 1100.0, u = 10.0 }\nright = { rho = 1000.0 }"));
  EXPECT_EQ(scene.reference_name(), "exact-riemann");
  const pelton::Tait eos;
  const auto exact = pelton::ExactRiemann::solve(eos, {1100.0, 10.0}, {1000.0, 0.0});
  ASSERT_TRUE(exact);
  Real rho = 0, v[2];
  const Real left_point[2] = {0.5, 0.4};  // n . x = 0.62 < 0.7
  scene.context().initial(left_point, rho, v);
  EXPECT_EQ(rho, 1100.0);
  EXPECT_DOUBLE_EQ(v[0], 6.0);
  EXPECT_DOUBLE_EQ(v[1], 8.0);
  const Real right_point[2] = {0.5, 0.6};  // n . x = 0.78
  scene.context().initial(right_point, rho, v);
  EXPECT_EQ(rho, 1000.0);
  EXPECT_EQ(v[0], 0.0);
  const Real t = 2e-5;
  for (const Real s : {0.66, 0.69, 0.71, 0.72, 0.75}) {
    // A point on the line x = s n, plus a tangential offset that must not matter.
    const Real x[2] = {s * 0.6 - 0.1 * 0.8, s * 0.8 + 0.1 * 0.6};
    scene.reference()(x, t, rho, v);
    const auto e = exact->sample((s - 0.7) / t);
    EXPECT_NEAR(rho, e.rho, 1e-9 * e.rho) << s;
    EXPECT_NEAR(v[0], 0.6 * e.u, 1e-9) << s;
    EXPECT_NEAR(v[1], 0.8 * e.u, 1e-9) << s;
  }
}

TEST(SceneDimensions, RiemannWithoutANormalIsAlongXInEveryDimension) {
  const auto scene = parse(scene_2d("type = \"riemann\"\nx0 = 0.5\nleft = { rho = 1100.0 }\nright = { rho = 1000.0 }"));
  const auto exact = pelton::ExactRiemann::solve(pelton::Tait{}, {1100.0, 0.0}, {1000.0, 0.0});
  const Real x[2] = {0.51, 0.9};
  Real rho = 0, v[2];
  scene.reference()(x, 1e-5, rho, v);
  EXPECT_DOUBLE_EQ(rho, exact->sample(0.01 / 1e-5).rho);
  EXPECT_DOUBLE_EQ(v[0], exact->sample(0.01 / 1e-5).u);
  EXPECT_EQ(v[1], 0.0);
}

TEST(SceneDimensions, NormalLengthIsCheckedTo1e9) {
  const auto with = [](const char* normal) {
    return scene_2d(std::string("type = \"riemann\"\nx0 = 0.5\nnormal = ") + normal +
                    "\nleft = { rho = 1100.0 }\nright = { rho = 1000.0 }");
  };
  EXPECT_NO_THROW((void)parse(with("[0.6, 0.8000000001]")));  // |n| - 1 = 8e-11
  EXPECT_EQ(errors(with("[0.6, 0.80001]")),
            std::vector<std::string>{"scene.toml:12:10: error: initial.normal = [0.6, 0.80001] is not a unit vector: "
                                     "its length is 1.000008; use [0.599995, 0.800004] (normal / |normal|)"});
  EXPECT_EQ(errors(with("[0.0, 0.0]")),
            std::vector<std::string>{
                "scene.toml:12:10: error: initial.normal = [0.0, 0.0] is not a unit vector: its length is 0"});
  // One entry per dimension.
  EXPECT_EQ(errors(with("[1.0]")),
            std::vector<std::string>{"scene.toml:12:10: error: initial.normal has 1 entry; expected 2 entries"});
}

TEST(SceneDimensions, ADiagonalPlaneCutsTheBoxWhereverNormalDotXIsInRange) {
  const auto with = [](const char* x0) {
    return scene_2d(std::string("type = \"riemann\"\nx0 = ") + x0 +
                    "\nnormal = [-0.6, 0.8]\nleft = { rho = 1100.0 }\nright = { rho = 1000.0 }");
  };
  // normal . x over the unit square: (-0.6, 0.8).
  EXPECT_NO_THROW((void)parse(with("-0.5")));
  EXPECT_NO_THROW((void)parse(with("0.75")));
  EXPECT_EQ(errors(with("0.8")), std::vector<std::string>{"scene.toml:11:6: error: initial.x0 = 0.8: the plane normal . "
                                                          "x = x0 (normal = [-0.6, 0.8]) does not cut the box; valid: "
                                                          "(-0.6, 0.8), the range of normal . x over the box"});
}

// ---- uniform ----------------------------------------------------------------------------------

TEST(SceneDimensions, UniformVelocityIsANumberAlongXOrOneEntryPerAxis) {
  const auto array = parse(scene_2d("type = \"uniform\"\nu = [3.0, -4.0]"));
  Real rho = 0, v[2];
  const Real x[2] = {0.3, 0.3};
  array.context().initial(x, rho, v);
  EXPECT_EQ(rho, 1000.0);
  EXPECT_EQ(v[0], 3.0);
  EXPECT_EQ(v[1], -4.0);
  array.reference()(x, 1.0, rho, v);
  EXPECT_EQ(v[1], -4.0);
  EXPECT_EQ(array.reference_name(), "uniform");

  const auto number = parse(scene_2d("type = \"uniform\"\nu = 2.5"));
  number.context().initial(x, rho, v);
  EXPECT_EQ(v[0], 2.5);
  EXPECT_EQ(v[1], 0.0);

  const auto none = parse(scene_2d("type = \"uniform\""));
  none.context().initial(x, rho, v);
  EXPECT_EQ(v[0], 0.0);
  EXPECT_EQ(v[1], 0.0);
}

TEST(SceneDimensions, SupersonicUniformVelocityArrayNamesItsMagnitude) {
  EXPECT_EQ(errors(scene_2d("type = \"uniform\"\nu = [1200.0, 900.0]")),
            std::vector<std::string>{
                "scene.toml:11:5: error: initial.u = [1200.0, 900.0] (|u| = 1500.0) m/s is supersonic: Mach 1.03 "
                "(|u| / c = 1500.0 / 1450 m/s, c at rho = 1000.0); the Tait fluid models a weakly compressible "
                "liquid, at most Mach 1; raise fluid.c0 (now 1450.0) or lower the velocity"});
}

// ---- taylor-green -----------------------------------------------------------------------------

TEST(SceneDimensions, TaylorGreenReferenceIsTheInitialFieldIn2D) {
  const auto scene = parse(scene_2d("type = \"taylor-green\"\nU = 2.0", kPeriodic2d, "[2.0, 2.0]"));
  EXPECT_EQ(scene.reference_name(), "taylor-green");
  const pelton::TaylorGreen tg(pelton::Tait{}, 2, 2.0, 2.0, 1000.0, {0.0, 0.0, 0.0});
  for (const Real y : {0.1, 0.7, 1.9}) {
    const Real x[2] = {0.35, y};
    Real rho = 0, v[2], rr = 0, vr[2], p = 0, rt = 0, vt[2];
    scene.context().initial(x, rho, v);
    scene.reference()(x, 0.3, rr, vr);
    tg.sample(x, p, rt, vt);
    EXPECT_EQ(rho, rt);
    EXPECT_EQ(v[0], vt[0]);
    EXPECT_EQ(v[1], vt[1]);
    EXPECT_EQ(rr, rho);
    EXPECT_EQ(vr[1], v[1]);
  }
}

TEST(SceneDimensions, TaylorGreenIn3DHasTheClassicFieldAndNoReference) {
  const std::string text =
      "[run]\nend_time = 1.0e-4\ndimension = 3\n\n[geometry]\nlower = [0.0, 0.0, 0.0]\nupper = [1.0, 1.0, 1.0]\n\n"
      "[boundary]\nxmin = \"periodic\"\nxmax = \"periodic\"\nymin = \"periodic\"\nymax = \"periodic\"\n"
      "zmin = \"periodic\"\nzmax = \"periodic\"\n\n[initial]\ntype = \"taylor-green\"\nU = 1.0\n\n"
      "[domains.sph]\nsolver = \"test-solver\"\ntolerance = 1e-6\n";
  const auto scene = parse(text);
  EXPECT_EQ(scene.reference_name(), "none (the 3D Taylor-Green vortex is not steady)");
  EXPECT_FALSE(scene.reference());
  const Real x[3] = {0.125, 0.0, 0.0};  // kx = pi/4, ky = kz = 0
  Real rho = 0, v[3];
  scene.context().initial(x, rho, v);
  EXPECT_NEAR(v[0], std::sqrt(0.5), 1e-15);
  EXPECT_EQ(v[1], 0.0);
  EXPECT_EQ(v[2], 0.0);
}

TEST(SceneDimensions, TaylorGreenWhosePressureTroughCavitatesIsRefused) {
  // U = 800 m/s with c0 = 1450: subsonic, but rho U^2 / 2 = 3.2e8 Pa exceeds B = 3.0e8.
  const auto e = errors(scene_2d("type = \"taylor-green\"\nU = 800.0", kPeriodic2d));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0],
            "scene.toml:11:5: error: initial.U = 800.0 m/s swings the pressure by +-3.2e+08 Pa about p(rho) = 0 Pa: the "
            "trough -3.2e+08 Pa is below the vacuum pressure -3.00357e+08 Pa of the fluid (density 1 % of rho0, near "
            "the tension limit -B): the vortices' centres would cavitate; use |U| < 775.1 m/s");
}

// ---- acoustic-pulse ---------------------------------------------------------------------------

TEST(SceneDimensions, AcousticPulseStartsAtRestAndIsReferencedByTheLinearSolution) {
  const auto scene =
      parse(scene_2d("type = \"acoustic-pulse\"\namplitude = 1.0e4\ncenter = [0.4, 0.5]\nwidth = 0.05"));
  EXPECT_EQ(scene.reference_name(), "acoustic-pulse");
  const pelton::Tait eos;
  const pelton::AcousticPulse pulse(eos, 2, 1.0e4, 0.05, {0.4, 0.5, 0.0});
  const Real x[2] = {0.43, 0.54};  // r = 0.05
  Real rho = 0, v[2];
  scene.context().initial(x, rho, v);
  EXPECT_NEAR(rho, 1000.0 + 1.0e4 * std::exp(-1.0) / (1450.0 * 1450.0), 1e-12);
  EXPECT_EQ(v[0], 0.0);
  EXPECT_EQ(v[1], 0.0);
  for (const Real t : {0.0, 1e-5, 3e-5}) {
    Real p = 0, rr = 0, vr[2];
    pulse.sample(x, t, p, rr, vr);
    scene.reference()(x, t, rho, v);
    EXPECT_NEAR(rho, rr, 1e-13 * rr) << t;
    EXPECT_NEAR(v[0], vr[0], 1e-13) << t;
    EXPECT_NEAR(v[1], vr[1], 1e-13) << t;
  }
}

TEST(SceneDimensions, AcousticPulseReachingAFaceBeforeEndTimeIsAWarningNamingWhen) {
  // Centre 0.4 from xmin, width 0.05: the front c0 t + 3 w reaches it at t = 0.25 / 1450.
  const std::string body = "type = \"acoustic-pulse\"\namplitude = 1.0e4\ncenter = [0.4, 0.5]\nwidth = 0.05";
  {
    LogCapture log;
    (void)parse(scene_2d(body));  // end_time 1e-4 < 1.72e-4
    EXPECT_EQ(log.str().find("reaches boundary"), std::string::npos) << log.str();
  }
  LogCapture log;
  std::string text = scene_2d(body);
  text.replace(text.find("end_time = 1.0e-4"), 17, "end_time = 2.0e-4");
  (void)parse(text);
  EXPECT_NE(log.str().find("warning scene.toml: initial: the acoustic pulse (centre [0.4, 0.5], width 0.05 m) "
                           "reaches boundary.xmin at t = 0.0001724 s, before run.end_time = 0.0002 s"),
            std::string::npos)
      << log.str();
}

TEST(SceneDimensions, AcousticPulseIn1DAnd3DUseTheirClosedForms) {
  const auto one = parse(
      "[run]\nend_time = 1.0e-4\n\n[initial]\ntype = \"acoustic-pulse\"\namplitude = 100.0\ncenter = [0.5]\n"
      "width = 0.1\n\n[domains.sph]\nsolver = \"test-solver\"\ntolerance = 1e-6\n");
  const Real x1[1] = {0.6};
  Real rho = 0, v[3];
  const Real t = 0.05 / 1450.0;  // tau = 0.5
  one.reference()(x1, t, rho, v);
  const Real em = std::exp(-0.25), ep = std::exp(-2.25);  // (x - c -+ c0 t) / w = 0.5, 1.5
  EXPECT_NEAR(rho, 1000.0 + 100.0 * 0.5 * (em + ep) / (1450.0 * 1450.0), 1e-12);
  EXPECT_NEAR(v[0], 100.0 / (1000.0 * 1450.0) * 0.5 * (em - ep), 1e-18);

  const auto three = parse(
      "[run]\nend_time = 1.0e-5\ndimension = 3\n\n[geometry]\nlower = [0.0, 0.0, 0.0]\nupper = [1.0, 1.0, 1.0]\n\n"
      "[initial]\ntype = \"acoustic-pulse\"\namplitude = 100.0\ncenter = [0.5, 0.5, 0.5]\nwidth = 0.1\n\n"
      "[domains.sph]\nsolver = \"test-solver\"\ntolerance = 1e-6\n");
  const Real x3[3] = {0.5, 0.5, 0.5};
  three.reference()(x3, t, rho, v);
  // Centre: P = (1 - 2 tau^2) exp(-tau^2).
  EXPECT_NEAR(rho, 1000.0 + 100.0 * 0.5 * std::exp(-0.25) / (1450.0 * 1450.0), 1e-12);
  EXPECT_EQ(v[0], 0.0);
}

// ---- regions as boxes -------------------------------------------------------------------------

std::string blocks_2d(const std::string& a, const std::string& b) {
  return "[run]\nend_time = 1.0e-4\ndimension = 2\n\n[geometry]\nlower = [0.0, 0.0]\nupper = [1.0, 1.0]\n\n"
         "[initial]\ntype = \"uniform\"\n\n"
         "[domains.a]\nsolver = \"test-block\"\ncells = 10\nregion = " + a + "\n\n"
         "[domains.b]\nsolver = \"test-block\"\ncells = 10\nregion = " + b + "\n\n"
         "[coupling]\ninterpolator = \"test-interp\"\n";
}

TEST(SceneDimensions, RegionsAreBoxesThatOverlapOnlyWhenEveryAxisOverlaps) {
  // Same x range, disjoint in y: no overlap.
  EXPECT_NO_THROW((void)parse(blocks_2d("{ lower = [0.2, 0.0], upper = [0.6, 0.4] }",
                                        "{ lower = [0.2, 0.5], upper = [0.6, 0.9] }"),
                              block_registry()));
  // Touching faces do not overlap either.
  EXPECT_NO_THROW((void)parse(blocks_2d("{ lower = [0.2, 0.0], upper = [0.6, 0.5] }",
                                        "{ lower = [0.2, 0.5], upper = [0.6, 0.9] }"),
                              block_registry()));
  EXPECT_EQ(errors(blocks_2d("{ lower = [0.2, 0.0], upper = [0.6, 0.5] }", "{ lower = [0.5, 0.4], upper = [0.8, 0.9] }"),
                   {}, "scene.toml", &block_registry()),
            std::vector<std::string>{
                "scene.toml:20:10: error: domains.b.region = [0.5, 0.8] x [0.4, 0.9] overlaps domains.a.region = "
                "[0.2, 0.6] x [0.0, 0.5]; overlapping meshes are not supported (make the regions disjoint or merge "
                "them into one domain)"});
}

TEST(SceneDimensions, ARegionLeftOutIsTheWholeBoxAndOverlapsAnyOther) {
  std::string text = blocks_2d("{ lower = [0.2, 0.0], upper = [0.6, 0.5] }", "{ lower = [0.7, 0.7], upper = [0.8, 0.9] }");
  text.erase(text.find("region = { lower = [0.2, 0.0], upper = [0.6, 0.5] }\n"), 51);
  EXPECT_EQ(errors(text, {}, "scene.toml", &block_registry()),
            std::vector<std::string>{
                "scene.toml:20:10: error: domains.b.region = [0.7, 0.8] x [0.7, 0.9] overlaps domains.a.region = "
                "[0.0, 1.0] x [0.0, 1.0] (the whole domain); overlapping meshes are not supported (make the regions "
                "disjoint or merge them into one domain)"});
}

TEST(SceneDimensions, ARegionOutsideTheBoxOrWithoutExtentIsRefused) {
  EXPECT_EQ(errors(blocks_2d("{ lower = [0.2, 0.5], upper = [0.6, 1.2] }", "{ lower = [0.7, 0.0], upper = [0.9, 0.4] }"),
                   {}, "scene.toml", &block_registry()),
            std::vector<std::string>{"scene.toml:15:10: error: domains.a.region = [0.2, 0.6] x [0.5, 1.2] must lie "
                                     "inside the global domain [0.0, 1.0] x [0.0, 1.0]"});
  EXPECT_EQ(errors(blocks_2d("{ lower = [0.2, 0.5], upper = [0.6, 0.5] }", "{ lower = [0.7, 0.0], upper = [0.9, 0.4] }"),
                   {}, "scene.toml", &block_registry()),
            std::vector<std::string>{"scene.toml:15:10: error: domains.a.region = [0.2, 0.6] x [0.5, 0.5] has no "
                                     "extent along y: lower < upper is needed on every axis"});
  // A region without extent takes part in no overlap check.
  EXPECT_EQ(errors(blocks_2d("{ lower = [0.6, 0.5], upper = [0.2, 0.9] }", "{ lower = [0.1, 0.6], upper = [0.9, 0.8] }"),
                   {}, "scene.toml", &block_registry())
                .size(),
            1u);
}

TEST(SceneDimensions, ThreeDimensionalRegionsOverlapInAllThreeAxes) {
  const std::string head =
      "[run]\nend_time = 1.0e-4\ndimension = 3\n\n[geometry]\nlower = [0.0, 0.0, 0.0]\nupper = [1.0, 1.0, 1.0]\n\n"
      "[initial]\ntype = \"uniform\"\n\n[coupling]\ninterpolator = \"test-interp\"\n\n";
  const std::string a =
      "[domains.a]\nsolver = \"test-block\"\ncells = 4\nregion = { lower = [0.1, 0.1, 0.1], upper = [0.5, 0.5, 0.5] }\n";
  EXPECT_NO_THROW((void)parse(head + a +
                                  "[domains.b]\nsolver = \"test-block\"\ncells = 4\nregion = { lower = [0.2, 0.2, "
                                  "0.6], upper = [0.4, 0.4, 0.9] }\n",
                              block_registry()));
  const auto e = errors(head + a +
                            "[domains.b]\nsolver = \"test-block\"\ncells = 4\nregion = { lower = [0.2, 0.2, 0.4], "
                            "upper = [0.4, 0.4, 0.9] }\n",
                        {}, "scene.toml", &block_registry());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NE(e[0].find("domains.b.region = [0.2, 0.4] x [0.2, 0.4] x [0.4, 0.9] overlaps domains.a.region = [0.1, "
                      "0.5] x [0.1, 0.5] x [0.1, 0.5]"),
            std::string::npos)
      << e[0];
}

TEST(SceneDimensions, OneDimensionalRegionsKeepTheirIntervalForm) {
  const std::string text =
      "[run]\nend_time = 1.0e-4\n\n[initial]\ntype = \"uniform\"\n\n[coupling]\ninterpolator = \"test-interp\"\n\n"
      "[domains.a]\nsolver = \"test-block\"\ncells = 10\nregion = [0.3, 0.6]\n\n"
      "[domains.b]\nsolver = \"test-block\"\ncells = 10\nregion = [0.5, 0.8]\n";
  EXPECT_EQ(errors(text, {}, "scene.toml", &block_registry()),
            std::vector<std::string>{"scene.toml:18:10: error: domains.b.region = [0.5, 0.8] overlaps domains.a.region "
                                     "= [0.3, 0.6]; overlapping meshes are not supported (make the regions disjoint or "
                                     "merge them into one domain)"});
}

// ---- memory and cost --------------------------------------------------------------------------

TEST(SceneDimensions, CellMemoryIsTheProductOverTheAxesOfTheRegion) {
  // 1e6 cells along x of a region 0.2 wide (dx = 2e-7): 1 / dx = 5e6 along y, 5e12 in all.
  std::string text = blocks_2d("{ lower = [0.4, 0.0], upper = [0.6, 1.0] }", "{ lower = [0.7, 0.0], upper = [0.9, 0.4] }");
  text.replace(text.find("cells = 10"), 10, "cells = 1000000");
  const auto e = errors(text, {}, "scene.toml", &block_registry());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NE(e[0].find("scene.toml:14:9: error: domains.a.cells = 1000000 needs about"), std::string::npos) << e[0];
  EXPECT_NE(e[0].find("(5e+12 cells in 2D at about 500 bytes each)"), std::string::npos) << e[0];

  text = blocks_2d("{ lower = [0.4, 0.0], upper = [0.6, 1.0] }", "{ lower = [0.7, 0.0], upper = [0.9, 0.4] }");
  text.replace(text.find("cells = 10"), 10, "cells = [4000000, 3000000]");
  const auto f = errors(text, {}, "scene.toml", &block_registry());
  ASSERT_EQ(f.size(), 1u);
  EXPECT_NE(f[0].find("domains.a.cells = [4000000, 3000000] needs about"), std::string::npos) << f[0];
  EXPECT_NE(f[0].find("(1.2e+13 cells in 2D"), std::string::npos) << f[0];
}

/// A 2D scene of the real plugins: sph-ale particles and an optional fv block.
std::string real_2d(const std::string& end_time, int particles, const std::string& fv = "") {
  return "[run]\nend_time = " + end_time +
         "\ndimension = 2\n\n[geometry]\nlower = [0.0, 0.0]\nupper = [1.0, 1.0]\n\n[boundary]\nxmin = "
         "\"transmissive\"\nxmax = \"transmissive\"\nymin = \"transmissive\"\nymax = \"transmissive\"\n\n"
         "[initial]\ntype = \"uniform\"\n\n[domains.sph]\nsolver = \"sph-ale\"\nparticles = " +
         std::to_string(particles) + "\nkernel = { type = \"wendland-c2\", h_over_dx = 1.97 }\n" + fv;
}

TEST(SceneDimensions, PointStepsCountEveryAxisOfTheLattice) {
  // 1000 x 1000 particles, dt = 0.4 x 1.97e-3 / 1450 = 5.43e-7 s: 1.84e6 steps for 1 s, and
  // 1.84e12 point-steps, over the limit only because the points are a product.
  const auto e = errors(real_2d("1.0", 1000), {}, "scene.toml", &real_registry());
  ASSERT_EQ(e.size(), 1u) << (e.empty() ? "" : e[0]);
  EXPECT_NE(e[0].find("run.end_time = 1.0 needs about 1.84e+06 time steps"), std::string::npos) << e[0];
  EXPECT_NE(e[0].find("and 1.84e+12 point-steps"), std::string::npos) << e[0];
  EXPECT_NO_THROW((void)pelton::Scene::parse(real_2d("0.5", 1000), "scene.toml", {}, real_registry()));
}

TEST(SceneDimensions, CoupledCellsAreComparedWithTheParticleSpacingAlongEachAxis) {
  // Particles 0.01 m apart: cells may be 0.02 m along each axis.
  const auto fv = [](const std::string& cells) {
    return "\n[domains.fv]\nsolver = \"fv\"\nregion = { lower = [0.4, 0.2], upper = [0.6, 0.8] }\ncells = " + cells +
           "\n";
  };
  EXPECT_NO_THROW((void)pelton::Scene::parse(real_2d("1.0e-5", 100, fv("[10, 30]")), "scene.toml", {}, real_registry()));
  const auto along_x = errors(real_2d("1.0e-5", 100, fv("[5, 30]")), {}, "scene.toml", &real_registry());
  ASSERT_EQ(along_x.size(), 1u);
  EXPECT_NE(along_x[0].find("domains.fv: cells of 0.04 m along x are coarser than the particle spacing 0.01 m along x of "
                            "domains.sph; the coupling needs dx_FV <= 2 dx_SPH = 0.02 m"),
            std::string::npos)
      << along_x[0];
  EXPECT_NE(along_x[0].find("use cells[0] >= 10"), std::string::npos) << along_x[0];
  const auto along_y = errors(real_2d("1.0e-5", 100, fv("[10, 5]")), {}, "scene.toml", &real_registry());
  ASSERT_EQ(along_y.size(), 1u);
  EXPECT_NE(along_y[0].find("cells of 0.12 m along y"), std::string::npos) << along_y[0];
  EXPECT_NE(along_y[0].find("use cells[1] >= 30"), std::string::npos) << along_y[0];
  // An integer is the count along x of square cells.
  const auto square = errors(real_2d("1.0e-5", 100, fv("4")), {}, "scene.toml", &real_registry());
  ASSERT_EQ(square.size(), 1u);
  EXPECT_NE(square[0].find("cells of 0.05 m along x"), std::string::npos) << square[0];
  EXPECT_NE(square[0].find("use cells >= 10"), std::string::npos) << square[0];
}

}  // namespace
