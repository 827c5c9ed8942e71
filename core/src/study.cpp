// Parameter studies: study files, the sweep, study.csv, the work-precision plot and the
// report (see study.hpp and docs/studies.md).
#include "pelton/study.hpp"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <limits>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <span>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "params_impl.hpp"
#include "params_validator.hpp"
#include "pelton/log.hpp"
#include "pelton/output.hpp"
#include "pelton/registry.hpp"
#include "pelton/simulation.hpp"
#include "pelton/version.hpp"

extern char** environ;

namespace pelton {

namespace fs = std::filesystem;
using detail::describe_node;
using detail::pos_of;

namespace {

/// A bisection's tol must be at least this many ulps of max(|lo|, |hi|), and it may ask
/// for at most this many halvings of [lo, hi] (docs/studies.md, "Bisection").
constexpr int kBisectUlps = 4;
constexpr double kMaxHalvings = 60;

// ---- study file schema --------------------------------------------------------------------
//
// The keys the core Schema can express (strings, integers, plain tables) are validated by
// the scene validator itself; `set` (an array of strings) and the sweep's `key` and
// `values` (a string or array of strings; values of any TOML type) cannot be, so they are
// taken out of the tree before validation and checked here. They are still declared, so
// that "unknown key ... valid:" lists them.

const Schema& study_table_schema() {
  static const Schema s = [] {
    Schema t;
    t.string("title", "title of the report and the plot (default: the study file's name)").def(std::string());
    t.integer("repeat", "runs of each point; the median wall time is reported").def(std::int64_t{1}).at_least(1);
    return t;
  }();
  return s;
}

const Schema& root_schema() {
  static const Schema s = [] {
    Schema t;
    t.table("study", study_table_schema(), "title and repetition");
    t.string("series", "[[series]] tables: one line of the plot each");  // checked by hand
    return t;
  }();
  return s;
}

const Schema& sweep_schema() {
  static const Schema s = [] {
    Schema t;
    t.string("key", "dotted scene key, or an array of keys varied in step");  // checked by hand
    t.string("values", "array of values (of arrays of values, one per key)");  // checked by hand
    return t;
  }();
  return s;
}

const Schema& bisect_schema() {
  static const Schema s = [] {
    Schema t;
    // key, lo, hi and tol are required, checked by hand: the validator would require them
    // of series without a bisection too.
    t.string("key", "dotted scene key bisected (a real, e.g. run.cfl)");
    t.real("lo", "a value expected to be stable: the reference run of the criterion");
    t.real("hi", "a value expected to be unstable; > lo");
    t.real("tol", "stop when the unstable and stable values are closer than this").positive();
    t.real("max_error_ratio", "stable: L1(rho) <= max_error_ratio * L1(rho) of the lo run").def(2.0).at_least(1.0);
    t.real("max_tv_ratio", "stable: total variation of rho <= max_tv_ratio * that of the lo run").def(1.1).at_least(1.0);
    return t;
  }();
  return s;
}

const Schema& series_schema() {
  static const Schema s = [] {
    Schema t;
    t.string("label", "legend label of the series").require();
    t.string("scene", "scene file, relative to the study file").require();
    t.string("set", "array of KEY=VALUE overrides for every run of the series");  // checked by hand
    t.table("sweep", sweep_schema(), "{ key = \"dotted.key\", values = [...] }");
    t.table("bisect", bisect_schema(), "{ key = \"run.cfl\", lo = ..., hi = ..., tol = ... }: largest stable value");
    t.choice("expect", {"success", "failure", "any"},
             "expected outcome of every run of the series; any: completes, or stops with a diagnostic").def(std::string("success"));
    t.string("diagnostic", "with expect = \"failure\": text the failure message must contain").def(std::string());
    t.real("jitter", "random displacement of the initial particles, a fraction of their spacing").def(0.0).range(0.0, 0.45);
    t.integer("seed", "seed of the jitter").def(std::int64_t{1}).at_least(0);
    t.real("periods", "> 0: report max|u| at the end over max|u| at the start, per period, over that many periods")
        .def(0.0)
        .at_least(0.0);
    return t;
  }();
  return s;
}

/// Takes `key` out of `t`, keeping its source position (toml++ copies drop positions,
/// moves keep them).
std::unique_ptr<toml::node> take(toml::table& t, std::string_view key) {
  toml::node* n = t.get(key);
  if (!n) return nullptr;
  std::unique_ptr<toml::node> out;
  n->visit([&](auto& v) { out = std::make_unique<std::remove_cvref_t<decltype(v)>>(std::move(v)); });
  t.erase(key);
  return out;
}


bool bare_key(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
  });
}

/// A value as TOML text, for `--set KEY=VALUE`: the scene parses it back to the same value.
std::string toml_text(const toml::node& n) {
  if (auto s = n.as_string()) return toml_quoted(s->get());
  if (auto i = n.as_integer()) return fmt::format("{}", i->get());
  if (auto f = n.as_floating_point()) return detail::format_real(f->get());
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::vector<std::string> parts;
    for (const auto& e : *a) parts.push_back(toml_text(e));
    return "[" + detail::join(parts) + "]";
  }
  if (auto t = n.as_table()) {
    std::vector<std::string> parts;
    for (auto&& [k, v] : *t) parts.push_back(fmt::format("{} = {}", bare_key(k.str()) ? std::string(k.str()) : toml_quoted(k.str()), toml_text(v)));
    return parts.empty() ? "{}" : "{ " + detail::join(parts) + " }";
  }
  return detail::format_node(n);
}

/// A value as a person reads it: strings without quotes.
std::string display_text(const toml::node& n) {
  if (auto s = n.as_string()) return s->get();
  return toml_text(n);
}

/// Letters, digits and . _ + - only, so that a label can name a folder.
std::string folder_name(std::string_view s) {
  std::string out;
  for (char c : s) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '.' || c == '_' || c == '+' || c == '-';
    if (ok) out += c;
    else if (!out.empty() && out.back() != '_') out += '_';
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out.empty() ? std::string("run") : out;
}

/// Checks a scene key by parsing `KEY=0` as an override would be.
bool check_key(std::string_view key, const SourcePos& pos, const std::string& what, detail::Validator& v) {
  try {
    (void)parse_override(fmt::format("{}=0", key));
    return true;
  } catch (const SceneError& e) {
    for (const auto& d : e.diagnostics()) v.error(pos, fmt::format("{}: {}", what, d.message));
    return false;
  }
}

class StudyParser {
 public:
  StudyParser(std::string file, fs::path base_dir, std::vector<Diagnostic>& diags)
      : file_(std::move(file)), base_dir_(std::move(base_dir)), v_(nullptr, nullptr, diags) {}

