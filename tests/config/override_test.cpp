// --set KEY=VALUE: parsing, value types, application to the scene, and their errors.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <memory>
#include <sstream>

#include "config_support.hpp"
#include "run_command.hpp"
#include "pelton/log.hpp"

using config_test::base_scene;
using config_test::errors;
using config_test::parse;
using config_test::sets;

namespace {

std::vector<pelton::Diagnostic> override_error(std::string_view arg) {
  try {
    (void)pelton::parse_override(arg);
  } catch (const pelton::SceneError& e) {
    return e.diagnostics();
  }
  ADD_FAILURE() << "override '" << arg << "' was accepted";
  return {};
}

}  // namespace

TEST(ParseOverride, SplitsAtTheFirstEqualsSign) {
  const auto o = pelton::parse_override("domains.sph.label=a=b");
  EXPECT_EQ(o.key, "domains.sph.label");
  EXPECT_EQ(o.value, "a=b");
  const auto spaced = pelton::parse_override(" run.cfl = 0.3 ");
  EXPECT_EQ(spaced.key, "run.cfl");
  EXPECT_EQ(spaced.value, "0.3");
}

TEST(ParseOverride, RejectsMissingEqualsSign) {
  const auto d = override_error("domains.sph.particles");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].str(), "--set: error: override 'domains.sph.particles' has no '='; expected KEY=VALUE");
}

TEST(ParseOverride, RejectsEmptyKey) {
  const auto d = override_error(" =5");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].str(), "--set: error: override ' =5' has an empty key; expected KEY=VALUE");
}

TEST(ParseOverride, RejectsIllFormedKeys) {
  const auto empty_part = override_error("domains..sph=1");
  ASSERT_EQ(empty_part.size(), 1u);
  EXPECT_EQ(empty_part[0].str(), "--set: error: override key 'domains..sph' has an empty part");
  const auto bad_char = override_error("run.end time=1");
  ASSERT_EQ(bad_char.size(), 1u);
  EXPECT_EQ(bad_char[0].str(),
            "--set: error: override key 'run.end time': 'end time' may only contain letters, digits, '_' and '-'");
}

TEST(Override, ValuesAreParsedAsTomlWithTheirTypes) {
  const auto scene = parse(base_scene, sets({"domains.sph.particles=5000", "run.cfl=0.25", "domains.sph.region=[0.1, 0.9]",
                                             "domains.sph.verbose=true", "domains.sph.transport=eulerian"}));
  const auto sph = scene.domain("sph");
  EXPECT_EQ(sph.integer("particles"), 5000);
  EXPECT_DOUBLE_EQ(scene.run().real("cfl"), 0.25);
  EXPECT_EQ(sph.reals("region"), (std::vector<double>{0.1, 0.9}));
  EXPECT_TRUE(sph.boolean("verbose"));
  EXPECT_EQ(sph.string("transport"), "eulerian");
}

TEST(Override, TextThatIsNotTomlIsAString) {
  const auto scene = parse(base_scene, sets({"domains.sph.label=two words", "domains.sph.riemann=test-hll"}));
  EXPECT_EQ(scene.domain("sph").string("label"), "two words");
  EXPECT_EQ(scene.domain("sph").sub("riemann").type(), "test-hll");
  // Quotes and backslashes survive the round trip through the TOML parser.
  const auto quoted = parse(base_scene, sets({R"(domains.sph.label=say "hi" \o/)"}));
  EXPECT_EQ(quoted.domain("sph").string("label"), R"(say "hi" \o/)");
}

TEST(Override, InlineTableReplacesAComponent) {
  const auto scene = parse(base_scene, sets({R"(domains.sph.kernel={ type = "test-kernel", h_over_dx = 3.5 })"}));
  EXPECT_DOUBLE_EQ(scene.domain("sph").sub("kernel").real("h_over_dx"), 3.5);
}

TEST(Override, AppliesInOrderLastWins) {
  const auto scene = parse(base_scene, sets({"domains.sph.particles=10", "domains.sph.particles=20"}));
  EXPECT_EQ(scene.domain("sph").integer("particles"), 20);
}

TEST(Override, CreatesIntermediateTables) {
  const auto scene = parse(base_scene, sets({"domains.fv.solver=test-solver", "domains.fv.tolerance=0.5",
                                             "domains.fv.limits.rho_max=50.0", "coupling.interpolator=test-interp"}));
  EXPECT_EQ(scene.domain_names(), (std::vector<std::string>{"sph", "fv"}));  // overrides come last
  EXPECT_DOUBLE_EQ(scene.domain("fv").sub("limits").real("rho_max"), 50.0);
  EXPECT_TRUE(scene.has_coupling());
  EXPECT_EQ(scene.coupling().sub("interpolator").type(), "test-interp");
}

