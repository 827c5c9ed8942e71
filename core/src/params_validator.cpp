#include "params_validator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numeric>
#include <sstream>
#include <tuple>

#include "pelton/registry.hpp"

namespace pelton::detail {

// ---- message helpers --------------------------------------------------------------------

std::size_t edit_distance(std::string_view a, std::string_view b) {
  const auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  const std::size_t n = a.size(), m = b.size();
  // Three rolling rows are enough for the transposition term.
  std::vector<std::size_t> prev2(m + 1), prev(m + 1), cur(m + 1);
  std::iota(prev.begin(), prev.end(), std::size_t{0});
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const bool same = lower(a[i - 1]) == lower(b[j - 1]);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[m];
}

namespace {

struct Folded {
  std::string text;                 ///< ASCII look-alikes replaced, lower case
  std::vector<std::string> found;   ///< "U+2010 HYPHEN for '-'", one per kind found
};

const char* lookalike_name(char32_t c) {
  switch (c) {
    case 0x2010: return "HYPHEN";
    case 0x2011: return "NON-BREAKING HYPHEN";
    case 0x2012: return "FIGURE DASH";
    case 0x2013: return "EN DASH";
    case 0x2014: return "EM DASH";
    case 0x2015: return "HORIZONTAL BAR";
    case 0x2212: return "MINUS SIGN";
    case 0xFE63: return "SMALL HYPHEN-MINUS";
    case 0x2018: return "LEFT SINGLE QUOTATION MARK";
    case 0x2019: return "RIGHT SINGLE QUOTATION MARK";
    case 0x00A0: return "NO-BREAK SPACE";
    case 0x3000: return "IDEOGRAPHIC SPACE";
    default: return c >= 0xFF01 && c <= 0xFF5E ? "FULLWIDTH FORM" : nullptr;
  }
}

/// Hyphens and dashes (U+2010-U+2015, U+2212, U+FE63), fullwidth forms (U+FF01-U+FF5E),
/// curly single quotes and odd spaces as the ASCII character they look like, then lower
/// case: 'SPH\u2010ALE' and 'sph-ale' fold to the same text.
Folded fold(std::string_view s) {
  Folded f;
  for (std::size_t i = 0; i < s.size();) {
    const auto c0 = static_cast<unsigned char>(s[i]);
    std::size_t n = c0 < 0x80 ? 1 : (c0 >> 5) == 0x6 ? 2 : (c0 >> 4) == 0xE ? 3 : (c0 >> 3) == 0x1E ? 4 : 1;
    if (i + n > s.size()) n = 1;
    char32_t cp = n == 1 ? c0 : c0 & (0x7F >> n);
    for (std::size_t k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
    char ascii = 0;
    if (n == 1) ascii = static_cast<char>(c0);
    else if ((cp >= 0x2010 && cp <= 0x2015) || cp == 0x2212 || cp == 0xFE63) ascii = '-';
    else if (cp >= 0xFF01 && cp <= 0xFF5E) ascii = static_cast<char>(cp - 0xFEE0);
    else if (cp == 0x2018 || cp == 0x2019) ascii = '\'';
    else if (cp == 0x00A0 || cp == 0x3000) ascii = ' ';
    if (n > 1 && ascii != 0) {
      const std::string what = fmt::format("U+{:04X} {} for '{}'", static_cast<unsigned>(cp), lookalike_name(cp), ascii);
      if (std::find(f.found.begin(), f.found.end(), what) == f.found.end()) f.found.push_back(what);
    }
    if (ascii != 0) f.text += static_cast<char>(std::tolower(static_cast<unsigned char>(ascii)));
    else f.text.append(s.substr(i, n));
    i += n;
  }
  return f;
}

}  // namespace

std::optional<std::string> closest(std::string_view word_in, const std::vector<std::string>& candidates) {
  // Look-alikes and case folded first, so that a pasted 'sph\u2010ale' still finds 'sph-ale'.
  const std::string folded = fold(word_in).text;
  const std::string_view word = folded;
  std::optional<std::string> best;
  std::size_t best_d = SIZE_MAX;
  for (const auto& c : candidates) {
    if (c == word_in) continue;
    const std::size_t d = edit_distance(word, fold(c).text);
    // About one typo per three characters; a single typo is always worth suggesting.
    const std::size_t limit = std::max<std::size_t>(1, std::min(word.size(), c.size()) / 3);
    if (d <= limit && d < best_d) {
      best = c;
      best_d = d;
    }
  }
  if (best || word.size() < 3) return best;
  // A truncated name ('euler' for 'eulerian') is far in edit distance but plainly meant.
  for (const auto& c : candidates)
    if (c.size() > word.size() && edit_distance(word, std::string_view(c).substr(0, word.size())) == 0) return c;
  return best;
}

std::string join(const std::vector<std::string>& items, std::string_view sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) out += sep;
    out += items[i];
  }
  return out;
}