  Study parse(toml::table& doc) {
    Study study;
    study.file = file_;
    const SourcePos root_pos{file_, 1, 1};
    std::unique_ptr<toml::node> series = take(doc, "series");
    const Params root(v_.table(&doc, root_schema(), {}, root_pos));
    const Params st = root.sub("study");
    study.title = st.string("title");
    if (study.title.empty()) study.title = fs::path(file_).stem().string();
    study.repeat = static_cast<int>(st.integer("repeat"));

    toml::array* arr = series ? series->as_array() : nullptr;
    if (!series) {
      v_.error(root_pos, "the study has no series; add a [[series]] table with label, scene and (optionally) sweep");
    } else if (!arr) {
      v_.error(pos_of(*series, root_pos), fmt::format("series: expected an array of tables ([[series]]), got {}", describe_node(*series)));
    } else if (arr->empty()) {
      v_.error(pos_of(*series, root_pos), "series is empty; add a [[series]] table with label, scene and (optionally) sweep");
    } else {
      for (std::size_t k = 0; k < arr->size(); ++k) {
        toml::node& n = *arr->get(k);
        const std::string path = fmt::format("series[{}]", k + 1);
        if (auto* t = n.as_table()) {
          if (auto s = one_series(*t, path)) study.series.push_back(std::move(*s));
        } else {
          v_.error(pos_of(n, pos_of(*series, root_pos)), fmt::format("{}: expected a table, got {}", path, describe_node(n)));
        }
      }
    }
    return study;
  }

 private:
  std::optional<StudySeries> one_series(toml::table& t, const std::string& path) {
    const std::size_t before = v_.error_count();
    const SourcePos tpos = pos_of(t, {file_, 0, 0});
    std::unique_ptr<toml::node> set = take(t, "set");
    toml::table* sweep_table = t.get_as<toml::table>("sweep");
    std::unique_ptr<toml::node> key, values;
    if (sweep_table) {
      key = take(*sweep_table, "key");
      values = take(*sweep_table, "values");
    }
    const Params p(v_.table(&t, series_schema(), path, tpos));

    StudySeries s;
    s.pos = tpos;
    s.label = p.string("label");
    s.scene_text = p.string("scene");
    if (p.has("label") && !p.impl().invalid.count("label")) {
      if (s.label.empty()) {
        v_.error(p.pos("label"), fmt::format("{}.label is empty", path));
      } else if (auto it = labels_.find(s.label); it != labels_.end()) {
        v_.error(p.pos("label"), fmt::format("{}.label '{}' is already used by the series at {}", path, s.label, it->second.str()));
      } else {
        labels_.emplace(s.label, p.pos("label"));
      }
    }
    if (p.has("scene") && !p.impl().invalid.count("scene")) {
      const fs::path given(s.scene_text);
      s.scene = given.is_absolute() ? given : (base_dir_ / given).lexically_normal();
      std::error_code ec;
      if (s.scene_text.empty()) v_.error(p.pos("scene"), fmt::format("{}.scene is empty", path));
      else if (!fs::is_regular_file(s.scene, ec))
        v_.error(p.pos("scene"), fmt::format("{}.scene: no such file '{}' (paths are relative to the study file)", path, s.scene.string()));
    }

    if (set) {
      const SourcePos spos = pos_of(*set, tpos);
      if (auto* a = set->as_array()) {
        for (std::size_t k = 0; k < a->size(); ++k) {
          const toml::node& e = *a->get(k);
          const SourcePos epos = pos_of(e, spos);
          const std::string entry = fmt::format("{}.set[{}]", path, k + 1);
          const auto* str = e.as_string();
          if (!str) {
            v_.error(epos, fmt::format("{}: expected a string KEY=VALUE, got {}", entry, describe_node(e)));
            continue;
          }
          try {
            const Override o = parse_override(str->get());
            s.set.push_back({o.key, o.value, epos});
          } catch (const SceneError& err) {
            for (const auto& d : err.diagnostics()) v_.error(epos, fmt::format("{}: {}", entry, d.message));
          }
        }
      } else {
        v_.error(spos, fmt::format("{}.set: expected an array of strings KEY=VALUE, got {}", path, describe_node(*set)));
      }
    }
    if (sweep_table) sweep(key.get(), values.get(), path + ".sweep", p.sub("sweep").pos(), s);
    const std::string expect = p.string("expect");
    s.options.expect = expect == "failure" ? Expect::failure : expect == "any" ? Expect::any : Expect::success;
    s.options.diagnostic = p.string("diagnostic");
    s.options.jitter = p.real("jitter");
    s.options.seed = p.integer("seed");
    s.options.periods = p.real("periods");
    if (!s.options.diagnostic.empty() && s.options.expect != Expect::failure)
      v_.error(p.pos("diagnostic"), fmt::format("{}.diagnostic needs expect = \"failure\"", path));
    if (t.get("bisect")) bisect(p.sub("bisect"), path + ".bisect", sweep_table != nullptr, s);

    if (v_.error_count() != before) return std::nullopt;
    return s;
  }

  void bisect(const Params& b, const std::string& path, bool has_sweep, StudySeries& s) {
    const std::size_t before = v_.error_count();
    if (has_sweep) v_.error(b.pos(), fmt::format("{}: a series has either a sweep or a bisection, not both", path));
    if (s.options.expect == Expect::failure)
      v_.error(b.pos(), fmt::format("{}: a bisection finds where runs start to fail; it cannot expect = \"failure\"", path));
    for (const char* k : {"key", "lo", "hi", "tol"})
      if (!b.has(k)) v_.error(b.pos(), fmt::format("missing required key {}.{} ({})", path, k, bisect_schema().find(k)->describe()));
    if (v_.error_count() != before) return;
    StudyBisection x;
    x.key = b.string("key");
    x.lo = b.real("lo");
    x.hi = b.real("hi");
    x.tol = b.real("tol");
    x.max_error_ratio = b.real("max_error_ratio");
    x.max_tv_ratio = b.real("max_tv_ratio");
    x.pos = b.pos();
    if (!check_key(x.key, b.pos("key"), path + ".key", v_)) return;
    if (!(x.lo < x.hi)) {
      v_.error(b.pos("hi"), fmt::format("{}: hi = {} must be greater than lo = {}", path, detail::format_real(x.hi),
                                        detail::format_real(x.lo)));
      return;
    }
    // The interval can only be halved until its ends are neighbouring doubles: below a few
    // ulps of the larger end the midpoint equals one of the ends and the bisection would
    // probe the same value forever (tol = 1e-300 on [0.1, 2] ran 2748 probes at 0.904949).
    // 60 halvings (a 1e18 narrowing) are also the most a study should ask for: each is a run.
    const Real scale = std::max(std::abs(x.lo), std::abs(x.hi));
    const Real finest = kBisectUlps * std::numeric_limits<Real>::epsilon() * scale;
    const Real halvings = std::ceil(std::log2((x.hi - x.lo) / x.tol));
    if (x.tol < finest || !(halvings <= kMaxHalvings)) {
      v_.error(b.pos("tol"),
               fmt::format("{}: tol = {} needs {} halvings of [{}, {}] ({} probes); doubles near {} resolve only {:.3g} "
                           "({} ulps) and a bisection is limited to {} halvings; use tol >= {:.3g}",
                           path, detail::format_real(x.tol), std::isfinite(halvings) ? fmt::format("{:.0f}", halvings) : "inf",
                           detail::format_real(x.lo), detail::format_real(x.hi),
                           std::isfinite(halvings) ? fmt::format("{:.0f}", halvings + 2) : "inf",
                           detail::format_real(scale), finest, kBisectUlps, kMaxHalvings,
                           std::max(finest, (x.hi - x.lo) / std::exp2(kMaxHalvings))));
      return;
    }
    s.bisect = x;
  }