TEST(Override, IntoANonTableIsAnError) {
  EXPECT_EQ(errors(base_scene, sets({"run.end_time.x=1"})),
            std::vector<std::string>{
                "--set run.end_time.x: error: cannot set run.end_time.x: run.end_time is float 0.0001, not a table"});
}

TEST(Override, ValidationErrorsNameTheOverride) {
  EXPECT_EQ(errors(base_scene, sets({"domains.sph.particles=1", "domains.sph.partciles=5", "run.integrator=rk9"})),
            (std::vector<std::string>{
                "--set domains.sph.particles: error: domains.sph.particles = 1 is out of range; valid: >= 2",
                "--set domains.sph.partciles: error: unknown key domains.sph.partciles; did you mean 'particles'? "
                "valid: cfl_factor, kernel, label, limits, particles, region, riemann, tolerance, transport, verbose",
                "--set run.integrator: error: invalid choice 'rk9' for run.integrator; valid: euler, ssp-rk2, ssp-rk3",
            }));
}

TEST(Override, EffectiveTextIsTheSceneAfterOverrides) {
  const auto scene = parse(base_scene, sets({"domains.sph.particles=321", "domains.sph.label=x y"}));
  EXPECT_NE(scene.effective_text().find("--set domains.sph.particles=321"), std::string::npos);
  // Re-parsing the effective text without overrides gives the same scene.
  const auto again = parse(scene.effective_text());
  EXPECT_EQ(again.domain("sph").integer("particles"), 321);
  EXPECT_EQ(again.domain("sph").string("label"), "x y");
  EXPECT_DOUBLE_EQ(again.run().real("end_time"), 1e-4);
  // Without overrides the text is kept verbatim (comments included).
  EXPECT_EQ(parse(base_scene).effective_text(), base_scene);
}

// ---- type switches: `--set T.type=NEW` where the scene gives T another type --------------