std::string suggest(std::string_view word, const std::vector<std::string>& valid) {
  std::string out;
  if (const Folded f = fold(word); !f.found.empty())
    out += fmt::format("; the name contains a non-ASCII look-alike ({})", join(f.found));
  if (auto c = closest(word, valid)) out += fmt::format("; did you mean '{}'?", *c);
  else out += ";";
  out += valid.empty() ? " valid: (none)" : " valid: " + join(valid);
  return out;
}

std::string join_path(std::string_view base, std::string_view key) {
  if (base.empty()) return std::string(key);
  return fmt::format("{}.{}", base, key);
}

std::string format_real(Real v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

namespace {
std::string format_bound(Real v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{}", v);
}
}  // namespace

std::string format_node(const toml::node& n) {
  if (auto s = n.as_string()) return fmt::format("'{}'", s->get());
  if (auto i = n.as_integer()) return fmt::format("{}", i->get());
  if (auto f = n.as_floating_point()) return format_real(f->get());
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::vector<std::string> parts;
    for (const auto& e : *a) parts.push_back(format_node(e));
    return "[" + join(parts) + "]";
  }
  if (n.is_table()) return "{ ... }";
  std::ostringstream os;
  n.visit([&os](const auto& v) { os << v; });
  return os.str();
}

std::string describe_node(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "string " + format_node(n);
    case toml::node_type::integer: return "integer " + format_node(n);
    case toml::node_type::floating_point: return "float " + format_node(n);
    case toml::node_type::boolean: return "boolean " + format_node(n);
    case toml::node_type::array: return "array " + format_node(n);
    case toml::node_type::table: return "table";
    case toml::node_type::date: return "date " + format_node(n);
    case toml::node_type::time: return "time " + format_node(n);
    case toml::node_type::date_time: return "date-time " + format_node(n);
    case toml::node_type::none: break;
  }
  return "nothing";
}

std::string range_text(const ParamSpec& spec) {
  const bool lo = spec.min.has_value(), hi = spec.max.has_value();
  if (lo && hi)
    return fmt::format("{}{}, {}]", spec.min_exclusive ? "(" : "[", format_bound(*spec.min),
                       format_bound(*spec.max));
  if (lo) return fmt::format("{} {}", spec.min_exclusive ? ">" : ">=", format_bound(*spec.min));
  if (hi) return fmt::format("<= {}", format_bound(*spec.max));
  return {};
}

const char* category_noun(Category c) {
  switch (c) {
    case Category::solver: return "solver";
    case Category::kernel: return "kernel";
    case Category::riemann: return "riemann solver";
    case Category::interpolator: return "interpolator";
  }
  return "component";
}

void sort_diagnostics(std::vector<Diagnostic>& diags, const std::string& file) {
  const auto key = [&](const Diagnostic& d) {
    return d.pos.file == file ? std::tuple{0, d.pos.line, d.pos.column} : std::tuple{1, 0, 0};
  };
  std::stable_sort(diags.begin(), diags.end(), [&](const Diagnostic& a, const Diagnostic& b) { return key(a) < key(b); });
}

// ---- the validator ----------------------------------------------------------------------

