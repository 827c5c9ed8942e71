// Parameter schemas, validated parameter sets and diagnostics (see params.hpp).
#include "pelton/params.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

#include "params_impl.hpp"
#include "params_validator.hpp"
#include "pelton/user_input.hpp"

namespace pelton {

// ---- names ------------------------------------------------------------------------------

const char* to_string(Category c) {
  switch (c) {
    case Category::solver: return "solver";
    case Category::kernel: return "kernel";
    case Category::riemann: return "riemann";
    case Category::interpolator: return "interpolator";
  }
  return "unknown";
}

std::optional<Category> category_from_string(std::string_view s) {
  for (Category c : all_categories)
    if (s == to_string(c)) return c;
  return std::nullopt;
}

const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::real: return "real";
    case ParamType::integer: return "integer";
    case ParamType::boolean: return "boolean";
    case ParamType::string: return "string";
    case ParamType::choice: return "choice";
    case ParamType::real_array: return "real array";
    case ParamType::component: return "component";
    case ParamType::table: return "table";
    case ParamType::table_array: return "array of tables";
  }
  return "unknown";
}

// ---- diagnostics --------------------------------------------------------------------------

std::string Diagnostic::str() const { return escape_user(pos.str()) + ": error: " + escape_user(message); }

std::string SourcePos::str() const {
  if (line <= 0) return file;
  return fmt::format("{}:{}:{}", file, line, column);
}

namespace {
std::string join_diagnostics(const std::vector<Diagnostic>& diags) {
  std::string out;
  for (const auto& d : diags) {
    if (!out.empty()) out += '\n';
    out += d.str();
  }
  return out;
}
}  // namespace

SceneError::SceneError(std::vector<Diagnostic> diags)
    : std::runtime_error(join_diagnostics(diags)), diags_(std::move(diags)) {}

// ---- schema -------------------------------------------------------------------------------

namespace {
std::string format_value(const ParamValue& v) {
  struct Visitor {
    std::string operator()(Real r) const { return detail::format_real(r); }
    std::string operator()(std::int64_t i) const { return fmt::format("{}", i); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return fmt::format("'{}'", s); }
    std::string operator()(const std::vector<Real>& a) const {
      std::vector<std::string> parts;
      for (Real r : a) parts.push_back(detail::format_real(r));
      return "[" + detail::join(parts) + "]";
    }
  };
  return std::visit(Visitor{}, v);
}
}  // namespace

std::string ParamSpec::describe() const {
  std::string kind = to_string(type);
  if (type == ParamType::component && !alternatives) kind = fmt::format("{} component", to_string(category));
  if (type == ParamType::real_array) {
    kind = integral ? "integer array" : "real array";
    if (scalar_ok) kind = (integral ? "integer or " : "real or ") + kind;
    if (table_form) {
      std::vector<std::string> keys;
      for (const auto& k : table_form->specs()) keys.push_back(k.name);
      kind += fmt::format(" or table {{ {} }}", detail::join(keys));
    }
  }
  if (type == ParamType::table_array && nested) {
    // The entries' keys with their types, e.g. "array of tables { name (string, required), x (real array) }".
    std::vector<std::string> keys;
    for (const auto& k : nested->specs())
      keys.push_back(fmt::format("{} ({}{})", k.name, to_string(k.type), k.required ? ", required" : ""));
    kind += keys.empty() ? " { }" : fmt::format(" {{ {} }}", detail::join(keys));
  }
  std::vector<std::string> parts;
  if (required) parts.emplace_back("required");
  if (default_value) parts.push_back("default " + format_value(*default_value));
  if (type == ParamType::component && !default_type.empty()) parts.push_back(fmt::format("default '{}'", default_type));
  if (type == ParamType::real_array || type == ParamType::table_array) {
    if (min_length == max_length) parts.push_back(fmt::format("{} entries", min_length));
    else if (max_length == SIZE_MAX && min_length > 0) parts.push_back(fmt::format("at least {} entries", min_length));
    else if (max_length != SIZE_MAX) parts.push_back(fmt::format("{} to {} entries", min_length, max_length));
  }
  const std::string range = detail::range_text(*this);
  if (!range.empty()) parts.push_back((type == ParamType::real_array ? "entries " : "valid ") + range);
  if (type == ParamType::choice) parts.push_back("one of " + detail::join(choices));
  if (alternatives) {
    std::vector<std::string> names;
    for (const auto& alt : *alternatives) names.push_back(alt.first);
    parts.push_back("type one of " + detail::join(names));
  }
  std::string out = kind;
  if (!parts.empty()) out += " (" + detail::join(parts, "; ") + ")";
  if (!doc.empty()) out += ": " + doc;
  return out;
}