namespace {

const std::string kCoupledScene = std::string(PELTON_SOURCE_DIR) + "/share/scenes/shock_tube_coupled.toml";

pelton::Registry& plugin_registry() {
  static pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

/// Info lines of the pelton logger while it is alive.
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

pelton::Scene load_coupled(const std::vector<pelton::Override>& overrides) {
  return pelton::Scene::load(kCoupledScene, overrides, plugin_registry());
}

std::vector<std::string> coupled_errors(const std::vector<pelton::Override>& overrides) {
  try {
    (void)load_coupled(overrides);
  } catch (const pelton::SceneError& e) {
    std::vector<std::string> out;
    for (const auto& d : e.diagnostics()) out.push_back(d.str());
    return out;
  }
  ADD_FAILURE() << "the coupled scene was accepted";
  return {};
}

using Command = pelton_test::CommandResult;
Command pelton_cli(const std::string& args) { return pelton_test::run_pelton(args); }

const std::string kReplaceHint =
    "(--set coupling.interpolator.type=shepard switched coupling.interpolator from 'mls' to 'shepard'; to give it "
    "only keys that 'shepard' takes, replace the whole table: --set 'coupling.interpolator={type=\"shepard\"}')";

}  // namespace

TEST(OverrideTypeSwitch, ShepardOnTheCoupledSceneDropsTheMlsKeysAndSaysSo) {
  const LogCapture log;
  const auto scene = load_coupled(sets({"coupling.interpolator.type=shepard"}));
  const auto interp = scene.coupling().sub("interpolator");
  EXPECT_EQ(interp.type(), "shepard");
  EXPECT_TRUE(interp.keys().empty());
  EXPECT_EQ(scene.effective_text().find("order"), std::string::npos) << scene.effective_text();
  EXPECT_NE(log.str().find("info --set coupling.interpolator.type=shepard: coupling.interpolator switches from 'mls' "
                           "to 'shepard'; dropped the scene's order (given for 'mls')"),
            std::string::npos)
      << log.str();
}

TEST(OverrideTypeSwitch, MlsShepardMlsIsNoSwitchAndKeepsTheScenesOrder) {
  const LogCapture log;
  const auto scene = load_coupled(sets({"coupling.interpolator.type=shepard", "coupling.interpolator.type=mls",
                                        "coupling.interpolator.rcond=1e-6"}));
  const auto interp = scene.coupling().sub("interpolator");
  EXPECT_EQ(interp.type(), "mls");
  EXPECT_EQ(interp.integer("order"), 1);  // the scene's
  EXPECT_DOUBLE_EQ(interp.real("rcond"), 1e-6);
  EXPECT_EQ(log.str().find("switches"), std::string::npos) << log.str();
}

TEST(OverrideTypeSwitch, KeysTheOverridesSetStayWhateverTheirOrder) {
  // Scene: mls, order = 1. Switch to shepard and back, with order = 2 before, between and after.
  for (const auto& list : {sets({"coupling.interpolator.order=2", "coupling.interpolator.type=shepard",
                                 "coupling.interpolator.type=mls"}),
                           sets({"coupling.interpolator.type=shepard", "coupling.interpolator.order=2",
                                 "coupling.interpolator.type=mls"}),
                           sets({"coupling.interpolator.type=shepard", "coupling.interpolator.type=mls",
                                 "coupling.interpolator.order=2"})}) {
    const auto interp = load_coupled(list).coupling().sub("interpolator");
    EXPECT_EQ(interp.type(), "mls");
    EXPECT_EQ(interp.integer("order"), 2);
  }
  // A switch of a domain's kernel keeps an h_over_dx given on the command line, before or
  // after the type, and drops the scene's (1.97 for wendland-c2: cubic-spline's default is 2).
  for (const auto& list : {sets({"domains.sph.kernel.h_over_dx=2.5", "domains.sph.kernel.type=cubic-spline"}),
                           sets({"domains.sph.kernel.type=cubic-spline", "domains.sph.kernel.h_over_dx=2.5"})}) {
    const auto kernel = load_coupled(list).domain("sph").sub("kernel");
    EXPECT_EQ(kernel.type(), "cubic-spline");
    EXPECT_DOUBLE_EQ(kernel.real("h_over_dx"), 2.5);
  }
  const auto kernel = load_coupled(sets({"domains.sph.kernel.type=cubic-spline"})).domain("sph").sub("kernel");
  EXPECT_DOUBLE_EQ(kernel.real("h_over_dx"), 2.0);
}

TEST(OverrideTypeSwitch, AKeyTheNewTypeDoesNotTakeSetExplicitlyIsAnErrorNamingTheTableReplacement) {
  for (const auto& list : {sets({"coupling.interpolator.type=shepard", "coupling.interpolator.order=2"}),
                           sets({"coupling.interpolator.order=2", "coupling.interpolator.type=shepard"})}) {
    EXPECT_EQ(coupled_errors(list),
              std::vector<std::string>{"--set coupling.interpolator.order: error: unknown key "
                                       "coupling.interpolator.order; 'shepard' takes no parameters " +
                                       kReplaceHint});
  }
  // The form the message suggests works.
  const auto scene = load_coupled(sets({R"(coupling.interpolator={type="shepard"})"}));
  EXPECT_EQ(scene.coupling().sub("interpolator").type(), "shepard");
  // Without a switch the message is the plain one.
  EXPECT_EQ(coupled_errors(sets({"coupling.interpolator.oder=2"})),
            std::vector<std::string>{"--set coupling.interpolator.oder: error: unknown key coupling.interpolator.oder; "
                                     "did you mean 'order'? valid: order, rcond"});
}

TEST(OverrideTypeSwitch, VariantsAndStringFormsSwitchToo) {
  // `initial` is a variant: riemann -> uniform drops x0, left and right.
  const auto scene = parse(base_scene, sets({"initial.type=uniform", "initial.rho=1000.0"}));
  EXPECT_EQ(scene.root().sub("initial").type(), "uniform");
  EXPECT_DOUBLE_EQ(scene.root().sub("initial").real("rho"), 1000.0);
  // A component written as a string takes a `.type` override like a table.
  const auto wall = load_coupled(sets({"boundary.xmin.type=wall"}));
  EXPECT_EQ(wall.root().sub("boundary").sub("xmin").type(), "wall");
}

TEST(OverrideTypeSwitch, PeltonCheckAgrees) {
  const auto ok = pelton_cli("check \"" + kCoupledScene + "\" --set coupling.interpolator.type=shepard");
  EXPECT_EQ(ok.code, 0) << ok.out;
  EXPECT_NE(ok.out.find("coupling.interpolator switches from 'mls' to 'shepard'; dropped the scene's order"),
            std::string::npos)
      << ok.out;
  EXPECT_NE(ok.out.find(": ok (2 domains"), std::string::npos) << ok.out;

  const auto back = pelton_cli("check \"" + kCoupledScene +
                               "\" --set coupling.interpolator.type=shepard --set coupling.interpolator.type=mls");
  EXPECT_EQ(back.code, 0) << back.out;
  EXPECT_EQ(back.out.find("switches"), std::string::npos) << back.out;

  const auto bad = pelton_cli("check \"" + kCoupledScene +
                              "\" --set coupling.interpolator.type=shepard --set coupling.interpolator.order=2");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find(kReplaceHint), std::string::npos) << bad.out;

  const auto replaced = pelton_cli("check \"" + kCoupledScene + "\" --set 'coupling.interpolator={type=\"shepard\"}'");
  EXPECT_EQ(replaced.code, 0) << replaced.out;
}

