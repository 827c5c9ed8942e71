// pelton: command-line driver. Exit codes (docs/scenes.md, "Exit codes"):
//   0 success; 1 failed self-test checks; 2 bad input (scene, override, plugin,
//   checkpoint, summary, a path given on the command line, OMP settings) found before
//   anything runs; 3 numerical failure; 4 the results could not be written (disk full:
//   the message names the file) or another system error (out of memory, an unexpected
//   exception: the message says what); 128 + signal when a run was interrupted (130
//   SIGINT, 143 SIGTERM).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pelton/checkpoint.hpp"
#include "pelton/conformance.hpp"
#include "pelton/log.hpp"
#include "pelton/mpi.hpp"
#include "pelton/output.hpp"
#include "pelton/parallel.hpp"
#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"
#include "pelton/user_input.hpp"
#include "pelton/version.hpp"
#include "explain.hpp"
#include "study_command.hpp"

namespace fs = std::filesystem;
using namespace pelton;

namespace {

constexpr int kOk = 0, kSelftestFailed = 1, kBadInput = 2, kNumerical = 3, kSystem = 4;
constexpr std::size_t kMaxReferencePoints = 100000000;  ///< `pelton reference`: rows at most

/// Every message that quotes user input is printed through escape_user.
/// A distributed run (mpirun): rank 0 reports what every rank finds alike (a scene error),
/// the others stay quiet until the ranks depend on each other (g_ranks_coupled): then an
/// error is one rank's own, reported by it, and ends every rank (mpi::Session::abort).
bool g_quiet_rank = false;
bool g_ranks_coupled = false;

void print_error(const std::string& message) {
  if (g_quiet_rank && !g_ranks_coupled) return;
  std::cerr << escape_user(message) << "\n";
}

/// libgomp reads OMP_WAIT_POLICY and GOMP_SPINCOUNT once, before main(). Its default spins
/// at every barrier, which on a loaded machine makes 2 threads several times slower than
/// one (docs/performance.md, "Threads on a loaded machine"). When more than one thread is
/// asked for and neither variable is set, pelton runs itself again (same pid, arguments and
/// environment) with the default below. PELTON_WAIT_POLICY_DEFAULT=0 turns this off.
constexpr const char* kDefaultWaitVariable = "OMP_WAIT_POLICY";
constexpr const char* kDefaultWaitValue = "passive";

void choose_wait_policy(char** argv) {
  if (max_threads() <= 1) return;
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || std::getenv("GOMP_SPINCOUNT") != nullptr) return;
  if (const char* off = std::getenv("PELTON_WAIT_POLICY_DEFAULT"); off != nullptr && std::string(off) == "0") return;
  if (::setenv(kDefaultWaitVariable, kDefaultWaitValue, 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  ::unsetenv(kDefaultWaitVariable);  // no /proc: go on with libgomp's default
}

std::vector<Override> parse_overrides(const std::vector<std::string>& sets) {
  std::vector<Override> out;
  std::vector<Diagnostic> diags;
  for (const auto& s : sets) {
    try {
      out.push_back(parse_override(s));
    } catch (const SceneError& e) {
      diags.insert(diags.end(), e.diagnostics().begin(), e.diagnostics().end());
    }
  }
  if (!diags.empty()) throw SceneError(diags);
  return out;
}

/// More threads than the hardware has free cost more than they give: a descheduled thread
/// stalls every barrier (docs/performance.md, "Threads on a loaded machine"). When the
/// 1-minute load average leaves fewer free hardware threads than OMP_NUM_THREADS asks for,
/// the run uses the free ones (at least 1), with a warning. PELTON_FOLLOW_LOAD=0 keeps
/// the number asked for. Called before the first parallel region; the results do not
/// depend on the thread count.
void follow_load() {
  const int asked = max_threads();
  if (asked <= 1) return;
  if (const char* off = std::getenv("PELTON_FOLLOW_LOAD"); off != nullptr && std::string(off) == "0") return;
  double load = 0;
  if (::getloadavg(&load, 1) != 1) return;
  const int hw = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  const int free = std::max(1, static_cast<int>(std::lround(static_cast<double>(hw) - load)));
  if (free >= asked) return;
  omp_set_num_threads(free);
  log().warn("load average {:.2f} on {} hardware threads: using {} thread{} of the {} asked for (more would wait for "
             "each other; PELTON_FOLLOW_LOAD=0 keeps {})",
             load, hw, free, free == 1 ? "" : "s", asked, asked);
}

/// The scene a summary.json recorded, with `extra` overrides after its own; without extra
/// overrides the validated scene must be the recorded one, or the run would not repeat.
Scene load_recorded(const fs::path& summary, const std::vector<std::string>& extra, Registry& reg) {
  const RecordedRun rec = read_recorded_run(summary);
  std::vector<std::string> sets = rec.overrides;
  sets.insert(sets.end(), extra.begin(), extra.end());
  Scene scene = Scene::parse(rec.scene_text, rec.scene_file, parse_overrides(sets), reg);
  if (extra.empty()) {
    std::vector<std::string> diff;
    for (const auto& d : scene_value_differences(rec.scene, scene))
      diff.push_back(!d.now    ? fmt::format("{} = {} then, not a key now", d.key, *d.then)
                     : !d.then ? fmt::format("{} = {} now, not a key then", d.key, *d.now)
                               : fmt::format("{} = {} then, {} now", d.key, *d.then, *d.now));
    if (!diff.empty()) {
      std::string msg = escape_user(fmt::format("{}: error: this Pelton reads the recorded scene differently "
                                                "(defaults or schemas changed since Pelton {}); the run would not be "
                                                "the same:",
                                                summary.string(), rec.pelton_version));
      for (const auto& d : diff) msg += "\n  " + escape_user(d);
      throw PathError(msg);
    }
  }
  const std::map<std::string, std::string> p_then(rec.plugins.begin(), rec.plugins.end());
  for (const auto& [p, v] : reg.loaded_plugin_versions())
    if (auto it = p_then.find(p); it != p_then.end() && it->second != v)
      log().warn("{}", escape_user(fmt::format("{} was made with plugin {} {}; {} is loaded now", summary.string(), p,
                                               it->second, v)));
  if (rec.pelton_version != PELTON_VERSION_STRING)
    log().warn("{}", escape_user(fmt::format("{} was made by Pelton {}; this is Pelton {}", summary.string(),
                                             rec.pelton_version, PELTON_VERSION_STRING)));
  log().info("{}", escape_user(fmt::format("running {} again as recorded in {}", rec.scene_file, summary.string())));
  return scene;
}

void print_diagnostics(const SceneError& e) {
  if (g_quiet_rank) return;
  for (const auto& d : e.diagnostics()) std::cerr << d.str() << "\n";
  std::cerr << fmt::format("{} error{} in scene; nothing was run\n", e.diagnostics().size(),
                           e.diagnostics().size() == 1 ? "" : "s");
}

int cmd_check(const std::string& scene_file, const std::vector<std::string>& sets) {
  Registry reg(Registry::default_search_path());
  const Scene scene = Scene::load(scene_file, parse_overrides(sets), reg);
  std::cout << fmt::format("{}: ok ({} domain{}, dimension {}, reference: {})\n", scene_file,
                           scene.domain_names().size(), scene.domain_names().size() == 1 ? "" : "s",
                           scene.dim(), scene.reference_name());
  std::string plugins;
  for (const auto& p : reg.loaded_plugins()) plugins += (plugins.empty() ? "" : ", ") + p;
  std::cout << "plugins needed: " << plugins << "\n";
  return kOk;
}

// The first SIGINT/SIGTERM asks the run loop to stop at the end of its step (checkpoint,
// summary, exit 128 + signal); a second one ends the process at once.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal flag must be async-signal-safe");

extern "C" void on_signal(int sig) {
  if (g_signal.exchange(sig) != 0) ::_exit(128 + sig);
}

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int cmd_run(const std::string& scene_file, const std::vector<std::string>& sets, std::string output,
            bool progress, const std::string& restart, bool explain) {
  Registry reg(Registry::default_search_path());
  const bool from_summary = is_summary_file(scene_file);
  const Scene scene = from_summary ? load_recorded(scene_file, sets, reg) : Scene::load(scene_file, parse_overrides(sets), reg);
  if (explain) {
    // Every rank builds its piece (the construction exchanges halo plans); rank 0 tells.
    g_ranks_coupled = world_communicator()->size() > 1;
    const Simulation sim(scene, reg);
    g_ranks_coupled = false;
    if (world_communicator()->rank() == 0) {
      if (world_communicator()->size() > 1)
        std::cout << fmt::format("distributed over {} ranks: the points and memory below are rank 0's piece\n",
                                 world_communicator()->size());
      explain_run(scene, reg, sim, std::cout);
    }
    return kOk;
  }
  RunOptions opt;
  RunControl ctl;
  if (!restart.empty()) {
    // A path that is neither a folder nor a regular file is named for what it is (a
    // device, a FIFO) before anything opens it.
    if (const std::string kind = file_kind(restart);
        kind != "missing" && kind != "a directory" && kind != "a regular file" && kind != "a symbolic link")
      throw CheckpointError(
          escape_user(fmt::format("{}: error: --restart: it is {}, not a checkpoint file or a folder of them", restart, kind)));
    ctl.restart_file = find_checkpoint(restart);
    if (const std::string kind = file_kind(fs::canonical(ctl.restart_file)); kind != "a regular file")
      throw CheckpointError(escape_user(fmt::format("{}: error: --restart: it is {}, not a checkpoint file",
                                                    ctl.restart_file.string(), kind)));
    ctl.restart = std::make_shared<const Checkpoint>(read_checkpoint(ctl.restart_file));
    // By default the run goes on in the folder it was checkpointed in.
    if (output.empty()) output = ctl.restart_file.parent_path().empty() ? "." : ctl.restart_file.parent_path().string();
  }
  if (output.empty()) output = fs::path(from_summary ? scene.file() : scene_file).stem().string() + (from_summary ? "_rerun" : "");
  // Before anything is built or run: a folder that cannot take the results is refused.
  check_output_folder(output, "--output", run_output_names());
  // From the construction on (its halo plans are collective) an error on one rank must end
  // them all; input errors, which every rank finds alike, still return normally.
  g_ranks_coupled = world_communicator()->size() > 1;
  Simulation sim(scene, reg);
  if (ctl.restart) {
    const auto problems = restart_mismatches(*ctl.restart, scene, reg.loaded_plugin_versions());
    if (!problems.empty()) {
      g_ranks_coupled = false;  // every rank found them: rank 0 reports
      print_error(fmt::format("{}: error: cannot restart {} from this checkpoint:", ctl.restart_file.string(), scene_file));
      for (const auto& p : problems) print_error("  " + p);
      if (!g_quiet_rank)
        std::cerr << fmt::format("{} difference{} between the checkpoint and this run; nothing was run (only run.end_time, "
                                 "run.max_steps, run.output_every and run.checkpoint_* may change at a restart)\n",
                                 problems.size(), problems.size() == 1 ? "" : "s");
      return kBadInput;
    }
  }
  opt.output_dir = output;
  opt.progress = progress && world_communicator()->rank() == 0;
  ctl.interrupt = &g_signal;
  install_signal_handlers();
  const RunResult r = sim.run(opt, ctl);
  g_ranks_coupled = false;
  std::string summary = fmt::format("{} steps to t = {:.6g} s in {:.3f} s ({:.3g} point-steps/s)", r.steps,
                                    r.end_time, r.wall_time_s,
                                    r.wall_time_s > 0 ? static_cast<double>(r.steps * r.points) / r.wall_time_s : 0.0);
  if (r.err_rho) summary += fmt::format("; L1(rho) = {:.4g}, L1(u) = {:.4g}", r.err_rho->L1, r.err_u->L1);
  summary += fmt::format("; mass drift {:.3g}", r.mass_drift);
  log().info("{}", summary);
  log().info("results in {}/ (summary.json{})", escape_user(output), r.final_csv_written ? ", final.csv" : "");
  if (r.signal) return r.exit_code;
  return r.exit_code == 0 ? kOk : kNumerical;
}

/// The points of `pelton reference --at FILE`: the positions of a samples CSV (final.csv,
/// profile_NNNN.csv, failed_state.csv) with its domain and weight columns, if any.
struct ReferencePoints {
  std::vector<std::array<Real, 3>> x;
  std::vector<std::string> domain, weight;
  bool has_domain = false, has_weight = false;
};

ReferencePoints read_reference_points(const std::string& file, int dim) {
  constexpr std::size_t kMaxBytes = std::size_t{1} << 34;  // 16 GiB: far beyond any final.csv
  const std::string text = read_input_file(file, "samples CSV (--at)", kMaxBytes);
  const auto fail = [&](const std::string& why) {
    throw PathError(escape_user(fmt::format("{}: error: --at: {}", file, why)));
  };
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) fail("empty file; expected a samples CSV with a header x[,y[,z]],...");
  const auto header = csv_split(line);
  const auto column = [&](const char* name) -> std::ptrdiff_t {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : it - header.begin();
  };
  static constexpr std::array<const char*, 3> kAxes{"x", "y", "z"};
  std::array<std::ptrdiff_t, 3> pos{-1, -1, -1};
  for (int d = 0; d < 3; ++d) pos[static_cast<std::size_t>(d)] = column(kAxes[static_cast<std::size_t>(d)]);
  int file_dim = 0;
  while (file_dim < 3 && pos[static_cast<std::size_t>(file_dim)] >= 0) ++file_dim;
  if (file_dim == 0) fail("no column x in the header; expected a samples CSV such as a run's final.csv");
  if (file_dim != dim)
    fail(fmt::format("its positions are {}D (columns {}), the scene is {}D (run.dimension = {})", file_dim,
                     file_dim == 1 ? "x" : file_dim == 2 ? "x,y" : "x,y,z", dim, dim));
  const std::ptrdiff_t dom = column("domain"), wt = column("weight");
  ReferencePoints pts;
  pts.has_domain = dom >= 0, pts.has_weight = wt >= 0;
  std::size_t lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line == "\r") continue;
    const auto f = csv_split(line);
    if (f.size() != header.size())
      fail(fmt::format("line {}: {} fields, the header has {}", lineno, f.size(), header.size()));
    std::array<Real, 3> x{0, 0, 0};
    for (int d = 0; d < dim; ++d) {
      const std::string& v = f[static_cast<std::size_t>(pos[static_cast<std::size_t>(d)])];
      char* endp = nullptr;
      x[static_cast<std::size_t>(d)] = std::strtod(v.c_str(), &endp);
      if (v.empty() || endp != v.c_str() + v.size() || !std::isfinite(x[static_cast<std::size_t>(d)]))
        fail(fmt::format("line {}: {} = '{}' is not a finite number", lineno, kAxes[static_cast<std::size_t>(d)], v));
    }
    pts.x.push_back(x);
    if (pts.has_domain) pts.domain.push_back(f[static_cast<std::size_t>(dom)]);
    if (pts.has_weight) pts.weight.push_back(f[static_cast<std::size_t>(wt)]);
  }
  if (pts.x.empty()) fail("no rows after the header");
  return pts;
}