namespace {

std::string expected_text(const ParamSpec& spec) {
  switch (spec.type) {
    case ParamType::real: return "a real";
    case ParamType::integer: return "an integer";
    case ParamType::boolean: return "a boolean";
    case ParamType::string: return "a string";
    case ParamType::choice: return "a string, one of " + join(spec.choices);
    case ParamType::real_array: {
      std::string t = spec.integral ? "an array of integers" : "an array of reals";
      if (spec.scalar_ok) t = (spec.integral ? "an integer or " : "a real or ") + t;
      if (spec.table_form) t += " or a table";
      return t;
    }
    case ParamType::table: return "a table";
    case ParamType::component: return "a table";
    case ParamType::table_array: return "an array of tables";
  }
  return "a value";
}

std::string length_text(const ParamSpec& spec) {
  const auto entries = [](std::size_t k) { return fmt::format("{} entr{}", k, k == 1 ? "y" : "ies"); };
  if (spec.min_length == spec.max_length) return entries(spec.min_length);
  if (spec.max_length == SIZE_MAX) return "at least " + entries(spec.min_length);
  return fmt::format("{} to {} entries", spec.min_length, spec.max_length);
}

bool is_number(const toml::node& n) { return n.is_integer() || n.is_floating_point(); }
Real number(const toml::node& n) {
  if (auto i = n.as_integer()) return static_cast<Real>(i->get());
  return n.as_floating_point()->get();
}

/// A schema default as a TOML value of the spec's type (numbers are coerced: a real
/// parameter may declare `def(2)`).
void insert_default(const ParamSpec& spec, toml::table& out) {
  const ParamValue& v = *spec.default_value;
  const auto as_real = [&]() -> std::optional<Real> {
    if (auto r = std::get_if<Real>(&v)) return *r;
    if (auto i = std::get_if<std::int64_t>(&v)) return static_cast<Real>(*i);
    return std::nullopt;
  };
  switch (spec.type) {
    case ParamType::real:
      if (auto r = as_real()) return void(out.insert_or_assign(spec.name, *r));
      break;
    case ParamType::integer:
      if (auto i = std::get_if<std::int64_t>(&v)) return void(out.insert_or_assign(spec.name, *i));
      if (auto r = std::get_if<Real>(&v)) return void(out.insert_or_assign(spec.name, static_cast<std::int64_t>(*r)));
      break;
    case ParamType::boolean:
      if (auto b = std::get_if<bool>(&v)) return void(out.insert_or_assign(spec.name, *b));
      break;
    case ParamType::string:
    case ParamType::choice:
      if (auto s = std::get_if<std::string>(&v)) return void(out.insert_or_assign(spec.name, *s));
      break;
    case ParamType::real_array:
      if (spec.scalar_ok) {  // a bare number as the default (kept as given, like a value)
        if (auto i = std::get_if<std::int64_t>(&v)) return void(out.insert_or_assign(spec.name, *i));
        if (auto r = std::get_if<Real>(&v)) return void(out.insert_or_assign(spec.name, *r));
      }
      if (auto a = std::get_if<std::vector<Real>>(&v)) {
        toml::array arr;
        for (Real x : *a) arr.push_back(x);
        return void(out.insert_or_assign(spec.name, std::move(arr)));
      }
      break;
    case ParamType::component:
    case ParamType::table:
    case ParamType::table_array:
      break;
  }
  throw std::logic_error(fmt::format("schema of '{}': default value does not match type {}", spec.name,
                                     to_string(spec.type)));
}

/// Keeps the key present after an invalid value so that readers never miss it.
void insert_placeholder(const ParamSpec& spec, toml::table& out) {
  switch (spec.type) {
    case ParamType::real: out.insert_or_assign(spec.name, 0.0); return;
    case ParamType::integer: out.insert_or_assign(spec.name, std::int64_t{0}); return;
    case ParamType::boolean: out.insert_or_assign(spec.name, false); return;
    case ParamType::string:
    case ParamType::choice:
      out.insert_or_assign(spec.name, spec.choices.empty() ? std::string() : spec.choices.front());
      return;
    case ParamType::real_array:
    case ParamType::table_array: out.insert_or_assign(spec.name, toml::array{}); return;
    case ParamType::component:
    case ParamType::table: out.insert_or_assign(spec.name, toml::table{}); return;
  }
}

}  // namespace

