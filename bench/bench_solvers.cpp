// Whole time steps through the core, and the parts of an SPH-ALE step, at several sizes.
//
// Scenes: share/scenes/shock_tube_sph.toml and shock_tube_fv.toml with
// --set domains.sph.particles=N / domains.fv.cells=N (everything else at the scene's
// defaults: SSP-RK2, CFL 0.4, MUSCL with minmod; SPH: Lagrangian, Wendland C2 h/dx = 1.97,
// linearised Riemann solver, renormalised gradients), and the coupled default scene
// shock_tube_coupled.toml through Simulation::run.
//
//   sph/step      one step as the run loop takes it (stable_dt, Integrator::step with its
//                 2 right-hand sides and geometry rebuilds, end_step, check):
//                 particle-steps/s
//   sph/rhs       Domain::rhs() alone at fixed geometry: gradients, reconstruction, the
//                 batched Riemann call and the flux scatter over every pair: pair
//                 evaluations/s (pairs counted here from the particle positions)
//   sph/rhs-2d, sph/rhs-3d   the same on the shock tube as a 2D / 3D box (sph_box())
//   sph/step-2d, sph/step-3d   whole steps of those boxes: particle-steps/s, and pair
//                 evaluations/s of the step's 2 right-hand sides
//   sph/geometry  Domain::state_changed(): primitives, ghosts, cell-list neighbour search,
//                 kernel evaluation, renormalisation matrices
//   neighbours/search-1d   the core's pair search (layer::PairSearch<1>) on a jittered lattice
//   fv/step, fv/rhs        the same for finite volumes: cell-steps/s
//   fv/step-2d, fv/step-3d, fv/rhs-2d, fv/rhs-3d   the FV shock tube as a 2D / 3D block
//                 (fv_box(): 1e5 and 1e6 cells, walls on the other faces): cell-steps/s
//   */step-omp    the 1e5 step with omp_set_num_threads(1) and (2), wall time
//   sph/rhs-omp, sph/geometry-omp   the two parts of that step on 1 and 2 threads
//   coupled/run   Simulation::run of the coupled scene: time per step, coupling fraction
//
// Every benchmark except the *-omp ones runs with one OpenMP thread (rates per core).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "pelton/layer/cell_grid.hpp"