/// `pelton reference` (docs/output.md, "pelton reference"): the exact solution at
/// run.end_time, along x (1D), on a lattice of cell centres (2D/3D), or at the positions of
/// a samples CSV (--at).
int cmd_reference(const std::string& scene_file, const std::vector<std::string>& sets,
                  std::optional<std::size_t> points, const std::string& at, std::string output) {
  Registry reg(Registry::default_search_path());
  const Scene scene = Scene::load(scene_file, parse_overrides(sets), reg);
  if (!scene.reference()) {
    print_error(fmt::format("pelton: error: {} has no exact reference solution ({})", scene_file, scene.reference_name()));
    return kBadInput;
  }
  if (!at.empty() && points) {
    print_error("pelton: error: reference: --at and --points exclude each other (--at samples at the file's positions)");
    return kBadInput;
  }
  const int dim = scene.dim();
  const auto udim = static_cast<std::size_t>(dim);
  ReferencePoints at_points;
  if (!at.empty()) at_points = read_reference_points(at, dim);
  if (output.empty()) output = fs::path(scene_file).stem().string() + "_reference.csv";
  check_output_file(output, "--output");
  const Context& ctx = scene.context();
  const Real t = scene.run().real("end_time");

  // The lattice (without --at): n[d] cell centres along each axis, spacing as equal as the
  // box allows; --points is the count along the longest axis (1D: along x).
  std::array<std::size_t, 3> n{1, 1, 1};
  std::size_t total = 0;
  if (at.empty()) {
    const std::size_t along = points.value_or(dim == 1 ? 4000 : dim == 2 ? 400 : 64);
    Real longest = 0;
    for (std::size_t d = 0; d < udim; ++d) longest = std::max(longest, ctx.bounds.upper[d] - ctx.bounds.lower[d]);
    const Real h = longest / static_cast<Real>(along);
    total = 1;
    for (std::size_t d = 0; d < udim; ++d) {
      const Real len = ctx.bounds.upper[d] - ctx.bounds.lower[d];
      n[d] = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(len / h)));
      total = total > kMaxReferencePoints / n[d] ? kMaxReferencePoints + 1 : total * n[d];
    }
    if (total > kMaxReferencePoints) {
      print_error(fmt::format("pelton: error: reference: --points {} gives a lattice of more than {} points in {}D; "
                              "use fewer --points",
                              along, kMaxReferencePoints, dim));
      return kBadInput;
    }
  } else {
    total = at_points.x.size();
  }

  static constexpr std::array<const char*, 3> kAxes{"x", "y", "z"}, kVel{"u", "v", "w"};
  std::string csv;
  for (std::size_t d = 0; d < udim; ++d) csv += std::string(kAxes[d]) + ",";
  csv += "rho";
  for (std::size_t d = 0; d < udim; ++d) csv += std::string(",") + kVel[d];
  csv += ",p";
  if (at_points.has_domain) csv += ",domain";
  if (at_points.has_weight) csv += ",weight";
  csv += "\n";
  std::array<Real, 3> x{0, 0, 0}, v{0, 0, 0};
  for (std::size_t k = 0; k < total; ++k) {
    if (at.empty()) {
      std::size_t rest = k;  // x fastest, then y, then z
      for (std::size_t d = 0; d < udim; ++d) {
        const std::size_t i = rest % n[d];
        rest /= n[d];
        const Real a = ctx.bounds.lower[d], b = ctx.bounds.upper[d];
        x[d] = a + (b - a) * (static_cast<Real>(i) + 0.5) / static_cast<Real>(n[d]);
      }
    } else {
      x = at_points.x[k];
    }
    Real rho = 0;
    v = {0, 0, 0};
    scene.reference()(x.data(), t, rho, v.data());
    for (std::size_t d = 0; d < udim; ++d) csv += fmt::format("{:.17g},", x[d]);
    csv += fmt::format("{:.17g}", rho);
    for (std::size_t d = 0; d < udim; ++d) csv += fmt::format(",{:.17g}", v[d]);
    csv += fmt::format(",{:.17g}", ctx.eos.pressure(rho));
    if (at_points.has_domain) csv += "," + csv_quote(at_points.domain[k]);
    if (at_points.has_weight) csv += "," + at_points.weight[k];
    csv += "\n";
  }
  try {
    write_file_atomic(output, csv);
  } catch (const std::exception& e) {
    throw OutputError(fmt::format("could not write {}: {}", output, e.what()));
  }
  std::string where;
  if (!at.empty()) {
    where = fmt::format("{} points of {}", total, at);
  } else if (dim == 1) {
    where = fmt::format("{} points", total);
  } else {
    where = fmt::format("{} points ({} lattice)", total,
                        dim == 2 ? fmt::format("{} x {}", n[0], n[1]) : fmt::format("{} x {} x {}", n[0], n[1], n[2]));
  }
  std::cout << escape_user(fmt::format("{}: {} at t = {:.6g} s, {} -> {}", scene_file, scene.reference_name(), t,
                                       where, output))
            << "\n";
  return kOk;
}