std::shared_ptr<Params::Impl> Validator::placeholder(std::string path, SourcePos pos, std::string type) {
  auto out = std::make_shared<Params::Impl>();
  out->path = std::move(path);
  out->pos = std::move(pos);
  out->type = std::move(type);
  out->ok = false;
  return out;
}

bool Validator::in_range(Real v, const ParamSpec& spec) const {
  if (spec.min && (spec.min_exclusive ? !(v > *spec.min) : !(v >= *spec.min))) return false;
  if (spec.max && !(v <= *spec.max)) return false;
  return true;
}

void Validator::unknown_keys(const toml::table& in, const Schema& schema, const std::string& path,
                             std::string_view skip_key, const std::string& owner) {
  std::vector<std::string> valid;
  for (const auto& s : schema.specs()) valid.push_back(s.name);
  std::sort(valid.begin(), valid.end());
  for (auto&& [key, value] : in) {
    if ((!skip_key.empty() && key.str() == skip_key) || schema.find(key.str())) continue;
    const SourcePos vpos = pos_of(value, pos_of(in, {}));
    const SourcePos kpos = to_pos(key.source(), vpos);
    const std::string full = join_path(path, key.str());
    if (valid.empty()) {
      const std::string who = !owner.empty() ? owner : !path.empty() ? path : std::string("this table");
      error(kpos, fmt::format("unknown key {}; {} takes no parameters", full, who));
    } else {
      error(kpos, fmt::format("unknown key {}{}", full, suggest(key.str(), valid)));
    }
  }
}

std::shared_ptr<Params::Impl> Validator::table(const toml::table* in, const Schema& schema, std::string path,
                                               SourcePos pos, std::string type, std::string_view skip_key) {
  auto out = std::make_shared<Params::Impl>();
  out->path = path;
  out->pos = pos;
  out->type = type;
  const std::size_t before = error_count();
  if (in) unknown_keys(*in, schema, path, skip_key, type.empty() ? path : fmt::format("'{}'", type));

  for (const ParamSpec& spec : schema.specs()) {
    const std::string key_path = join_path(path, spec.name);
    const toml::node* n = in ? in->get(spec.name) : nullptr;
    const SourcePos npos = n ? pos_of(*n, pos) : pos;
    if (n) out->key_pos.emplace(spec.name, npos);

    const auto missing = [&] {
      error(pos, fmt::format("missing required key {} ({}{}{})", key_path, to_string(spec.type),
                             spec.doc.empty() ? "" : ": ", spec.doc));
    };

    // An array key whose table form was given (ParamSpec::or_table): a nested table.
    if (n && spec.type == ParamType::real_array && spec.table_form && n->is_table()) {
      auto child = table(n->as_table(), *spec.table_form, key_path, npos);
      out->values.insert_or_assign(spec.name, child->values);
      out->subs.emplace(spec.name, std::move(child));
      out->keys.push_back(spec.name);
      continue;
    }
    if (spec.type == ParamType::table_array) {
      if (!n && spec.required) missing();
      table_list(n, spec, key_path, npos, *out);
      continue;
    }
    const bool nested = spec.type == ParamType::component || spec.type == ParamType::table;
    if (nested) {
      // An optional component without a default may be left out (has() is then false).
      if (!n && !spec.required && spec.type == ParamType::component && spec.default_type.empty()) continue;
      std::shared_ptr<Params::Impl> child;
      if (!n && spec.required && spec.type == ParamType::table) {
        missing();
        child = placeholder(key_path, npos, {});
      } else if (spec.type == ParamType::table) {
        const toml::table* t = n ? n->as_table() : nullptr;
        if (n && !t) {
          error(npos, fmt::format("{}: expected a table, got {}", key_path, describe_node(*n)));
          child = placeholder(key_path, npos, {});
        } else {
          child = table(t, spec.nested ? *spec.nested : Schema{}, key_path, npos);
        }
      } else if (spec.alternatives) {
        child = variant(n, spec, key_path, npos);
      } else {
        child = component(n, spec.category, spec.default_type, key_path, npos);
      }
      toml::table copy = child->values;
      if (!child->type.empty()) copy.insert_or_assign("type", child->type);
      out->values.insert_or_assign(spec.name, std::move(copy));
      out->subs.emplace(spec.name, std::move(child));
      out->keys.push_back(spec.name);
      continue;
    }

    bool have = n && scalar(*n, spec, key_path, *out);
    if (!have && (n || spec.required)) out->invalid.insert(spec.name);
    if (!have && spec.default_value) {
      insert_default(spec, out->values);
      have = true;
    }
    if (!n && !spec.default_value && spec.required) missing();
    if (!have && (n || spec.required)) {
      insert_placeholder(spec, out->values);
      have = true;
    }
    if (have) out->keys.push_back(spec.name);
  }
  out->ok = error_count() == before;
  return out;
}

