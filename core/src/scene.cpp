// Scene files: parsing, overrides, validation of the whole scene, run context and
// reference solution (see scene.hpp and docs/scenes.md).
#include "pelton/scene.hpp"
#include "pelton/probes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "params_impl.hpp"
#include "params_validator.hpp"
#include "pelton/exact.hpp"
#include "pelton/log.hpp"
#include "pelton/resources.hpp"
#include "pelton/user_input.hpp"
#include "scene_schema.hpp"

namespace pelton {

using detail::describe_node;
using detail::format_real;
using detail::join;
using detail::pos_of;

// ---- overrides ------------------------------------------------------------------------------

namespace {

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

std::vector<std::string> split_key(std::string_view key) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    out.emplace_back(key.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) return out;
    start = dot + 1;
  }
}

bool bare_key(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
  });
}


std::string override_file(const Override& o) { return fmt::format("{} {}", override_source_prefix, o.key); }

/// `v = VALUE` as TOML; if that is not exactly one valid value, VALUE is a string.
toml::table parse_value(const Override& o) {
  const std::string file = override_file(o);
  if (o.value.find_first_of("\r\n") == std::string::npos) {
    try {
      toml::table t = toml::parse(std::string_view("v = " + o.value), std::string_view(file));
      if (t.size() == 1 && t.contains("v")) return t;
    } catch (const toml::parse_error&) {
      // not TOML: taken as text below
    }
  }
  return toml::parse(std::string_view("v = " + toml_quoted(o.value)), std::string_view(file));
}

void apply_override(toml::table& doc, const Override& o, std::vector<Diagnostic>& diags) {
  const std::string file = override_file(o);
  const std::vector<std::string> path = split_key(o.key);
  toml::table* cur = &doc;
  std::string walked;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    walked = detail::join_path(walked, path[i]);
    toml::node* n = cur->get(path[i]);
    if (!n) {
      // An empty table parsed from the override, so that it carries the override's name.
      toml::table holder = toml::parse(std::string_view("v = {}"), std::string_view(file));
      toml::table& t = *holder.get("v")->as_table();
      t.is_inline(false);
      n = cur->insert_or_assign(path[i], std::move(t)).first->second.as_table();
    } else if (!n->is_table()) {
      Diagnostic d;
      d.pos.file = file;
      d.message = fmt::format("cannot set {}: {} is {}, not a table", o.key, walked, describe_node(*n));
      diags.push_back(std::move(d));
      return;
    }
    cur = n->as_table();
  }
  toml::table value;
  try {
    value = parse_value(o);
  } catch (const toml::parse_error& e) {
    // Not even as a string: the value is not valid UTF-8.
    Diagnostic d;
    d.pos.file = file;
    d.message = fmt::format("cannot set {}: the value is not valid TOML text: {}", o.key, e.description());
    diags.push_back(std::move(d));
    return;
  }
  value.get("v")->visit([&](auto&& v) { cur->insert_or_assign(path.back(), std::move(v)); });
}

// ---- type switches (docs/scenes.md, "Overrides") ----------------------------------------------

/// The component (or variant) a value selects: its string, its `type`, else `default_type`.
std::string selected_type(const toml::node* n, const std::string& default_type) {
  if (!n) return default_type;
  if (const auto* s = n->as_string()) return s->get();
  if (const auto* t = n->as_table())
    if (const toml::node* type = t->get("type"); type && type->is_string()) return type->as_string()->get();
  return default_type;
}

/// The declaration of the value at `path` in the scene `doc`, following the scene's own
/// choices (a domain's solver, a component's type) down the path; null where no schema
/// declares it or a plugin cannot say. Schemas built here are kept alive in `keep`.
const ParamSpec* declared(const toml::table& doc, const std::vector<std::string>& path, Registry& registry,
                          std::vector<std::shared_ptr<const Schema>>& keep) {
  const auto hold = [&](Schema s) {
    keep.push_back(std::make_shared<const Schema>(std::move(s)));
    return keep.back().get();
  };
  const auto component_schema = [&](Category c, const std::string& name) -> const Schema* {
    if (name.empty() || !registry.provides(c, name)) return nullptr;
    try {
      return &registry.info(c, name).schema;
    } catch (const std::exception&) {
      return nullptr;  // the validator reports it
    }
  };
  if (path.empty()) return nullptr;
  const toml::node* top = doc.get(path[0]);
  const toml::table* at = top ? top->as_table() : nullptr;  // the scene's table described by `schema`
  const Schema* schema = nullptr;
  std::size_t i = 1;
  if (path[0] == "domains") {
    // domains.NAME is a solver selected by its `solver` key, not by `type`.
    if (path.size() < 3) return nullptr;
    const toml::node* d = at ? at->get(path[1]) : nullptr;
    at = d ? d->as_table() : nullptr;
    schema = component_schema(Category::solver, selected_type(at ? at->get("solver") : nullptr, ""));
    i = 2;
  } else if (path[0] == "initial") {
    schema = hold(detail::initial_schema(1.0, 1.0, 0));  // one variant named "initial", found in `doc`
    at = &doc;
    i = 0;
  } else if (path[0] == "run") {
    schema = hold(detail::run_schema());
  } else if (path[0] == "fluid") {
    schema = hold(detail::fluid_schema(0));
  } else if (path[0] == "geometry") {
    schema = hold(detail::geometry_schema(0));
  } else if (path[0] == "boundary") {
    schema = hold(detail::boundary_schema());
  } else if (path[0] == "coupling") {
    schema = hold(detail::coupling_schema());
  }
  for (; schema && i < path.size(); ++i) {
    const ParamSpec* spec = schema->find(path[i]);
    if (!spec || i + 1 == path.size()) return spec;
    const toml::node* n = at ? at->get(path[i]) : nullptr;
    at = n ? n->as_table() : nullptr;
    const std::string type = selected_type(n, spec->default_type);
    if (spec->type == ParamType::table) {
      schema = spec->nested.get();
    } else if (spec->type == ParamType::component && spec->alternatives) {
      const auto it = std::find_if(spec->alternatives->begin(), spec->alternatives->end(),
                                   [&](const auto& alt) { return alt.first == type; });
      schema = it == spec->alternatives->end() ? nullptr : &it->second;
    } else if (spec->type == ParamType::component) {
      schema = component_schema(spec->category, type);
    } else {
      return nullptr;
    }
  }
  return nullptr;
}

/// `--set T.type=NEW` where the scene gives the component table T another type.
struct TypeSwitch {
  std::string table;    ///< dotted path of T
  std::string from;     ///< the scene's type of T (written, or the default)
  std::string to;       ///< the type the overrides give T last
  std::string setting;  ///< that override, KEY=VALUE
  std::vector<std::string> dropped;  ///< the scene's keys of T removed for the switch
};

/// Finds the type switches of `overrides` and prepares `doc` for them: a component written
/// as a string becomes a table, and the keys the scene gave a switched table are removed
/// (those that the overrides set come back when they are applied, whatever their order).
/// The switch is judged against the scene's type, so that switching away and back again
/// drops nothing.
std::vector<TypeSwitch> prepare_type_switches(toml::table& doc, const std::vector<Override>& overrides,
                                              Registry& registry) {
  std::vector<TypeSwitch> out;
  for (const Override& o : overrides) {
    std::vector<std::string> path = split_key(o.key);
    if (path.size() < 2 || path.back() != "type") continue;
    path.pop_back();
    std::optional<std::string> to;
    try {
      to = parse_value(o).get("v")->value<std::string>();
    } catch (const toml::parse_error&) {
      // reported when the override is applied
    }
    if (!to) continue;  // not a name: the validator reports it
    const std::string table = join(path, ".");
    auto it = std::find_if(out.begin(), out.end(), [&](const TypeSwitch& s) { return s.table == table; });
    if (it == out.end()) it = out.insert(out.end(), TypeSwitch{table, {}, {}, {}, {}});
    it->to = *to;
    it->setting = fmt::format("{}={}", o.key, o.value);
  }

  std::vector<std::shared_ptr<const Schema>> keep;
  std::erase_if(out, [&](TypeSwitch& sw) {
    const std::vector<std::string> path = split_key(sw.table);
    const ParamSpec* spec = declared(doc, path, registry, keep);
    if (!spec || spec->type != ParamType::component) return true;
    // The scene's value of the table, and the table that holds it.
    toml::table* parent = &doc;
    for (std::size_t i = 0; i + 1 < path.size() && parent; ++i) {
      toml::node* n = parent->get(path[i]);
      parent = n ? n->as_table() : nullptr;
    }
    toml::node* node = parent ? parent->get(path.back()) : nullptr;
    sw.from = selected_type(node, spec->default_type);
    if (node && node->is_string()) {
      // `kernel = "cubic-spline"`: the same component as a table, so that `.type` can be set.
      toml::table t;
      t.insert("type", sw.from);
      node = parent->insert_or_assign(path.back(), std::move(t)).first->second.as_table();
    }
    if (sw.from == sw.to) return true;
    toml::table* t = node ? node->as_table() : nullptr;
    if (!t) return false;
    // Keys of the table that the overrides set (directly, or as a longer key below them).
    std::vector<std::string> set_again;
    for (const Override& o : overrides) {
      const std::vector<std::string> k = split_key(o.key);
      if (k.size() > path.size() && std::equal(path.begin(), path.end(), k.begin()))
        set_again.push_back(k[path.size()]);
    }
    // Every key goes (those set again come back from their override, positioned there);
    // the others are the ones dropped.
    std::vector<std::string> drop;
    for (auto&& [key, value] : *t)
      if (key.str() != "type") drop.emplace_back(key.str());
    for (const auto& k : drop) {
      t->erase(k);
      if (std::find(set_again.begin(), set_again.end(), k) == set_again.end()) sw.dropped.push_back(k);
    }
    return false;
  });
  return out;
}

/// An override's key the new type of a switched table does not take: the error says how to
/// start the table afresh instead.
void explain_type_switches(std::vector<Diagnostic>& diags, const std::vector<TypeSwitch>& switches) {
  for (Diagnostic& d : diags) {
    if (d.pos.file.rfind(override_source_prefix, 0) != 0) continue;
    for (const TypeSwitch& sw : switches) {
      if (d.message.rfind(fmt::format("unknown key {}.", sw.table), 0) != 0) continue;
      d.message += fmt::format(
          " (--set {} switched {} from '{}' to '{}'; to give it only keys that '{}' takes, replace the whole "
          "table: --set '{}={{type=\"{}\"}}')",
          sw.setting, sw.table, sw.from, sw.to, sw.to, sw.table, sw.to);
      break;
    }
  }
}

}  // namespace

Override parse_override(std::string_view arg) {
  const auto fail = [](std::string message) -> Override {
    throw SceneError(std::vector<Diagnostic>{{SourcePos{std::string(override_source_prefix), 0, 0}, std::move(message)}});
  };
  const std::size_t eq = arg.find('=');
  if (eq == std::string_view::npos) return fail(fmt::format("override '{}' has no '='; expected KEY=VALUE", arg));
  const std::string_view key = trim(arg.substr(0, eq));
  if (key.empty()) return fail(fmt::format("override '{}' has an empty key; expected KEY=VALUE", arg));
  for (const auto& seg : split_key(key)) {
    if (seg.empty()) return fail(fmt::format("override key '{}' has an empty part", key));
    if (!bare_key(seg))
      return fail(fmt::format("override key '{}': '{}' may only contain letters, digits, '_' and '-'", key, seg));
  }
  return {std::string(key), std::string(trim(arg.substr(eq + 1)))};
}