std::pair<std::optional<Category>, std::string> split_name(const std::string& arg) {
  const auto slash = arg.find('/');
  if (slash == std::string::npos) return {std::nullopt, arg};
  return {category_from_string(arg.substr(0, slash)), arg.substr(slash + 1)};
}

int cmd_plugins(const std::string& name) {
  Registry reg(Registry::default_search_path());
  if (name.empty()) {
    for (Category c : all_categories) {
      std::cout << to_string(c) << ":\n";
      const auto names = reg.names(c);
      if (names.empty()) std::cout << "  (none)\n";
      for (const auto& n : names) {
        const PluginManifest* m = reg.provider(c, n);
        std::cout << fmt::format("  {:<18} {:<22} {}\n", n, m ? m->plugin : "?",
                                 m ? m->library.filename().string() : "");
      }
    }
    std::cout << "search path:";
    for (const auto& p : reg.search_path()) std::cout << " " << p.string();
    std::cout << "\n";
    return kOk;
  }
  auto [cat, comp] = split_name(name);
  std::vector<Category> matches;
  for (Category c : all_categories)
    if ((!cat || *cat == c) && reg.provides(c, comp)) matches.push_back(c);
  if (matches.empty()) {
    print_error(fmt::format("pelton: error: no component named '{}'; `pelton plugins` lists them", name));
    return kBadInput;
  }
  if (matches.size() > 1) {
    std::string msg = fmt::format("pelton: error: '{}' is ambiguous; write CATEGORY/NAME:", name);
    for (Category c : matches) msg += fmt::format(" {}/{}", to_string(c), comp);
    print_error(msg);
    return kBadInput;
  }
  const ComponentInfo& info = reg.info(matches[0], comp);
  std::cout << fmt::format("{}/{}: {}\n  plugin {} ({})\n", to_string(info.category), info.name, info.doc,
                           info.plugin, info.library);
  if (info.schema.specs().empty()) std::cout << "  parameters: none\n";
  else std::cout << "  parameters:\n";
  for (const auto& s : info.schema.specs()) std::cout << fmt::format("    {:<20} {}\n", s.name, s.describe());
  return kOk;
}

