#pragma once
// Private to the core: validation of a toml++ tree against a Schema.
//
// The validator never stops at the first problem: every diagnostic is appended to the
// caller's list, invalid values are replaced by their default (or a neutral placeholder)
// so that validation can continue, and the caller throws one SceneError at the end.
#include <toml++/toml.h>

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "params_impl.hpp"
#include "pelton/domain.hpp"
#include "pelton/params.hpp"

namespace pelton {
class Registry;
}

namespace pelton::detail {

// ---- message helpers (shared with the scene loader) -----------------------------------

/// Optimal-string-alignment distance (adjacent transpositions count 1), case-insensitive.
std::size_t edit_distance(std::string_view a, std::string_view b);
/// The closest candidate if it is a plausible misspelling of `word`.
std::optional<std::string> closest(std::string_view word, const std::vector<std::string>& candidates);
/// "; did you mean 'x'? valid: a, b, c" (the first part only when a candidate is close).
std::string suggest(std::string_view word, const std::vector<std::string>& valid);
std::string join(const std::vector<std::string>& items, std::string_view sep = ", ");
std::string join_path(std::string_view base, std::string_view key);
/// A real as TOML writes it (9.0, 0.25, 1e-05).
std::string format_real(Real v);
/// Short rendering of a value for messages: 'text', 3, 2.5, true, [1, 2].
std::string format_node(const toml::node& n);
/// "string 'abc'", "integer 3", "table", ...
std::string describe_node(const toml::node& n);
/// "[1, 4]", "(0, 2]", "> 0", ">= 1", "<= 5", or "" without bounds.
std::string range_text(const ParamSpec& spec);
/// "riemann solver", "kernel", "solver", "interpolator".
const char* category_noun(Category c);

// ---- the validator ----------------------------------------------------------------------

class Validator {
 public:
  /// `registry` may be null (component values are then errors). Component checks run
  /// only with a `context`.
  Validator(Registry* registry, const Context* context, std::vector<Diagnostic>& diags)
      : registry_(registry), context_(context), diags_(diags) {}

  void set_context(const Context* context) { context_ = context; }

  /// Validates `in` (null: the table is absent) against `schema`. `skip_key` is the key
  /// that selected the component (`type`, `solver`), not part of the schema.
  std::shared_ptr<Params::Impl> table(const toml::table* in, const Schema& schema, std::string path,
                                      SourcePos pos, std::string type = {},
                                      std::string_view skip_key = {});

  /// A component value `{ type = "NAME", ... }` or "NAME" (null: absent), resolved through
  /// the registry. `type_key` names the selecting key ("type"; "solver" for domains).
  std::shared_ptr<Params::Impl> component(const toml::node* node, Category c,
                                          const std::string& default_type, std::string path,
                                          SourcePos pos, std::string_view type_key = "type");

  /// A value with local alternatives (ParamSpec::alternatives), same forms as a component.
  std::shared_ptr<Params::Impl> variant(const toml::node* node, const ParamSpec& spec,
                                        std::string path, SourcePos pos);

  /// An empty table standing in for an invalid one, so that validation can go on.
  static std::shared_ptr<Params::Impl> placeholder(std::string path, SourcePos pos, std::string type);

  void error(SourcePos pos, std::string message) { diags_.push_back({std::move(pos), std::move(message)}); }
  [[nodiscard]] std::size_t error_count() const { return diags_.size(); }

 private:
  /// Selects the alternative of a component or variant value: its name and where it was given.
  struct Selection {
    bool ok = false;
    std::string name;
    std::string where;  ///< dotted path naming the selection, for messages
    SourcePos pos;
    const toml::table* params = nullptr;
  };
  Selection select(const toml::node* node, const std::string& default_type, const std::string& path,
                   const SourcePos& pos, std::string_view type_key, const std::string& expected);

  /// Checks a scalar or array value; on success stores it into `out.values[spec.name]`.
  bool scalar(const toml::node& n, const ParamSpec& spec, const std::string& path, Params::Impl& out);
  /// Checks an array of tables (ParamType::table_array; null: absent) and stores its
  /// entries into `out.values[spec.name]` (a toml::array of tables) and `out.lists`.
  void table_list(const toml::node* n, const ParamSpec& spec, const std::string& path, const SourcePos& pos,
                  Params::Impl& out);
  bool in_range(Real v, const ParamSpec& spec) const;
  void unknown_keys(const toml::table& in, const Schema& schema, const std::string& path,
                    std::string_view skip_key, const std::string& owner);
  Registry* registry_;
  const Context* context_;
  std::vector<Diagnostic>& diags_;
};

/// Position of a toml node, or `fallback` for nodes built in memory.
inline SourcePos pos_of(const toml::node& n, const SourcePos& fallback) { return to_pos(n.source(), fallback); }

/// Diagnostics of `file` in file order first, then the others in the order found.
void sort_diagnostics(std::vector<Diagnostic>& diags, const std::string& file);

inline SourcePos pos_of_error(const toml::parse_error& e, const std::string& file) {
  return to_pos(e.source(), {file, 0, 0});
}

/// The document, or a SceneError with the syntax error's position in `file`.
inline toml::table parse_document(std::string_view text, const std::string& file) {
  try {
    return toml::parse(text, std::string_view(file));
  } catch (const toml::parse_error& e) {
    throw SceneError(std::vector<Diagnostic>{
        Diagnostic{pos_of_error(e, file), fmt::format("TOML syntax error: {}", e.description())}});
  }
}

}  // namespace pelton::detail