void Validator::table_list(const toml::node* n, const ParamSpec& spec, const std::string& path,
                           const SourcePos& pos, Params::Impl& out) {
  if (spec.default_value)  // the absent key is the empty list; a default could only disagree
    throw std::logic_error(fmt::format("schema of '{}': an array of tables takes no default value", spec.name));
  const Schema empty;
  const Schema& schema = spec.nested ? *spec.nested : empty;
  std::vector<std::shared_ptr<const Params::Impl>> entries;
  toml::array values;
  bool ok = true;
  const toml::array* a = n ? n->as_array() : nullptr;
  // An array without a single table (`[1, 2]`, `["a"]`) is the wrong type as a whole; an
  // array that mixes tables and other values has wrong entries.
  const bool any_table = a && std::any_of(a->begin(), a->end(), [](const toml::node& e) { return e.is_table(); });
  if (n && (!a || (!a->empty() && !any_table))) {
    std::string message = fmt::format("{}: expected an array of tables, got {}", path, describe_node(*n));
    if (n->is_table() && pos.file.rfind(override_source_prefix, 0) == 0) {
      // `--set KEY.NAME=VALUE` made KEY a table: overrides cannot reach into an entry.
      message += fmt::format("; --set cannot set a key of one entry of an array of tables: give the whole "
                             "array instead, e.g. --set '{}=[{{ ... }}, {{ ... }}]'",
                             path);
    }
    error(pos, std::move(message));
    ok = false;
  } else if (a) {
    if (a->size() < spec.min_length || a->size() > spec.max_length) {
      error(pos, fmt::format("{} has {} entr{}; expected {}", path, a->size(), a->size() == 1 ? "y" : "ies",
                             length_text(spec)));
      ok = false;
    }
    for (std::size_t k = 0; k < a->size(); ++k) {
      const toml::node& e = *a->get(k);
      const std::string entry = fmt::format("{}[{}]", path, k);
      const SourcePos epos = pos_of(e, pos);
      std::shared_ptr<Params::Impl> child;
      if (const toml::table* t = e.as_table()) {
        child = table(t, schema, entry, epos);
      } else {
        error(epos, fmt::format("{}: expected a table (an entry of the array of tables {}), got {}", entry, path,
                                describe_node(e)));
        child = placeholder(entry, epos, {});
      }
      ok = ok && child->ok;
      values.push_back(child->values);
      entries.push_back(std::move(child));
    }
  }
  // Absent (and optional): the empty list. Invalid: what could be validated, or nothing.
  if (!ok || (!n && spec.required)) out.invalid.insert(spec.name);
  out.values.insert_or_assign(spec.name, std::move(values));
  out.lists.insert_or_assign(spec.name, std::move(entries));
  out.keys.push_back(spec.name);
}

