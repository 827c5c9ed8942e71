// Schema, ParamSpec::describe, Params accessors, defaults and positions.
#include <gtest/gtest.h>

#include <algorithm>

#include "config_support.hpp"
#include "pelton/params.hpp"

namespace {

pelton::Schema every_type() {
  pelton::Schema s;
  s.real("dt", "time step").def(0.5).positive();
  s.integer("n", "count").def(std::int64_t{3}).range(1, 10);
  s.boolean("flag", "a switch").def(true);
  s.string("label", "free text");
  s.choice("mode", {"fast", "exact"}, "how").def(std::string("fast"));
  s.reals("x", "point").length(2, 2).def(std::vector<double>{0.0, 1.0});
  pelton::Schema state;
  state.real("rho", "density").require().positive();
  state.real("u", "velocity").def(0.0);
  s.table("left", state, "left state");
  std::vector<std::pair<std::string, pelton::Schema>> alts;
  alts.emplace_back("plain", pelton::Schema{});
  pelton::Schema fancy;
  fancy.integer("level", "fanciness").def(std::int64_t{1});
  alts.emplace_back("fancy", fancy);
  s.variant("style", alts, "plain", "presentation");
  return s;
}

std::vector<std::string> from_toml_errors(std::string_view text, const pelton::Schema& schema,
                                          pelton::Registry* reg = nullptr) {
  try {
    (void)pelton::Params::from_toml(text, schema, "p.toml", reg);
  } catch (const pelton::SceneError& e) {
    std::vector<std::string> out;
    for (const auto& d : e.diagnostics()) out.push_back(d.str());
    return out;
  }
  ADD_FAILURE() << "accepted: " << text;
  return {};
}

}  // namespace

TEST(Names, CategoriesRoundTrip) {
  for (pelton::Category c : pelton::all_categories) EXPECT_EQ(pelton::category_from_string(pelton::to_string(c)), c);
  EXPECT_FALSE(pelton::category_from_string("riemanns"));
  EXPECT_STREQ(pelton::to_string(pelton::ParamType::real_array), "real array");
}

TEST(Diagnostics, PositionsAndJoinedMessage) {
  EXPECT_EQ((pelton::SourcePos{"a.toml", 3, 7}.str()), "a.toml:3:7");
  EXPECT_EQ((pelton::SourcePos{"--set run.cfl", 0, 0}.str()), "--set run.cfl");
  std::vector<pelton::Diagnostic> diags(2);
  diags[0].pos = {"a.toml", 1, 2};
  diags[0].message = "first";
  diags[1].pos.file = "--set x";
  diags[1].message = "second";
  const pelton::SceneError e(diags);
  EXPECT_STREQ(e.what(), "a.toml:1:2: error: first\n--set x: error: second");
  EXPECT_EQ(e.diagnostics().size(), 2u);
}

TEST(Schema, DescribeGivesTypeDefaultRangeAndDoc) {
  const auto s = every_type();
  EXPECT_EQ(s.find("dt")->describe(), "real (default 0.5; valid > 0): time step");
  EXPECT_EQ(s.find("n")->describe(), "integer (default 3; valid [1, 10]): count");
  EXPECT_EQ(s.find("mode")->describe(), "choice (default 'fast'; one of fast, exact): how");
  EXPECT_EQ(s.find("x")->describe(), "real array (default [0.0, 1.0]; 2 entries): point");
  EXPECT_EQ(s.find("label")->describe(), "string: free text");
  EXPECT_EQ(s.find("style")->describe(), "component (default 'plain'; type one of plain, fancy): presentation");
  pelton::Schema c;
  c.component("kernel", pelton::Category::kernel, "wendland-c2", "smoothing kernel");
  c.real("t", "end").require().positive();
  EXPECT_EQ(c.find("kernel")->describe(), "kernel component (default 'wendland-c2'): smoothing kernel");
  EXPECT_EQ(c.find("t")->describe(), "real (required; valid > 0): end");
  EXPECT_THROW(c.real("t", "again"), std::logic_error);  // a name declared twice
  EXPECT_EQ(c.find("missing"), nullptr);
}