// ---- validation of the whole scene -------------------------------------------------------------

namespace {

BoundaryType boundary_type(const std::string& name) {
  if (name == "periodic") return BoundaryType::periodic;
  if (name == "transmissive") return BoundaryType::transmissive;
  if (name == "inlet") return BoundaryType::inlet;
  if (name == "outlet") return BoundaryType::outlet;
  return BoundaryType::wall;
}

struct Built {
  Params root;
  Context context;
  ReferenceSolution reference;
  std::string reference_name;
};

/// Validates the core tables in dependency order (run -> fluid, geometry -> boundary ->
/// initial), then every domain and the coupling against their components' schemas.
class SceneBuilder {
 public:
  SceneBuilder(const toml::table& doc, std::string file, Registry& registry, std::vector<Diagnostic>& diags)
      : doc_(doc), file_(std::move(file)), root_pos_{file_, 1, 1}, v_(&registry, nullptr, diags),
        registry_(registry) {}

  Built build() {
    auto root = std::make_shared<Params::Impl>();
    root->pos = root_pos_;
    unknown_tables();

    const std::size_t core_start = v_.error_count();
    add(*root, "run", stage_run());
    add(*root, "fluid", stage_fluid());
    add(*root, "geometry", stage_geometry());
    add(*root, "boundary", stage_boundary());
    add(*root, "initial", stage_initial());
    core_ok_ = v_.error_count() == core_start;

    Built out;
    out.context = context();
    reference(out);

    add(*root, "domains", stage_domains(out.context));
    if (domain_count_ > 1 || doc_.contains("coupling")) add(*root, "coupling", stage_coupling(out.context));
    auto output = core_table("output", detail::output_schema());
    if (output->ok && dim_ok_ && geometry_ok_) {
      std::vector<Diagnostic> probe_diags;
      check_probes(Params(output), dim_, bounds_, probe_diags);
      for (auto& d : probe_diags) v_.error(d.pos, d.message);
    }
    add(*root, "output", std::move(output));
    out.root = Params(std::move(root));
    return out;
  }

 private:
  SourcePos pos_at(const toml::node* n, const SourcePos& fallback) const { return n ? pos_of(*n, fallback) : fallback; }

  /// Validates a top-level table. A value that is not a table is reported once; what its
  /// absence would add (missing required keys) is not reported on top.
  std::shared_ptr<Params::Impl> core_table(const std::string& key, const Schema& schema) {
    const toml::node* n = doc_.get(key);
    if (n && !n->is_table()) {
      const SourcePos pos = pos_of(*n, root_pos_);
      v_.error(pos, fmt::format("{}: expected a table, got {}", key, describe_node(*n)));
      std::vector<Diagnostic> ignored;
      auto impl = detail::Validator(nullptr, nullptr, ignored).table(nullptr, schema, key, pos);
      impl->ok = false;
      return impl;
    }
    const toml::table* t = n ? n->as_table() : nullptr;
    return v_.table(t, schema, key, pos_at(t, root_pos_));
  }

  static bool valid(const Params& p, std::string_view key) { return !p.impl().invalid.contains(key); }

  void add(Params::Impl& root, const std::string& key, std::shared_ptr<Params::Impl> impl) {
    if (const toml::node* n = doc_.get(key)) root.key_pos.emplace(key, pos_of(*n, root_pos_));
    toml::table copy = impl->values;
    if (!impl->type.empty()) copy.insert_or_assign("type", impl->type);
    root.values.insert_or_assign(key, std::move(copy));
    root.keys.push_back(key);
    root.subs.emplace(key, std::move(impl));
  }

  void unknown_tables() {
    const std::vector<std::string> valid_tables(detail::scene_tables.begin(), detail::scene_tables.end());
    for (auto&& [key, value] : doc_) {
      if (std::find(valid_tables.begin(), valid_tables.end(), key.str()) != valid_tables.end()) continue;
      v_.error(to_pos(key.source(), pos_of(value, root_pos_)),
               fmt::format("unknown table {}{}", key.str(), detail::suggest(key.str(), valid_tables)));
    }
  }

  std::shared_ptr<Params::Impl> stage_run() {
    // The dimension shapes every other table: read it first, and if it is itself invalid,
    // do not add array-length errors that would only repeat that mistake.
    const toml::node* run = doc_.get("run");
    if (const toml::node* d = run && run->is_table() ? run->as_table()->get("dimension") : nullptr) {
      const auto* i = d->as_integer();
      dim_ok_ = i && i->get() >= 1 && i->get() <= 3;
      if (dim_ok_) dim_ = static_cast<int>(i->get());
    }
    auto impl = core_table("run", detail::run_schema());
    run_ = Params(impl);
    check_intervals(run_);
    return impl;
  }

  /// Simulated-time intervals that ask for more files than a run should write (docs/scenes.md,
  /// "Cost checks"): end_time / output_every profile_NNNN.csv files stay in the output folder,
  /// and end_time / checkpoint_every checkpoints of the whole state are written (a tiny
  /// interval also hung the run loop: 1e-300 never advanced the next output time).
  void check_intervals(const Params& p) {
    if (!valid(p, "end_time")) return;
    const Real end = p.real("end_time");
    const auto check = [&](std::string_view key, std::string_view what) {
      if (!valid(p, key)) return;
      const Real every = p.real(key);
      if (!(every > 0)) return;
      const Real files = end / every;
      if (files <= kMaxFiles * (1.0 + 1e-9)) return;  // 1e-4 / 1e-9 may round above 1e5
      v_.error(p.pos(key), fmt::format("run.{} = {} asks for {:.3g} {} (end_time / {} = {} / {}); at most {:g} are "
                                       "allowed; use {} >= {:.3g} (or 0 for none)",
                                       key, format_real(every), files, what, key, format_real(end),
                                       format_real(every), kMaxFiles, key, end / kMaxFiles));
    };
    check("output_every", "profile snapshots (profile_NNNN.csv files)");
    check("checkpoint_every", "checkpoints of the whole state");
    if (valid(p, "checkpoint_keep") && static_cast<Real>(p.integer("checkpoint_keep")) > kMaxFiles)
      v_.error(p.pos("checkpoint_keep"),
               fmt::format("run.checkpoint_keep = {} is more checkpoints than a run may write ({:g}); each kept "
                           "checkpoint holds the whole state on disk; use checkpoint_keep <= {:g}",
                           p.integer("checkpoint_keep"), kMaxFiles, kMaxFiles));
  }

  std::shared_ptr<Params::Impl> stage_fluid() {
    auto impl = core_table("fluid", detail::fluid_schema(dim_ok_ ? dim_ : 0));
    // Invalid values were replaced by their defaults: the EOS is always usable, and
    // checks that depend on it run only when it is the one the scene asked for.
    const Params p(impl);
    eos_.rho0 = p.real("rho0");
    eos_.c0 = p.real("c0");
    eos_.gamma = p.real("gamma");
    eos_ok_ = valid(p, "rho0") && valid(p, "c0") && valid(p, "gamma");
    if (eos_ok_) {
      // Each value may be finite and in range while B overflows or underflows: the
      // pressure would then be inf or 0/0 everywhere.
      const Real B = eos_.B();
      if (!std::isnormal(B) || !std::isnormal(eos_.c0 * eos_.c0)) {
        // Point at the factor furthest from water (c0 counts twice: it is squared).
        const bool c0_worse = 2.0 * std::abs(std::log(eos_.c0 / 1450.0)) > std::abs(std::log(eos_.rho0 / 1000.0));
        const std::string_view key = c0_worse ? "c0" : "rho0";
        v_.error(p.pos(key), fmt::format("fluid: the Tait stiffness B = rho0 c0^2 / gamma = {} (rho0 = {}, c0 = {}) "
                                         "is not a representable positive number",
                                         format_real(B), format_real(eos_.rho0), format_real(eos_.c0)));
        eos_ok_ = false;
      }
    }
    const auto g = p.reals("gravity");
    for (std::size_t d = 0; d < g.size() && d < 3; ++d) gravity_[d] = g[d];
    fluid_ = p;
    return impl;
  }

  std::shared_ptr<Params::Impl> stage_geometry() {
    auto impl = core_table("geometry", detail::geometry_schema(dim_ok_ ? dim_ : 0));
    const Params p(impl);
    const auto lo = p.reals("lower"), hi = p.reals("upper");
    geometry_ok_ = valid(p, "lower") && valid(p, "upper");
    for (std::size_t d = 0; d < lo.size() && d < hi.size() && d < 3; ++d) {
      bounds_.lower[d] = lo[d];
      bounds_.upper[d] = hi[d];
      if (geometry_ok_ && !(hi[d] > lo[d])) {
        v_.error(p.pos("upper"), fmt::format("geometry.upper[{}] = {} must be greater than geometry.lower[{}] = {}", d,
                                             format_real(hi[d]), d, format_real(lo[d])));
        geometry_ok_ = false;
      } else if (geometry_ok_ && !std::isfinite(hi[d] - lo[d])) {
        v_.error(p.pos("upper"), fmt::format("geometry: the length upper[{0}] - lower[{0}] = {1} - ({2}) overflows",
                                             d, format_real(hi[d]), format_real(lo[d])));
        geometry_ok_ = false;
      } else if (geometry_ok_ && hi[d] - lo[d] < kMinLength) {
        // Below a nanometre a few water molecules span the box: no continuum to model, and
        // the spacings follow it towards the denormals (upper = [1e-300] was accepted).
        v_.error(p.pos("upper"), fmt::format("geometry: the length upper[{0}] - lower[{0}] = {1} m is below {2:g} m, "
                                             "where no continuum is left to model",
                                             d, format_real(hi[d] - lo[d]), kMinLength));
        geometry_ok_ = false;
      }
    }
    return impl;
  }