bool Validator::scalar(const toml::node& n, const ParamSpec& spec, const std::string& path, Params::Impl& out) {
  const SourcePos pos = pos_of(n, out.pos);
  const auto wrong_type = [&] {
    error(pos, fmt::format("{}: expected {}, got {}", path, expected_text(spec), describe_node(n)));
    return false;
  };
  const auto out_of_range = [&](const std::string& what, const std::string& value) {
    error(pos, fmt::format("{} = {} is out of range; valid: {}", what, value, range_text(spec)));
    return false;
  };

  switch (spec.type) {
    case ParamType::real: {
      if (!is_number(n)) return wrong_type();
      const Real v = number(n);
      if (!std::isfinite(v)) {
        error(pos, fmt::format("{} = {} is not a finite number", path, format_node(n)));
        return false;
      }
      if (!in_range(v, spec)) return out_of_range(path, format_node(n));
      out.values.insert_or_assign(spec.name, v);
      return true;
    }
    case ParamType::integer: {
      const auto* i = n.as_integer();
      if (!i) return wrong_type();
      if (!in_range(static_cast<Real>(i->get()), spec)) return out_of_range(path, format_node(n));
      out.values.insert_or_assign(spec.name, i->get());
      return true;
    }
    case ParamType::boolean: {
      const auto* b = n.as_boolean();
      if (!b) return wrong_type();
      out.values.insert_or_assign(spec.name, b->get());
      return true;
    }
    case ParamType::string: {
      const auto* s = n.as_string();
      if (!s) return wrong_type();
      out.values.insert_or_assign(spec.name, s->get());
      return true;
    }
    case ParamType::choice: {
      const auto* s = n.as_string();
      if (!s) return wrong_type();
      if (std::find(spec.choices.begin(), spec.choices.end(), s->get()) == spec.choices.end()) {
        error(pos, fmt::format("invalid choice '{}' for {}{}", s->get(), path, suggest(s->get(), spec.choices)));
        return false;
      }
      out.values.insert_or_assign(spec.name, s->get());
      return true;
    }
    case ParamType::real_array: {
      const auto integral_ok = [&](const toml::node& e, const std::string& what, const SourcePos& epos) {
        if (!spec.integral || e.is_integer()) return true;
        error(epos, fmt::format("{} = {}: expected an integer", what, format_node(e)));
        return false;
      };
      if (spec.scalar_ok && is_number(n)) {
        const Real v = number(n);
        if (!integral_ok(n, path, pos)) return false;
        if (!std::isfinite(v)) {
          error(pos, fmt::format("{} = {} is not a finite number", path, format_node(n)));
          return false;
        }
        if (!in_range(v, spec)) return out_of_range(path, format_node(n));
        if (const auto* i = n.as_integer()) out.values.insert_or_assign(spec.name, i->get());
        else out.values.insert_or_assign(spec.name, v);
        return true;
      }
      const auto* a = n.as_array();
      if (!a) return wrong_type();
      bool ok = true;
      if (a->size() < spec.min_length || a->size() > spec.max_length) {
        error(pos, fmt::format("{} has {} entr{}; expected {}", path, a->size(), a->size() == 1 ? "y" : "ies",
                               length_text(spec)));
        ok = false;
      }
      toml::array values;
      for (std::size_t k = 0; k < a->size(); ++k) {
        const toml::node& e = *a->get(k);
        const std::string entry = fmt::format("{}[{}]", path, k);
        const SourcePos epos = pos_of(e, pos);
        if (!is_number(e)) {
          error(epos, fmt::format("{}: expected a real, got {}", entry, describe_node(e)));
          ok = false;
          continue;
        }
        const Real v = number(e);
        if (!integral_ok(e, entry, epos)) {
          ok = false;
        } else if (!std::isfinite(v)) {
          error(epos, fmt::format("{} = {} is not a finite number", entry, format_node(e)));
          ok = false;
        } else if (!in_range(v, spec)) {
          error(epos, fmt::format("{} = {} is out of range; valid: {}", entry, format_node(e), range_text(spec)));
          ok = false;
        }
        if (const auto* i = e.as_integer(); i && spec.integral) values.push_back(i->get());
        else values.push_back(v);
      }
      if (!ok) return false;
      out.values.insert_or_assign(spec.name, std::move(values));
      return true;
    }
    case ParamType::component:
    case ParamType::table:
    case ParamType::table_array:
      break;
  }
  return wrong_type();
}