ParamSpec& Schema::add(std::string name, ParamType t, std::string doc) {
  if (find(name)) throw std::logic_error(fmt::format("schema declares '{}' twice", name));
  ParamSpec s;
  s.name = std::move(name);
  s.type = t;
  s.doc = std::move(doc);
  specs_.push_back(std::move(s));
  return specs_.back();
}

ParamSpec& Schema::real(std::string name, std::string doc) { return add(std::move(name), ParamType::real, std::move(doc)); }
ParamSpec& Schema::integer(std::string name, std::string doc) {
  return add(std::move(name), ParamType::integer, std::move(doc));
}
ParamSpec& Schema::boolean(std::string name, std::string doc) {
  return add(std::move(name), ParamType::boolean, std::move(doc));
}
ParamSpec& Schema::string(std::string name, std::string doc) {
  return add(std::move(name), ParamType::string, std::move(doc));
}
ParamSpec& Schema::choice(std::string name, std::vector<std::string> choices, std::string doc) {
  ParamSpec& s = add(std::move(name), ParamType::choice, std::move(doc));
  s.choices = std::move(choices);
  return s;
}
ParamSpec& Schema::reals(std::string name, std::string doc) {
  return add(std::move(name), ParamType::real_array, std::move(doc));
}
ParamSpec& ParamSpec::or_table(Schema form) {
  table_form = std::make_shared<const Schema>(std::move(form));
  return *this;
}
ParamSpec& Schema::component(std::string name, Category c, std::string default_type, std::string doc) {
  ParamSpec& s = add(std::move(name), ParamType::component, std::move(doc));
  s.category = c;
  s.default_type = std::move(default_type);
  return s;
}
ParamSpec& Schema::table(std::string name, Schema nested, std::string doc) {
  ParamSpec& s = add(std::move(name), ParamType::table, std::move(doc));
  s.nested = std::make_shared<const Schema>(std::move(nested));
  return s;
}
ParamSpec& Schema::tables(std::string name, Schema nested, std::string doc) {
  ParamSpec& s = add(std::move(name), ParamType::table_array, std::move(doc));
  s.nested = std::make_shared<const Schema>(std::move(nested));
  return s;
}
ParamSpec& Schema::variant(std::string name, std::vector<std::pair<std::string, Schema>> alternatives,
                           std::string default_type, std::string doc) {
  ParamSpec& s = add(std::move(name), ParamType::component, std::move(doc));
  s.alternatives = std::make_shared<const std::vector<std::pair<std::string, Schema>>>(std::move(alternatives));
  s.default_type = std::move(default_type);
  return s;
}

const ParamSpec* Schema::find(std::string_view name) const {
  for (const auto& s : specs_)
    if (s.name == name) return &s;
  return nullptr;
}

// ---- params -------------------------------------------------------------------------------

namespace {
const std::shared_ptr<const Params::Impl>& empty_impl() {
  static const auto e = std::make_shared<const Params::Impl>();
  return e;
}

const toml::node& lookup(const Params::Impl& impl, std::string_view key) {
  const toml::node* n = impl.values.get(key);
  if (!n) {
    throw std::out_of_range(fmt::format("parameters '{}' have no key '{}' (not declared in the schema?)",
                                        impl.path.empty() ? "<root>" : impl.path, key));
  }
  return *n;
}

[[noreturn]] void wrong_type(const Params::Impl& impl, std::string_view key, const char* wanted) {
  throw std::logic_error(fmt::format("parameter {} is {}, not {}", detail::join_path(impl.path, key),
                                     detail::describe_node(lookup(impl, key)), wanted));
}
}  // namespace

Params::Params() : impl_(empty_impl()) {}
Params::Params(std::shared_ptr<const Impl> impl) : impl_(impl ? std::move(impl) : empty_impl()) {}

bool Params::has(std::string_view key) const { return impl_->values.contains(key); }

Real Params::real(std::string_view key) const {
  const toml::node& n = lookup(*impl_, key);
  if (auto f = n.as_floating_point()) return f->get();
  if (auto i = n.as_integer()) return static_cast<Real>(i->get());
  wrong_type(*impl_, key, "a real");
}

