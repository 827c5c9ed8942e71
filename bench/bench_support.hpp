#pragma once
// Shared pieces of the benchmark programs: the plugin registry of the build tree, scenes
// from share/scenes with --set style overrides, a stepper that advances a Simulation's
// domains exactly like the run loop does (one benchmark iteration = one step), and a
// console reporter that remembers every result so that main() can print ratios
// (plugin / inline, 2 threads / 1 thread, 1e6 / 1e4) after the run.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "pelton/integrator.hpp"
#include "pelton/log.hpp"
#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"

#ifndef PELTON_BENCH_PLUGIN_DIR
#error "PELTON_BENCH_PLUGIN_DIR must name the build's plugin folder"
#endif
#ifndef PELTON_BENCH_SCENE_DIR
#error "PELTON_BENCH_SCENE_DIR must name share/scenes"
#endif

namespace pelton::bench {

/// One registry for the whole program, over the build's plugin folder only (no
/// PELTON_PLUGIN_PATH): what is measured is the plugin boundary of this build.
inline Registry& registry() {
  static Registry reg({std::filesystem::path(PELTON_BENCH_PLUGIN_DIR)});
  return reg;
}

inline std::unique_ptr<Scene> load_scene(const std::string& file, const std::vector<Override>& overrides) {
  const std::filesystem::path path = std::filesystem::path(PELTON_BENCH_SCENE_DIR) / file;
  return std::make_unique<Scene>(Scene::load(path, overrides, registry()));
}

/// A scene's Simulation, stepped by hand with the run loop's sequence: dt = min over the
/// domains of stable_dt(cfl), Integrator::step, end_step and check of every domain.
/// Only for scenes without coupling (the coupled scene goes through Simulation::run).
class Stepper {
 public:
  Stepper(const std::string& file, const std::vector<Override>& overrides)
      : scene_(load_scene(file, overrides)),
        sim_(std::make_unique<Simulation>(*scene_, registry())),
        integrator_(*time_scheme_from_string(scene_->run().string("integrator"))),
        cfl_(scene_->run().real("cfl")) {
    if (scene_->has_coupling() && sim_->domains().size() > 1)
      throw std::invalid_argument("Stepper: coupled scenes go through Simulation::run");
    for (const auto& [name, d] : sim_->domains()) {
      names_.push_back(name);
      ptrs_.push_back(d.get());
    }
  }

  [[gnu::noinline]] void step() {
    Real dt = std::numeric_limits<Real>::infinity();
    for (Domain* d : ptrs_) dt = std::min(dt, d->stable_dt(cfl_));
    if (!(dt > 0) || !std::isfinite(dt)) throw std::runtime_error(fmt::format("time step collapsed (dt = {})", dt));
    if (auto f = integrator_.step(ptrs_, names_, t_, dt))
      throw std::runtime_error(fmt::format("step failed in '{}': {}", f->domain, f->failure.what));
    t_ += dt;
    for (std::size_t k = 0; k < ptrs_.size(); ++k) {
      ptrs_[k]->end_step(t_);
      if (auto bad = ptrs_[k]->check())
        throw std::runtime_error(fmt::format("state check failed in '{}': {}", names_[k], bad->what));
    }
    ++steps_;
  }

  [[nodiscard]] Domain& domain(std::size_t k = 0) const { return *ptrs_.at(k); }
  [[nodiscard]] std::size_t points() const {
    std::size_t n = 0;
    for (const Domain* d : ptrs_) n += d->points();
    return n;
  }
  [[nodiscard]] Real time() const { return t_; }
  [[nodiscard]] std::size_t steps() const { return steps_; }
  [[nodiscard]] const Scene& scene() const { return *scene_; }