  void sweep(const toml::node* key, const toml::node* values, const std::string& path, const SourcePos& pos,
             StudySeries& s) {
    if (!key) v_.error(pos, fmt::format("missing required key {}.key (a dotted scene key, or an array of them)", path));
    if (!values) v_.error(pos, fmt::format("missing required key {}.values (an array of values)", path));
    if (!key || !values) return;

    const SourcePos kpos = pos_of(*key, pos);
    bool keys_ok = true;
    bool several = false;
    if (auto* str = key->as_string()) {
      keys_ok = check_key(str->get(), kpos, path + ".key", v_);
      s.sweep_keys.push_back(str->get());
    } else if (auto* a = key->as_array(); a && !a->empty()) {
      several = true;
      for (std::size_t k = 0; k < a->size(); ++k) {
        const toml::node& e = *a->get(k);
        const std::string entry = fmt::format("{}.key[{}]", path, k + 1);
        if (auto* ks = e.as_string()) {
          keys_ok = check_key(ks->get(), pos_of(e, kpos), entry, v_) && keys_ok;
          s.sweep_keys.push_back(ks->get());
        } else {
          v_.error(pos_of(e, kpos), fmt::format("{}: expected a string (a dotted scene key), got {}", entry, describe_node(e)));
          keys_ok = false;
        }
      }
    } else {
      v_.error(kpos, fmt::format("{}.key: expected a string (a dotted scene key) or a non-empty array of them, got {}", path,
                                 describe_node(*key)));
      keys_ok = false;
    }

    const SourcePos vpos = pos_of(*values, pos);
    const auto* va = values->as_array();
    if (!va || va->empty()) {
      v_.error(vpos, fmt::format("{}.values: expected a non-empty array of values, got {}", path, describe_node(*values)));
      return;
    }
    if (!keys_ok) return;
    const std::size_t nkeys = s.sweep_keys.size();
    for (std::size_t k = 0; k < va->size(); ++k) {
      const toml::node& e = *va->get(k);
      const SourcePos epos = pos_of(e, vpos);
      const std::string entry = fmt::format("{}.values[{}]", path, k + 1);
      std::vector<const toml::node*> point;
      if (!several) {
        point.push_back(&e);
      } else if (auto* tuple = e.as_array(); tuple && tuple->size() == nkeys) {
        for (const auto& x : *tuple) point.push_back(&x);
      } else {
        v_.error(epos, fmt::format("{}: expected an array of {} values (one per key), got {}", entry, nkeys, describe_node(e)));
        continue;
      }
      SweepPoint sp;
      std::vector<std::string> shown;
      for (const toml::node* x : point) {
        sp.values.push_back(toml_text(*x));
        shown.push_back(display_text(*x));
      }
      sp.shown = detail::join(shown, "/");
      sp.pos = epos;
      s.sweep.push_back(std::move(sp));
    }
  }

  std::string file_;
  fs::path base_dir_;
  detail::Validator v_;
  std::map<std::string, SourcePos> labels_;
};

}  // namespace

// ---- study files ------------------------------------------------------------------------------

Study parse_study(std::string_view text, std::string_view name, const fs::path& base_dir) {
  const std::string file(name);
  toml::table doc = detail::parse_document(text, file);
  std::vector<Diagnostic> diags;
  Study study = StudyParser(file, base_dir, diags).parse(doc);
  if (!diags.empty()) {
    detail::sort_diagnostics(diags, file);
    throw SceneError(std::move(diags));
  }
  return study;
}

Study load_study(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw SceneError(std::vector<Diagnostic>{Diagnostic{SourcePos{file.string(), 0, 0}, "cannot read the study file"}});
  std::ostringstream text;
  text << in.rdbuf();
  Study s = parse_study(text.str(), file.string(), file.parent_path());
  s.file = file;
  return s;
}

namespace {

StudyRun bisection_probe(const StudyRun& base, const StudyBisection& b, Real value) {
  StudyRun r = base;
  r.options.expect = Expect::probe;
  r.bisect_value = value;
  r.value = fmt::format("{:.6g}", value);
  r.overrides.push_back({b.key, detail::format_real(value), b.pos});
  r.name = folder_name(r.label + "_" + r.value);
  return r;
}

}  // namespace

std::vector<StudyRun> Study::runs() const {
  std::vector<StudyRun> out;
  std::set<std::string> names;
  const auto unique = [&](std::string n) {
    std::string candidate = n;
    for (int k = 2; names.count(candidate); ++k) candidate = fmt::format("{}_{}", n, k);
    names.insert(candidate);
    return candidate;
  };
  for (std::size_t index = 0; index < series.size(); ++index) {
    const StudySeries& s = series[index];
    StudyRun base;
    base.label = s.label;
    base.scene = s.scene;
    base.scene_text = s.scene_text;
    base.overrides = s.set;
    base.series = index;
    base.options = s.options;
    if (s.bisect) {
      for (const Real v : {s.bisect->lo, s.bisect->hi}) {
        StudyRun r = bisection_probe(base, *s.bisect, v);
        r.name = unique(r.name);
        out.push_back(std::move(r));
      }
      continue;
    }
    if (s.sweep.empty()) {
      base.name = unique(folder_name(s.label));
      out.push_back(std::move(base));
      continue;
    }
    for (const auto& point : s.sweep) {
      StudyRun r = base;
      r.value = point.shown;
      for (std::size_t k = 0; k < s.sweep_keys.size(); ++k) r.overrides.push_back({s.sweep_keys[k], point.values[k], point.pos});
      r.name = unique(folder_name(s.label + "_" + point.shown));
      out.push_back(std::move(r));
    }
  }
  return out;
}

