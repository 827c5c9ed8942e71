// Peak memory per particle (per cell for FV) of a simulation, at 1e5 and 1e6 points.
//
// ru_maxrss only grows, so each measurement runs in a forked child: it builds the scene's
// Simulation, takes three steps (so every work array has been allocated and touched) and
// reports its peak RSS and the RSS it started with. The per-point figure is marginal:
// (growth at N - growth at 1000) / (N - 1000), which removes what does not scale with N
// (plugin libraries mapped in, the scene). The raw peak RSS of the child is shown too.
//
// memory/*-run measure a whole `pelton run` instead: Simulation::run to an end time of
// about ten steps, writing final.csv, summary.json and (at the end) nothing else, into a
// temporary folder. Its peak is what a user's run needs; `over_stepping` is its ratio to
// the stepping figure of the same size (the output phase must not copy the state).
// No OpenMP thread team exists in this process when it forks (nothing here runs a
// parallel region in the parent), so the children may use OpenMP freely.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "bench_support.hpp"

namespace {

struct Usage {
  double start_rss = 0;  ///< bytes, when the child began
  double peak_rss = 0;   ///< bytes
  bool ok = false;
};

double status_kib(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return std::stod(line.substr(key.size()));
  return 0;
}

/// A whole run of the scene (about ten steps, then its outputs) in `dir`.
void whole_run(const std::string& scene, const std::string& key, std::int64_t n, const std::filesystem::path& dir) {
  // dt ~ cfl h / c ~ 5e-4 / n s for the 1 m tubes: 4e-3 / n is about ten steps.
  const std::string end_time = fmt::format("{:.6g}", 4e-3 / static_cast<double>(n));
  auto sc = pelton::bench::load_scene(scene, {{key, std::to_string(n)}, {"run.end_time", end_time}});
  pelton::Simulation sim(*sc, pelton::bench::registry());
  pelton::RunOptions opt;
  opt.output_dir = dir;
  opt.progress = false;
  const pelton::RunResult r = sim.run(opt);
  if (r.exit_code != 0) throw std::runtime_error(fmt::format("whole run exited {}", r.exit_code));
}

/// Runs the scene with `n` points in a child process and returns its memory use: three
/// steps (the stepping level) or, with `run`, a whole run with its outputs.
Usage measure(const std::string& scene, const std::string& key, std::int64_t n, bool run = false) {
  int fd[2];
  if (pipe(fd) != 0) return {};
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) return {};
  if (pid == 0) {
    close(fd[0]);
    Usage u;
    u.start_rss = status_kib("VmRSS") * 1024.0;
    try {
      if (run) {
        const auto dir = std::filesystem::temp_directory_path() /
                         fmt::format("pelton_bench_memory_{}_{}", static_cast<long>(getpid()), n);
        whole_run(scene, key, n, dir);
        u.peak_rss = pelton::bench::peak_rss_bytes();
        std::filesystem::remove_all(dir);
      } else {
        pelton::bench::Stepper s(scene, {{key, std::to_string(n)}});
        for (int k = 0; k < 3; ++k) s.step();
        u.peak_rss = pelton::bench::peak_rss_bytes();
      }
      u.ok = true;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_memory: %s\n", e.what());
    }
    const ssize_t w = write(fd[1], &u, sizeof u);
    _exit(w == static_cast<ssize_t>(sizeof u) && u.ok ? 0 : 1);
  }
  close(fd[1]);
  Usage u;
  const ssize_t got = read(fd[0], &u, sizeof u);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (got != static_cast<ssize_t>(sizeof u) || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return {};
  return u;
}

/// Marginal bytes per point between the 1000-point run and `u`.
double per_point(const Usage& u, const Usage& small, std::int64_t n) {
  return ((u.peak_rss - u.start_rss) - (small.peak_rss - small.start_rss)) / static_cast<double>(n - 1000);
}

void memory_benchmark(benchmark::State& state, const std::string& scene, const std::string& key, bool run) {
  const std::int64_t n = state.range(0);
  static std::map<std::pair<std::string, bool>, Usage> small;  // the 1000-point run of each scene and mode
  for (bool mode : {false, run})
    if (!small.count({scene, mode})) small[{scene, mode}] = measure(scene, key, 1000, mode);
  Usage u;
  for (auto _ : state) u = measure(scene, key, n, run);
  const Usage& s = small[{scene, run}];
  if (!u.ok || !s.ok) {
    state.SkipWithError("child run failed");
    return;
  }
  state.counters["bytes_per_point"] = per_point(u, s, n);
  state.counters["bytes_per_point_raw"] = (u.peak_rss - u.start_rss) / static_cast<double>(n);
  state.counters["peak_rss_MiB"] = u.peak_rss / (1024.0 * 1024.0);
  if (run) {
    // The stepping level of the same size, measured in this benchmark so that the ratio
    // compares two numbers of one run of the program.
    const Usage st = measure(scene, key, n, false);
    const Usage& st_small = small[{scene, false}];
    if (st.ok && st_small.ok) state.counters["over_stepping"] = per_point(u, s, n) / per_point(st, st_small, n);
  }
}

void register_all() {
  for (bool run : {false, true}) {
    for (std::int64_t n : {100000, 1000000}) {
      benchmark::RegisterBenchmark(run ? "memory/sph-run" : "memory/sph", [run](benchmark::State& st) {
        memory_benchmark(st, "shock_tube_sph.toml", "domains.sph.particles", run);
      })->Arg(n)->ArgName("particles")->Iterations(1)->Unit(benchmark::kMillisecond);
    }
    for (std::int64_t n : {100000, 1000000}) {
      benchmark::RegisterBenchmark(run ? "memory/fv-run" : "memory/fv", [run](benchmark::State& st) {
        memory_benchmark(st, "shock_tube_fv.toml", "domains.fv.cells", run);
      })->Arg(n)->ArgName("cells")->Iterations(1)->Unit(benchmark::kMillisecond);
    }
  }
}

void summary(const pelton::bench::CollectingReporter& rep) {
  std::printf("\nPeak memory per point (marginal, bytes)\n");
  for (const auto& [name, r] : rep.results()) {
    auto it = r.counters.find("bytes_per_point");
    auto peak = r.counters.find("peak_rss_MiB");
    auto over = r.counters.find("over_stepping");
    if (it != r.counters.end() && peak != r.counters.end())
      std::printf("  %-44s %8.0f B/point   peak RSS %.1f MiB%s\n", name.c_str(), it->second, peak->second,
                  over == r.counters.end() ? "" : fmt::format("   {:.3f} x stepping", over->second).c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  return pelton::bench::run_main(argc, argv, summary);
}
