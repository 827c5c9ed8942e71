#pragma once
// Parameter schemas and validated parameter sets.
//
// Every component declares a Schema: the single source of its validation, its defaults
// and its documentation (`pelton plugins NAME` prints it). The scene loader validates the
// whole scene against the schemas before anything runs; components then read their
// values through Params, which always holds a value (explicit or default) for every
// declared key and remembers where each value came from, so that a later semantic check
// can still report `scene.toml:LINE:COL: error: ...`.
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "pelton/types.hpp"

namespace pelton {

class Schema;
class Registry;

enum class Category { solver, kernel, riemann, interpolator };
inline constexpr Category all_categories[] = {Category::solver, Category::kernel,
                                              Category::riemann, Category::interpolator};
[[nodiscard]] const char* to_string(Category c);
[[nodiscard]] std::optional<Category> category_from_string(std::string_view s);

/// Where a value came from: a scene file position, or a command-line override.
struct SourcePos {
  std::string file;  ///< scene path; "--set KEY" for an override's value, "--set" for a malformed override
  int line = 0;      ///< 1-based; 0 = unknown
  int column = 0;
  [[nodiscard]] std::string str() const;  ///< "file:line:col" (or "file" when unknown)
};

struct Diagnostic {
  SourcePos pos;
  std::string message;  ///< without the "error: " prefix
  /// "file:line:col: error: message", with control, bidi and invalid UTF-8 characters
  /// escaped (escape_user, pelton/user_input.hpp): user text is quoted in both parts.
  [[nodiscard]] std::string str() const;
};

/// A list of scene problems. Thrown as a whole so that every problem is reported at once.
class SceneError : public std::runtime_error {
 public:
  explicit SceneError(std::vector<Diagnostic> diags);
  [[nodiscard]] const std::vector<Diagnostic>& diagnostics() const { return diags_; }

 private:
  std::vector<Diagnostic> diags_;
};

/// `table_array` is an array of tables with a fixed schema per entry (Schema::tables).
enum class ParamType { real, integer, boolean, string, choice, real_array, component, table, table_array };
[[nodiscard]] const char* to_string(ParamType t);

using ParamValue = std::variant<Real, std::int64_t, bool, std::string, std::vector<Real>>;

/// One declared parameter. Built with the chainable setters of Schema.
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::real;
  std::string doc;
  bool required = false;
  std::optional<ParamValue> default_value;
  std::optional<Real> min, max;      ///< inclusive bounds (numbers and array entries)
  bool min_exclusive = false;        ///< strict lower bound (e.g. densities > 0)
  std::vector<std::string> choices;  ///< for ParamType::choice
  std::size_t min_length = 0, max_length = SIZE_MAX;  ///< entries, for real_array and table_array
  Category category = Category::kernel;  ///< for ParamType::component
  std::string default_type;              ///< component used when the key is absent
  /// For ParamType::table: the nested table's schema; for ParamType::table_array: the
  /// schema of every entry. For ParamType::component with
  /// local alternatives (core tables such as `initial`): type name -> schema, used
  /// instead of the registry.
  std::shared_ptr<const Schema> nested;
  std::shared_ptr<const std::vector<std::pair<std::string, Schema>>> alternatives;
  /// For ParamType::real_array: a bare number is accepted too (kept as given; Params::reals
  /// returns it as one entry), e.g. `cells = 100` or `cells = [100, 50]`.
  bool scalar_ok = false;
  /// For ParamType::real_array: every entry (and a bare number) must be an integer.
  bool integral = false;
  /// For ParamType::real_array: a table validated against this schema is accepted too,
  /// e.g. `region = [0.4, 0.6]` (1D) or `region = { lower = [...], upper = [...] }`.
  std::shared_ptr<const Schema> table_form;

  ParamSpec& def(ParamValue v) { default_value = std::move(v); return *this; }
  ParamSpec& require() { required = true; return *this; }
  ParamSpec& range(Real lo, Real hi) { min = lo; max = hi; return *this; }
  ParamSpec& at_least(Real lo) { min = lo; return *this; }
  ParamSpec& positive() { min = 0.0; min_exclusive = true; return *this; }
  ParamSpec& length(std::size_t lo, std::size_t hi) { min_length = lo; max_length = hi; return *this; }
  ParamSpec& scalar_or_array() { scalar_ok = true; return *this; }
  ParamSpec& integers() { integral = true; return *this; }
  ParamSpec& or_table(Schema form);
  [[nodiscard]] std::string describe() const;  ///< one line: type, default, range/choices, doc
};

