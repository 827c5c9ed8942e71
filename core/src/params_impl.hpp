#pragma once
// Private to the core: the validated contents behind pelton::Params, and the helpers that
// turn toml++ source regions into SourcePos.
#include <toml++/toml.h>

#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "pelton/params.hpp"

namespace pelton {

/// TOML basic-string escaping, so that a value taken as text still goes through the parser
/// (and so carries the override's source name like every other overridden value).
inline std::string toml_quoted(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\u{:04X}", static_cast<unsigned>(u));
    } else {
      out += c;
    }
  }
  return out + "\"";
}


struct Params::Impl {
  std::string path;  ///< dotted path of this table ("" for a root)
  std::string type;  ///< component / alternative name; "" for plain tables
  SourcePos pos;     ///< where the table (or the component value) was given
  /// Validated values with defaults filled in; nested tables and components included
  /// (components with their `type` key), so that the tree can be printed as TOML.
  toml::table values;
  std::vector<std::string> keys;  ///< keys with a value, in schema (or scene) order
  std::map<std::string, SourcePos, std::less<>> key_pos;  ///< absent: defaulted (use pos)
  std::map<std::string, std::shared_ptr<const Impl>, std::less<>> subs;
  /// Entries of arrays of tables (ParamType::table_array), in order; `values` holds the
  /// same entries as a toml::array of tables.
  std::map<std::string, std::vector<std::shared_ptr<const Impl>>, std::less<>> lists;
  // Validation bookkeeping, so that later semantic checks skip what is already reported.
  bool ok = true;  ///< no diagnostic anywhere in this table's subtree
  std::set<std::string, std::less<>> invalid;  ///< scalar keys whose value was rejected or missing
};

/// Overrides are parsed as one-line TOML documents whose source path is "--set KEY"; a
/// line number there would only point into that synthetic document, so it is dropped.
inline constexpr std::string_view override_source_prefix = "--set";

inline SourcePos to_pos(const toml::source_region& s, const SourcePos& fallback) {
  if (!s.path || s.begin.line == 0) return fallback;
  const std::string& file = *s.path;
  if (file.rfind(override_source_prefix, 0) == 0) return {file, 0, 0};
  return {file, static_cast<int>(s.begin.line), static_cast<int>(s.begin.column)};
}

}  // namespace pelton