 private:
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Simulation> sim_;
  Integrator integrator_;
  Real cfl_;
  std::vector<std::string> names_;
  std::vector<Domain*> ptrs_;
  Real t_ = 0;
  std::size_t steps_ = 0;
};

/// Keeps one Stepper alive across the repeated calls Google Benchmark makes to a
/// benchmark function (setting up 1e6 particles takes a while); a different key drops
/// the previous one first, so that at most one large simulation is in memory.
inline Stepper& cached_stepper(const std::string& file, const std::vector<Override>& overrides) {
  static std::string key;
  static std::unique_ptr<Stepper> cached;
  std::string k = file;
  for (const auto& o : overrides) k += fmt::format(";{}={}", o.key, o.value);
  if (!cached || k != key) {
    cached.reset();
    cached = std::make_unique<Stepper>(file, overrides);
    key = k;
  }
  return *cached;
}

/// Peak resident set size of this process so far, in bytes.
inline double peak_rss_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) * 1024.0;  // Linux reports KiB
}

/// Console output as usual, plus every iteration run remembered by name (the fastest of
/// --benchmark_repetitions, the least disturbed by other load on a shared machine).
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  struct Result {
    double cpu_s = 0;   ///< CPU time per iteration
    double real_s = 0;  ///< wall time per iteration
    std::map<std::string, double> counters;
    std::vector<double> all_cpu_s, all_real_s;  ///< every repetition
    [[nodiscard]] double median_cpu_s() const { return median(all_cpu_s); }
    [[nodiscard]] double median_real_s() const { return median(all_real_s); }

   private:
    static double median(std::vector<double> v) {
      if (v.empty()) return 0;
      std::sort(v.begin(), v.end());
      const std::size_t m = v.size() / 2;
      return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
    }
  };

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) errors_.push_back(r.benchmark_name() + ": " + r.error_message);
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      const double unit = benchmark::GetTimeUnitMultiplier(r.time_unit);
      Result res;
      res.cpu_s = r.GetAdjustedCPUTime() / unit;
      res.real_s = r.GetAdjustedRealTime() / unit;
      for (const auto& [name, c] : r.counters) res.counters[name] = c.value;
      const std::string name = r.benchmark_name();
      // Wall-time benchmarks (threads, whole runs) are judged by wall time, the others by
      // CPU time, which other processes on the machine disturb less.
      const bool wall = name.find("real_time") != std::string::npos || name.find("manual_time") != std::string::npos;
      auto it = results_.find(name);
      if (it == results_.end()) it = results_.emplace(name, res).first;
      Result& best = it->second;
      std::vector<double> cpu = std::move(best.all_cpu_s), real = std::move(best.all_real_s);
      if (wall ? res.real_s < best.real_s : res.cpu_s < best.cpu_s) best = res;
      cpu.push_back(res.cpu_s);
      real.push_back(res.real_s);
      best.all_cpu_s = std::move(cpu);
      best.all_real_s = std::move(real);
    }
  }

  [[nodiscard]] const Result* find(const std::string& name) const {
    auto it = results_.find(name);
    return it == results_.end() ? nullptr : &it->second;
  }
  [[nodiscard]] const std::map<std::string, Result>& results() const { return results_; }
  [[nodiscard]] const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::map<std::string, Result> results_;
  std::vector<std::string> errors_;
};

/// Runs the registered benchmarks with the collecting reporter, then `summary(reporter)`.
/// Exit code 1 when a benchmark reported an error (so that bench_smoke fails on it) or
/// when the filter matched nothing.
template <class Summary>
int run_main(int argc, char** argv, Summary&& summary) {
  set_log_level("warn");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  CollectingReporter reporter;
  const std::size_t ran = benchmark::RunSpecifiedBenchmarks(&reporter);
  summary(reporter);
  benchmark::Shutdown();
  for (const auto& e : reporter.errors()) std::fprintf(stderr, "benchmark error: %s\n", e.c_str());
  if (ran == 0) std::fprintf(stderr, "no benchmark matched the filter\n");
  return reporter.errors().empty() && ran > 0 ? 0 : 1;
}

}  // namespace pelton::bench
