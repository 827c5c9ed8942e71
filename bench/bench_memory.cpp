// Peak memory per particle (per cell for FV) of a simulation, at 1e5 and 1e6 points.
//
// ru_maxrss only grows, so each measurement runs in a forked child: it builds the scene's
// Simulation, takes three steps (so every work array has been allocated and touched) and
// reports its peak RSS and the RSS it started with. The per-point figure is marginal:
// (growth at N - growth at 1000) / (N - 1000), which removes what does not scale with N
// (plugin libraries mapped in, the scene). The raw peak RSS of the child is shown too.
// No OpenMP thread team exists in this process when it forks (nothing here runs a
// parallel region in the parent), so the children may use OpenMP freely.
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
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

/// Runs the scene with `n` points in a child process and returns its memory use.
Usage measure(const std::string& scene, const std::string& key, std::int64_t n) {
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
      pelton::bench::Stepper s(scene, {{key, std::to_string(n)}});
      for (int k = 0; k < 3; ++k) s.step();
      u.peak_rss = pelton::bench::peak_rss_bytes();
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

void memory_benchmark(benchmark::State& state, const std::string& scene, const std::string& key) {
  const std::int64_t n = state.range(0);
  static std::map<std::string, Usage> small;  // the 1000-point run of each scene
  if (!small.count(scene)) small[scene] = measure(scene, key, 1000);
  Usage u;
  for (auto _ : state) u = measure(scene, key, n);
  const Usage& s = small[scene];
  if (!u.ok || !s.ok) {
    state.SkipWithError("child run failed");
    return;
  }
  const double growth = u.peak_rss - u.start_rss, growth_small = s.peak_rss - s.start_rss;
  state.counters["bytes_per_point"] = (growth - growth_small) / static_cast<double>(n - 1000);
  state.counters["bytes_per_point_raw"] = growth / static_cast<double>(n);
  state.counters["peak_rss_MiB"] = u.peak_rss / (1024.0 * 1024.0);
}

void register_all() {
  for (std::int64_t n : {100000, 1000000}) {
    benchmark::RegisterBenchmark("memory/sph", [](benchmark::State& st) {
      memory_benchmark(st, "shock_tube_sph.toml", "domains.sph.particles");
    })->Arg(n)->ArgName("particles")->Iterations(1)->Unit(benchmark::kMillisecond);
  }
  for (std::int64_t n : {100000, 1000000}) {
    benchmark::RegisterBenchmark("memory/fv", [](benchmark::State& st) {
      memory_benchmark(st, "shock_tube_fv.toml", "domains.fv.cells");
    })->Arg(n)->ArgName("cells")->Iterations(1)->Unit(benchmark::kMillisecond);
  }
}

void summary(const pelton::bench::CollectingReporter& rep) {
  std::printf("\nPeak memory per point (marginal, bytes)\n");
  for (const auto& [name, r] : rep.results()) {
    auto it = r.counters.find("bytes_per_point");
    auto peak = r.counters.find("peak_rss_MiB");
    if (it != r.counters.end() && peak != r.counters.end())
      std::printf("  %-44s %8.0f B/point   peak RSS %.1f MiB\n", name.c_str(), it->second, peak->second);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  return pelton::bench::run_main(argc, argv, summary);
}