  std::shared_ptr<Params::Impl> stage_boundary() {
    const toml::node* node = doc_.get("boundary");
    if (const toml::table* t = node ? node->as_table() : nullptr; t && dim_ok_) {
      std::vector<std::string> faces;
      for (int f = 0; f < 2 * dim_; ++f) faces.emplace_back(detail::face_names[static_cast<std::size_t>(f)]);
      for (auto&& [key, value] : *t) {
        const auto at = std::find(detail::face_names.begin(), detail::face_names.end(), key.str());
        if (at - detail::face_names.begin() < 2 * dim_ || at == detail::face_names.end()) continue;
        v_.error(to_pos(key.source(), pos_of(value, root_pos_)),
                 fmt::format("boundary.{}: the scene is {}D (run.dimension = {}); its faces are {}", key.str(), dim_,
                             dim_, join(faces)));
      }
    }
    auto impl = core_table("boundary", detail::boundary_schema());
    const Params p(impl);

    // A face whose type was rejected takes part in no further check.
    static constexpr std::array<std::string_view, 5> types{"wall", "periodic", "transmissive", "inlet", "outlet"};
    std::array<bool, 6> known{};
    for (std::size_t f = 0; f < 6; ++f) {
      const Params b = p.sub(detail::face_names[f]);
      known[f] = std::find(types.begin(), types.end(), b.type()) != types.end();
      if (!known[f]) continue;
      BoundarySpec& spec = boundaries_[f];
      spec.type = boundary_type(b.type());
      if (spec.type == BoundaryType::inlet) {
        spec.u = b.real("u");
        spec.U0 = b.real("U0");
        spec.frequency = b.real("frequency");
      } else if (spec.type == BoundaryType::outlet) {
        spec.p = b.real("p");
        if (eos_ok_ && valid(b, "p") && !(spec.p > -eos_.B()))
          v_.error(b.pos("p"), fmt::format("{}.p = {} is out of range; valid: > -B = {} (tension limit of the fluid)",
                                           b.path(), format_real(spec.p), format_real(-eos_.B())));
      }
    }
    static constexpr const char* axes[] = {"x", "y", "z"};
    for (int d = 0; d < dim_; ++d) {
      const auto lo = static_cast<std::size_t>(2 * d), hi = lo + 1;
      if (!known[lo] || !known[hi]) continue;
      const bool plo = boundaries_[lo].type == BoundaryType::periodic, phi = boundaries_[hi].type == BoundaryType::periodic;
      if (plo == phi) continue;
      const std::string_view pf = detail::face_names[plo ? lo : hi], other = detail::face_names[plo ? hi : lo];
      v_.error(p.pos(pf), fmt::format("boundary.{} is periodic but boundary.{} is '{}'; periodic must be set on both "
                                      "faces of the {} axis",
                                      pf, other, p.sub(other).type(), axes[d]));
    }
    x_periodic_ = known[0] && boundaries_[0].type == BoundaryType::periodic && boundaries_[1].type == BoundaryType::periodic;
    run_boundary_ = p;
    return impl;
  }

  std::shared_ptr<Params::Impl> stage_initial() {
    const toml::node* n = doc_.get("initial");
    const Schema schema =
        detail::initial_schema(eos_.rho0, bounds_.upper[0] - bounds_.lower[0], dim_ok_ ? dim_ : 0);
    const ParamSpec& spec = *schema.find("initial");
    if (!n) {
      std::vector<std::string> types;
      for (const auto& alt : *spec.alternatives) types.push_back(alt.first);
      v_.error(root_pos_, fmt::format("missing required table [initial] (type = one of {})", join(types)));
      return detail::Validator::placeholder("initial", root_pos_, {});
    }
    auto impl = v_.variant(n, spec, "initial", pos_of(*n, root_pos_));
    const Params p(impl);

    const Real lo = bounds_.lower[0], hi = bounds_.upper[0];
    if (p.type() == "riemann") {
      check_riemann_plane(p);
    } else if (p.type() == "taylor-green") {
      check_taylor_green(p);
    } else if (p.type() == "acoustic-pulse") {
      check_acoustic_pulse(p);
    } else if (p.type() == "hydrostatic") {
      check_hydrostatic(p);
    } else if (p.type() == "acoustic-wave" && geometry_ok_ && x_periodic_ && valid(p, "wavelength")) {
      const Real waves = (hi - lo) / p.real("wavelength");
      if (std::abs(waves - std::round(waves)) > 1e-9 * std::max<Real>(1.0, waves) || std::round(waves) < 1.0)
        v_.error(p.pos("wavelength"),
                 fmt::format("initial.wavelength = {} does not fit the periodic domain: its length {} must be a whole "
                             "number of wavelengths",
                             format_real(p.real("wavelength")), format_real(hi - lo)));
    }
    if (eos_ok_) check_states(p);
    if (eos_ok_) check_mach(p);
    if (eos_ok_ && geometry_ok_) check_gravity();
    if (impl->ok) initial_ = p;
    return impl;
  }

  /// `initial.normal` (default the x axis) as a unit vector, nullopt when it is invalid or
  /// not of unit length (reported by check_riemann_plane).
  [[nodiscard]] std::optional<std::array<Real, 3>> riemann_normal(const Params& p) const {
    std::array<Real, 3> n{1, 0, 0};
    if (!p.has("normal")) return n;
    if (!valid(p, "normal")) return std::nullopt;
    const auto v = p.reals("normal");
    if (v.size() != static_cast<std::size_t>(dim_)) return std::nullopt;
    Real len2 = 0;
    for (const Real x : v) len2 += x * x;
    const Real len = std::sqrt(len2);
    if (!(std::abs(len - 1.0) <= kUnitTolerance)) return std::nullopt;
    n = {0, 0, 0};
    for (std::size_t d = 0; d < v.size(); ++d) n[d] = v[d] / len;
    return n;
  }

  /// The discontinuity normal . x = x0 of a riemann initial state: a unit normal, and a
  /// plane that cuts the box (docs/scenes.md, [initial]).
  void check_riemann_plane(const Params& p) {
    if (p.has("normal") && valid(p, "normal") && dim_ok_) {
      const auto v = p.reals("normal");
      Real len2 = 0;
      for (const Real x : v) len2 += x * x;
      const Real len = std::sqrt(len2);
      if (v.size() == static_cast<std::size_t>(dim_) && !(std::abs(len - 1.0) <= kUnitTolerance)) {
        std::string hint;
        if (len > 0 && std::isfinite(len)) {
          std::vector<Real> unit;
          for (const Real x : v) unit.push_back(x / len);
          hint = fmt::format("; use {} (normal / |normal|)", format_reals(unit, true));
        }
        v_.error(p.pos("normal"), fmt::format("initial.normal = {} is not a unit vector: its length is {:.10g}{}",
                                              format_reals(v), len, hint));
      }
    }
    if (!geometry_ok_ || !valid(p, "x0")) return;
    const auto n = riemann_normal(p);
    if (!n) return;
    const Real x0 = p.real("x0");
    // The plane cuts the box where normal . x takes values on both sides of x0: between
    // the smallest and the largest normal . corner.
    Real lo = 0, hi = 0;
    for (int d = 0; d < dim_; ++d) {
      const auto a = static_cast<std::size_t>(d);
      lo += std::min((*n)[a] * bounds_.lower[a], (*n)[a] * bounds_.upper[a]);
      hi += std::max((*n)[a] * bounds_.lower[a], (*n)[a] * bounds_.upper[a]);
    }
    if (x0 > lo && x0 < hi) return;
    if (!p.has("normal")) {
      v_.error(p.pos("x0"), fmt::format("initial.x0 = {} is outside the domain; valid: ({}, {})", format_real(x0),
                                        bounds_.lower[0], bounds_.upper[0]));
    } else {
      v_.error(p.pos("x0"), fmt::format("initial.x0 = {}: the plane normal . x = x0 (normal = {}) does not cut the "
                                        "box; valid: ({:.10g}, {:.10g}), the range of normal . x over the box",
                                        format_real(x0), format_reals(p.reals("normal")), lo, hi));
    }
  }

  /// Every face periodic and every side of the same length (relative 1e-9).
  void check_taylor_green(const Params& p) {
    if (!dim_ok_) return;
    if (dim_ == 1) {
      v_.error(p.pos("type"), "initial: taylor-green needs run.dimension = 2 or 3 (the scene is 1D)");
      return;
    }
    static constexpr const char* axes[] = {"x", "y", "z"};
    std::vector<std::string> not_periodic;
    for (int f = 0; f < 2 * dim_; ++f)
      if (boundaries_[static_cast<std::size_t>(f)].type != BoundaryType::periodic)
        not_periodic.emplace_back(detail::face_names[static_cast<std::size_t>(f)]);
    if (!not_periodic.empty())
      v_.error(p.pos("type"), fmt::format("initial: taylor-green needs a periodic box, but boundary.{} {} not "
                                          "periodic; set every face periodic",
                                          join(not_periodic, ", boundary."), not_periodic.size() == 1 ? "is" : "are"));
    if (!geometry_ok_) return;
    const Real L = bounds_.upper[0] - bounds_.lower[0];
    std::vector<std::string> sides;
    bool square = true;
    for (int d = 0; d < dim_; ++d) {
      const auto a = static_cast<std::size_t>(d);
      const Real len = bounds_.upper[a] - bounds_.lower[a];
      sides.push_back(fmt::format("L{} = {}", axes[d], format_real(len)));
      if (std::abs(len - L) > 1e-9 * L) square = false;
    }
    if (!square)
      v_.error(p.pos("type"), fmt::format("initial: taylor-green needs a {} box of equal sides, got {}; make "
                                          "geometry.upper - geometry.lower the same on every axis",
                                          dim_ == 2 ? "square" : "cubic", join(sides)));
  }

  /// The pulse's centre inside the box, its density positive; a warning when end_time lets
  /// it reach a face (the reference is the free-space solution).
  void check_acoustic_pulse(const Params& p) {
    static constexpr const char* axes[] = {"x", "y", "z"};
    if (geometry_ok_ && valid(p, "center") && p.has("center")) {
      const auto c = p.reals("center");
      for (std::size_t d = 0; d < c.size() && d < static_cast<std::size_t>(dim_); ++d) {
        if (c[d] > bounds_.lower[d] && c[d] < bounds_.upper[d]) continue;
        v_.error(p.pos("center"), fmt::format("initial.center = {} is outside the box: center[{}] = {} is not in "
                                              "({}, {}), the box along {}",
                                              format_reals(c), d, format_real(c[d]), bounds_.lower[d],
                                              bounds_.upper[d], axes[d]));
        return;
      }
    }
    if (eos_ok_ && valid(p, "amplitude")) {
      const Real A = p.real("amplitude");
      const Real rho_min = eos_.rho0 + std::min<Real>(A, 0.0) / (eos_.c0 * eos_.c0);
      if (!(rho_min > eos_.vacuum_density()))
        v_.error(p.pos("amplitude"),
                 fmt::format("initial.amplitude = {} Pa gives a density rho0 + amplitude / c0^2 = {:.6g} kg/m^3 at "
                             "the centre, below the vacuum density {:g} kg/m^3 (1 % of rho0); a linear-acoustics "
                             "pulse needs |amplitude| << rho0 c0^2 = {:.6g} Pa",
                             format_real(A), rho_min, eos_.vacuum_density(), eos_.rho0 * eos_.c0 * eos_.c0));
    }
    if (!geometry_ok_ || !eos_ok_ || !valid(p, "center") || !valid(p, "width") || !valid(run_, "end_time")) return;
    const auto c = p.reals("center");
    if (c.size() != static_cast<std::size_t>(dim_)) return;
    // The nearest face, and when the pulse (its front c0 t + 3 widths: exp(-9) = 1e-4 of the
    // amplitude) reaches it.
    Real gap = std::numeric_limits<Real>::infinity();
    std::string face;
    for (int d = 0; d < dim_; ++d) {
      const auto a = static_cast<std::size_t>(d);
      for (const bool upper : {false, true}) {
        const Real g = upper ? bounds_.upper[a] - c[a] : c[a] - bounds_.lower[a];
        if (g < gap) {
          gap = g;
          face = detail::face_names[2 * a + (upper ? 1 : 0)];
        }
      }
    }
    const Real width = p.real("width"), end = run_.real("end_time");
    const Real reach = gap - kPulseWidths * width;
    if (eos_.c0 * end <= reach) return;
    const Real t_reach = std::max<Real>(0.0, reach / eos_.c0);
    log().warn("{}: initial: the acoustic pulse (centre {}, width {} m) reaches boundary.{} at t = {:.4g} s, before "
               "run.end_time = {} s (front c0 t + {:g} widths, {:.3g} m away): the reference is the free-space "
               "solution, so the errors in summary.json will include what that face reflects or lets in",
               file_, format_reals(c), format_real(width), face, t_reach, format_real(end), kPulseWidths, gap);
  }