/// Ordered list of parameters of one component (or of a scene section).
class Schema {
 public:
  ParamSpec& real(std::string name, std::string doc);
  ParamSpec& integer(std::string name, std::string doc);
  ParamSpec& boolean(std::string name, std::string doc);
  ParamSpec& string(std::string name, std::string doc);
  ParamSpec& choice(std::string name, std::vector<std::string> choices, std::string doc);
  ParamSpec& reals(std::string name, std::string doc);
  /// A nested component: a table `{ type = "NAME", ... }` (or just the string "NAME")
  /// whose remaining keys are validated against that component's schema.
  ParamSpec& component(std::string name, Category c, std::string default_type, std::string doc);
  /// A nested table with a fixed schema (e.g. `left = { rho = 1100.0, u = 0.0 }`).
  ParamSpec& table(std::string name, Schema nested, std::string doc);
  /// An array of tables, each entry validated against `nested` (defaults filled per entry),
  /// written either as TOML's array-of-tables syntax or as an inline array of inline tables:
  ///
  ///     [[output.probes]]        # one entry per header
  ///     name = "a"
  ///     [[output.probes]]
  ///     name = "b"
  ///
  ///     probes = [ { name = "a" }, { name = "b" } ]   # the same, inline (in [output])
  ///
  /// `.length(lo, hi)` bounds the number of entries of a written array; `.require()` makes
  /// the key mandatory. An absent optional key is the empty list (whatever length() says):
  /// has() is then true and Params::tables() returns no entries. No default can be declared.
  /// Entries are named `KEY[0]`, `KEY[1]`, ... (0-based) in paths and diagnostics.
  ParamSpec& tables(std::string name, Schema nested, std::string doc);
  /// A table `{ type = "ALT", ... }` whose keys are validated against the alternative's schema.
  ParamSpec& variant(std::string name, std::vector<std::pair<std::string, Schema>> alternatives,
                     std::string default_type, std::string doc);

  [[nodiscard]] const std::vector<ParamSpec>& specs() const { return specs_; }
  [[nodiscard]] const ParamSpec* find(std::string_view name) const;

 private:
  ParamSpec& add(std::string name, ParamType t, std::string doc);
  std::vector<ParamSpec> specs_;
};

/// Validated parameters of one component or scene table. Cheap to copy (shared).
/// Every key declared in the schema has a value (defaults are filled in by the validator).
class Params {
 public:
  struct Impl;
  Params();
  explicit Params(std::shared_ptr<const Impl> impl);

  [[nodiscard]] bool has(std::string_view key) const;
  /// `key` was written in the scene (or set by an override), not filled in by its default.
  [[nodiscard]] bool given(std::string_view key) const;
  [[nodiscard]] Real real(std::string_view key) const;  ///< integers are accepted too
  [[nodiscard]] std::int64_t integer(std::string_view key) const;
  [[nodiscard]] bool boolean(std::string_view key) const;
  [[nodiscard]] std::string string(std::string_view key) const;
  /// An array of numbers; a bare number (ParamSpec::scalar_or_array) as one entry.
  [[nodiscard]] std::vector<Real> reals(std::string_view key) const;
  /// The value of `key` is an array (not a bare number, not a table).
  [[nodiscard]] bool is_array(std::string_view key) const;
  /// The value of `key` was given as a table (ParamSpec::or_table); read it with sub(key).
  [[nodiscard]] bool is_table(std::string_view key) const;
  /// Nested table (a component's parameters, or a sub-table such as `left`).
  [[nodiscard]] Params sub(std::string_view key) const;
  /// The entries of an array of tables (Schema::tables), in order; empty when the key was
  /// absent. Entry k has path() "PATH.KEY[k]" and pos() where the entry was written (its
  /// `[[...]]` header or its `{`), so diag()/fail() on it are positioned like any table.
  /// Throws std::logic_error if `key` is not an array of tables, std::out_of_range if absent.
  [[nodiscard]] std::vector<Params> tables(std::string_view key) const;
  /// For a component value: the component name (its `type`).
  [[nodiscard]] std::string type() const;
  [[nodiscard]] std::vector<std::string> keys() const;
  [[nodiscard]] std::string path() const;  ///< dotted path of this table, e.g. "domains.sph.kernel"
  [[nodiscard]] SourcePos pos(std::string_view key = {}) const;  ///< where key (or this table) was given
  /// A positioned diagnostic for `key` (or the table itself), for checks a schema cannot express.
  [[nodiscard]] Diagnostic diag(std::string_view key, std::string message) const;
  /// Throws SceneError with diag(key, message).
  [[noreturn]] void fail(std::string_view key, std::string message) const;

  /// Validates TOML text against `schema` and fills defaults. Nested components are
  /// validated against their own schemas through `registry` (loading their plugins);
  /// without a registry they are not allowed. Throws SceneError. For tests and for
  /// conformance checks outside a scene.
  static Params from_toml(std::string_view toml_text, const Schema& schema,
                          std::string_view name = "<params>", Registry* registry = nullptr);
  /// All defaults of `schema` (throws SceneError if a key is required).
  static Params defaults(const Schema& schema, std::string_view type_name = {});

  [[nodiscard]] const Impl& impl() const { return *impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
};

}  // namespace pelton