std::int64_t Params::integer(std::string_view key) const {
  if (auto i = lookup(*impl_, key).as_integer()) return i->get();
  wrong_type(*impl_, key, "an integer");
}

bool Params::boolean(std::string_view key) const {
  if (auto b = lookup(*impl_, key).as_boolean()) return b->get();
  wrong_type(*impl_, key, "a boolean");
}

std::string Params::string(std::string_view key) const {
  if (auto s = lookup(*impl_, key).as_string()) return s->get();
  wrong_type(*impl_, key, "a string");
}

bool Params::is_array(std::string_view key) const { return lookup(*impl_, key).is_array(); }
bool Params::is_table(std::string_view key) const { return impl_->subs.contains(key) && lookup(*impl_, key).is_table(); }

std::vector<Real> Params::reals(std::string_view key) const {
  const toml::node& n = lookup(*impl_, key);
  if (auto f = n.as_floating_point()) return {f->get()};
  if (auto i = n.as_integer()) return {static_cast<Real>(i->get())};
  const auto* a = n.as_array();
  if (!a) wrong_type(*impl_, key, "an array of reals");
  std::vector<Real> out;
  out.reserve(a->size());
  for (const auto& e : *a) {
    if (auto f = e.as_floating_point()) out.push_back(f->get());
    else if (auto i = e.as_integer()) out.push_back(static_cast<Real>(i->get()));
    else wrong_type(*impl_, key, "an array of reals");
  }
  return out;
}

Params Params::sub(std::string_view key) const {
  const auto it = impl_->subs.find(key);
  if (it == impl_->subs.end()) {
    if (impl_->values.contains(key)) wrong_type(*impl_, key, "a table");
    throw std::out_of_range(fmt::format("parameters '{}' have no table '{}'",
                                        impl_->path.empty() ? "<root>" : impl_->path, key));
  }
  return Params(it->second);
}

std::vector<Params> Params::tables(std::string_view key) const {
  const auto it = impl_->lists.find(key);
  if (it == impl_->lists.end()) {
    if (impl_->values.contains(key)) wrong_type(*impl_, key, "an array of tables");
    throw std::out_of_range(fmt::format("parameters '{}' have no array of tables '{}'",
                                        impl_->path.empty() ? "<root>" : impl_->path, key));
  }
  std::vector<Params> out;
  out.reserve(it->second.size());
  for (const auto& e : it->second) out.emplace_back(e);
  return out;
}

std::string Params::type() const { return impl_->type; }
std::vector<std::string> Params::keys() const { return impl_->keys; }
std::string Params::path() const { return impl_->path; }

bool Params::given(std::string_view key) const { return impl_->key_pos.contains(key); }

SourcePos Params::pos(std::string_view key) const {
  if (!key.empty()) {
    const auto it = impl_->key_pos.find(key);
    if (it != impl_->key_pos.end()) return it->second;
  }
  return impl_->pos;
}

Diagnostic Params::diag(std::string_view key, std::string message) const { return {pos(key), std::move(message)}; }

void Params::fail(std::string_view key, std::string message) const {
  throw SceneError(std::vector<Diagnostic>{diag(key, std::move(message))});
}

Params Params::from_toml(std::string_view toml_text, const Schema& schema, std::string_view name,
                         Registry* registry) {
  const std::string file(name);
  toml::table doc = detail::parse_document(toml_text, file);
  std::vector<Diagnostic> diags;
  // Outside a scene there is no run context; checks see the defaults (1D, water).
  const Context context;
  detail::Validator v(registry, &context, diags);
  auto impl = v.table(&doc, schema, {}, {file, 1, 1});
  if (!diags.empty()) {
    detail::sort_diagnostics(diags, file);
    throw SceneError(std::move(diags));
  }
  return Params(std::move(impl));
}

Params Params::defaults(const Schema& schema, std::string_view type_name) {
  std::vector<Diagnostic> diags;
  const std::string name = type_name.empty() ? std::string("<defaults>") : std::string(type_name);
  detail::Validator v(nullptr, nullptr, diags);
  auto impl = v.table(nullptr, schema, {}, {name, 0, 0}, std::string(type_name));
  if (!diags.empty()) throw SceneError(std::move(diags));
  return Params(std::move(impl));
}

}  // namespace pelton
