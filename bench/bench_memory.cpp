// Peak memory per particle (per cell for FV) of a simulation, at 1e5 and 1e6 points.
//
// ru_maxrss only grows, so each measurement runs in a forked child: it builds the scene's
// Simulation, takes three steps (so every work array has been allocated and touched) and
// reports its peak RSS and the RSS it started with. The per-point figure is marginal:
// (growth at N - growth at 1000) / (N - 1000), which removes what does not scale with N
// (plugin libraries mapped in, the scene). The raw peak RSS of the child is shown too.
//
// memory/fv-2d, memory/fv-3d: the FV shock tube as a 2D strip [0, 1] x [0, 0.1] and a 3D bar
// [0, 1] x [0, 0.1]^2 (cells = N along x, square cells: N^2 / 10 and N^3 / 100 cells), and
// memory/fv-2d-run, memory/fv-3d-run their whole runs; the per-cell figure divides by the
// cells actually made. memory/sph-2d: the SPH shock tube on the same strip, 1000 x 100
// particles (3 steps, small run 100 x 10).
//
// memory/*-run measure a whole `pelton run` instead: Simulation::run to an end time of
// about ten steps, writing final.csv, summary.json and (at the end) nothing else, into a
// temporary folder. Its peak is what a user's run needs; `over_stepping` is its ratio to
// the three-step figure of the same size, and `over_run_stepping` its ratio to the same run
// without output files (write_files = false: the run loop's own stepping level, with the
// start of each step it keeps for a rollback, and no output phase). The output phase
// streams the samples in pieces and must not copy the state: over_run_stepping <= 1.1.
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
  double points = 0;     ///< particles or cells of the run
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
double whole_run(const std::string& scene, const std::string& key, std::int64_t n, const std::filesystem::path& dir,
                 std::vector<pelton::Override> extra, bool files) {
  // dt ~ cfl h / c ~ 5e-4 / n s for the 1 m tubes: 4e-3 / n is about ten steps.
  const std::string end_time = fmt::format("{:.6g}", 4e-3 / static_cast<double>(n));
  extra.push_back({key, std::to_string(n)});
  extra.push_back({"run.end_time", end_time});
  auto sc = pelton::bench::load_scene(scene, extra);
  pelton::Simulation sim(*sc, pelton::bench::registry());
  pelton::RunOptions opt;
  opt.output_dir = dir;
  opt.progress = false;
  opt.write_files = files;
  const pelton::RunResult r = sim.run(opt);
  if (r.exit_code != 0) throw std::runtime_error(fmt::format("whole run exited {}", r.exit_code));
  return static_cast<double>(r.points);
}

