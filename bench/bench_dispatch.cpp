// Cost of the plugin boundary: a batch solved through a plugin (one virtual call per
// batch into a dlopen'ed library) against the same arithmetic compiled inline here.
//
// Riemann: `linearized` (averaged variant, the default) and `hll` from docs/theory.md
// §4.2 and §4.4, on N = 1e3 .. 1e5 interfaces of water states around rho0 (|u| <= 60 m/s,
// moving interfaces |s| <= 40 m/s, a few supersonic rays). Kernel: `wendland-c2`
// evaluate() (W and dW/dr) on N distances in [0, 2.05 h), 1D, against an inline Wendland
// C2 (docs/theory.md §8.2). The inline references are the same operations (the solvers'
// pointwise fluxes compiled here; the kernel written out), so the outputs must agree bit
// for bit; each benchmark checks that before timing. The summary prints plugin time /
// inline time (target: <= 1.05).
// The linearized plugin has a vectorised batch (riemann/linearized/linearized.hpp) that
// the one-interface-at-a-time inline loop does not: its ratio measures that, not
// dispatch; HLL's ratio is the dispatch measure.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "pelton/kernel.hpp"
#include "pelton/riemann.hpp"
#include "riemann/linearized/linearized.hpp"

namespace {

using pelton::Real;
using pelton::Tait;

// ---- inline references ----------------------------------------------------------------

/// The solvers' own pointwise fluxes compiled here, one interface at a time: the same
/// operations as behind the plugin boundary, without it. `linearized`: the plugin's
/// flux() (riemann/linearized/linearized.hpp: acoustic star state, blended into the
/// two-rarefaction solution below p_E = -B/4, docs/theory.md §4.2; the inputs include such
/// strong rarefactions); `hll`: the core's hll_flux(), which the hll plugin calls.
template <class PointFlux>
[[gnu::noinline]] std::size_t solve_pointwise_inline(const PointFlux& flux, const pelton::RiemannBatch& b) {
  std::size_t failed = std::numeric_limits<std::size_t>::max();
  for (std::size_t i = 0; i < b.n; ++i) {
    const pelton::RiemannFlux f = flux(pelton::RiemannState{b.rho_l[i], b.u_l[i]}, pelton::RiemannState{b.rho_r[i], b.u_r[i]}, b.s[i]);
    b.mass_flux[i] = f.mass;
    b.momentum_flux[i] = f.momentum;
    if (!f.ok && failed == std::numeric_limits<std::size_t>::max()) failed = i;
  }
  return failed;
}

std::size_t linearized_inline(const Tait& eos, const pelton::RiemannBatch& b) {
  const pelton::riemann::Linearized<pelton::riemann::AcousticVariant::averaged> solver(eos);
  return solve_pointwise_inline([&](auto l, auto r, Real s) { return solver.flux(l, r, s); }, b);
}

std::size_t hll_inline(const Tait& eos, const pelton::RiemannBatch& b) {
  return solve_pointwise_inline([&](auto l, auto r, Real s) { return pelton::hll_flux(eos, l, r, s); }, b);
}

/// Wendland C2, W = sigma_d / h^d f(q): 1D f = (1 - q/2)^3 (1.5 q + 1), sigma = 5/8;
/// 2D/3D f = (1 - q/2)^4 (2 q + 1), sigma = 7/(4 pi), 21/(16 pi).
[[gnu::noinline]] void wendland_c2_inline(int dim, Real h, std::size_t n, const Real* r, Real* w, Real* dwdr) {
  const Real sigma = dim == 1 ? 5.0 / 8.0 : dim == 2 ? 7.0 / (4.0 * std::numbers::pi) : 21.0 / (16.0 * std::numbers::pi);
  Real hd = h;
  for (int d = 1; d < dim; ++d) hd *= h;
  const Real norm = sigma / hd;
  const Real inv_h = 1.0 / h;
  const auto f = [dim](Real q) {
    const Real t = 1.0 - 0.5 * q;
    if (t <= 0.0) return 0.0;
    const Real t3 = t * t * t;
    return dim == 1 ? t3 * (1.5 * q + 1.0) : t3 * t * (2.0 * q + 1.0);
  };
  const auto dfdq = [dim](Real q) {
    const Real t = 1.0 - 0.5 * q;
    if (t <= 0.0) return 0.0;
    return dim == 1 ? -3.0 * q * t * t : -5.0 * q * t * t * t;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Real q = r[i] * inv_h;
    if (w) w[i] = q < 2.0 ? norm * f(q) : 0.0;
    if (dwdr) dwdr[i] = q < 2.0 ? norm * inv_h * dfdq(q) : 0.0;
  }
}

// ---- inputs -----------------------------------------------------------------------------

struct RiemannInput {
  std::vector<Real> rho_l, u_l, rho_r, u_r, s, mass, momentum;
  pelton::RiemannBatch batch() {
    pelton::RiemannBatch b;
    b.n = rho_l.size();
    b.rho_l = rho_l.data();
    b.u_l = u_l.data();
    b.rho_r = rho_r.data();
    b.u_r = u_r.data();
    b.s = s.data();
    b.mass_flux = mass.data();
    b.momentum_flux = momentum.data();
    return b;
  }
};

RiemannInput riemann_input(std::size_t n) {
  std::mt19937_64 gen(12345);
  std::uniform_real_distribution<Real> rho(980.0, 1120.0), u(-60.0, 60.0), s(-40.0, 40.0),
      pick(0.0, 1.0);
  RiemannInput in;
  for (auto* v : {&in.rho_l, &in.u_l, &in.rho_r, &in.u_r, &in.s, &in.mass, &in.momentum}) v->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    in.rho_l[i] = rho(gen);
    in.rho_r[i] = rho(gen);
    in.u_l[i] = u(gen);
    in.u_r[i] = u(gen);
    // 1 % supersonic rays on either side, so both wave-selection branches are taken.
    const Real p = pick(gen);
    in.s[i] = p < 0.005 ? -2500.0 : p > 0.995 ? 2500.0 : s(gen);
  }
  return in;
}