// ---- the sweep ----------------------------------------------------------------------------------

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kOk = 0, kInternal = 1, kBadInput = 2, kNumerical = 3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Row {
  StudyRun run;
  std::string method;
  std::size_t points = 0;
  int dim = 1;
  std::optional<ErrorNorms> rho, u;
  std::optional<ErrorNorms> v, w, velocity;  ///< 2D/3D: y, z components and |v - v_ref| (empty in 1D)
  double wall = kNaN;  ///< median time-stepping wall time of the repeats
  double wall_min = kNaN;
  double elapsed = 0;  ///< everything the run took (building, repeats, files)
  std::size_t steps = 0;
  int repeats = 0;
  Real mass_drift = kNaN, momentum_drift = kNaN;
  Real end_time = kNaN;  ///< of the state the errors are measured on (the last good one on failure)
  double tv_rho = kNaN;  ///< total variation of rho over x of the final state (1D), weighted points
  double max_u = kNaN, max_u0 = kNaN;  ///< max |u| of the final and of the initial state
  double min_rho = kNaN;               ///< of the final state
  bool finite = true;    ///< every value of the final state is finite
  int exit_code = -1;  ///< -1: not run (yet)
  std::string message;
  std::string diagnostic;  ///< the failure with its step, time, point, position and state
  std::optional<bool> stable;  ///< bisection probes: the stability criterion
  std::string unstable_because;
  bool pareto = false;
  [[nodiscard]] bool ok() const { return exit_code == kOk; }
  [[nodiscard]] bool as_expected() const {
    switch (run.options.expect) {
      case Expect::probe: return exit_code == kOk || exit_code == kNumerical;
      case Expect::any: return (exit_code == kOk && finite) || exit_code == kNumerical;
      case Expect::failure:
        return exit_code == kNumerical &&
               (run.options.diagnostic.empty() || diagnostic.find(run.options.diagnostic) != std::string::npos);
      case Expect::success: break;
    }
    return exit_code == kOk && finite;
  }
  [[nodiscard]] std::string outcome() const {
    if (exit_code < 0) return "not run";
    if (exit_code == kBadInput) return "invalid scene";
    if (exit_code == kInternal) return "internal error";
    switch (run.options.expect) {
      case Expect::probe:
        if (!stable) return exit_code == kOk ? "completed" : "stopped";
        return *stable ? "stable" : "unstable (" + unstable_because + ")";
      case Expect::failure:
        if (exit_code == kOk) return "completed, but a failure was expected";
        return as_expected() ? "stopped as expected" : "stopped, without the expected diagnostic";
      case Expect::any:
      case Expect::success: break;
    }
    if (exit_code == kNumerical) return run.options.expect == Expect::any ? "stopped with a diagnostic" : "stopped (unexpected)";
    return finite ? "completed" : "completed with non-finite values";
  }
  /// Amplitude ratio per period, (max|u| / max|u|_0)^(1 / periods).
  [[nodiscard]] double decay_per_period() const {
    if (!(run.options.periods > 0) || !(max_u0 > 0) || exit_code != kOk) return kNaN;
    return std::pow(max_u / max_u0, 1.0 / run.options.periods);
  }
  [[nodiscard]] bool measured() const { return exit_code == kOk && rho.has_value(); }
  [[nodiscard]] std::string title() const { return run.value.empty() ? run.label : run.label + " " + run.value; }
};

Row make_row(StudyRun run) {
  Row row;
  row.run = std::move(run);
  return row;
}

std::string num(double v, const char* spec = "{:.9g}") {
  if (std::isnan(v)) return {};
  return fmt::format(fmt::runtime(spec), v);
}

std::string overrides_text(const StudyRun& r) {
  std::vector<std::string> parts;
  for (const auto& o : r.overrides) parts.push_back(o.key + "=" + o.value);
  return detail::join(parts, "; ");
}

const char* expect_name(Expect e) {
  switch (e) {
    case Expect::failure: return "failure";
    case Expect::probe: return "probe";
    case Expect::any: return "any";
    case Expect::success: break;
  }
  return "success";
}

std::string study_csv(const std::vector<Row>& rows) {
  std::string out =
      "label,method,points,L1_rho,L1_u,Linf_rho,wall_time_s,steps,scene,overrides,exit_code,value,L2_rho,Linf_u,"
      "mass_drift,repeats,wall_time_min_s,pareto,run_dir,message,outcome,expected,as_expected,diagnostic,"
      "momentum_drift,end_time,tv_rho,max_abs_u,max_abs_u_initial,decay_per_period,finite,stable,min_rho,"
      "L1_v,Linf_v,L1_w,Linf_w,L1_velocity,L2_velocity,Linf_velocity\n";
  for (const Row& r : rows) {
    const bool ran = r.exit_code == kOk || r.exit_code == kNumerical;
    const auto norm = [&](const std::optional<ErrorNorms>& n, Real ErrorNorms::*m) {
      return n && ran ? num((*n).*m) : std::string();
    };
    const std::vector<std::string> fields = {
        r.run.label,
        r.method,
        r.points ? fmt::format("{}", r.points) : std::string(),
        norm(r.rho, &ErrorNorms::L1),
        norm(r.u, &ErrorNorms::L1),
        norm(r.rho, &ErrorNorms::Linf),
        ran ? num(r.wall, "{:.6f}") : std::string(),
        ran ? fmt::format("{}", r.steps) : std::string(),
        r.run.scene_text,
        overrides_text(r.run),
        fmt::format("{}", r.exit_code),
        r.run.value,
        norm(r.rho, &ErrorNorms::L2),
        norm(r.u, &ErrorNorms::Linf),
        ran ? num(r.mass_drift, "{:.3e}") : std::string(),
        fmt::format("{}", r.repeats),
        ran ? num(r.wall_min, "{:.6f}") : std::string(),
        r.pareto ? "1" : "0",
        "runs/" + r.run.name,
        r.message,
        r.outcome(),
        expect_name(r.run.options.expect),
        r.as_expected() ? "1" : "0",
        r.diagnostic,
        ran ? num(r.momentum_drift, "{:.3e}") : std::string(),
        ran ? num(r.end_time) : std::string(),
        ran ? num(r.tv_rho) : std::string(),
        ran ? num(r.max_u) : std::string(),
        ran ? num(r.max_u0) : std::string(),
        num(r.decay_per_period()),
        ran ? (r.finite ? "1" : "0") : std::string(),
        r.stable ? (*r.stable ? "1" : "0") : std::string(),
        ran ? num(r.min_rho) : std::string(),
        norm(r.v, &ErrorNorms::L1),
        norm(r.v, &ErrorNorms::Linf),
        norm(r.w, &ErrorNorms::L1),
        norm(r.w, &ErrorNorms::Linf),
        norm(r.velocity, &ErrorNorms::L1),
        norm(r.velocity, &ErrorNorms::L2),
        norm(r.velocity, &ErrorNorms::Linf),
    };
    std::vector<std::string> quoted;
    for (const auto& f : fields) quoted.push_back(csv_quote(f));
    out += detail::join(quoted, ",") + "\n";
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string duration_text(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "--";
  if (s < 10) return fmt::format("{:.1f} s", s);
  if (s < 60) return fmt::format("{:.0f} s", std::ceil(s));
  const auto total = static_cast<long>(std::ceil(s));
  if (total < 3600) return fmt::format("{} min {:02d} s", total / 60, total % 60);
  return fmt::format("{} h {:02d} min", total / 3600, (total % 3600) / 60);
}

/// Scene diagnostics of a run. A value given by an override is located at the line of the
/// study file that gave it, rather than at the anonymous "--set KEY".
std::vector<Diagnostic> locate(const SceneError& e, const StudyRun& r) {
  std::vector<Diagnostic> out = e.diagnostics();
  for (Diagnostic& d : out) {
    const std::string prefix = "--set ";
    if (d.pos.file.rfind(prefix, 0) != 0) continue;
    const std::string key = d.pos.file.substr(prefix.size());
    for (auto it = r.overrides.rbegin(); it != r.overrides.rend(); ++it) {
      if (it->key != key && key.rfind(it->key + ".", 0) != 0) continue;
      d.message += fmt::format(" (override {}={} of scene {})", it->key, it->value, r.scene_text);
      d.pos = it->pos;
      break;
    }
  }
  return out;
}

std::string first_message(const std::vector<Diagnostic>& diags) {
  if (diags.empty()) return {};
  std::string m = diags.front().str();
  if (diags.size() > 1) m += fmt::format(" (and {} more)", diags.size() - 1);
  return m;
}

/// The executable's folder (Linux), for finding share/ next to an installed or built pelton.
std::optional<fs::path> exe_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return std::nullopt;
  return exe.parent_path();
}

struct PlotScript {
  fs::path found;              ///< empty: not found
  std::vector<fs::path> tried;  ///< in the order looked at
};

/// plot_study.py: StudyOptions::plot_script; else $PELTON_PLOT_DIR; else share/plot/ in
/// the study file's folder or one above it (a source tree); else next to the executable,
/// <bin>/../<datadir>/pelton/plot/, which the build tree mirrors (docs/studies.md, "Output").
PlotScript find_plot_script(const StudyOptions& opt, const fs::path& study_file) {
  PlotScript out;
  if (!opt.plot_script.empty()) {
    out.tried.push_back(opt.plot_script);
  } else {
    if (const char* env = std::getenv("PELTON_PLOT_DIR"); env && *env) out.tried.push_back(fs::path(env) / "plot_study.py");
    std::error_code ec;
    fs::path dir = fs::absolute(study_file, ec).parent_path();
    for (int depth = 0; depth < 8 && !dir.empty(); ++depth) {
      out.tried.push_back(dir / "share" / "plot" / "plot_study.py");
      if (dir == dir.parent_path()) break;
      dir = dir.parent_path();
    }
    if (auto d = exe_dir())
      out.tried.push_back((*d / ".." / PELTON_DATA_INSTALL_DIR / "plot" / "plot_study.py").lexically_normal());
  }
  for (const auto& c : out.tried) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) {
      out.found = c;
      break;
    }
  }
  return out;
}