/// Runs the scene with `n` points in a child process and returns its memory use: three
/// steps (the stepping level) or, with `run`, a whole run, with its output files or not.
Usage measure(const std::string& scene, const std::string& key, std::int64_t n, bool run = false,
              const std::vector<pelton::Override>& extra = {}, bool files = true) {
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
        u.points = whole_run(scene, key, n, dir, extra, files);
        u.peak_rss = pelton::bench::peak_rss_bytes();
        std::filesystem::remove_all(dir);
      } else {
        std::vector<pelton::Override> ov = extra;
        ov.push_back({key, std::to_string(n)});
        pelton::bench::Stepper s(scene, ov);
        for (int k = 0; k < 3; ++k) s.step();
        u.peak_rss = pelton::bench::peak_rss_bytes();
        u.points = static_cast<double>(s.points());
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

/// Marginal bytes per point between the small run and `u`.
double per_point(const Usage& u, const Usage& small) {
  return ((u.peak_rss - u.start_rss) - (small.peak_rss - small.start_rss)) / (u.points - small.points);
}

/// `extra`: overrides of the scene (2D/3D boxes); `small_n`: the count of the small run (about
/// 1000 points).
void memory_benchmark(benchmark::State& state, const std::string& scene, const std::string& key, bool run,
                      const std::vector<pelton::Override>& extra = {}, std::int64_t small_n = 1000) {
  const std::int64_t n = state.range(0);
  std::string layout = scene;
  for (const auto& o : extra) layout += ";" + o.key + "=" + o.value;
  static std::map<std::pair<std::string, bool>, Usage> small;  // the small run of each layout and mode
  for (bool mode : {false, run})
    if (!small.count({layout, mode})) small[{layout, mode}] = measure(scene, key, small_n, mode, extra);
  Usage u;
  for (auto _ : state) u = measure(scene, key, n, run, extra);
  const Usage& s = small[{layout, run}];
  if (!u.ok || !s.ok) {
    state.SkipWithError("child run failed");
    return;
  }
  state.counters["bytes_per_point"] = per_point(u, s);
  state.counters["bytes_per_point_raw"] = (u.peak_rss - u.start_rss) / u.points;
  state.counters["peak_rss_MiB"] = u.peak_rss / (1024.0 * 1024.0);
  state.counters["points"] = u.points;
  if (run) {
    // The stepping level of the same size, measured in this benchmark so that the ratio
    // compares two numbers of one run of the program.
    const Usage st = measure(scene, key, n, false, extra);
    const Usage& st_small = small[{layout, false}];
    if (st.ok && st_small.ok) state.counters["over_stepping"] = per_point(u, s) / per_point(st, st_small);
    static std::map<std::string, Usage> small_quiet;  // the small run without files, per layout
    if (!small_quiet.count(layout)) small_quiet[layout] = measure(scene, key, small_n, true, extra, false);
    const Usage quiet = measure(scene, key, n, true, extra, false);
    const Usage& quiet_small = small_quiet[layout];
    if (quiet.ok && quiet_small.ok)
      state.counters["over_run_stepping"] = per_point(u, s) / per_point(quiet, quiet_small);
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
  // FV blocks: cells along x (1e5 and 1e6 cells in all), small runs of about 1000 cells.
  const std::vector<pelton::Override> strip = {
      {"run.dimension", "2"}, {"geometry.lower", "[0, 0]"}, {"geometry.upper", "[1, 0.1]"}};
  const std::vector<pelton::Override> bar = {
      {"run.dimension", "3"}, {"geometry.lower", "[0, 0, 0]"}, {"geometry.upper", "[1, 0.1, 0.1]"}};
  for (bool run : {false, true}) {
    for (std::int64_t n : {1000, 3162})
      benchmark::RegisterBenchmark(run ? "memory/fv-2d-run" : "memory/fv-2d", [strip, run](benchmark::State& st) {
        memory_benchmark(st, "shock_tube_fv.toml", "domains.fv.cells", run, strip, 100);
      })->Arg(n)->ArgName("cells_x")->Iterations(1)->Unit(benchmark::kMillisecond);
    for (std::int64_t n : {215, 464})
      benchmark::RegisterBenchmark(run ? "memory/fv-3d-run" : "memory/fv-3d", [bar, run](benchmark::State& st) {
        memory_benchmark(st, "shock_tube_fv.toml", "domains.fv.cells", run, bar, 46);
      })->Arg(n)->ArgName("cells_x")->Iterations(1)->Unit(benchmark::kMillisecond);
  }
  // SPH-ALE on the same 2D strip: 1000 x 100 = 1e5 particles, small run 100 x 10 (3 steps).
  benchmark::RegisterBenchmark("memory/sph-2d", [strip](benchmark::State& st) {
    memory_benchmark(st, "shock_tube_sph.toml", "domains.sph.particles", false, strip, 100);
  })->Arg(1000)->ArgName("particles_x")->Iterations(1)->Unit(benchmark::kMillisecond);
}

void summary(const pelton::bench::CollectingReporter& rep) {
  std::printf("\nPeak memory per point (marginal, bytes)\n");
  for (const auto& [name, r] : rep.results()) {
    auto it = r.counters.find("bytes_per_point");
    auto peak = r.counters.find("peak_rss_MiB");
    auto over = r.counters.find("over_stepping");
    auto over_run = r.counters.find("over_run_stepping");
    std::string ratios;
    if (over != r.counters.end()) ratios += fmt::format("   {:.3f} x 3 steps", over->second);
    if (over_run != r.counters.end()) ratios += fmt::format("   {:.3f} x the run without files (target <= 1.1)", over_run->second);
    if (it != r.counters.end() && peak != r.counters.end())
      std::printf("  %-44s %8.0f B/point   peak RSS %.1f MiB%s\n", name.c_str(), it->second, peak->second, ratios.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  return pelton::bench::run_main(argc, argv, summary);
}