TEST(Params, FromTomlFillsDefaultsAndReadsEveryType) {
  const auto p = pelton::Params::from_toml("n = 7\nlabel = 'hi'\nx = [2, 3.5]\nleft = { rho = 1000 }\n"
                                           "style = { type = 'fancy' }\n",
                                           every_type(), "p.toml");
  EXPECT_DOUBLE_EQ(p.real("dt"), 0.5);
  EXPECT_EQ(p.integer("n"), 7);
  EXPECT_DOUBLE_EQ(p.real("n"), 7.0);  // real() accepts integers
  EXPECT_TRUE(p.boolean("flag"));
  EXPECT_EQ(p.string("label"), "hi");
  EXPECT_EQ(p.string("mode"), "fast");
  EXPECT_EQ(p.reals("x"), (std::vector<double>{2.0, 3.5}));
  EXPECT_DOUBLE_EQ(p.sub("left").real("rho"), 1000.0);  // an integer given for a real
  EXPECT_DOUBLE_EQ(p.sub("left").real("u"), 0.0);
  EXPECT_EQ(p.sub("left").path(), "left");
  EXPECT_EQ(p.sub("style").type(), "fancy");
  EXPECT_EQ(p.sub("style").integer("level"), 1);
  EXPECT_EQ(p.keys(), (std::vector<std::string>{"dt", "n", "flag", "label", "mode", "x", "left", "style"}));
}

TEST(Params, OptionalKeyWithoutDefaultIsAbsent) {
  const auto p = pelton::Params::from_toml("left = { rho = 1.0 }", every_type(), "p.toml");
  EXPECT_FALSE(p.has("label"));
  EXPECT_TRUE(p.has("dt"));
  EXPECT_THROW((void)p.string("label"), std::out_of_range);
}

TEST(Params, AccessorsRejectTheWrongTypeAndUnknownKeys) {
  const auto p = pelton::Params::from_toml("left = { rho = 1.0 }", every_type(), "p.toml");
  EXPECT_THROW((void)p.integer("dt"), std::logic_error);
  EXPECT_THROW((void)p.string("n"), std::logic_error);
  EXPECT_THROW((void)p.sub("dt"), std::logic_error);
  EXPECT_THROW((void)p.real("nope"), std::out_of_range);
  EXPECT_THROW((void)p.sub("nope"), std::out_of_range);
  const pelton::Params empty;
  EXPECT_FALSE(empty.has("x"));
  EXPECT_TRUE(empty.keys().empty());
}

TEST(Params, PositionsPointAtValuesAndDefaultsAtTheirTable) {
  const auto p = pelton::Params::from_toml("n = 4\n[left]\nrho =   2.0\n", every_type(), "p.toml");
  EXPECT_EQ(p.pos("n").str(), "p.toml:1:5");
  EXPECT_EQ(p.sub("left").pos("rho").str(), "p.toml:3:9");
  EXPECT_EQ(p.sub("left").pos("u").str(), "p.toml:2:1");  // defaulted: the table's position
  EXPECT_EQ(p.sub("left").pos().str(), "p.toml:2:1");
  const auto d = p.sub("left").diag("rho", "too light");
  EXPECT_EQ(d.str(), "p.toml:3:9: error: too light");
  try {
    p.fail("n", "n must be even");
    FAIL() << "fail() returned";
  } catch (const pelton::SceneError& e) {
    EXPECT_STREQ(e.what(), "p.toml:1:5: error: n must be even");
  }
}

TEST(Params, FromTomlReportsEveryProblem) {
  EXPECT_EQ(from_toml_errors("dt = -1\nn = 2.5\nflag = 'yes'\nmode = 'exakt'\nx = [1, 'a', 3]\nextra = 1\n"
                             "style = 'fancyy'\n",
                             every_type()),
            (std::vector<std::string>{
                "p.toml:1:1: error: missing required key left.rho (real: density)",
                "p.toml:1:6: error: dt = -1 is out of range; valid: > 0",
                "p.toml:2:5: error: n: expected an integer, got float 2.5",
                "p.toml:3:8: error: flag: expected a boolean, got string 'yes'",
                "p.toml:4:8: error: invalid choice 'exakt' for mode; did you mean 'exact'? valid: fast, exact",
                "p.toml:5:5: error: x has 3 entries; expected 2 entries",
                "p.toml:5:9: error: x[1]: expected a real, got string 'a'",
                "p.toml:6:1: error: unknown key extra; valid: dt, flag, label, left, mode, n, style, x",
                "p.toml:7:9: error: unknown type 'fancyy' for style; did you mean 'fancy'? valid: plain, fancy",
            }));
}