/// Runs a program (no shell) and waits for it; returns its exit status, or -1.
int spawn_and_wait(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void mark_pareto(std::vector<Row>& rows) {
  for (Row& a : rows) {
    if (!a.measured()) continue;
    a.pareto = std::none_of(rows.begin(), rows.end(), [&](const Row& b) {
      if (&a == &b || !b.measured()) return false;
      const bool no_worse = b.wall <= a.wall && b.rho->L1 <= a.rho->L1;
      const bool better = b.wall < a.wall || b.rho->L1 < a.rho->L1;
      return no_worse && better;
    });
  }
}

/// Least-squares slope of log L1(rho) against log wall time (NaN with fewer than 2 runs).
double work_precision_slope(const std::vector<const Row*>& rows) {
  std::vector<std::pair<double, double>> xy;
  for (const Row* r : rows)
    if (r->measured() && r->wall > 0 && r->rho->L1 > 0) xy.emplace_back(std::log(r->wall), std::log(r->rho->L1));
  if (xy.size() < 2) return kNaN;
  double mx = 0, my = 0;
  for (auto [x, y] : xy) mx += x, my += y;
  mx /= static_cast<double>(xy.size());
  my /= static_cast<double>(xy.size());
  double sxx = 0, sxy = 0;
  for (auto [x, y] : xy) sxx += (x - mx) * (x - mx), sxy += (x - mx) * (y - my);
  return sxx > 0 ? sxy / sxx : kNaN;
}

std::string report_md(const Study& study, const std::vector<Row>& rows, int repeat, bool have_png, int exit_code) {
  std::size_t ok = 0;
  for (const Row& r : rows) ok += r.ok() ? 1 : 0;
  const std::time_t now = std::time(nullptr);
  std::array<char, 32> date{};
  std::strftime(date.data(), date.size(), "%Y-%m-%d %H:%M", std::localtime(&now));
  std::string md = fmt::format("# {}\n\n", study.title);
  md += fmt::format("Study `{}`: {} run{}, {} ok; exit code {}. Written by pelton {} on {}.\n\n", study.file.string(),
                    rows.size(), rows.size() == 1 ? "" : "s", ok, exit_code, PELTON_VERSION_STRING, date.data());
  md += fmt::format(
      "Wall time is the time-stepping time of a run (summary.json `wall_time_s`){}; errors are "
      "against the scene's exact solution at the end time, volume-weighted over all domains. "
      "Runs marked * are on the Pareto front: no other run is both faster and more accurate.\n\n",
      repeat > 1 ? fmt::format(", the median of {} repetitions", repeat) : std::string());
  if (have_png) md += "![L1(rho) against wall time](work_precision.png)\n\n";
  else md += "(work_precision.png could not be drawn; see the log of `pelton study`.)\n\n";

  md += "## Runs\n\n| series | value | method | points | steps | wall time (s) | L1(rho) | L1(u) | Linf(rho) | exit | |\n";
  md += "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const Row& r : rows) {
    const bool ran = r.exit_code == kOk || r.exit_code == kNumerical;
    const auto norm = [&](const std::optional<ErrorNorms>& n, Real ErrorNorms::*m) {
      return n && ran ? fmt::format("{:.4g}", (*n).*m) : std::string("-");
    };
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r.run.label,
                      r.run.value.empty() ? "-" : r.run.value, r.method.empty() ? "-" : r.method,
                      r.points ? fmt::format("{}", r.points) : "-", ran ? fmt::format("{}", r.steps) : "-",
                      ran ? fmt::format("{:.4g}", r.wall) : "-", norm(r.rho, &ErrorNorms::L1), norm(r.u, &ErrorNorms::L1),
                      norm(r.rho, &ErrorNorms::Linf), r.exit_code, r.pareto ? "*" : "");
  }

  md += "\n## Series\n\n| series | method | runs with errors | L1(rho) | wall time (s) | slope of log L1 against log time |\n";
  md += "|---|---|---:|---|---|---:|\n";
  std::vector<std::string> labels;
  for (const Row& r : rows)
    if (std::find(labels.begin(), labels.end(), r.run.label) == labels.end()) labels.push_back(r.run.label);
  for (const auto& label : labels) {
    std::vector<const Row*> mine;
    for (const Row& r : rows)
      if (r.run.label == label) mine.push_back(&r);
    std::vector<const Row*> good;
    for (const Row* r : mine)
      if (r->measured()) good.push_back(r);
    std::string err = "-", wall = "-";
    if (!good.empty()) {
      const auto [emin, emax] = std::minmax_element(good.begin(), good.end(), [](const Row* a, const Row* b) { return a->rho->L1 < b->rho->L1; });
      const auto [tmin, tmax] = std::minmax_element(good.begin(), good.end(), [](const Row* a, const Row* b) { return a->wall < b->wall; });
      err = fmt::format("{:.3g} .. {:.3g}", (*emin)->rho->L1, (*emax)->rho->L1);
      wall = fmt::format("{:.3g} .. {:.3g}", (*tmin)->wall, (*tmax)->wall);
    }
    const double slope = work_precision_slope(good);
    md += fmt::format("| {} | {} | {} of {} | {} | {} | {} |\n", label, mine.front()->method.empty() ? "-" : mine.front()->method,
                      good.size(), mine.size(), err, wall, std::isnan(slope) ? std::string("-") : fmt::format("{:.2f}", slope));
  }

  std::vector<const Row*> front;
  for (const Row& r : rows)
    if (r.pareto) front.push_back(&r);
  std::sort(front.begin(), front.end(), [](const Row* a, const Row* b) { return a->wall < b->wall; });
  if (!front.empty()) {
    md += "\n## Pareto front (fastest first)\n\n";
    for (const Row* r : front)
      md += fmt::format("- {} ({}): {:.4g} s, L1(rho) = {:.4g}\n", r->title(), r->method, r->wall, r->rho->L1);
  }
  bool any_failed = false;
  for (const Row& r : rows) any_failed = any_failed || r.exit_code != kOk;
  if (any_failed) {
    md += "\n## Failed runs\n\n";
    for (const Row& r : rows)
      if (r.exit_code != kOk)
        md += fmt::format("- {} (exit {}): {} (`runs/{}/`)\n", r.title(), r.exit_code, r.message.empty() ? "-" : r.message, r.run.name);
  }
  md += "\nPer-run results: `runs/<label>_<value>/summary.json` and `final.csv`; all numbers: `study.csv`.\n";
  return md;
}

