// --set KEY=VALUE: parsing, value types, application to the scene, and their errors.
#include <gtest/gtest.h>

#include "config_support.hpp"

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