TEST(Params, SyntaxErrorIsPositioned) {
  const auto e = from_toml_errors("a = 1\nb = [1,\n", every_type());
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].rfind("p.toml:2:", 0), 0u) << e[0];
  EXPECT_NE(e[0].find("error: TOML syntax error: "), std::string::npos) << e[0];
}

TEST(Params, ComponentsNeedARegistry) {
  pelton::Schema s;
  s.component("riemann", pelton::Category::riemann, "test-riemann", "solver");
  EXPECT_EQ(from_toml_errors("riemann = 'test-hll'", s),
            std::vector<std::string>{"p.toml:1:11: error: riemann: riemann solver components need a plugin registry here"});
  const auto p = pelton::Params::from_toml("riemann = { damping = 0.25 }", s, "p.toml", &config_test::fixture_registry());
  EXPECT_EQ(p.sub("riemann").type(), "test-riemann");  // the default type
  EXPECT_DOUBLE_EQ(p.sub("riemann").real("damping"), 0.25);
}

TEST(Params, DefaultsOfASchema) {
  pelton::Schema s;
  s.real("damping", "d").def(1);  // an integer default for a real parameter
  s.choice("mode", {"a", "b"}, "m").def(std::string("b"));
  const auto p = pelton::Params::defaults(s, "test-riemann");
  EXPECT_EQ(p.type(), "test-riemann");
  EXPECT_DOUBLE_EQ(p.real("damping"), 1.0);
  EXPECT_EQ(p.string("mode"), "b");
  s.real("x0", "position").require();
  EXPECT_THROW((void)pelton::Params::defaults(s, "t"), pelton::SceneError);
}

TEST(Params, DefaultsOfARegisteredComponentCreateIt) {
  auto& reg = config_test::fixture_registry();
  const auto& info = reg.info(pelton::Category::riemann, "test-riemann");
  const pelton::Context ctx;
  auto solver = reg.create<pelton::RiemannSolver>(pelton::Params::defaults(info.schema, "test-riemann"), ctx);
  ASSERT_TRUE(solver);
  // Equal states: the flux is the physical flux whatever the dissipation.
  double rho = 1000.0, u = 2.0, s = 0.0, m = 0, mom = 0;
  const pelton::RiemannBatch b{1, &rho, &u, &rho, &u, &s, &m, &mom};
  ASSERT_TRUE(solver->solve(b).ok());
  EXPECT_DOUBLE_EQ(m, 2000.0);
  EXPECT_NEAR(mom, 4000.0, 1e-9);
}

TEST(Params, OptionalComponentWithoutDefaultMayBeOmitted) {
  pelton::Schema s;
  s.component("limiter_kernel", pelton::Category::kernel, "", "optional kernel");
  pelton::Schema inner;
  inner.real("a", "a").def(1.0);
  s.table("needed", inner, "a table that must be written").require();
  auto& reg = config_test::fixture_registry();
  const auto p = pelton::Params::from_toml("needed = {}", s, "p.toml", &reg);
  EXPECT_FALSE(p.has("limiter_kernel"));
  EXPECT_DOUBLE_EQ(p.sub("needed").real("a"), 1.0);
  const auto given = pelton::Params::from_toml("needed = {}\nlimiter_kernel = 'test-kernel'", s, "p.toml", &reg);
  EXPECT_EQ(given.sub("limiter_kernel").type(), "test-kernel");
  EXPECT_EQ(from_toml_errors("", s, &reg),
            std::vector<std::string>{"p.toml:1:1: error: missing required key needed (table: a table that must be written)"});
}