/// Relative cost of a run for the ETA: points times steps, with steps ~ points^(1/dim).
double cost_estimate(const Row& r) {
  const double n = static_cast<double>(std::max<std::size_t>(r.points, 1));
  return n * std::pow(n, 1.0 / std::max(r.dim, 1));
}

void print(const std::vector<Diagnostic>& diags) {
  for (const auto& d : diags) std::cerr << d.str() << "\n";
}


/// The final-state columns of a row: total variation of rho along x (1D, points that count
/// in the norms), max |u|, and whether every value is finite.
void measure_state(const std::vector<std::pair<std::string, Samples>>& samples, Row& row, bool initial) {
  std::vector<std::pair<Real, Real>> line;
  bool one_d = true, finite = true;
  Real max_u = 0, min_rho = std::numeric_limits<Real>::infinity();
  for (const auto& [name, s] : samples) {
    const auto dim = static_cast<std::size_t>(s.dim);
    one_d = one_d && dim == 1;
    for (std::size_t i = 0; i < s.size(); ++i) {
      Real speed2 = 0;
      bool ok = std::isfinite(s.rho[i]) && std::isfinite(s.p[i]);
      for (std::size_t d = 0; d < dim; ++d) {
        ok = ok && std::isfinite(s.x[i * dim + d]) && std::isfinite(s.v[i * dim + d]);
        speed2 += s.v[i * dim + d] * s.v[i * dim + d];
      }
      finite = finite && ok;
      if (!(s.weight[i] > 0)) continue;
      max_u = std::max(max_u, std::sqrt(speed2));
      min_rho = std::min(min_rho, s.rho[i]);
      if (dim == 1) line.emplace_back(s.x[i], s.rho[i]);
    }
  }
  if (initial) {
    row.max_u0 = max_u;
    return;
  }
  row.max_u = max_u;
  row.min_rho = min_rho;
  row.finite = finite;
  row.tv_rho = kNaN;
  if (one_d && !line.empty()) {
    std::sort(line.begin(), line.end());
    double tv = 0;
    for (std::size_t i = 1; i < line.size(); ++i) tv += std::abs(line[i].second - line[i - 1].second);
    row.tv_rho = tv;
  }
}

/// Moves the initial particles of every particle domain by a uniform random fraction of
/// their spacing (volume^(1/dim)) in each direction. The positions a solver exposes for
/// coupling must be part of its state vector (the evolved positions of SPH-ALE), so that
/// the move is seen by state_changed().
std::size_t jitter_particles(const Simulation& sim, Real fraction, std::int64_t seed) {
  std::mt19937_64 gen(static_cast<std::uint64_t>(seed));
  std::uniform_real_distribution<Real> shift(-fraction, fraction);
  std::size_t moved = 0;
  for (const auto& [name, d] : sim.domains()) {
    ParticleCoupling* pc = d->particle_coupling();
    if (!pc || pc->count() == 0) continue;
    const std::span<const Real> pos = pc->positions();
    const std::span<const Real> vol = pc->volumes();
    const std::span<Real> state = d->state();
    const std::less<const Real*> before;
    if (before(pos.data(), state.data()) || before(state.data() + state.size(), pos.data() + pos.size()))
      throw std::runtime_error(fmt::format("jitter: the positions of domain '{}' are not part of its state", name));
    const auto offset = static_cast<std::size_t>(pos.data() - state.data());
    const std::size_t n = pc->count();
    const std::size_t dim = pos.size() / n;
    for (std::size_t i = 0; i < n; ++i) {
      const Real spacing = std::pow(vol[i], 1.0 / static_cast<Real>(dim));
      for (std::size_t k = 0; k < dim; ++k) state[offset + i * dim + k] += shift(gen) * spacing;
    }
    d->state_changed(0);
    moved += n;
  }
  return moved;
}

/// A failure as the stability table shows it.
std::string failure_text(const RunResult& r) {
  const StepFailure& f = *r.failure;
  const Failure& x = f.failure;
  if (f.domain.empty()) return x.what;
  return fmt::format("{} (domain '{}', step {}, t = {:.6g} s, point {} at x = {:.6g}: rho = {:.6g}, u = {:.6g})", x.what,
                     f.domain, r.steps, r.failure_time, x.index, x.x[0], x.rho, x.v[0]);
}

/// State of a bisection: the probes of one series classified by the criterion.
struct BisectionState {
  Real stable = kNaN;    ///< largest stable value below the smallest unstable one
  Real unstable = kNaN;  ///< smallest unstable value
  std::size_t probes = 0;
  bool stuck = false;  ///< a probe that could not be judged (invalid scene, internal error)
  [[nodiscard]] std::optional<Real> next(const StudyBisection& b) const {
    if (stuck || std::isnan(stable) || std::isnan(unstable) || unstable - stable <= b.tol) return std::nullopt;
    // A midpoint that is no longer strictly inside the interval (its ends are neighbouring
    // doubles) would repeat a probe: the bisection cannot progress and stops.
    const Real mid = 0.5 * (stable + unstable);
    if (!(mid > stable && mid < unstable)) return std::nullopt;
    return mid;
  }
};

/// Applies the criterion to the probes of series `s` (the first probe, at lo, is the
/// reference) and sets their `stable` flags.
BisectionState classify(std::vector<Row>& rows, std::size_t s, const StudyBisection& b) {
  BisectionState st;
  const Row* ref = nullptr;
  std::vector<std::pair<Real, bool>> judged;
  for (Row& r : rows) {
    if (r.run.series != s || !r.run.bisect_value || r.exit_code < 0) continue;
    ++st.probes;
    if (r.exit_code != kOk && r.exit_code != kNumerical) {
      st.stuck = true;
      continue;
    }
    std::vector<std::string> why;
    if (r.exit_code != kOk) why.push_back("stopped");
    if (!r.finite) why.push_back("non-finite");
    if (ref && r.exit_code == kOk) {
      if (ref->rho && r.rho && r.rho->L1 > b.max_error_ratio * ref->rho->L1)
        why.push_back(fmt::format("L1 x{:.3g}", r.rho->L1 / ref->rho->L1));
      if (r.tv_rho > b.max_tv_ratio * ref->tv_rho) why.push_back(fmt::format("TV x{:.3g}", r.tv_rho / ref->tv_rho));
    }
    r.stable = why.empty();
    r.unstable_because = detail::join(why, ", ");
    if (!ref) {
      ref = &r;
      if (!*r.stable) st.stuck = true;  // nothing to compare with: lo itself is unstable
    }
    judged.emplace_back(*r.run.bisect_value, *r.stable);
  }
  for (auto [v, ok] : judged)
    if (!ok && !(v >= st.unstable)) st.unstable = v;
  for (auto [v, ok] : judged)
    if (ok && (std::isnan(st.unstable) || v < st.unstable) && !(v <= st.stable)) st.stable = v;
  return st;
}