namespace {

using pelton::Override;
using pelton::Real;
using pelton::bench::cached_stepper;
using pelton::bench::Stepper;

constexpr const char* sph_scene = "shock_tube_sph.toml";
constexpr const char* fv_scene = "shock_tube_fv.toml";

std::vector<Override> sph_size(std::int64_t n) { return {{"domains.sph.particles", std::to_string(n)}}; }
std::vector<Override> fv_size(std::int64_t n) { return {{"domains.fv.cells", std::to_string(n)}}; }
/// The FV shock tube as a block of about n cells (1e5 or 1e6): 2D 1000 x 100 on [0, 1] x
/// [0, 0.1] or 1000 x 1000 on [0, 1]^2; 3D 100 x 32 x 32 on [0, 1] x [0, 0.32]^2 or 100^3 on
/// [0, 1]^3 (cells along x; square cells).
std::vector<Override> fv_box(int dim, std::int64_t n) {
  const bool big = n >= 1000000;
  if (dim == 2)
    return {{"run.dimension", "2"}, {"geometry.lower", "[0, 0]"}, {"geometry.upper", big ? "[1, 1]" : "[1, 0.1]"},
            {"domains.fv.cells", "1000"}};
  return {{"run.dimension", "3"}, {"geometry.lower", "[0, 0, 0]"},
          {"geometry.upper", big ? "[1, 1, 1]" : "[1, 0.32, 0.32]"}, {"domains.fv.cells", "100"}};
}
/// The SPH shock tube as a box: 2D [0, 1] x [0, 0.1] with 1000 x 100 particles, 3D
/// [0, 1] x [0, 0.05]^2 with 300 x 15 x 15.
std::vector<Override> sph_box(int dim) {
  if (dim == 2)
    return {{"run.dimension", "2"}, {"geometry.lower", "[0, 0]"}, {"geometry.upper", "[1, 0.1]"},
            {"domains.sph.particles", "1000"}};
  return {{"run.dimension", "3"}, {"geometry.lower", "[0, 0, 0]"}, {"geometry.upper", "[1, 0.05, 0.05]"},
          {"domains.sph.particles", "300"}};
}

/// Interacting pairs of a 1D particle domain, as the solver forms them: real-real pairs
/// closer than the kernel support, plus real-ghost pairs with the mirror images of the
/// particles within one support of each non-periodic face (periodic faces: shifted
/// images). The number of Riemann problems per right-hand side.
std::size_t count_pairs_1d(pelton::Domain& d, const pelton::Scene& scene) {
  auto* pc = d.particle_coupling();
  if (!pc || scene.dim() != 1) return 0;
  const auto pos = pc->positions();
  std::vector<Real> x(pos.begin(), pos.end());
  std::sort(x.begin(), x.end());
  const Real radius = pc->kernel().support() * pc->smoothing_lengths()[0];
  const auto& ctx = scene.context();
  const Real lo = ctx.bounds.lower[0], hi = ctx.bounds.upper[0];
  std::vector<Real> images;
  const bool periodic = ctx.boundaries[0].type == pelton::BoundaryType::periodic;
  for (Real xi : x) {
    if (xi - lo >= 0 && xi - lo < radius) images.push_back(periodic ? xi + (hi - lo) : 2.0 * lo - xi);
    if (hi - xi >= 0 && hi - xi < radius) images.push_back(periodic ? xi - (hi - lo) : 2.0 * hi - xi);
  }
  std::size_t pairs = 0;
  std::size_t b = 0;
  for (std::size_t a = 0; a < x.size(); ++a) {
    b = std::max(b, a + 1);
    while (b < x.size() && x[b] - x[a] < radius) ++b;
    for (std::size_t k = a + 1; k < b; ++k)
      if (x[k] - x[a] > 0) ++pairs;
  }
  for (Real g : images)
    for (auto it = std::lower_bound(x.begin(), x.end(), g - radius); it != x.end() && *it < g + radius; ++it) {
      const Real r = std::abs(*it - g);
      if (r > 0 && r < radius) ++pairs;
    }
  return pairs;
}

/// Interacting pairs of a particle domain in any dimension, as the solver forms them:
/// pairs closer than the support with at least one real particle, the images being the
/// mirror images across every non-periodic face of the points (real, or images of an
/// earlier axis) within one support of it; periodic axes by the minimum image. A plain
/// cell list of its own, so that the count does not depend on the code measured.
std::size_t count_pairs(pelton::Domain& d, const pelton::Scene& scene) {
  auto* pc = d.particle_coupling();
  if (!pc) return 0;
  const int dim = scene.dim();
  const auto sd = static_cast<std::size_t>(dim);
  const auto& ctx = scene.context();
  const Real radius = pc->kernel().support() * pc->smoothing_lengths()[0];
  const auto pos = pc->positions();
  const std::size_t n = pc->count();
  std::vector<std::array<Real, 3>> x(n, {0, 0, 0});
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t a = 0; a < sd; ++a) x[i][a] = pos[i * sd + a];
  std::array<bool, 3> periodic{false, false, false};
  for (std::size_t a = 0; a < sd; ++a) {
    periodic[a] = ctx.boundaries[2 * a].type == pelton::BoundaryType::periodic;
    if (periodic[a]) continue;
    const std::size_t before = x.size();
    for (int side = 0; side < 2; ++side) {
      const Real plane = side ? ctx.bounds.upper[a] : ctx.bounds.lower[a];
      for (std::size_t p = 0; p < before; ++p) {
        const Real dist = side ? plane - x[p][a] : x[p][a] - plane;
        if (dist < 0 || dist >= radius) continue;
        std::array<Real, 3> g = x[p];
        g[a] = 2.0 * plane - g[a];
        x.push_back(g);
      }
    }
  }
  std::array<Real, 3> lo{0, 0, 0}, len{1, 1, 1};
  std::array<long, 3> cells{1, 1, 1};
  for (std::size_t a = 0; a < sd; ++a) {
    Real mn = ctx.bounds.lower[a], mx = ctx.bounds.upper[a];
    for (const auto& p : x) mn = std::min(mn, p[a]), mx = std::max(mx, p[a]);
    lo[a] = periodic[a] ? ctx.bounds.lower[a] : mn;
    len[a] = periodic[a] ? ctx.bounds.upper[a] - ctx.bounds.lower[a] : mx - mn;
    cells[a] = std::max<long>(1, static_cast<long>(std::floor(len[a] / radius)));
  }
  const auto cell_of = [&](const std::array<Real, 3>& p, std::size_t a) {
    return std::clamp<long>(static_cast<long>(std::floor((p[a] - lo[a]) / len[a] * static_cast<Real>(cells[a]))), 0,
                            cells[a] - 1);
  };
  std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(cells[0] * cells[1] * cells[2]));
  const auto flat = [&](long c0, long c1, long c2) { return static_cast<std::size_t>(c0 + cells[0] * (c1 + cells[1] * c2)); };
  for (std::size_t p = 0; p < x.size(); ++p)
    grid[flat(cell_of(x[p], 0), dim > 1 ? cell_of(x[p], 1) : 0, dim > 2 ? cell_of(x[p], 2) : 0)].push_back(p);
  std::size_t pairs = 0;
  std::vector<std::size_t> seen;
  for (std::size_t p = 0; p < n; ++p) {
    std::array<long, 3> c{cell_of(x[p], 0), dim > 1 ? cell_of(x[p], 1) : 0, dim > 2 ? cell_of(x[p], 2) : 0};
    seen.clear();
    for (long o2 = dim > 2 ? -1 : 0; o2 <= (dim > 2 ? 1 : 0); ++o2)
      for (long o1 = dim > 1 ? -1 : 0; o1 <= (dim > 1 ? 1 : 0); ++o1)
        for (long o0 = -1; o0 <= 1; ++o0) {
          std::array<long, 3> q{c[0] + o0, c[1] + o1, c[2] + o2};
          bool inside = true;
          for (std::size_t a = 0; a < 3; ++a) {
            if (periodic[a]) q[a] = (q[a] + cells[a]) % cells[a];
            else if (q[a] < 0 || q[a] >= cells[a]) inside = false;
          }
          if (!inside) continue;
          const std::size_t k = flat(q[0], q[1], q[2]);
          if (std::find(seen.begin(), seen.end(), k) != seen.end()) continue;  // short periodic axes
          seen.push_back(k);
          for (std::size_t b : grid[k]) {
            if (b <= p) continue;
            Real r2 = 0;
            for (std::size_t a = 0; a < sd; ++a) {
              Real e = x[b][a] - x[p][a];
              if (periodic[a]) e -= len[a] * std::round(e / len[a]);
              r2 += e * e;
            }
            if (r2 > 0 && r2 < radius * radius) ++pairs;
          }
        }
  }
  return pairs;
}