namespace {
pelton::Schema block_schema() {
  pelton::Schema s;
  s.reals("cells", "cells per axis").scalar_or_array().integers().length(1, 3).at_least(1).def(std::int64_t{4});
  pelton::Schema box;
  box.reals("lower", "lower corner").length(2, 2).require();
  box.reals("upper", "upper corner").length(2, 2).require();
  s.reals("region", "[lo, hi] or { lower, upper }").length(2, 2).or_table(box);
  return s;
}
/// The single error of `text`, which must contain `what`.
void expect_one_error(std::string_view text, std::string_view what) {
  const auto errors = from_toml_errors(text, block_schema());
  ASSERT_EQ(errors.size(), 1u) << text;
  EXPECT_NE(errors[0].find(what), std::string::npos) << errors[0];
}
}  // namespace

TEST(ScalarOrArray, ABareNumberReadsAsOneEntryAndKeepsItsType) {
  const auto p = pelton::Params::from_toml("cells = 100", block_schema(), "p.toml");
  EXPECT_FALSE(p.is_array("cells"));
  EXPECT_EQ(p.integer("cells"), 100);
  EXPECT_EQ(p.reals("cells"), std::vector<double>{100.0});
  const auto q = pelton::Params::from_toml("cells = [100, 50]", block_schema(), "p.toml");
  EXPECT_TRUE(q.is_array("cells"));
  EXPECT_EQ(q.reals("cells"), (std::vector<double>{100.0, 50.0}));
  const auto d = pelton::Params::from_toml("", block_schema(), "p.toml");
  EXPECT_EQ(d.integer("cells"), 4);
}

TEST(ScalarOrArray, IntegralEntriesRangeAndLengthAreCheckedInBothForms) {
  expect_one_error("cells = 2.5", "p.toml:1:9: error: cells = 2.5: expected an integer");
  expect_one_error("cells = [10, 2.5]", "cells[1] = 2.5: expected an integer");
  expect_one_error("cells = 0", "out of range");
  expect_one_error("cells = [1, 2, 3, 4]", "has 4 entries; expected 1 to 3 entries");
  expect_one_error("cells = 'many'", "expected an integer or an array of integers, got string");
}

TEST(OrTable, TheTableFormIsValidatedAgainstItsSchemaAndReadWithSub) {
  const auto p = pelton::Params::from_toml("region = { lower = [0, 0], upper = [1, 2] }", block_schema(), "p.toml");
  ASSERT_TRUE(p.is_table("region"));
  EXPECT_FALSE(p.is_array("region"));
  EXPECT_EQ(p.sub("region").reals("upper"), (std::vector<double>{1.0, 2.0}));
  const auto q = pelton::Params::from_toml("region = [0.25, 0.75]", block_schema(), "p.toml");
  EXPECT_FALSE(q.is_table("region"));
  EXPECT_EQ(q.reals("region"), (std::vector<double>{0.25, 0.75}));
  const auto typo = from_toml_errors("region = { lower = [0, 0], uppr = [1, 2] }", block_schema());
  EXPECT_TRUE(std::any_of(typo.begin(), typo.end(), [](const std::string& e) { return e.find("region.uppr") != e.npos; }));
  expect_one_error("region = 'x'", "expected an array of reals or a table");
  const pelton::Schema schema = block_schema();
  const pelton::ParamSpec* r = schema.find("region");
  EXPECT_NE(r->describe().find("real array or table { lower, upper }"), std::string::npos) << r->describe();
}

// ---- arrays of tables (Schema::tables) ------------------------------------------------------

namespace {
pelton::Schema probes_schema() {
  pelton::Schema probe;
  probe.string("name", "probe name").require();
  probe.reals("x", "position").length(1, 3).def(std::vector<double>{0.0});
  probe.integer("every", "sampling interval in steps").def(std::int64_t{1}).at_least(1);
  pelton::Schema output;
  output.tables("probes", probe, "sampling points").length(0, 3);
  pelton::Schema s;
  s.table("output", output, "what a run writes");
  pelton::Schema box;
  box.reals("lower", "lower corner").length(2, 2).require();
  box.reals("upper", "upper corner").length(2, 2).require();
  s.tables("fluid", box, "boxes filled with fluid");
  return s;
}
std::vector<std::string> probe_errors(std::string_view text) { return from_toml_errors(text, probes_schema()); }
}  // namespace