  /// The hydrostatic column of `initial.type = "hydrostatic"` (docs/scenes.md, docs/theory.md
  /// §9.8): q = (rho/rho0)^(gamma-1) = q_s + (gamma-1) |g| (surface - h) / c0^2 at the height
  /// h = -g/|g| . x, q_s that of p_surface. nullopt without gravity or usable keys.
  struct Column {
    Tait eos;
    int dim = 1;
    std::array<Real, 3> up{0, 0, 0};  ///< -g / |g|
    Real g = 0, surface = 0, q_s = 1;
    [[nodiscard]] Real height(const Real* x) const {
      Real h = 0;
      for (int d = 0; d < dim; ++d) h += up[static_cast<std::size_t>(d)] * x[d];
      return h;
    }
    [[nodiscard]] Real q_at(Real h) const { return q_s + (eos.gamma - 1.0) * g * (surface - h) / (eos.c0 * eos.c0); }
    [[nodiscard]] Real rho_at(Real h) const {
      const Real q = q_at(h);
      return q > 0 ? eos.rho0 * std::pow(q, 1.0 / (eos.gamma - 1.0)) : 0.0;
    }
    /// The lowest and highest heights of the box.
    [[nodiscard]] std::pair<Real, Real> range(const Box& b) const {
      Real lo = 0, hi = 0;
      for (int d = 0; d < dim; ++d) {
        const auto a = static_cast<std::size_t>(d);
        lo += std::min(up[a] * b.lower[a], up[a] * b.upper[a]);
        hi += std::max(up[a] * b.lower[a], up[a] * b.upper[a]);
      }
      return {lo, hi};
    }
  };
  [[nodiscard]] std::optional<Column> column(const Params& p) const {
    if (!eos_ok_ || !dim_ok_ || !valid(fluid_, "gravity") || !valid(p, "surface") || !valid(p, "p_surface"))
      return std::nullopt;
    Column c;
    c.eos = eos_;
    c.dim = dim_;
    Real g2 = 0;
    for (int d = 0; d < dim_; ++d) g2 += gravity_[static_cast<std::size_t>(d)] * gravity_[static_cast<std::size_t>(d)];
    if (!(g2 > 0)) return std::nullopt;
    c.g = std::sqrt(g2);
    for (int d = 0; d < dim_; ++d) c.up[static_cast<std::size_t>(d)] = -gravity_[static_cast<std::size_t>(d)] / c.g;
    c.surface = p.real("surface");
    c.q_s = Tait::power(p.real("p_surface") / eos_.B() + 1.0, (eos_.gamma - 1.0) / eos_.gamma);
    return c;
  }

  /// initial.type = "hydrostatic": gravity, a surface that cuts the box, no cavitation.
  void check_hydrostatic(const Params& p) {
    if (!eos_ok_ || !dim_ok_ || !valid(fluid_, "gravity")) return;
    Real g2 = 0;
    for (int d = 0; d < dim_; ++d) g2 += gravity_[static_cast<std::size_t>(d)] * gravity_[static_cast<std::size_t>(d)];
    if (!(g2 > 0)) {
      v_.error(p.pos("type"), fmt::format("initial: hydrostatic needs gravity, but fluid.gravity is zero; set it, "
                                          "e.g. fluid.gravity = {} (m/s^2)",
                                          dim_ == 1 ? "[-9.81]" : dim_ == 2 ? "[0.0, -9.81]" : "[0.0, 0.0, -9.81]"));
      return;
    }
    if (valid(p, "p_surface") && !(p.real("p_surface") > -eos_.B() * (1.0 - std::pow(0.01, eos_.gamma)))) {
      v_.error(p.pos("p_surface"),
               fmt::format("initial.p_surface = {} Pa is at or below the tension limit: the vacuum density {:g} "
                           "kg/m^3 (1 % of rho0) has p = {:.6g} Pa",
                           format_real(p.real("p_surface")), eos_.vacuum_density(),
                           eos_.pressure(eos_.vacuum_density())));
      return;
    }
    const auto c = column(p);
    if (!c || !geometry_ok_) return;
    const auto [lo, hi] = c->range(bounds_);
    const Real tol = 1e-12 * std::max<Real>(1.0, hi - lo);
    if (c->surface < lo - tol || c->surface > hi + tol) {
      v_.error(p.pos("surface"),
               fmt::format("initial.surface = {} m is outside the box: heights -g/|g| . x in the box range over "
                           "[{:.6g}, {:.6g}] m (fluid.gravity = {}); put the surface inside, e.g. {:.6g} for a full tank",
                           format_real(c->surface), lo, hi, format_reals(fluid_.reals("gravity")), hi));
      return;
    }
    // The least dense point is the highest one (tension above the surface, p_surface < 0).
    const Real rho_top = c->rho_at(hi);
    if (!(c->q_at(hi) > 0))
      v_.error(p.pos("surface"),
               fmt::format("initial: the hydrostatic column cavitates: at the top of the box (height {:.6g} m) the "
                           "pressure would be below the tension limit -B = {:.6g} Pa; raise initial.p_surface or "
                           "lower the top of the box",
                           hi, -eos_.B()));
    else if (!(rho_top > eos_.vacuum_density()))
      v_.error(p.pos("surface"),
               fmt::format("initial: the hydrostatic column cavitates: at the top of the box (height {:.6g} m) the "
                           "density would be {:.6g} kg/m^3, below the vacuum density {:g} kg/m^3 (1 % of rho0); "
                           "raise initial.p_surface or lower the top of the box",
                           hi, rho_top, eos_.vacuum_density()));
    const Real rho_bottom = c->rho_at(lo);
    if (!std::isfinite(eos_.pressure(rho_bottom)) || !std::isnormal(eos_.sound_speed(rho_bottom)))
      v_.error(p.pos("p_surface"), fmt::format("initial: the hydrostatic density at the bottom of the box, {:.6g} "
                                               "kg/m^3, cannot be represented with this fluid",
                                               rho_bottom));
  }

  /// "[0.6, 0.8]" (format_real entries, or 6 significant digits when `short_form`).
  static std::string format_reals(const std::vector<Real>& v, bool short_form = false) {
    std::vector<std::string> parts;
    for (const Real x : v) parts.push_back(short_form ? fmt::format("{:.6g}", x) : format_real(x));
    return "[" + join(parts) + "]";
  }