int cmd_selftest(const std::vector<std::string>& only) {
  Registry reg(Registry::default_search_path());
  auto wanted = [&](Category c, const std::string& n) {
    if (only.empty()) return true;
    for (const auto& o : only) {
      auto [cat, comp] = split_name(o);
      if (comp == n && (!cat || *cat == c)) return true;
    }
    return false;
  };
  Context ctx;  // default fluid: rho0 = 1000, c0 = 1450, gamma = 7
  ctx.create = [&](Category c, const Params& p) { return reg.create(c, p, ctx); };
  std::size_t passed = 0, failed = 0, components = 0;
  auto report = [&](const std::string& comp, const std::vector<CheckResult>& results) {
    ++components;
    for (const auto& r : results) {
      (r.passed ? passed : failed)++;
      std::cout << fmt::format("{} {:<28} {:<26} {}\n", r.passed ? "PASS" : "FAIL", comp, r.check, r.detail);
    }
  };
  auto make = [&](Category c, const std::string& n) {
    const ComponentInfo& info = reg.info(c, n);
    return reg.create(c, Params::defaults(info.schema, n), ctx);
  };
  std::shared_ptr<Kernel> probe_kernel;
  for (const auto& n : reg.names(Category::kernel)) {
    auto k = std::static_pointer_cast<Kernel>(make(Category::kernel, n));
    if (!probe_kernel || n == "wendland-c2") probe_kernel = k;
    // The lattice first-moment check runs at the kernel's default h_over_dx: the value a
    // scene gets when it does not choose one (the kernel-moment trap, docs/theory.md §2.6).
    const Params kp = Params::defaults(reg.info(Category::kernel, n).schema, n);
    const Real h_over_dx = kp.has("h_over_dx") ? kp.real("h_over_dx") : 0.0;
    if (wanted(Category::kernel, n)) report("kernel/" + n, check_kernel(*k, n, h_over_dx));
  }
  for (const auto& n : reg.names(Category::riemann))
    if (wanted(Category::riemann, n))
      report("riemann/" + n, check_riemann(*std::static_pointer_cast<RiemannSolver>(make(Category::riemann, n)), n));
  for (const auto& n : reg.names(Category::interpolator)) {
    if (!wanted(Category::interpolator, n)) continue;
    if (!probe_kernel) {
      std::cout << "FAIL interpolator/" << n << " needs a kernel plugin to be tested; none found\n";
      ++failed;
      continue;
    }
    report("interpolator/" + n,
           check_interpolator(*std::static_pointer_cast<Interpolator>(make(Category::interpolator, n)), *probe_kernel, n));
  }
  if (components == 0) {
    std::cerr << "pelton: error: no component matched; `pelton plugins` lists them\n";
    return kBadInput;
  }
  std::cout << fmt::format("selftest: {} components\n", components);
  std::cout << fmt::format("{} passed, {} failed\n", passed, failed);
  return failed == 0 ? kOk : kSelftestFailed;
}

}  // namespace