TEST(TableArray, NameAndDescribeShowTheEntriesKeys) {
  EXPECT_STREQ(pelton::to_string(pelton::ParamType::table_array), "array of tables");
  const pelton::Schema s = probes_schema();
  const pelton::ParamSpec* probes = s.find("output")->nested->find("probes");
  ASSERT_NE(probes, nullptr);
  EXPECT_EQ(probes->type, pelton::ParamType::table_array);
  EXPECT_EQ(probes->describe(),
            "array of tables { name (string, required), x (real array), every (integer) } (0 to 3 entries): "
            "sampling points");
  EXPECT_EQ(s.find("fluid")->describe(),
            "array of tables { lower (real array, required), upper (real array, required) }: boxes filled with fluid");
}

TEST(TableArray, BothTomlFormsValidateToTheSameValues) {
  const auto headers = pelton::Params::from_toml(
      "[[fluid]]\nlower = [0, 0]\nupper = [1, 2]\n[[fluid]]\nlower = [1, 0]\nupper = [2, 2.5]\n", probes_schema(),
      "p.toml");
  const auto inline_form = pelton::Params::from_toml(
      "fluid = [ { lower = [0, 0], upper = [1, 2] }, { lower = [1, 0], upper = [2, 2.5] } ]\n", probes_schema(),
      "p.toml");
  for (const pelton::Params& p : {headers, inline_form}) {
    ASSERT_TRUE(p.has("fluid"));
    EXPECT_TRUE(p.is_array("fluid"));
    const std::vector<pelton::Params> boxes = p.tables("fluid");
    ASSERT_EQ(boxes.size(), 2u);
    EXPECT_EQ(boxes[0].reals("lower"), (std::vector<double>{0.0, 0.0}));
    EXPECT_EQ(boxes[0].reals("upper"), (std::vector<double>{1.0, 2.0}));
    EXPECT_EQ(boxes[1].reals("lower"), (std::vector<double>{1.0, 0.0}));
    EXPECT_EQ(boxes[1].reals("upper"), (std::vector<double>{2.0, 2.5}));
    EXPECT_EQ(boxes[0].path(), "fluid[0]");
    EXPECT_EQ(boxes[1].path(), "fluid[1]");
  }
  EXPECT_EQ(headers.keys(), inline_form.keys());
}

TEST(TableArray, DefaultsAreFilledPerEntry) {
  const auto p = pelton::Params::from_toml(
      "[output]\n[[output.probes]]\nname = 'a'\n[[output.probes]]\nname = 'b'\nx = [0.5]\nevery = 10\n",
      probes_schema(), "p.toml");
  const auto probes = p.sub("output").tables("probes");
  ASSERT_EQ(probes.size(), 2u);
  EXPECT_EQ(probes[0].string("name"), "a");
  EXPECT_EQ(probes[0].reals("x"), std::vector<double>{0.0});
  EXPECT_EQ(probes[0].integer("every"), 1);
  EXPECT_EQ(probes[0].keys(), (std::vector<std::string>{"name", "x", "every"}));
  EXPECT_EQ(probes[1].string("name"), "b");
  EXPECT_EQ(probes[1].reals("x"), std::vector<double>{0.5});
  EXPECT_EQ(probes[1].integer("every"), 10);
  EXPECT_EQ(probes[0].path(), "output.probes[0]");
  EXPECT_EQ(probes[1].path(), "output.probes[1]");
}

TEST(TableArray, AnAbsentKeyGivesAnEmptyList) {
  const auto p = pelton::Params::from_toml("", probes_schema(), "p.toml");
  EXPECT_TRUE(p.has("fluid"));
  EXPECT_TRUE(p.tables("fluid").empty());
  EXPECT_TRUE(p.sub("output").has("probes"));
  EXPECT_TRUE(p.sub("output").tables("probes").empty());
  const auto q = pelton::Params::from_toml("fluid = []", probes_schema(), "p.toml");
  EXPECT_TRUE(q.tables("fluid").empty());
  const auto d = pelton::Params::defaults(probes_schema());
  EXPECT_TRUE(d.tables("fluid").empty());
  pelton::Schema with_default;
  with_default.tables("boxes", pelton::Schema{}, "boxes").def(std::int64_t{1});  // a schema bug
  EXPECT_THROW((void)pelton::Params::defaults(with_default), std::logic_error);
}