pelton::Context plain_context() {
  pelton::Context ctx;
  ctx.dim = 1;
  ctx.bounds.upper = {1.0, 1.0, 1.0};
  return ctx;
}

template <class I>
std::shared_ptr<I> make_component(const std::string& name) {
  auto& reg = pelton::bench::registry();
  const auto& info = reg.info(I::category, name);
  return reg.create<I>(pelton::Params::defaults(info.schema, name), plain_context());
}

// ---- benchmarks -------------------------------------------------------------------------

using InlineSolve = std::size_t (*)(const Tait&, const pelton::RiemannBatch&);

void riemann_benchmark(benchmark::State& state, const std::string& name, InlineSolve inline_solve,
                       bool through_plugin) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto solver = make_component<pelton::RiemannSolver>(name);
  RiemannInput in = riemann_input(n);
  RiemannInput ref = in;
  pelton::RiemannBatch b = in.batch(), rb = ref.batch();
  // Same numbers from both paths, or the comparison means nothing.
  (void)solver->solve(b);
  (void)inline_solve(solver->eos(), rb);
  for (std::size_t i = 0; i < n; ++i)
    if (in.mass[i] != ref.mass[i] || in.momentum[i] != ref.momentum[i]) {
      state.SkipWithError(fmt::format("{}: plugin and inline fluxes differ at {}", name, i).c_str());
      return;
    }
  const Tait eos = solver->eos();
  if (through_plugin) {
    for (auto _ : state) {
      const pelton::RiemannResult r = solver->solve(b);
      benchmark::DoNotOptimize(r);
      benchmark::ClobberMemory();
    }
  } else {
    for (auto _ : state) {
      const std::size_t f = inline_solve(eos, b);
      benchmark::DoNotOptimize(f);
      benchmark::ClobberMemory();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n) * state.iterations());
  state.counters["interfaces/s"] =
      benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void kernel_benchmark(benchmark::State& state, bool through_plugin) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto kernel = make_component<pelton::Kernel>("wendland-c2");
  const Real h = 1.97e-3;
  std::mt19937_64 gen(777);
  std::uniform_real_distribution<Real> dist(0.0, 2.05 * h);
  std::vector<Real> r(n), w(n), dw(n), w_ref(n), dw_ref(n);
  for (auto& x : r) x = dist(gen);
  kernel->evaluate(1, h, n, r.data(), w.data(), dw.data());
  wendland_c2_inline(1, h, n, r.data(), w_ref.data(), dw_ref.data());
  for (std::size_t i = 0; i < n; ++i)
    if (w[i] != w_ref[i] || dw[i] != dw_ref[i]) {
      state.SkipWithError(fmt::format("wendland-c2: plugin and inline values differ at {}", i).c_str());
      return;
    }
  if (through_plugin) {
    for (auto _ : state) {
      kernel->evaluate(1, h, n, r.data(), w.data(), dw.data());
      benchmark::ClobberMemory();
    }
  } else {
    for (auto _ : state) {
      wendland_c2_inline(1, h, n, r.data(), w.data(), dw.data());
      benchmark::ClobberMemory();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(n) * state.iterations());
  state.counters["evaluations/s"] =
      benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void register_all() {
  const std::vector<std::int64_t> sizes = {1000, 10000, 100000};
  struct R {
    const char* name;
    InlineSolve solve;
  };
  for (const R& r : {R{"linearized", &linearized_inline}, R{"hll", &hll_inline}}) {
    for (const bool plugin : {true, false}) {
      const std::string bname = fmt::format("riemann/{}/{}", r.name, plugin ? "plugin" : "inline");
      auto* b = benchmark::RegisterBenchmark(bname.c_str(), [r, plugin](benchmark::State& st) {
        riemann_benchmark(st, r.name, r.solve, plugin);
      });
      for (auto n : sizes) b->Arg(n);
      b->ArgName("n");
    }
  }
  for (const bool plugin : {true, false}) {
    const std::string bname = fmt::format("kernel/wendland-c2/{}", plugin ? "plugin" : "inline");
    auto* b = benchmark::RegisterBenchmark(bname.c_str(), [plugin](benchmark::State& st) { kernel_benchmark(st, plugin); });
    for (auto n : sizes) b->Arg(n);
    b->ArgName("n");
  }
}

void summary(const pelton::bench::CollectingReporter& rep) {
  bool header = false;
  for (const auto& [name, res] : rep.results()) {
    const auto pos = name.find("/plugin/");
    if (pos == std::string::npos) continue;
    std::string other = name;
    other.replace(pos, 8, "/inline/");
    const auto* inl = rep.find(other);
    if (!inl || inl->cpu_s <= 0) continue;
    if (!header) {
      std::printf("\nDispatch cost: plugin CPU time / inline CPU time (target <= 1.05)\n");
      std::printf("  %-36s %14s %14s %5s\n", "", "ratio of mins", "of medians", "reps");
      header = true;
    }
    const double ratio = res.cpu_s / inl->cpu_s;
    const double med = res.median_cpu_s() / inl->median_cpu_s();
    std::printf("  %-36s %8.4f (%+5.1f %%) %7.4f (%+5.1f %%) %3zu\n",
                name.substr(0, pos).append(name.substr(pos + 7)).c_str(), ratio, 100.0 * (ratio - 1.0), med,
                100.0 * (med - 1.0), res.all_cpu_s.size());
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  return pelton::bench::run_main(argc, argv, summary);
}