Validator::Selection Validator::select(const toml::node* node, const std::string& default_type,
                                       const std::string& path, const SourcePos& pos, std::string_view type_key,
                                       const std::string& expected) {
  Selection s;
  s.pos = pos;
  s.where = path;
  if (!node) {
    s.name = default_type;
  } else if (const auto* str = node->as_string()) {
    s.name = str->get();
  } else if (const auto* t = node->as_table()) {
    s.params = t;
    if (const toml::node* tn = t->get(type_key)) {
      s.where = join_path(path, type_key);
      s.pos = pos_of(*tn, pos);
      const auto* name = tn->as_string();
      if (!name) {
        error(s.pos, fmt::format("{}: expected a string naming {}, got {}", s.where, expected, describe_node(*tn)));
        return s;
      }
      s.name = name->get();
    } else {
      s.name = default_type;
    }
  } else {
    error(pos, fmt::format("{}: expected a table {{ {} = \"...\", ... }} or a string naming {}, got {}", path,
                           type_key, expected, describe_node(*node)));
    return s;
  }
  s.ok = true;
  return s;
}

std::shared_ptr<Params::Impl> Validator::component(const toml::node* node, Category c,
                                                   const std::string& default_type, std::string path,
                                                   SourcePos pos, std::string_view type_key) {
  const std::string noun = category_noun(c);
  Selection s = select(node, default_type, path, pos, type_key, "a " + noun);
  if (!s.ok) return placeholder(path, pos, {});
  if (!registry_) {
    error(s.pos, fmt::format("{}: {} components need a plugin registry here", path, noun));
    return placeholder(path, pos, s.name);
  }
  if (s.name.empty()) {
    error(pos, fmt::format("missing required key {}{}", join_path(path, type_key), suggest("", registry_->names(c))));
    return placeholder(path, pos, {});
  }
  if (!registry_->provides(c, s.name)) {
    const std::string where = node ? s.where : fmt::format("{} (its default)", path);
    error(s.pos, fmt::format("unknown {} '{}' in {}{}", noun, s.name, where, suggest(s.name, registry_->names(c))));
    return placeholder(path, pos, s.name);
  }
  const ComponentInfo* info = nullptr;
  try {
    info = &registry_->info(c, s.name);
  } catch (const std::exception& e) {  // PluginError, or anything a broken library throws
    error(s.pos, fmt::format("cannot load {} '{}' for {}: {}", noun, s.name, path, e.what()));
    return placeholder(path, pos, s.name);
  }

  const std::size_t before = error_count();
  auto out = table(s.params, info->schema, path, pos, s.name, type_key);
  if (type_key != "type") {
    // Keep the selecting key so that the validated tree prints back as the scene wrote it.
    out->values.insert_or_assign(std::string(type_key), s.name);
  }
  if (context_ && info->check && error_count() == before) {
    const Params p(out);
    try {
      info->check(p, *context_, diags_);
    } catch (const SceneError& e) {
      diags_.insert(diags_.end(), e.diagnostics().begin(), e.diagnostics().end());
    } catch (const std::exception& e) {
      error(pos, fmt::format("{}: check of {} '{}' failed: {}", path, noun, s.name, e.what()));
    }
  }
  return out;
}

std::shared_ptr<Params::Impl> Validator::variant(const toml::node* node, const ParamSpec& spec, std::string path,
                                                 SourcePos pos) {
  std::vector<std::string> names;
  for (const auto& alt : *spec.alternatives) names.push_back(alt.first);
  Selection s = select(node, spec.default_type, path, pos, "type", "one of " + join(names));
  if (!s.ok) return placeholder(path, pos, {});
  if (s.name.empty()) {
    error(pos, fmt::format("missing required key {}{}", join_path(path, "type"), suggest("", names)));
    return placeholder(path, pos, {});
  }
  const auto it = std::find_if(spec.alternatives->begin(), spec.alternatives->end(),
                               [&](const auto& alt) { return alt.first == s.name; });
  if (it == spec.alternatives->end()) {
    error(s.pos, fmt::format("unknown type '{}' for {}{}", s.name, path, suggest(s.name, names)));
    return placeholder(path, pos, s.name);
  }
  return table(s.params, it->second, path, pos, s.name, "type");
}

}  // namespace pelton::detail