TEST(TableArray, AccessorsRejectOtherTypes) {
  const auto p = pelton::Params::from_toml("[[fluid]]\nlower = [0, 0]\nupper = [1, 1]\n", probes_schema(), "p.toml");
  EXPECT_THROW((void)p.tables("output"), std::logic_error);  // a table, not an array of tables
  EXPECT_THROW((void)p.sub("fluid"), std::logic_error);
  EXPECT_THROW((void)p.tables("nope"), std::out_of_range);
  EXPECT_FALSE(p.is_table("fluid"));
}

TEST(TableArray, UnknownKeyInAnEntryIsReportedWithItsIndexAndLine) {
  EXPECT_EQ(probe_errors("[output]\n[[output.probes]]\nname = 'a'\n\n[[output.probes]]\nnam = 'b'\n"),
            (std::vector<std::string>{
                "p.toml:5:1: error: missing required key output.probes[1].name (string: probe name)",
                "p.toml:6:1: error: unknown key output.probes[1].nam; did you mean 'name'? valid: every, name, x",
            }));
  EXPECT_EQ(probe_errors("fluid = [ { lower = [0, 0], upper = [1, 2] },\n"
                         "          { lower = [0, 0], uper = [1, 2] } ]\n"),
            (std::vector<std::string>{
                "p.toml:2:11: error: missing required key fluid[1].upper (real array: upper corner)",
                "p.toml:2:29: error: unknown key fluid[1].uper; did you mean 'upper'? valid: lower, upper",
            }));
}

TEST(TableArray, EntriesValuesAreCheckedAgainstTheEntrySchema) {
  EXPECT_EQ(probe_errors("[[output.probes]]\nname = 'a'\nevery = 0\nx = [1, 2, 3, 4]\n"),
            (std::vector<std::string>{
                "p.toml:3:9: error: output.probes[0].every = 0 is out of range; valid: >= 1",
                "p.toml:4:5: error: output.probes[0].x has 4 entries; expected 1 to 3 entries",
            }));
}

TEST(TableArray, WrongTypesArePositionedErrors) {
  EXPECT_EQ(probe_errors("fluid = 3\n"),
            std::vector<std::string>{"p.toml:1:9: error: fluid: expected an array of tables, got integer 3"});
  EXPECT_EQ(probe_errors("fluid = [1, 2]\n"),
            std::vector<std::string>{"p.toml:1:9: error: fluid: expected an array of tables, got array [1, 2]"});
  EXPECT_EQ(probe_errors("fluid = { lower = [0, 0], upper = [1, 1] }\n"),
            std::vector<std::string>{"p.toml:1:9: error: fluid: expected an array of tables, got table"});
  EXPECT_EQ(probe_errors("fluid = [ { lower = [0, 0], upper = [1, 1] }, 'box' ]\n"),
            std::vector<std::string>{"p.toml:1:47: error: fluid[1]: expected a table (an entry of the array of tables "
                                     "fluid), got string 'box'"});
}

TEST(TableArray, EntryCountOutsideTheLengthIsAPositionedError) {
  EXPECT_EQ(probe_errors("[output]\nprobes = [{ name = 'a' }, { name = 'b' }, { name = 'c' }, { name = 'd' }]\n"),
            std::vector<std::string>{"p.toml:2:10: error: output.probes has 4 entries; expected 0 to 3 entries"});
  pelton::Schema box;
  box.real("a", "a").def(0.0);
  pelton::Schema s;
  s.tables("boxes", box, "at least one").length(1, SIZE_MAX);
  s.tables("needed", box, "required").require();
  EXPECT_EQ(from_toml_errors("boxes = []\nneeded = [{}]\n", s),
            std::vector<std::string>{"p.toml:1:9: error: boxes has 0 entries; expected at least 1 entry"});
  EXPECT_EQ(from_toml_errors("", s), std::vector<std::string>{
                                         "p.toml:1:1: error: missing required key needed (array of tables: required)"});
  // An absent optional key is the empty list, whatever length() says.
  const auto p = pelton::Params::from_toml("needed = [{}, { a = 2 }]", s, "p.toml");
  EXPECT_TRUE(p.tables("boxes").empty());
  EXPECT_DOUBLE_EQ(p.tables("needed")[1].real("a"), 2.0);
}