std::string outcomes_md(const std::vector<Row>& rows) {
  std::string md =
      "\n## Outcomes\n\n| case | expected | outcome | steps | end time (s) | L1(rho) | TV(rho) | min rho | "
      "max abs u (m/s) | amplitude per period | mass drift | momentum drift | diagnostic |\n";
  md += "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  const auto g = [](double v, const char* spec = "{:.4g}") {
    return std::isnan(v) ? std::string("-") : fmt::format(fmt::runtime(spec), v);
  };
  std::size_t probes = 0;
  for (const Row& r : rows) {
    if (r.run.options.expect == Expect::probe) {
      ++probes;  // in the bisection table
      continue;
    }
    const bool ran = r.exit_code == kOk || r.exit_code == kNumerical;
    std::string diag = r.diagnostic.empty() ? r.message : r.diagnostic;
    for (char& c : diag)
      if (c == '|') c = '/';
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r.title(),
                      expect_name(r.run.options.expect), r.outcome(), ran ? fmt::format("{}", r.steps) : "-",
                      ran ? g(r.end_time) : "-", ran && r.rho ? g(r.rho->L1) : "-", ran ? g(r.tv_rho) : "-",
                      ran ? g(r.min_rho) : "-", ran ? g(r.max_u) : "-", g(r.decay_per_period(), "{:.6f}"), ran ? g(r.mass_drift, "{:.2e}") : "-",
                      ran ? g(r.momentum_drift, "{:.2e}") : "-", diag.empty() ? "-" : diag);
  }
  if (probes > 0) md += fmt::format("\n{} bisection probes are left out here: see the bisection below and study.csv.\n", probes);
  return md;
}

std::string bisection_md(const Study& study, std::vector<Row>& rows) {
  std::string md;
  for (std::size_t s = 0; s < study.series.size(); ++s) {
    if (!study.series[s].bisect) continue;
    const StudyBisection& b = *study.series[s].bisect;
    if (md.empty()) {
      md = "\n## Bisection: largest stable value\n\nA probe is stable when it completes (exit 0) with finite values "
           "and, against the probe at lo: L1(rho) <= max_error_ratio times its L1(rho) (when the scene has an exact "
           "solution) and TV(rho) <= max_tv_ratio times its TV(rho).\n\n"
           "| series | key | largest stable | smallest unstable | unstable there because | probes | criterion |\n"
           "|---|---|---:|---:|---|---:|---|\n";
    }
    const BisectionState st = classify(rows, s, b);
    const auto g = [](Real v, std::string_view none) { return std::isnan(v) ? std::string(none) : fmt::format("{:.4g}", v); };
    std::string because = "-";
    for (const Row& r : rows)
      if (r.run.series == s && r.run.bisect_value && *r.run.bisect_value == st.unstable) because = r.unstable_because;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | L1 x{:g}, TV x{:g}, tol {:g} |\n", study.series[s].label, b.key,
                      g(st.stable, "none"), g(st.unstable, fmt::format("> {:g}", b.hi)), because, st.probes,
                      b.max_error_ratio, b.max_tv_ratio, b.tol);
  }
  return md;
}

}  // namespace