int run_main(int argc, char** argv);

int main(int argc, char** argv) {
  choose_wait_policy(argv);
  // MPI when an MPI launcher started this process (docs/adr/0012-distributed-runs.md).
  const pelton::mpi::Session mpi_session(argc, argv);
  if (!pelton::mpi::available() && pelton::mpi::launched_ranks() > 1) {
    // K copies of a serial run would write one output folder at once.
    if (pelton::mpi::launched_rank() == 0)
      print_error(fmt::format("pelton: error: started on {} ranks, but this pelton was built without MPI "
                              "(cmake -DPELTON_MPI=ON, with libopenmpi-dev installed); run it without mpirun",
                              pelton::mpi::launched_ranks()));
    return kBadInput;
  }
  g_quiet_rank = world_communicator()->rank() > 0;
  const int code = run_main(argc, argv);
  if (g_ranks_coupled && world_communicator()->size() > 1) mpi_session.abort(code);  // one rank's error
  return code;
}

int run_main(int argc, char** argv) {
  CLI::App app{"Pelton: coupled SPH-ALE / finite-volume flow simulation"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("pelton ") + PELTON_VERSION_STRING);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")->capture_default_str();

  std::string scene_file, output;
  std::vector<std::string> sets;
  bool no_progress = false;
  auto* run = app.add_subcommand("run", "Run a scene; results go to --output (default: a folder named after the scene)");
  run->add_option("scene", scene_file,
                  "scene file (TOML), or a summary.json to run again exactly as it records (default output: "
                  "SCENE_rerun)")
      ->required();
  run->add_option("--set", sets, "override a scene key: dotted.key=VALUE (VALUE parsed as TOML)");
  run->add_option("-o,--output", output, "output folder");
  run->add_flag("--no-progress", no_progress, "no progress line");
  std::string restart;
  bool explain = false;
  run->add_flag("--explain", explain, "print what the scene loads and allocates, and why; run nothing");
  run->add_option("--restart", restart,
                  "continue from a checkpoint file, or from the newest checkpoint in a folder (default output: its folder)");

  auto* check = app.add_subcommand("check", "Validate a scene without running it");
  check->add_option("scene", scene_file, "scene file (TOML)")->required();
  check->add_option("--set", sets, "override a scene key: dotted.key=VALUE");

  std::string plugin_name;
  auto* plugins = app.add_subcommand("plugins", "List components by category, or one component's parameters");
  plugins->add_option("name", plugin_name, "component name (or category/name)");

  std::size_t ref_points = 0;
  std::string ref_at;
  auto* reference = app.add_subcommand("reference", "Sample the scene's exact solution at run.end_time into a CSV");
  reference->add_option("scene", scene_file, "scene file (TOML)")->required();
  reference->add_option("--set", sets, "override a scene key: dotted.key=VALUE");
  auto* ref_points_opt = reference->add_option(
      "--points", ref_points,
      "sample points along x (1D, default 4000); 2D/3D: along the longest axis of a lattice of cell centres "
      "(default 400 in 2D, 64 in 3D)")->check(CLI::Range(2, 100000000));
  reference->add_option("--at", ref_at,
                        "sample at the positions of a samples CSV instead (a run's final.csv), keeping its domain "
                        "and weight columns");
  reference->add_option("-o,--output", output, "CSV file (default: SCENE_reference.csv)");

  std::vector<std::string> only;
  auto* selftest = app.add_subcommand("selftest", "Run the interface contract tests against every discovered component");
  selftest->add_option("names", only, "only these components (name or category/name)");

  std::function<int()> study_action;
  add_study_command(app, study_action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e) == 0 ? kOk : kBadInput;  // --help, --version
    print_error(fmt::format("pelton: error: {}", e.what()));
    std::cerr << "Run with --help for more information.\n";
    return kBadInput;
  }
  if (!set_log_level(log_level)) {
    print_error(fmt::format("pelton: error: unknown --log-level '{}' (valid: trace, debug, info, warn, error, off)", log_level));
    return kBadInput;
  }
  if (g_quiet_rank && (log_level == "info" || log_level == "debug" || log_level == "trace")) (void)set_log_level("warn");
  if (!thread_setup_warning().empty() && !g_quiet_rank) log().warn("{}", thread_setup_warning());
  follow_load();
  // Under mpirun with several ranks only `run` is distributed (with --explain, every rank
  // builds its piece and rank 0 reports rank 0's); the other commands are one process's
  // work: rank 0 does it, the others leave at once. A study runs scenes one after the
  // other and would need every rank for each: it is refused.
  if (world_communicator()->size() > 1 && !*run) {
    if (study_action) {
      print_error("pelton: error: `pelton study` does not run under mpirun with several ranks; run it without mpirun "
                  "(docs/adr/0012-distributed-runs.md)");
      return kBadInput;
    }
    if (g_quiet_rank) return kOk;
  }
  try {
    if (study_action) return study_action();
    if (*run) return cmd_run(scene_file, sets, output, !no_progress, restart, explain);
    if (*check) return cmd_check(scene_file, sets);
    if (*reference)
      return cmd_reference(scene_file, sets,
                           ref_points_opt->count() ? std::optional<std::size_t>(ref_points) : std::nullopt, ref_at,
                           output);
    if (*plugins) return cmd_plugins(plugin_name);
    if (*selftest) return cmd_selftest(only);
  } catch (const SceneError& e) {
    g_ranks_coupled = false;  // input errors: every rank finds them alike, rank 0 reports
    print_diagnostics(e);
    return kBadInput;
  } catch (const PluginError& e) {
    g_ranks_coupled = false;
    print_error(e.what());
    return kBadInput;
  } catch (const CheckpointError& e) {
    g_ranks_coupled = false;
    print_error(e.what());
    return kBadInput;
  } catch (const PathError& e) {
    g_ranks_coupled = false;
    if (!g_quiet_rank) std::cerr << e.what() << "\n";  // escaped where it was made
    return kBadInput;
  } catch (const OutputError& e) {
    print_error(fmt::format("pelton: error: {}; the files written before it are kept", e.what()));
    return kSystem;
  } catch (const std::bad_alloc&) {
    print_error("pelton: error: out of memory (try fewer points, or `pelton run --explain` for what a scene allocates)");
    return kSystem;
  } catch (const std::filesystem::filesystem_error& e) {
    print_error(fmt::format("pelton: error: {}", e.what()));
    return kSystem;
  } catch (const std::exception& e) {
    print_error(fmt::format("pelton: error: {} (unexpected: please report it with the command line)", e.what()));
    return kSystem;
  } catch (...) {
    print_error("pelton: error: unexpected failure of an unknown kind (please report it with the command line)");
    return kSystem;
  }
  return kSystem;
}