TEST(TableArray, EntriesArePositionedThroughDiag) {
  const auto p = pelton::Params::from_toml(
      "[output]\n[[output.probes]]\nname = 'a'\n\n[[output.probes]]\nname =  'b'\n", probes_schema(), "p.toml");
  const auto probes = p.sub("output").tables("probes");
  ASSERT_EQ(probes.size(), 2u);
  EXPECT_EQ(probes[0].pos().str(), "p.toml:2:1");
  EXPECT_EQ(probes[1].pos().str(), "p.toml:5:1");
  EXPECT_EQ(probes[1].pos("name").str(), "p.toml:6:9");
  EXPECT_EQ(probes[1].pos("every").str(), "p.toml:5:1");  // defaulted: the entry's position
  EXPECT_EQ(probes[1].diag("name", "duplicate probe name").str(), "p.toml:6:9: error: duplicate probe name");
  EXPECT_EQ(probes[0].diag({}, "probe outside the domain").str(), "p.toml:2:1: error: probe outside the domain");
  try {
    probes[1].fail("name", "bad");
    FAIL() << "fail() returned";
  } catch (const pelton::SceneError& e) {
    EXPECT_STREQ(e.what(), "p.toml:6:9: error: bad");
  }
  const auto q = pelton::Params::from_toml(
      "fluid = [ { lower = [0, 0], upper = [1, 2] },\n  { lower = [1, 0], upper = [2, 2] } ]\n", probes_schema(),
      "p.toml");
  EXPECT_EQ(q.tables("fluid")[1].pos().str(), "p.toml:2:3");
  EXPECT_EQ(q.tables("fluid")[1].diag("upper", "x").str(), "p.toml:2:29: error: x");
}

TEST(TableArray, OverridesCannotReachIntoAnEntryAndSaySo) {
  // `--set KEY.NAME=VALUE` where the scene writes KEY as an array of tables: the override
  // passes through a value that is not a table (scene.cpp, apply_override).
  const auto through = config_test::errors(config_test::base_scene + "\n[[extra]]\nname = 'a'\n",
                                           config_test::sets({"extra.name=x"}));
  EXPECT_TRUE(std::any_of(through.begin(), through.end(), [](const std::string& e) {
    return e == "--set extra.name: error: cannot set extra.name: extra is array [{ ... }], not a table";
  })) << ::testing::PrintToString(through);
  // An index in the key is not a bare key: refused when the override is parsed.
  EXPECT_THROW((void)pelton::parse_override("output.probes[0].name=x"), pelton::SceneError);
  // Where the scene has no such key, the override creates a table; the validator says
  // that an entry cannot be set and how to give the whole array instead.
  try {
    (void)pelton::Params::from_toml("[output]\nprobes = { name = 'x' }\n", probes_schema(), "--set output.probes.name");
    ADD_FAILURE() << "accepted";
  } catch (const pelton::SceneError& e) {
    ASSERT_EQ(e.diagnostics().size(), 1u);
    EXPECT_EQ(e.diagnostics()[0].str(),
              "--set output.probes.name: error: output.probes: expected an array of tables, got table; --set cannot "
              "set a key of one entry of an array of tables: give the whole array instead, e.g. --set "
              "'output.probes=[{ ... }, { ... }]'");
  }
  // The whole array as one override value is accepted.
  const auto whole = pelton::Params::from_toml("[output]\nprobes = [{ name = 'x' }, { name = 'y', every = 2 }]\n",
                                               probes_schema(), "--set output.probes");
  EXPECT_EQ(whole.sub("output").tables("probes")[1].integer("every"), 2);
  EXPECT_EQ(whole.sub("output").tables("probes")[1].pos().str(), "--set output.probes");
}