int run_study(const fs::path& file, const StudyOptions& opt) {
  Study study;
  try {
    study = load_study(file);
    if (opt.repeat && *opt.repeat < 1)
      throw SceneError({Diagnostic{SourcePos{"--repeat", 0, 0}, fmt::format("--repeat = {} must be at least 1", *opt.repeat)}});
  } catch (const SceneError& e) {
    print(e.diagnostics());
    std::cerr << fmt::format("{} error{} in study file; nothing was run\n", e.diagnostics().size(),
                             e.diagnostics().size() == 1 ? "" : "s");
    return kBadInput;
  }
  const int repeat = opt.repeat.value_or(study.repeat);
  const fs::path out = opt.output_dir.empty() ? fs::path(file.stem()) : opt.output_dir;
  fs::create_directories(out / "runs");
  Registry reg(opt.plugin_path.empty() ? Registry::default_search_path() : opt.plugin_path);

  std::vector<Row> rows;
  for (auto& r : study.runs()) rows.push_back(make_row(std::move(r)));
  // Bisection probes are inserted while the study runs: rows and scenes grow together.
  std::vector<std::optional<Scene>> scenes(rows.size());

  const auto load = [&](std::size_t k) {
    Row& row = rows[k];
    const std::size_t n = rows.size();
    std::vector<Override> overrides;
    for (const auto& o : row.run.overrides) overrides.push_back(o.to_override());
    try {
      scenes[k].emplace(Scene::load(row.run.scene, overrides, reg));
      const Simulation sim(*scenes[k], reg);
      for (const auto& [name, d] : sim.domains()) row.points += d->points();
      row.method = sim.domains().size() > 1 ? "coupled" : sim.domains().front().second->method();
      row.dim = scenes[k]->dim();
      if (row.run.options.jitter > 0 &&
          std::none_of(sim.domains().begin(), sim.domains().end(), [](const auto& d) { return d.second->particle_coupling(); }))
        throw PluginError(fmt::format("jitter = {} needs a particle domain; the scene has none", row.run.options.jitter));
    } catch (const SceneError& e) {
      const auto diags = locate(e, row.run);
      log().error("run {} of {}: {}: invalid scene {}; it will not run", k + 1, n, row.title(), row.run.scene_text);
      print(diags);
      row.exit_code = kBadInput;
      row.message = first_message(diags);
      scenes[k].reset();
    } catch (const PluginError& e) {
      log().error("run {} of {}: {}: {}; it will not run", k + 1, n, row.title(), e.what());
      row.exit_code = kBadInput;
      row.message = e.what();
      scenes[k].reset();
    } catch (const std::exception& e) {
      log().error("run {} of {}: {}: internal error: {}; it will not run", k + 1, n, row.title(), e.what());
      row.exit_code = kInternal;
      row.message = e.what();
      scenes[k].reset();
    }
  };
  // Every scene is loaded and built before anything runs, so that a bad override in the
  // last series is reported now rather than after the rest of the sweep.
  for (std::size_t k = 0; k < rows.size(); ++k) load(k);

  const auto write_csv = [&] { write_file_atomic(out / "study.csv", study_csv(rows)); };
  const auto execute = [&](std::size_t k) {
    Row& row = rows[k];
    const std::size_t n = rows.size();
    // ETA: the cost model calibrated on the runs done, within the series when it can be.
    double series_time = 0, series_cost = 0, all_time = 0, all_cost = 0, eta = kNaN;
    for (std::size_t j = 0; j < k; ++j) {
      if (rows[j].exit_code < 0 || rows[j].repeats == 0) continue;
      const double c = cost_estimate(rows[j]) * rows[j].repeats;
      all_time += rows[j].elapsed, all_cost += c;
      if (rows[j].run.label == row.run.label) series_time += rows[j].elapsed, series_cost += c;
    }
    if (all_cost > 0) {
      eta = 0;
      for (std::size_t j = k; j < n; ++j) {
        if (!scenes[j]) continue;
        const bool same = rows[j].run.label == row.run.label && series_cost > 0;
        eta += cost_estimate(rows[j]) * repeat * (same ? series_time / series_cost : all_time / all_cost);
      }
    }
    log().info("run {} of {}: {} ({}, {} points) ... ETA {}", k + 1, n, row.title(), row.method, row.points,
               duration_text(eta));

    const auto t0 = Clock::now();
    std::vector<double> walls;
    try {
      for (int rep = 0; rep < repeat; ++rep) {
        Simulation sim(*scenes[k], reg);
        if (row.run.options.jitter > 0) jitter_particles(sim, row.run.options.jitter, row.run.options.seed);
        if (rep == 0) measure_state(sim.samples(), row, true);
        RunOptions ro;
        ro.output_dir = out / "runs" / row.run.name;
        ro.progress = false;
        ro.write_files = rep == 0;
        const RunResult r = sim.run(ro);
        walls.push_back(r.wall_time_s);
        ++row.repeats;
        if (rep == 0) {
          row.rho = r.err_rho;
          row.u = r.err_u;
          row.v = r.err_v;
          row.w = r.err_w;
          row.velocity = r.err_velocity;
          row.steps = r.steps;
          row.points = r.points;
          row.mass_drift = r.mass_drift;
          row.momentum_drift = r.momentum_drift;
          row.end_time = r.end_time;
          measure_state(sim.samples(), row, false);
        }
        row.exit_code = r.exit_code == 0 ? kOk : kNumerical;
        if (r.failure) {
          row.message = r.failure->domain.empty()
                            ? r.failure->failure.what
                            : fmt::format("{} in domain '{}'", r.failure->failure.what, r.failure->domain);
          row.diagnostic = failure_text(r);
          break;
        }
      }
    } catch (const SceneError& e) {
      const auto diags = locate(e, row.run);
      print(diags);
      row.exit_code = kBadInput;
      row.message = first_message(diags);
    } catch (const std::exception& e) {
      log().error("run {} of {}: {}: internal error: {}", k + 1, n, row.title(), e.what());
      row.exit_code = kInternal;
      row.message = e.what();
    }
    row.wall = median(walls);
    if (!walls.empty()) row.wall_min = *std::min_element(walls.begin(), walls.end());
    row.elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    if (row.exit_code == kOk && row.rho) {
      log().info("run {} of {}: {}: L1(rho) = {:.4g}, L1(u) = {:.4g}, {:.3g} s, {} steps", k + 1, n, row.title(),
                 row.rho->L1, row.u->L1, row.wall, row.steps);
    } else if (row.exit_code == kOk) {
      log().info("run {} of {}: {}: {:.3g} s, {} steps (the scene has no exact solution: no errors)", k + 1, n,
                 row.title(), row.wall, row.steps);
    } else if (row.as_expected()) {
      log().info("run {} of {}: {}: {} (exit {}): {}", k + 1, n, row.title(), row.outcome(), row.exit_code, row.message);
    } else {
      log().error("run {} of {}: {}: failed (exit {}): {}; the sweep goes on", k + 1, n, row.title(), row.exit_code,
                  row.message);
    }
  };

  const auto study_start = Clock::now();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (scenes[k]) execute(k);
    // After the last probe of a bisection so far: the next probe, if the interval is not
    // yet narrow enough, goes right after it.
    const std::size_t s = rows[k].run.series;
    const auto& bisect = study.series[s].bisect;
    if (bisect && (k + 1 == rows.size() || rows[k + 1].run.series != s)) {
      if (const auto next = classify(rows, s, *bisect).next(*bisect)) {
        StudyRun base = rows[k].run;
        base.overrides.pop_back();  // the previous probe's value
        StudyRun probe = bisection_probe(base, *bisect, *next);
        std::string name = probe.name;
        for (int j = 2; std::any_of(rows.begin(), rows.end(), [&](const Row& r) { return r.run.name == name; }); ++j)
          name = fmt::format("{}_{}", probe.name, j);
        probe.name = name;
        rows.insert(rows.begin() + static_cast<std::ptrdiff_t>(k + 1), make_row(std::move(probe)));
        scenes.insert(scenes.begin() + static_cast<std::ptrdiff_t>(k + 1), std::nullopt);
        load(k + 1);
      }
    }
    write_csv();
  }
  mark_pareto(rows);
  write_csv();

  int code = kOk;
  const auto any = [&](int c) { return std::any_of(rows.begin(), rows.end(), [c](const Row& r) { return r.exit_code == c; }); };
  if (any(kBadInput)) code = kBadInput;
  else if (any(kInternal)) code = kInternal;
  else if (std::any_of(rows.begin(), rows.end(), [](const Row& r) { return !r.as_expected(); })) code = kNumerical;

  bool have_png = false;
  const fs::path png = out / "work_precision.png";
  if (opt.plot) {
    std::error_code ec;
    fs::remove(png, ec);  // a stale picture must not pass for this study's
    const PlotScript found = find_plot_script(opt, file);
    const fs::path& script = found.found;
    if (script.empty()) {
      std::string tried;
      for (const auto& t : found.tried) tried += "\n  " + t.string();
      log().warn("plot_study.py not found; no work_precision.png (set PELTON_PLOT_DIR to the folder that has it). "
                 "Looked for:{}",
                 tried);
    } else if (!fs::exists(opt.python, ec)) {
      log().warn("{} not found (Debian's python3 with python3-matplotlib draws the plot); no work_precision.png",
                 opt.python.string());
    } else {
      const int rc = spawn_and_wait({opt.python.string(), script.string(), (out / "study.csv").string(), "--output",
                                     png.string(), "--title=" + study.title});
      have_png = rc == 0 && fs::is_regular_file(png, ec);
      if (!have_png) log().warn("{} {} failed (exit {}); no work_precision.png", opt.python.string(), script.string(), rc);
    }
  }
  std::string md = report_md(study, rows, repeat, have_png, code);
  md += outcomes_md(rows) + bisection_md(study, rows);
  write_file_atomic(out / "report.md", md);
  std::size_t ok = 0, expected = 0;
  for (const Row& r : rows) ok += r.ok() ? 1 : 0, expected += r.as_expected() ? 1 : 0;
  log().info("study: {} of {} runs ok, {} with the expected outcome, in {}; results in {}/ (study.csv, {}report.md)", ok,
             rows.size(), expected,
             duration_text(std::chrono::duration<double>(Clock::now() - study_start).count()), out.string(),
             have_png ? "work_precision.png, " : "");
  return code;
}

}  // namespace pelton