void rate(benchmark::State& state, const char* name, double per_iteration) {
  state.counters[name] =
      benchmark::Counter(per_iteration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

template <class F>
void guarded(benchmark::State& state, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

void step_benchmark(benchmark::State& state, const char* scene, std::vector<Override> ov, const char* counter) {
  omp_set_num_threads(1);
  guarded(state, [&] {
    Stepper& s = cached_stepper(scene, ov);
    // The first step allocates the integrator's and the solver's work arrays; first
    // touches of fresh pages are expensive in this VM and are not what a run repeats.
    if (s.steps() == 0) s.step();
    for (auto _ : state) s.step();
    rate(state, counter, static_cast<double>(s.points()));
    state.counters["points"] = static_cast<double>(s.points());
  });
}

void sph_rhs_benchmark(benchmark::State& state, std::int64_t n, int threads = 1, std::vector<Override> ov = {}) {
  omp_set_num_threads(threads);
  guarded(state, [&] {
    const bool box = !ov.empty();
    if (!box) ov = sph_size(n);
    Stepper& s = cached_stepper(sph_scene, ov);
    pelton::Domain& d = s.domain();
    const std::size_t pairs = box ? count_pairs(d, s.scene()) : count_pairs_1d(d, s.scene());
    std::vector<Real> dudt(d.state().size());
    d.state_changed(s.time());    // the geometry cuts the particles into one slice per thread
    (void)d.rhs(s.time(), dudt);  // warm-up: first touch of dudt and the work arrays
    for (auto _ : state) {
      auto f = d.rhs(s.time(), dudt);
      benchmark::DoNotOptimize(f);
      benchmark::ClobberMemory();
    }
    rate(state, "pair_evals/s", static_cast<double>(pairs));
    rate(state, "particles/s", static_cast<double>(d.points()));
    state.counters["pairs"] = static_cast<double>(pairs);
  });
  omp_set_num_threads(1);
}

/// One step of the SPH shock tube as a 2D / 3D box (sph_box()), as sph/step takes it.
/// pair_evals/s: the pairs (counted from the positions) of the two right-hand sides of
/// an SSP-RK2 step, per second of the whole step (geometry rebuilds included).
void sph_step_box_benchmark(benchmark::State& state, int dim) {
  omp_set_num_threads(1);
  guarded(state, [&] {
    Stepper& s = cached_stepper(sph_scene, sph_box(dim));
    const std::size_t pairs = count_pairs(s.domain(), s.scene());
    if (s.steps() == 0) s.step();
    for (auto _ : state) s.step();
    rate(state, "particle_steps/s", static_cast<double>(s.points()));
    rate(state, "pair_evals/s", 2.0 * static_cast<double>(pairs));
    state.counters["pairs"] = static_cast<double>(pairs);
  });
}

void sph_geometry_benchmark(benchmark::State& state, std::int64_t n, int threads = 1) {
  omp_set_num_threads(threads);
  guarded(state, [&] {
    Stepper& s = cached_stepper(sph_scene, sph_size(n));
    pelton::Domain& d = s.domain();
    const std::size_t pairs = count_pairs_1d(d, s.scene());
    for (auto _ : state) {
      d.state_changed(s.time());
      benchmark::ClobberMemory();
    }
    rate(state, "particles/s", static_cast<double>(d.points()));
    rate(state, "pairs/s", static_cast<double>(pairs));
  });
  omp_set_num_threads(1);
}

void fv_rhs_benchmark(benchmark::State& state, std::int64_t n, int dim = 1) {
  omp_set_num_threads(1);
  guarded(state, [&] {
    Stepper& s = cached_stepper(fv_scene, dim == 1 ? fv_size(n) : fv_box(dim, n));
    pelton::Domain& d = s.domain();
    std::vector<Real> dudt(d.state().size());
    (void)d.rhs(s.time(), dudt);  // warm-up: first touch of dudt and the work arrays
    for (auto _ : state) {
      auto f = d.rhs(s.time(), dudt);
      benchmark::DoNotOptimize(f);
      benchmark::ClobberMemory();
    }
    if (dim == 1) rate(state, "faces/s", static_cast<double>(d.points() + 1));
    rate(state, "cells/s", static_cast<double>(d.points()));
    state.counters["points"] = static_cast<double>(d.points());
  });
}

/// The core's pair search (layer::PairSearch<1>, under SPH-ALE's Verlet list) on n points
/// of a lattice with 10 % jitter,
/// radius 2 h at h/dx = 1.97 (the scene's Wendland C2 support).
void neighbour_benchmark(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const Real dx = 1.0 / static_cast<Real>(n);
  std::mt19937_64 gen(99);
  std::uniform_real_distribution<Real> jitter(-0.1 * dx, 0.1 * dx);
  std::vector<Real> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = (static_cast<Real>(i) + 0.5) * dx + jitter(gen);
  pelton::layer::PairSearch<1> search({false}, {0.0}, {1.0});
  pelton::layer::PairList<1> pairs;
  const Real radius = 2.0 * 1.97 * dx;
  search.build(x.data(), n, n, radius, pairs);  // warm-up: the pair list keeps its capacity
  for (auto _ : state) {
    search.build(x.data(), n, n, radius, pairs);
    benchmark::DoNotOptimize(pairs.r.data());
  }
  rate(state, "pairs/s", static_cast<double>(pairs.size()));
  rate(state, "points/s", static_cast<double>(n));
  state.counters["pairs"] = static_cast<double>(pairs.size());
}

void omp_step_benchmark(benchmark::State& state, const char* scene, std::vector<Override> ov, const char* counter) {
  const int threads = static_cast<int>(state.range(1));
  guarded(state, [&] {
    Stepper& s = cached_stepper(scene, ov);
    omp_set_num_threads(threads);
    s.step();  // warm-up with this thread count
    for (auto _ : state) s.step();
    omp_set_num_threads(1);
    // Rate against wall time: kIsRate divides by CPU time, which threads add up.
    state.counters["omp_threads"] = threads;
    state.counters[counter] = static_cast<double>(s.points());  // per step; rate in the summary
  });
  omp_set_num_threads(1);
}

/// Simulation::run of the coupled default scene (run.end_time of the scene), one full run
/// per iteration; time = the run's wall_time_s.
void coupled_benchmark(benchmark::State& state) {
  omp_set_num_threads(1);
  guarded(state, [&] {
    auto scene = pelton::bench::load_scene("shock_tube_coupled.toml", {});
    double steps = 0, wall = 0, coupling = 0, substeps = 0;
    for (auto _ : state) {
      pelton::Simulation sim(*scene, pelton::bench::registry());
      const pelton::RunResult r = sim.run({.output_dir = {}, .progress = false, .write_files = false});
      if (r.failure) throw std::runtime_error("coupled run failed: " + r.failure->failure.what);
      state.SetIterationTime(r.wall_time_s);
      steps += static_cast<double>(r.steps);
      wall += r.wall_time_s;
      if (r.coupling) {
        coupling += r.coupling->seconds;
        substeps += static_cast<double>(r.coupling->substeps);
      }
    }
    state.counters["steps"] = steps / static_cast<double>(state.iterations());
    state.counters["fv_substeps"] = substeps / static_cast<double>(state.iterations());
    state.counters["us_per_step"] = steps > 0 ? 1e6 * wall / steps : 0.0;
    state.counters["coupling_fraction"] = wall > 0 ? coupling / wall : 0.0;
  });
}

void register_all() {
  using benchmark::kMillisecond;
  const std::vector<std::int64_t> sizes = {10000, 100000, 1000000};
  // One family per size, in this order, so that each cached simulation is built once.
  for (auto n : sizes) {
    benchmark::RegisterBenchmark("sph/step", [n](benchmark::State& st) {
      step_benchmark(st, sph_scene, sph_size(n), "particle_steps/s");
    })->Arg(n)->ArgName("particles")->Unit(kMillisecond);
    benchmark::RegisterBenchmark("sph/rhs", [n](benchmark::State& st) { sph_rhs_benchmark(st, n); })
        ->Arg(n)->ArgName("particles")->Unit(kMillisecond);
    benchmark::RegisterBenchmark("sph/geometry", [n](benchmark::State& st) { sph_geometry_benchmark(st, n); })
        ->Arg(n)->ArgName("particles")->Unit(kMillisecond);
    if (n == 100000) {
      benchmark::RegisterBenchmark("sph/step-omp", [n](benchmark::State& st) {
        omp_step_benchmark(st, sph_scene, sph_size(n), "particles");
      })->Args({n, 1})->Args({n, 2})->ArgNames({"particles", "threads"})->UseRealTime()->Unit(kMillisecond);
      // The step's two parts on 1 and 2 threads: which one limits the speed-up.
      benchmark::RegisterBenchmark("sph/rhs-omp", [n](benchmark::State& st) {
        sph_rhs_benchmark(st, n, static_cast<int>(st.range(1)));
      })->Args({n, 1})->Args({n, 2})->ArgNames({"particles", "threads"})->UseRealTime()->Unit(kMillisecond);
      benchmark::RegisterBenchmark("sph/geometry-omp", [n](benchmark::State& st) {
        sph_geometry_benchmark(st, n, static_cast<int>(st.range(1)));
      })->Args({n, 1})->Args({n, 2})->ArgNames({"particles", "threads"})->UseRealTime()->Unit(kMillisecond);
    }
  }
  // The shock tube as a 2D / 3D box (walls on the other faces): 1e5 / 6.75e4 particles.
  benchmark::RegisterBenchmark("sph/rhs-2d", [](benchmark::State& st) {
    sph_rhs_benchmark(st, 0, 1, sph_box(2));
  })->Arg(100000)->ArgName("particles")->Unit(kMillisecond);
  benchmark::RegisterBenchmark("sph/rhs-3d", [](benchmark::State& st) {
    sph_rhs_benchmark(st, 0, 1, sph_box(3));
  })->Arg(67500)->ArgName("particles")->Unit(kMillisecond);
  // Whole steps of the same boxes (after the rhs benchmarks, which use the same cached
  // simulations at their initial state).
  benchmark::RegisterBenchmark("sph/step-2d", [](benchmark::State& st) { sph_step_box_benchmark(st, 2); })
      ->Arg(100000)->ArgName("particles")->Unit(kMillisecond);
  benchmark::RegisterBenchmark("sph/step-3d", [](benchmark::State& st) { sph_step_box_benchmark(st, 3); })
      ->Arg(67500)->ArgName("particles")->Unit(kMillisecond);
  benchmark::RegisterBenchmark("neighbours/search-1d", neighbour_benchmark)
      ->Arg(10000)->Arg(100000)->Arg(1000000)->ArgName("points")->Unit(kMillisecond);
  for (auto n : sizes) {
    benchmark::RegisterBenchmark("fv/step", [n](benchmark::State& st) {
      step_benchmark(st, fv_scene, fv_size(n), "cell_steps/s");
    })->Arg(n)->ArgName("cells")->Unit(kMillisecond);
    benchmark::RegisterBenchmark("fv/rhs", [n](benchmark::State& st) { fv_rhs_benchmark(st, n); })
        ->Arg(n)->ArgName("cells")->Unit(kMillisecond);
    if (n == 100000)
      benchmark::RegisterBenchmark("fv/step-omp", [n](benchmark::State& st) {
        omp_step_benchmark(st, fv_scene, fv_size(n), "cells");
      })->Args({n, 1})->Args({n, 2})->ArgNames({"cells", "threads"})->UseRealTime()->Unit(kMillisecond);
  }
  // The FV shock tube as a 2D / 3D block.
  for (int dim : {2, 3})
    for (std::int64_t n : {std::int64_t{100000}, std::int64_t{1000000}}) {
      const std::string suffix = fmt::format("-{}d", dim);
      benchmark::RegisterBenchmark(("fv/step" + suffix).c_str(), [dim, n](benchmark::State& st) {
        step_benchmark(st, fv_scene, fv_box(dim, n), "cell_steps/s");
      })->Arg(n)->ArgName("cells")->Unit(kMillisecond);
      benchmark::RegisterBenchmark(("fv/rhs" + suffix).c_str(), [dim, n](benchmark::State& st) {
        fv_rhs_benchmark(st, n, dim);
      })->Arg(n)->ArgName("cells")->Unit(kMillisecond);
    }
  benchmark::RegisterBenchmark("coupled/run", coupled_benchmark)
      ->Iterations(5)->UseManualTime()->Unit(kMillisecond);
}

double counter(const pelton::bench::CollectingReporter::Result* r, const char* name) {
  if (!r) return 0;
  auto it = r->counters.find(name);
  return it == r->counters.end() ? 0.0 : it->second;
}

void summary(const pelton::bench::CollectingReporter& rep) {
  std::printf("\nSummary (rates per core; ratio = measured / target)\n");
  auto target = [&](const char* what, const std::string& name, const char* c, double goal) {
    const auto* r = rep.find(name);
    if (!r) return;
    const double v = counter(r, c);
    std::printf("  %-44s %12.4g  target %9.3g  ratio %.3f\n", what, v, goal, v / goal);
  };
  target("SPH-ALE particle-steps/s at 1e5", "sph/step/particles:100000", "particle_steps/s", 2e6);
  target("SPH-ALE pair evaluations/s at 1e5", "sph/rhs/particles:100000", "pair_evals/s", 5e7);
  target("SPH-ALE pair evaluations/s, 2D 1e5", "sph/rhs-2d/particles:100000", "pair_evals/s", 5e7);
  target("SPH-ALE pair evaluations/s, 3D 6.75e4", "sph/rhs-3d/particles:67500", "pair_evals/s", 5e7);
  target("FV cell-steps/s at 1e5 (MUSCL minmod)", "fv/step/cells:100000", "cell_steps/s", 2e7);
  target("FV cell-steps/s at 1e6 (MUSCL minmod)", "fv/step/cells:1000000", "cell_steps/s", 2e7);
  target("FV cell-steps/s, 2D 1e5 (1000 x 100)", "fv/step-2d/cells:100000", "cell_steps/s", 1e7);
  target("FV cell-steps/s, 2D 1e6 (1000 x 1000)", "fv/step-2d/cells:1000000", "cell_steps/s", 1e7);
  // 3D: no target of its own; against the 2D one (three sweeps instead of two).
  target("FV cell-steps/s, 3D 1e5 (100 x 32 x 32)", "fv/step-3d/cells:100000", "cell_steps/s", 1e7);
  target("FV cell-steps/s, 3D 1e6 (100^3)", "fv/step-3d/cells:1000000", "cell_steps/s", 1e7);

  auto scaling = [&](const char* what, const char* family, const char* arg, const char* c) {
    const auto* small = rep.find(fmt::format("{}/{}:10000", family, arg));
    if (!small || counter(small, c) <= 0) return;
    for (const char* n : {"100000", "1000000"}) {
      const auto* big = rep.find(fmt::format("{}/{}:{}", family, arg, n));
      if (!big) continue;
      const double ratio = counter(big, c) / counter(small, c);
      std::printf("  %-44s rate(%s)/rate(1e4) = %.3f  (linear within 20 %%: %s)\n", what, n, ratio,
                  ratio >= 0.8 && ratio <= 1.2 ? "yes" : "no");
    }
  };
  scaling("SPH-ALE step scaling", "sph/step", "particles", "particle_steps/s");
  scaling("FV step scaling", "fv/step", "cells", "cell_steps/s");

  for (const char* family : {"sph/step-omp/particles:100000", "sph/rhs-omp/particles:100000",
                             "sph/geometry-omp/particles:100000", "fv/step-omp/cells:100000"}) {
    const auto* one = rep.find(fmt::format("{}/threads:1/real_time", family));
    const auto* two = rep.find(fmt::format("{}/threads:2/real_time", family));
    if (one && two && two->real_s > 0)
      std::printf("  %-44s %.3f  (wall %.3f ms -> %.3f ms per step)\n",
                  fmt::format("OpenMP speed-up 2 threads, {}", family).c_str(), one->real_s / two->real_s,
                  1e3 * one->real_s, 1e3 * two->real_s);
  }
  if (const auto* c = rep.find("coupled/run/iterations:5/manual_time"))
    std::printf("  %-44s %.1f us/step, %.0f steps, coupling fraction %.3f\n", "coupled default scene",
                counter(c, "us_per_step"), counter(c, "steps"), counter(c, "coupling_fraction"));
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  return pelton::bench::run_main(argc, argv, summary);
}