  /// The initial velocity of a uniform state: `u` as a number (along x) or per axis.
  [[nodiscard]] std::array<Real, 3> uniform_velocity(const Params& p) const {
    std::array<Real, 3> v{0, 0, 0};
    if (!valid(p, "u") || !p.has("u")) return v;
    const auto u = p.reals("u");
    for (std::size_t d = 0; d < u.size() && d < 3; ++d) v[d] = u[d];
    return v;
  }
  static Real norm(const std::array<Real, 3>& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

  /// The pressure range of a Taylor-Green vortex about its base pressure: +-rho U^2 / 2
  /// (2D), +-3/8 rho U^2 (3D).
  [[nodiscard]] Real taylor_green_swing(const Params& p) const {
    const Real rho = p.real("rho"), U = p.real("U");
    return (dim_ == 3 ? 0.375 : 0.5) * rho * U * U;
  }

  /// The largest |u| of the initial state and the inlets, and the largest sound speed of
  /// the initial densities (nullopt while the initial table is unusable): the signal speeds
  /// of the time-step estimate. They are lower bounds of what the run will see.
  struct Speeds {
    Real c = 0, u = 0;
  };
  [[nodiscard]] Speeds initial_speeds(const Params& p) const {
    Speeds s;
    const auto add = [&](const Params& t, Real extra_u) {
      if (!valid(t, "rho") || !t.has("rho")) return;
      s.c = std::max(s.c, eos_.sound_speed(t.real("rho")));
      if (valid(t, "u") && t.has("u")) s.u = std::max(s.u, std::abs(t.real("u")) + extra_u);
    };
    if (p.type() == "riemann") {
      for (const char* side : {"left", "right"})
        if (p.impl().subs.contains(side)) add(p.sub(side), 0.0);
    } else if (p.type() == "uniform") {
      if (valid(p, "rho")) s.c = eos_.sound_speed(p.real("rho"));
      s.u = norm(uniform_velocity(p));
    } else if (p.type() == "acoustic-wave") {
      add(p, valid(p, "amplitude") ? std::abs(p.real("amplitude")) : 0.0);
    } else if (p.type() == "taylor-green" && valid(p, "rho") && valid(p, "U")) {
      // The densest point, at the pressure maximum.
      s.c = eos_.sound_speed(eos_.density(eos_.pressure(p.real("rho")) + taylor_green_swing(p)));
      s.u = std::abs(p.real("U"));
    } else if (p.type() == "acoustic-pulse" && valid(p, "amplitude")) {
      const Real A = p.real("amplitude");
      s.c = eos_.sound_speed(eos_.rho0 + std::max<Real>(A, 0.0) / (eos_.c0 * eos_.c0));
      s.u = std::abs(A) / (eos_.rho0 * eos_.c0);
    } else if (p.type() == "hydrostatic") {
      // The densest point, at the bottom of the box.
      if (const auto c = column(p); c && geometry_ok_) s.c = eos_.sound_speed(c->rho_at(c->range(bounds_).first));
    }
    for (const BoundarySpec& b : boundaries_)
      if (b.type == BoundaryType::inlet) s.u = std::max(s.u, std::abs(b.u) + std::abs(b.U0));
    if (!(s.c > 0) || !std::isfinite(s.c)) s.c = eos_.c0;
    return s;
  }

  /// A supersonic uniform state, acoustic wave or inlet: the Tait fluid models a weakly compressible liquid
  /// (density changes of a few per cent), so |u| > c means that c0 is not the liquid's
  /// sound speed (the "c0 so small", e.g. c0 = 1 m/s under a 100 m/s flow).
  void check_mach(const Params& p) {
    // `what` = value, or just `what` when it names the value itself (with_value false).
    const auto check = [&](const Params& t, std::string_view key, Real rho, Real u, std::string_view what,
                           bool with_value = true) {
      const Real c = eos_.sound_speed(rho);
      const Real mach = std::abs(u) / c;
      if (!(mach > kMaxMach)) return;
      const std::string named = with_value ? fmt::format("{} = {}", what, format_real(u)) : std::string(what);
      v_.error(t.pos(key), fmt::format("{} m/s is supersonic: Mach {:.3g} (|u| / c = {} / {:.6g} m/s, c at rho = "
                                       "{}); the Tait fluid models a weakly compressible liquid, at most Mach {:g}; "
                                       "raise fluid.c0 (now {}) or lower the velocity",
                                       named, mach, format_real(std::abs(u)), c, format_real(rho),
                                       kMaxMach, format_real(eos_.c0)));
    };
    const auto state = [&](const Params& t, Real extra) {
      if (!valid(t, "rho") || !valid(t, "u") || !t.has("rho") || !t.has("u")) return;
      check(t, "u", t.real("rho"), std::abs(t.real("u")) + extra, t.path() + ".u" + (extra > 0 ? " + amplitude" : ""));
    };
    // Riemann data are left to the exact solver: strong and cavitating waves are legitimate
    // scenes whose run must fail (exit 3, "vacuum in Riemann problem"); a state supersonic
    // everywhere (uniform, acoustic wave, inlet) is what a wrong c0 gives.
    if (p.type() == "uniform" && p.has("u") && valid(p, "u") && p.is_array("u")) {
      // initial.u = [300.0, 400.0] (|u| = 500.0) m/s is supersonic: ...
      if (valid(p, "rho"))
        check(p, "u", p.real("rho"), norm(uniform_velocity(p)),
              fmt::format("{}.u = {} (|u| = {})", p.path(), format_reals(p.reals("u")),
                          format_real(norm(uniform_velocity(p)))),
              false);
    } else if (p.type() == "uniform") {
      state(p, 0.0);
    } else if (p.type() == "acoustic-wave" && valid(p, "amplitude")) {
      state(p, std::abs(p.real("amplitude")));
    } else if (p.type() == "taylor-green" && valid(p, "rho") && valid(p, "U")) {
      check(p, "U", p.real("rho"), p.real("U"), p.path() + ".U");
    }
    const Params b = run_boundary_;
    for (std::size_t f = 0; f < boundaries_.size(); ++f) {
      const BoundarySpec& spec = boundaries_[f];
      if (spec.type != BoundaryType::inlet || !b.impl().subs.contains(detail::face_names[f])) continue;
      const Params face = b.sub(detail::face_names[f]);
      const Real u = std::abs(spec.u) + std::abs(spec.U0);
      check(face, spec.U0 != 0.0 ? "U0" : "u", eos_.rho0, u, face.path() + " |u| + |U0|");
    }
  }

  /// Gravity whose hydrostatic pressure over the box, rho0 |g| L, exceeds the Tait
  /// stiffness B: the liquid at the bottom would be compressed by more than 2^(1/gamma)
  /// (10 % for water), beyond the weakly compressible model (g = 9.81 over 1 m of water
  /// is 3e-5 B).
  void check_gravity() {
    for (int d = 0; d < dim_; ++d) {
      const auto k = static_cast<std::size_t>(d);
      const Real length = bounds_.upper[k] - bounds_.lower[k];
      const Real head = eos_.rho0 * std::abs(gravity_[k]) * length;
      if (!(head > eos_.B())) continue;
      v_.error(fluid_.pos("gravity"),
               fmt::format("fluid.gravity[{}] = {} m/s^2 gives a hydrostatic pressure rho0 |g| L = {:.3g} Pa over the "
                           "box (L = {}), more than the Tait stiffness B = {:.6g} Pa: the liquid would be compressed "
                           "beyond the weakly compressible model; use |g| <= B / (rho0 L) = {:.3g} m/s^2",
                           d, format_real(gravity_[k]), head, format_real(length), eos_.B(),
                           eos_.B() / (eos_.rho0 * length)));
    }
  }

  /// Initial densities whose pressure or sound speed the fluid cannot represent (rho0 =
  /// 1000 and rho = 1e300 gives (rho/rho0)^gamma = inf) would fail at the first step.
  void check_states(const Params& p) {
    const auto check = [&](const Params& t, std::string_view key) {
      if (!valid(t, key) || !t.has(key)) return;
      const Real rho = t.real(key);
      const Real pressure = eos_.pressure(rho), c = eos_.sound_speed(rho);
      if (std::isfinite(pressure) && std::isnormal(c)) return;
      v_.error(t.pos(key), fmt::format("{}.{} = {} cannot be represented with this fluid (rho0 = {}, gamma = {}): "
                                       "pressure {}, sound speed {}",
                                       t.path(), key, format_real(rho), format_real(eos_.rho0),
                                       format_real(eos_.gamma), format_real(pressure), format_real(c)));
    };
    if (p.type() == "riemann") {
      for (const char* side : {"left", "right"})
        if (p.impl().subs.contains(side)) check(p.sub(side), "rho");
    } else if (p.type() == "uniform" || p.type() == "acoustic-wave" || p.type() == "taylor-green") {
      check(p, "rho");
    }
    // The vortex's pressure minimum must stay above the tension limit -B (and its maximum
    // representable): U^2 rho / 2 > B + p(rho) leaves the centre of each vortex without a
    // density.
    if (p.type() == "taylor-green" && dim_ok_ && dim_ >= 2 && valid(p, "rho") && valid(p, "U")) {
      const Real base = eos_.pressure(p.real("rho")), swing = taylor_green_swing(p);
      const Real p_vac = eos_.pressure(eos_.vacuum_density());
      const std::string head = fmt::format("initial.U = {} m/s swings the pressure by +-{:.6g} Pa about p(rho) = {:.6g} Pa",
                                           format_real(p.real("U")), swing, base);
      if (!(base - swing > p_vac)) {
        // The largest |U| whose trough stays above the vacuum pressure.
        const Real u_max = std::sqrt(std::max<Real>(0.0, base - p_vac) / (taylor_green_swing(p) / (p.real("U") * p.real("U"))));
        v_.error(p.pos("U"), fmt::format("{}: the trough {:.6g} Pa is below the vacuum pressure {:.6g} Pa of the fluid "
                                         "(density 1 % of rho0, near the tension limit -B): the vortices' centres would "
                                         "cavitate; use |U| < {:.4g} m/s",
                                         head, base - swing, p_vac, u_max));
      } else if (!std::isfinite(eos_.density(base + swing))) {
        v_.error(p.pos("U"), fmt::format("{}: the peak {:.6g} Pa has no representable density; lower U", head,
                                         base + swing));
      }
    }
  }

  Context context() const {
    Context ctx;
    ctx.dim = dim_;
    ctx.eos = eos_;
    ctx.gravity = gravity_;
    ctx.bounds = bounds_;
    ctx.boundaries = boundaries_;
    return ctx;
  }

  /// Initial state and exact reference (docs/scenes.md, [initial]).
  void reference(Built& out) const {
    if (initial_.type().empty()) return;
    const int dim = dim_;
    const Tait eos = eos_;
    const Params p = initial_;
    const auto put = [dim](Real* v, Real u) {
      v[0] = u;
      for (int d = 1; d < dim; ++d) v[d] = 0.0;
    };

    if (p.type() == "riemann") {
      // The plane normal . x = x0; u is the velocity along the normal (1D: n = (1), the
      // same bits as x[0] and u).
      const auto normal = riemann_normal(p);
      if (!normal) return;  // reported by check_riemann_plane
      const std::array<Real, 3> n = *normal;
      const Real x0 = p.real("x0");
      const RiemannState left{p.sub("left").real("rho"), p.sub("left").real("u")};
      const RiemannState right{p.sub("right").real("rho"), p.sub("right").real("u")};
      const auto along = [dim, n](const Real* x) {
        Real s = 0;
        for (int d = 0; d < dim; ++d) s += n[static_cast<std::size_t>(d)] * x[d];
        return s;
      };
      const auto put_normal = [dim, n](Real* v, Real u) {
        for (int d = 0; d < dim; ++d) v[d] = u * n[static_cast<std::size_t>(d)];
      };
      out.context.initial = [=](const Real* x, Real& rho, Real* v) {
        const RiemannState s = along(x) < x0 ? left : right;
        rho = s.rho;
        put_normal(v, s.u);
      };
      const auto exact = ExactRiemann::solve(eos, left, right);
      if (!exact) {
        // Cavitating data are a legitimate scene: the run itself must fail (exit 3).
        out.reference_name = "none (vacuum)";
        return;
      }
      out.reference = [=, sol = *exact](const Real* x, Real t, Real& rho, Real* v) {
        const Real xn = along(x);
        const RiemannState s = t > 0 ? sol.sample((xn - x0) / t) : (xn < x0 ? left : right);
        rho = s.rho;
        put_normal(v, s.u);
      };
      out.reference_name = "exact-riemann";
    } else if (p.type() == "uniform") {
      const Real rho0 = p.real("rho");
      const std::array<Real, 3> u0 = uniform_velocity(p);
      const auto constant = [=](const Real*, Real& rho, Real* v) {
        rho = rho0;
        for (int d = 0; d < dim; ++d) v[d] = u0[static_cast<std::size_t>(d)];
      };
      out.context.initial = constant;
      const BoundarySpec& in = boundaries_[0];
      if (in.type == BoundaryType::inlet && in.U0 != 0.0 && in.frequency > 0.0) {
        const bool at_rest =
            norm(u0) == 0.0 && in.u == 0.0 && std::abs(rho0 - eos.rho0) <= 1e-12 * eos.rho0;
        if (!at_rest) {
          out.reference_name = "none (inlet into fluid not at rest at rho0)";
          return;
        }
        const SimpleWaveInlet wave(eos, in.U0, in.frequency);
        const Real x_in = bounds_.lower[0];
        out.reference = [=](const Real* x, Real t, Real& rho, Real* v) {
          const RiemannState s = wave.sample(x[0] - x_in, t);
          rho = s.rho;
          put(v, s.u);
        };
        out.reference_name = "simple-wave-inlet";
      } else {
        out.reference = [=](const Real* x, Real, Real& rho, Real* v) { constant(x, rho, v); };
        out.reference_name = "uniform";
      }
    } else if (p.type() == "acoustic-wave") {
      const PeriodicSimpleWave wave(eos, p.real("amplitude"), p.real("wavelength"), p.real("rho"), p.real("u"),
                                    bounds_.lower[0]);
      out.context.initial = [=](const Real* x, Real& rho, Real* v) {
        const RiemannState s = wave.sample(x[0], 0.0);
        rho = s.rho;
        put(v, s.u);
      };
      if (!x_periodic_) {
        out.reference_name = "none (acoustic-wave needs periodic x boundaries)";
        return;
      }
      out.reference = [=](const Real* x, Real t, Real& rho, Real* v) {
        const RiemannState s = wave.sample(x[0], t);
        rho = s.rho;
        put(v, s.u);
      };
      out.reference_name = "periodic-simple-wave";
    } else if (p.type() == "taylor-green") {
      if (dim < 2) return;  // refused by check_taylor_green
      const TaylorGreen vortex(eos, dim, p.real("U"), bounds_.upper[0] - bounds_.lower[0], p.real("rho"),
                               bounds_.lower);
      const auto field = [=](const Real* x, Real& rho, Real* v) {
        Real pressure = 0;
        vortex.sample(x, pressure, rho, v);
      };
      out.context.initial = field;
      if (dim == 3) {
        // The 3D vortex stretches and breaks down: its initial field is no solution at t > 0.
        out.reference_name = "none (the 3D Taylor-Green vortex is not steady)";
        return;
      }
      // Steady for the incompressible Euler equations; the weakly compressible flow departs
      // from it by O(Ma^2) (docs/theory.md §9.6).
      out.reference = [=](const Real* x, Real, Real& rho, Real* v) { field(x, rho, v); };
      out.reference_name = "taylor-green";
    } else if (p.type() == "acoustic-pulse") {
      const auto c = p.reals("center");
      std::array<Real, 3> center{0, 0, 0};
      for (std::size_t d = 0; d < c.size() && d < 3; ++d) center[d] = c[d];
      // The farthest corner of the box from the centre: the 2D table's range.
      Real reach2 = 0;
      for (int d = 0; d < dim; ++d) {
        const auto a = static_cast<std::size_t>(d);
        const Real far = std::max(center[a] - bounds_.lower[a], bounds_.upper[a] - center[a]);
        reach2 += far * far;
      }
      const Real A = p.real("amplitude"), width = p.real("width");
      const AcousticPulse pulse(eos, dim, A, width, center, 1.01 * std::sqrt(reach2));
      out.context.initial = [=](const Real* x, Real& rho, Real* v) {
        Real r2 = 0;
        for (int d = 0; d < dim; ++d) {
          const Real e = x[d] - center[static_cast<std::size_t>(d)];
          r2 += e * e;
        }
        rho = eos.rho0 + A * std::exp(-r2 / (width * width)) / (eos.c0 * eos.c0);
        for (int d = 0; d < dim; ++d) v[d] = 0.0;
      };
      out.reference = [=](const Real* x, Real t, Real& rho, Real* v) {
        Real p_prime = 0;
        pulse.sample(x, t, p_prime, rho, v);
      };
      out.reference_name = "acoustic-pulse";
    } else if (p.type() == "hydrostatic") {
      // docs/theory.md §9.8: the fluid at rest, exact Tait hydrostatics; the reference is the
      // same state, so summary.json's errors measure the departure from rest.
      const auto c = column(p);
      if (!c) return;  // refused by check_hydrostatic
      const auto field = [col = *c, dim](const Real* x, Real& rho, Real* v) {
        rho = col.rho_at(col.height(x));
        for (int d = 0; d < dim; ++d) v[d] = 0.0;
      };
      out.context.initial = field;
      out.reference = [=](const Real* x, Real, Real& rho, Real* v) { field(x, rho, v); };
      out.reference_name = "hydrostatic";
    }
  }

  std::shared_ptr<Params::Impl> stage_domains(const Context& base) {
    const toml::node* n = doc_.get("domains");
    auto out = detail::Validator::placeholder("domains", pos_at(n, root_pos_), {});
    const std::string hint = fmt::format("add a table [domains.NAME] with solver = \"...\"{}",
                                         detail::suggest("", registry_.names(Category::solver)));
    if (!n) {
      v_.error(root_pos_, "the scene has no domain; " + hint);
      return out;
    }
    const toml::table* t = n->as_table();
    if (!t) {
      v_.error(out->pos, fmt::format("domains: expected a table of named domains, got {}", describe_node(*n)));
      return out;
    }
    if (t->empty()) {
      v_.error(out->pos, "the scene has no domain; " + hint);
      return out;
    }

    // Scene order (the order of the file), so that outputs list domains as written;
    // domains created by overrides come last.
    std::vector<std::pair<std::string, const toml::node*>> domains;
    for (auto&& [key, value] : *t) domains.emplace_back(std::string(key.str()), &value);
    const auto order = [this](const toml::node* x) {
      const SourcePos p = pos_of(*x, {});
      return std::pair{p.line > 0 && p.file == file_ ? 0 : 1, std::pair{p.line, p.column}};
    };
    std::stable_sort(domains.begin(), domains.end(),
                     [&](const auto& a, const auto& b) { return order(a.second) < order(b.second); });

    for (const auto& [name, node] : domains) {
      const std::string path = "domains." + name;
      const SourcePos pos = pos_of(*node, out->pos);
      if (!bare_key(name))
        v_.error(pos, fmt::format("domain name '{}' may only contain letters, digits, '_' and '-'", name));
      Context ctx = base;
      ctx.domain_name = name;
      // A count that cannot fit is refused before the solver's own check, which may
      // compute with it (lattice sizes, grading ratios).
      const bool fits = fits_in_memory(*node, path);
      all_fit_ = all_fit_ && fits;
      v_.set_context(core_ok_ && fits ? &ctx : nullptr);
      const std::size_t errors_before = v_.error_count();
      auto impl = v_.component(node, Category::solver, "", path, pos, "solver");
      v_.set_context(nullptr);
      if (v_.error_count() != errors_before) reported_domains_.insert(name);
      out->key_pos.emplace(name, pos);
      out->values.insert_or_assign(name, impl->values);
      out->keys.push_back(name);
      out->subs.emplace(name, std::move(impl));
    }
    domain_count_ = domains.size();
    if (core_ok_ && geometry_ok_) check_regions(*out);
    // A domain refused for its memory is not costed again.
    if (core_ok_ && geometry_ok_ && all_fit_) check_cost(*out);
    return out;
  }

  /// What the time-step estimate knows of one domain of the in-tree solvers.
  struct DomainCost {
    Params p;
    bool particles = false;
    Real points = 0;     ///< particles or cells in total (the product over the axes)
    std::array<Real, 3> spacing{0, 0, 0};  ///< per axis: sph-ale the lattice spacing; fv the largest cell
    std::array<Real, 3> extent{0, 0, 0};   ///< fv: the region's length per axis
    bool per_axis_cells = false;           ///< fv: `cells` given per axis
    bool stretched = false;                ///< fv: a stretching other than 1 on some axis
    Real smallest = 0;   ///< sph-ale: h; fv: the smallest cell (the CFL length)
    Real speed = 0;      ///< signal speed of the CFL condition
    Real dt = 0;         ///< cfl * smallest / speed
    std::string length;  ///< what `smallest` is, for the message
  };

  /// The box of a domain's validated `region` (1D `[lower, upper]`; `{ lower = [...], upper
  /// = [...] }`, one entry per axis), the global box when it has none; nullopt for a shape
  /// this dimension does not take (the solver's schema or check reports it). Never reads a
  /// table-form value with reals().
  [[nodiscard]] std::optional<Box> region_box(const Params& p) const {
    Box b = bounds_;
    if (!p.has("region")) return b;
    const auto dim = static_cast<std::size_t>(dim_);
    if (p.is_table("region")) {
      const Params r = p.sub("region");
      if (!r.has("lower") || !r.has("upper") || r.is_table("lower") || r.is_table("upper")) return std::nullopt;
      const auto lo = r.reals("lower"), hi = r.reals("upper");
      if (lo.size() != dim || hi.size() != dim) return std::nullopt;
      for (std::size_t d = 0; d < dim; ++d) {
        b.lower[d] = lo[d];
        b.upper[d] = hi[d];
      }
      return b;
    }
    const auto r = p.reals("region");
    if (dim != 1 || r.size() != 2) return std::nullopt;
    b.lower[0] = r[0];
    b.upper[0] = r[1];
    return b;
  }

  /// "[0.4, 0.6]" in 1D, "[0.4, 0.6] x [0.2, 0.8]" in 2D/3D.
  [[nodiscard]] std::string format_box(const Box& b) const {
    std::vector<std::string> axes;
    for (int d = 0; d < dim_; ++d) {
      const auto a = static_cast<std::size_t>(d);
      axes.push_back(fmt::format("[{}, {}]", format_real(b.lower[a]), format_real(b.upper[a])));
    }
    return join(axes, " x ");
  }

  /// A validated `stretching` along axis d: a number (every axis) or one entry per axis.
  [[nodiscard]] Real stretching_along(const Params& p, int d) const {
    if (!p.has("stretching") || p.is_table("stretching")) return 1.0;
    const auto st = p.reals("stretching");
    if (st.size() == 1) return st[0];
    const auto a = static_cast<std::size_t>(d);
    return a < st.size() ? st[a] : 1.0;
  }

  /// sph-ale and fv domains as their stable_dt() sees them at t = 0 (SphAle<D>::stable_dt:
  /// cfl h / max(c + |v - v0|); FvDomain::stable_dt: cfl dx_min / max(|u| + c)). Other
  /// solvers are not estimated. Points are the product over the axes: sph-ale's lattice
  /// (make_lattice: `particles` along x, round(L / dx) on the other axes), fv's `cells`
  /// (per axis, or along x with square cells: round(L / dx) on the other axes of its region).
  std::vector<DomainCost> domain_costs(const Params::Impl& domains) const {
    std::vector<DomainCost> out;
    const Speeds sp = initial_speeds(initial_);
    const Real cfl = run_.real("cfl");
    const Real lx = bounds_.upper[0] - bounds_.lower[0];
    for (const auto& name : domains.keys) {
      const Params p(domains.subs.at(name));
      // A domain its solver's check refused is not costed: its numbers are what was refused.
      if (!p.impl().ok || reported_domains_.contains(name)) continue;
      DomainCost c;
      c.p = p;
      if (p.type() == "sph-ale" && p.has("particles")) {
        const auto n = static_cast<Real>(p.integer("particles"));
        const Params k = p.sub("kernel");
        const Real h_over_dx = k.has("h_over_dx") ? k.real("h_over_dx") : 2.0;
        c.particles = true;
        c.spacing[0] = lx / n;
        c.smallest = h_over_dx * c.spacing[0];
        c.points = n;
        for (int d = 1; d < dim_; ++d) {
          const auto a = static_cast<std::size_t>(d);
          const Real len = bounds_.upper[a] - bounds_.lower[a];
          const Real count = std::max<Real>(1.0, std::round(len / c.spacing[0]));
          c.points *= count;
          c.spacing[a] = len / count;
        }
        // Lagrangian particles move with the flow: only c counts (|v - v0| = 0).
        c.speed = sp.c + (p.string("transport") == "lagrangian" ? 0.0 : sp.u);
        c.length = fmt::format("h = {:.3g} m", c.smallest);
      } else if (p.type() == "fv" && p.has("cells")) {
        const Box b = region_box(p).value_or(bounds_);
        std::array<Real, 3> cells{1, 1, 1};
        if (p.is_array("cells")) {
          const auto given = p.reals("cells");
          if (given.size() != static_cast<std::size_t>(dim_)) continue;  // the solver's schema reports it
          for (std::size_t d = 0; d < given.size(); ++d) cells[d] = given[d];
          c.per_axis_cells = true;
        } else {
          cells[0] = static_cast<Real>(p.integer("cells"));
          const Real dx = (b.upper[0] - b.lower[0]) / cells[0];
          for (int d = 1; d < dim_; ++d) {
            const auto a = static_cast<std::size_t>(d);
            cells[a] = std::max<Real>(1.0, std::round((b.upper[a] - b.lower[a]) / dx));
          }
        }
        c.points = 1;
        c.smallest = std::numeric_limits<Real>::infinity();
        for (int d = 0; d < dim_; ++d) {
          const auto a = static_cast<std::size_t>(d);
          const Real st = stretching_along(p, d);
          c.stretched = c.stretched || st != 1.0;
          c.extent[a] = b.upper[a] - b.lower[a];
          const auto [smallest, largest] =
              fv_cell_sizes(static_cast<std::int64_t>(std::min<Real>(cells[a], 9e18)), c.extent[a], st);
          c.points *= cells[a];
          c.spacing[a] = largest;
          c.smallest = std::min(c.smallest, smallest);
        }
        c.speed = sp.c + sp.u;
        c.length = fmt::format("smallest cell {:.3g} m", c.smallest);
      } else {
        continue;
      }
      c.dt = cfl * c.smallest / c.speed;
      out.push_back(std::move(c));
    }
    return out;
  }

  /// Smallest and largest cell of fv's graded mesh over a region of length `length`
  /// (graded_faces in plugins/solvers/fv: size r^k at k cells from the middle, k <= kmax =
  /// (cells - 1) / 2, every k > 0 twice and k = 0 once (odd) or twice (even)), summed
  /// relative to the largest cell so that nothing overflows.
  static std::pair<Real, Real> fv_cell_sizes(std::int64_t cells, Real length, Real stretching) {
    if (cells < 1 || !(stretching > 0)) return {length, length};
    const std::int64_t kmax = (cells - 1) / 2;
    const Real q = stretching > 1 ? 1.0 / stretching : stretching;  // <= 1
    const Real k = static_cast<Real>(kmax);
    const Real geometric = q == 1.0 ? k + 1.0 : (1.0 - std::pow(q, k + 1.0)) / (1.0 - q);  // sum of q^j, j <= kmax
    const Real centre = stretching > 1 ? std::pow(q, k) : 1.0;  // the middle cell, relative to the largest
    const Real total = 2.0 * geometric - (cells % 2 == 1 ? centre : 0.0);
    const Real largest = length / total;
    return {largest * std::pow(q, k), largest};
  }

  /// Cost and meaning checks that need every domain (docs/scenes.md, "Cost checks"): the
  /// FV cells of a coupled scene against the particle spacing, and the number of time
  /// steps the run needs.
  void check_cost(const Params::Impl& domains) {
    if (!valid(run_, "end_time") || !valid(run_, "cfl") || initial_.type().empty()) return;
    const std::vector<DomainCost> costs = domain_costs(domains);
    if (costs.empty()) return;

    // Coupled FV cells coarser than kMaxCellOverSpacing particle spacings (measured on
    // shock_tube_coupled.toml, docs/scenes.md "Coupling"): the result gets worse than the
    // particles alone, up to u = 175 m/s against the exact 80 at cells = 2.
    const auto particle = std::find_if(costs.begin(), costs.end(), [](const DomainCost& c) { return c.particles; });
    if (particle != costs.end() && costs.size() > 1) {
      static constexpr const char* axes[] = {"x", "y", "z"};
      for (const DomainCost& c : costs) {
        if (c.particles) continue;
        // The axis whose cells are coarsest against the particle spacing along it.
        int worst = -1;
        Real ratio = 0;
        for (int d = 0; d < dim_; ++d) {
          const auto a = static_cast<std::size_t>(d);
          if (!(c.spacing[a] > kMaxCellOverSpacing * particle->spacing[a] * (1.0 + 1e-9))) continue;
          if (c.spacing[a] / particle->spacing[a] > ratio * (1.0 + 1e-9)) {  // ties: the first axis
            ratio = c.spacing[a] / particle->spacing[a];
            worst = d;
          }
        }
        if (worst < 0) continue;
        const auto a = static_cast<std::size_t>(worst);
        const Real sph = particle->spacing[a];
        const std::string along = dim_ == 1 ? "" : fmt::format(" along {}", axes[worst]);
        // Integer cells are along x (square cells): the x count that brings this axis to the limit.
        const auto needed = static_cast<std::int64_t>(std::ceil(std::min<Real>(
            9e18, (c.per_axis_cells ? c.extent[a] : c.extent[0]) / (kMaxCellOverSpacing * sph) * (1.0 - 1e-12))));
        std::string how;
        if (c.stretched)
          how = "use more cells or a stretching closer to 1";
        else if (c.per_axis_cells)
          how = fmt::format("use cells[{}] >= {}", worst, needed);
        else
          how = fmt::format("use cells >= {}", needed);
        v_.error(c.p.pos(c.stretched ? "stretching" : "cells"),
                 fmt::format("{}: {} of {:.3g} m{} {} coarser than the particle spacing {:.3g} m{} of {}; the "
                             "coupling needs dx_FV <= {:g} dx_SPH = {:.3g} m (coarser cells give larger errors than "
                             "the particles alone); {}",
                             c.p.path(), c.stretched ? "the largest cell" : "cells", c.spacing[a], along,
                             c.stretched ? "is" : "are", sph, along, particle->p.path(), kMaxCellOverSpacing,
                             kMaxCellOverSpacing * sph, how));
      }
    }

    // What an sph-ale domain cannot do beside FV blocks yet (docs/scenes.md): shifting (the
    // overlap breaks the partition its sum measures) and obstacles (the cells in an overlap
    // would need wall points of their own).
    const bool meshes = std::any_of(costs.begin(), costs.end(), [](const DomainCost& c) { return !c.particles; });
    for (const DomainCost& c : costs) {
      if (!meshes || !c.particles) continue;
      if (c.p.has("shifting") && c.p.real("shifting") > 0)
        v_.error(c.p.pos("shifting"),
                 fmt::format("{}.shifting: particle shifting in a scene with FV blocks is not supported yet (the "
                             "overlap's volumes do not partition the kernel support, so every particle near a "
                             "block would be shifted); set it to 0 or remove the FV domains",
                             c.p.path()));
      if (c.p.has("obstacle") && !c.p.tables("obstacle").empty())
        v_.error(c.p.pos("obstacle"),
                 fmt::format("{}.obstacle: obstacles in a scene with FV blocks are not supported yet (cells in an "
                             "overlap have no wall points); remove the obstacles or the FV domains",
                             c.p.path()));
    }

    // Time steps: the run loop's steps take the particle domains' dt when sub-cycling (the
    // FV domains then take their own sub-steps), else the smallest dt of all.
    const Real end = run_.real("end_time");
    const bool subcycle =
        costs.size() > 1 && !(doc_.contains("coupling") && coupling_time_stepping() == "global");
    const bool any_particles = particle != costs.end();
    const DomainCost* limiting = nullptr;
    for (const DomainCost& c : costs)
      if ((!subcycle || !any_particles || c.particles) && (!limiting || c.dt < limiting->dt)) limiting = &c;
    const Real steps = std::ceil(end / limiting->dt);
    const auto max_steps = static_cast<Real>(run_.integer("max_steps"));
    Real point_steps = 0;
    for (const DomainCost& c : costs) {
      const Real own = std::max(steps, std::ceil(end / c.dt));
      // FV sub-cycles beyond run.max_steps per step: the run loop stops at once, before the
      // first step (CouplingManager::limit_fv_steps), so they are not counted here.
      if (subcycle && !c.particles && own / steps > max_steps) continue;
      point_steps += c.points * (subcycle ? own : steps);
    }
    const bool max_steps_given = doc_.contains("run") && doc_.get("run")->is_table() &&
                                 doc_.get("run")->as_table()->contains("max_steps");
    const std::string estimate = fmt::format(
        "about {:.3g} time steps (end_time / dt = {} / {:.3g} s; dt = cfl {} x {} / signal speed {:.4g} m/s in {}) and "
        "{:.3g} point-steps",
        steps, format_real(end), limiting->dt, format_real(run_.real("cfl")), limiting->length, limiting->speed,
        limiting->p.path(), point_steps);
    const std::string how = "lower run.end_time, raise run.cfl, or use fewer and larger particles or cells";
    if (steps > kMaxSteps || point_steps > kMaxPointSteps) {
      v_.error(run_.pos("end_time"),
               fmt::format("run.end_time = {} needs {}; at most {:g} steps and {:g} point-steps are allowed (days of one "
                           "core); {}",
                           format_real(end), estimate, kMaxSteps, kMaxPointSteps, how));
    } else if (steps > max_steps && !max_steps_given) {
      v_.error(run_.pos("end_time"),
               fmt::format("run.end_time = {} needs {}: the run would stop at run.max_steps = {:.0f} before end_time; "
                           "{}, or raise run.max_steps",
                           format_real(end), estimate, max_steps, how));
    } else if (steps > max_steps) {
      // A max_steps below the estimate is a deliberate safety stop (exit 3), as studies use it.
      log().warn("{}: run.end_time = {} needs {}; the run will stop at run.max_steps = {:.0f} before end_time",
                 file_, format_real(end), estimate, max_steps);
    }
  }

  std::string coupling_time_stepping() const {
    const toml::node* c = doc_.get("coupling");
    const toml::node* t = c && c->is_table() ? c->as_table()->get("time_stepping") : nullptr;
    return t && t->is_string() ? t->as_string()->get() : std::string("subcycle");
  }

  /// A finite number of the scene text (integer or float), for checks made before the
  /// schema has validated the value.
  static std::optional<Real> raw_number(const toml::node* n) {
    if (!n) return std::nullopt;
    if (const auto* i = n->as_integer()) return static_cast<Real>(i->get());
    if (const auto* f = n->as_floating_point(); f && std::isfinite(f->get())) return f->get();
    return std::nullopt;
  }

  /// The box of a domain's `region` as the scene writes it (1D `[lower, upper]`, or `{ lower
  /// = [...], upper = [...] }`), the global box when it is absent or unusable.
  [[nodiscard]] Box raw_region(const toml::table& domain) const {
    Box b = bounds_;
    const toml::node* r = domain.get("region");
    if (!r) return b;
    const auto dim = static_cast<std::size_t>(dim_);
    std::array<Real, 3> lo{}, hi{};
    if (const auto* a = r->as_array()) {
      if (dim != 1 || a->size() != 2) return b;
      const auto l = raw_number(a->get(0)), h = raw_number(a->get(1));
      if (!l || !h) return b;
      lo[0] = *l;
      hi[0] = *h;
    } else if (const auto* t = r->as_table()) {
      const auto* la = t->get("lower") ? t->get("lower")->as_array() : nullptr;
      const auto* ua = t->get("upper") ? t->get("upper")->as_array() : nullptr;
      if (!la || !ua || la->size() != dim || ua->size() != dim) return b;
      for (std::size_t d = 0; d < dim; ++d) {
        const auto l = raw_number(la->get(d)), h = raw_number(ua->get(d));
        if (!l || !h) return b;
        lo[d] = *l;
        hi[d] = *h;
      }
    } else {
      return b;
    }
    for (std::size_t d = 0; d < dim; ++d)
      if (!(lo[d] < hi[d])) return b;
    for (std::size_t d = 0; d < dim; ++d) {
      b.lower[d] = lo[d];
      b.upper[d] = hi[d];
    }
    return b;
  }

  /// Estimated memory of a domain's `particles` or `cells` (docs/scenes.md, "Resource
  /// checks"): `particles` is the count along x, the other axes get count * L_axis / L_x
  /// points (at least 1); `cells` is the count along x of the region (square cells: the
  /// other axes get count * L_axis / L_x of the region) or one count per axis. Values the
  /// schema will reject are left to it, and so is everything when the dimension or the
  /// geometry is invalid. Returns false when the domain was refused.
  bool fits_in_memory(const toml::node& domain, const std::string& path) {
    const toml::table* t = domain.as_table();
    if (!t || !dim_ok_ || !geometry_ok_) return true;
    bool fits = true;
    for (const char* key : {"particles", "cells"}) {
      const bool particle = std::string_view(key) == "particles";
      const toml::node* n = t->get(key);
      if (!n) continue;
      const Box b = particle ? bounds_ : raw_region(*t);
      double points = 0;
      std::string value;
      if (const auto* i = n->as_integer()) {
        if (i->get() < 1) continue;
        const auto count = static_cast<double>(i->get());
        points = count;
        const double lx = b.upper[0] - b.lower[0];
        for (int d = 1; d < dim_; ++d) {
          const auto k = static_cast<std::size_t>(d);
          points *= std::max(1.0, std::round(count * (b.upper[k] - b.lower[k]) / lx));
        }
        value = std::to_string(i->get());
      } else if (const auto* a = n->as_array(); a && !particle) {
        // One count per axis (fv): the product, when every entry is a positive integer.
        if (a->size() != static_cast<std::size_t>(dim_)) continue;
        points = 1;
        std::vector<std::string> parts;
        for (const toml::node& e : *a) {
          const auto* ei = e.as_integer();
          if (!ei || ei->get() < 1) {
            points = 0;
            break;
          }
          points *= static_cast<double>(ei->get());
          parts.push_back(std::to_string(ei->get()));
        }
        if (!(points > 0)) continue;
        value = "[" + join(parts) + "]";
      } else {
        continue;
      }
      const auto per_point =
          static_cast<double>(particle ? bytes_per_particle(dim_, support_in_spacings(*t)) : bytes_per_cell(dim_));
      const double bytes = points * per_point;
      // 2^63: far beyond any memory, and still exactly representable as a size_t.
      const double clamped = std::min(bytes, 9.2233720368547758e18);
      if (!available_) available_ = available_memory().value_or(kUnknownMemory);
      if (auto why = check_allocation(static_cast<std::size_t>(clamped), *available_)) {
        v_.error(pos_of(*n, pos_of(domain, root_pos_)),
                 fmt::format("{}.{} = {} {} ({:.3g} {} in {}D at about {} bytes each)", path, key, value, *why,
                             points, particle ? "particles" : "cells", dim_, per_point));
        fits = false;
      }
    }
    return fits;
  }

  /// The neighbour search radius in initial spacings, 2 * kernel.h_over_dx (support 2 h)
  /// when the domain sets one, else 4 (the default kernels).
  static double support_in_spacings(const toml::table& domain) {
    const toml::node* k = domain.get("kernel");
    const toml::table* kt = k ? k->as_table() : nullptr;
    const toml::node* h = kt ? kt->get("h_over_dx") : nullptr;
    if (!h || !(h->is_integer() || h->is_floating_point())) return 4.0;
    const double v = h->is_integer() ? static_cast<double>(h->as_integer()->get()) : h->as_floating_point()->get();
    return std::isfinite(v) && v > 0 ? 2.0 * v : 4.0;
  }

  /// Domains whose solver declares a `region` (1D an x interval, 2D/3D a box `{ lower,
  /// upper }`; left out: the whole domain). A region must lie inside the global box with a
  /// positive extent along every axis (checked here unless the solver's own check already
  /// reported on that domain, as fv's does in 1D), and regions must not overlap where one
  /// of them gives it: overlapping meshes have no coupling. (Two that both leave it out are
  /// left to the coupling, which knows whether they are meshes.)
  void check_regions(const Params::Impl& domains) {
    struct Region {
      Params p;
      Box box;
      bool given;
    };
    static constexpr const char* axes[] = {"x", "y", "z"};
    std::vector<Region> regions;
    for (const auto& name : domains.keys) {
      const Params p(domains.subs.at(name));
      if (!p.impl().ok || p.type().empty() || !registry_.provides(Category::solver, p.type())) continue;
      const ComponentInfo* info = nullptr;
      try {
        info = &registry_.info(Category::solver, p.type());
      } catch (const std::exception&) {
        continue;  // already reported by the validator
      }
      const ParamSpec* spec = info->schema.find("region");
      if (!spec || spec->type != ParamType::real_array) continue;
      const bool given = p.has("region");
      const auto found = region_box(p);
      if (!found) continue;  // a form this dimension does not take: the solver's schema or check reports it
      const Box box = *found;
      bool usable = true;
      for (int d = 0; d < dim_ && usable; ++d) {
        const auto a = static_cast<std::size_t>(d);
        if (!(box.lower[a] < box.upper[a])) usable = false;
      }
      if (given && !reported_domains_.contains(name)) {
        const Real tol = 1e-12;
        bool inside = true;
        for (int d = 0; d < dim_; ++d) {
          const auto a = static_cast<std::size_t>(d);
          const Real slack = tol * (bounds_.upper[a] - bounds_.lower[a]);
          if (box.lower[a] < bounds_.lower[a] - slack || box.upper[a] > bounds_.upper[a] + slack) inside = false;
        }
        if (!usable) {
          int flat = 0;
          while (flat + 1 < dim_ && box.lower[static_cast<std::size_t>(flat)] < box.upper[static_cast<std::size_t>(flat)])
            ++flat;
          v_.error(p.pos("region"),
                   fmt::format("{}.region = {} has no extent along {}: lower < upper is needed on every axis",
                               p.path(), format_box(box), axes[flat]));
        } else if (!inside) {
          v_.error(p.pos("region"), fmt::format("{}.region = {} must lie inside the global domain {}", p.path(),
                                                format_box(box), format_box(bounds_)));
          usable = false;
        }
      }
      if (!usable) continue;
      for (const Region& other : regions) {
        if (!given && !other.given) continue;
        bool overlap = true;
        for (int d = 0; d < dim_; ++d) {
          const auto a = static_cast<std::size_t>(d);
          if (!(box.lower[a] < other.box.upper[a] && other.box.lower[a] < box.upper[a])) overlap = false;
        }
        if (overlap)
          v_.error(p.pos("region"),
                   fmt::format("{}.region = {} overlaps {}.region = {}{}; overlapping meshes are not "
                               "supported (make the regions disjoint or merge them into one domain)",
                               p.path(), format_box(box), other.p.path(), format_box(other.box),
                               other.given ? "" : " (the whole domain)"));
      }
      regions.push_back({p, box, given});
    }
  }

  std::shared_ptr<Params::Impl> stage_coupling(const Context& ctx) {
    v_.set_context(core_ok_ ? &ctx : nullptr);
    auto impl = core_table("coupling", detail::coupling_schema());
    v_.set_context(nullptr);
    return impl;
  }

  const toml::table& doc_;
  std::string file_;
  SourcePos root_pos_;
  detail::Validator v_;
  Registry& registry_;

  int dim_ = 1;
  bool dim_ok_ = true;
  bool eos_ok_ = false, geometry_ok_ = false, x_periodic_ = false, core_ok_ = false;
  Params initial_;
  Tait eos_;
  std::array<Real, 3> gravity_{0, 0, 0};
  Box bounds_{{0, 0, 0}, {1, 1, 1}};
  std::array<BoundarySpec, 6> boundaries_{};
  std::size_t domain_count_ = 0;
  Params run_, fluid_, run_boundary_;
  bool all_fit_ = true;
  static constexpr Real kMaxMach = 1.0;
  /// |normal| - 1 allowed for initial.normal.
  static constexpr Real kUnitTolerance = 1e-9;
  /// An acoustic pulse "reaches" a face when its front c0 t + this many widths does
  /// (exp(-9) = 1.2e-4 of the amplitude there).
  static constexpr Real kPulseWidths = 3.0;
  /// Time steps and point-steps (points x steps) a run may need. 1e12 point-steps are 3.5
  /// days of one core for sph-ale (3.3e6 particle-steps/s measured, 1D ssp-rk2) and 10 hours
  /// for fv (2.7e7 cell-steps/s); 1e9 steps of even one point print days of ETA.
  static constexpr Real kMaxSteps = 1e9;
  static constexpr Real kMaxPointSteps = 1e12;
  /// Coupled FV cells may be at most this many particle spacings (docs/scenes.md, "Coupling").
  static constexpr Real kMaxCellOverSpacing = 2.0;
  /// Cost limits (docs/scenes.md, "Cost checks"): files a run writes, smallest length.
  static constexpr Real kMaxFiles = 1e5;
  static constexpr Real kMinLength = 1e-9;
  /// Where /proc/meminfo is missing: assumed, so that absurd counts are still refused.
  static constexpr std::uint64_t kUnknownMemory = std::uint64_t{1} << 40;
  std::optional<std::uint64_t> available_;
  /// Domains on which the solver's own check (or schema) reported something: their region
  /// is not checked again here.
  std::set<std::string> reported_domains_;
};

[[noreturn]] void throw_sorted(std::vector<Diagnostic> diags, const std::string& file,
                               const std::vector<Override>& overrides) {
  // The scene file in file order, then the overrides in the order given, then the rest.
  const auto rank = [&](const Diagnostic& d) -> std::pair<std::size_t, std::pair<int, int>> {
    if (d.pos.file == file) return {0, {d.pos.line, d.pos.column}};
    for (std::size_t i = 0; i < overrides.size(); ++i)
      if (d.pos.file == override_file(overrides[i])) return {1 + i, {0, 0}};
    return {1 + overrides.size(), {0, 0}};
  };
  std::stable_sort(diags.begin(), diags.end(), [&](const Diagnostic& a, const Diagnostic& b) { return rank(a) < rank(b); });
  throw SceneError(std::move(diags));
}

}  // namespace

// ---- Scene ------------------------------------------------------------------------------------

namespace {
constexpr std::size_t kMaxSceneBytes = std::size_t{16} << 20;
}  // namespace

Scene Scene::load(const std::filesystem::path& file, const std::vector<Override>& overrides, Registry& registry) {
  const auto fail = [&](const std::string& why) {
    throw SceneError(std::vector<Diagnostic>{
        Diagnostic{SourcePos{file.string(), 0, 0}, fmt::format("cannot read the scene file: {}", why)}});
  };
  // Regular files only, read without blocking: the path may name a FIFO or a device that
  // never ends (user_input.hpp).
  std::string text;
  std::string why = read_regular_file(file, kMaxSceneBytes, text);
  if (why.starts_with("it is larger than")) why += "; a scene is a short text file";
  if (!why.empty()) fail(why);
  return parse(text, file.string(), overrides, registry);
}

Scene Scene::parse(std::string_view text, std::string_view name, const std::vector<Override>& overrides,
                   Registry& registry) {
  const std::string file(name);
  toml::table doc = detail::parse_document(text, file);

  std::vector<Diagnostic> diags;
  const std::vector<TypeSwitch> switches = prepare_type_switches(doc, overrides, registry);
  for (const TypeSwitch& sw : switches)
    if (!sw.dropped.empty())
      log().info("{}", escape_user(fmt::format("--set {}: {} switches from '{}' to '{}'; dropped the scene's {} (given "
                                               "for '{}')",
                                               sw.setting, sw.table, sw.from, sw.to, join(sw.dropped), sw.from)));
  for (const Override& o : overrides) apply_override(doc, o, diags);

  Scene scene;
  scene.file_ = file;
  scene.source_text_ = std::string(text);
  scene.overrides_ = overrides;
  if (overrides.empty()) {
    scene.text_ = std::string(text);
  } else {
    std::ostringstream os;
    os << "# " << file << " with";
    for (const Override& o : overrides) {
      std::string value = o.value;
      std::replace_if(value.begin(), value.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
      os << " --set " << o.key << '=' << value;
    }
    os << "\n" << doc << "\n";
    scene.text_ = os.str();
  }

  Built built = SceneBuilder(doc, file, registry, diags).build();
  explain_type_switches(diags, switches);
  if (!diags.empty()) throw_sorted(std::move(diags), file, overrides);
  scene.root_ = std::move(built.root);
  scene.context_ = std::move(built.context);
  scene.reference_ = std::move(built.reference);
  scene.reference_name_ = built.reference_name.empty() ? "none" : std::move(built.reference_name);
  return scene;
}

std::vector<std::string> Scene::domain_names() const { return root_.sub("domains").keys(); }

Params Scene::domain(std::string_view name) const { return root_.sub("domains").sub(name); }

bool Scene::has_coupling() const { return domain_names().size() > 1; }

}  // namespace pelton
