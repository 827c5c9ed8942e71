#pragma once
// OpenMP helpers shared by the solvers. Thread count: OMP_NUM_THREADS (omp_set_num_threads).
// Everything here gives results that do not depend on the number of threads.
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pelton/riemann.hpp"

namespace pelton {

/// Threads a parallel region would use now (OMP_NUM_THREADS, omp_set_num_threads()).
int max_threads();
/// The most threads OMP_NUM_THREADS may ask for: 4 per hardware thread, at most 256.
/// A larger value is clamped to it (with thread_setup_warning()).
int thread_limit();
/// Why the core did not take OMP_NUM_THREADS as given (too large: clamped; not a positive
/// whole number: 1 thread), for the command line to print; empty when it did.
const std::string& thread_setup_warning();

/// Whole-state vector loops of the core (integrator updates, state copies) run on all
/// threads from this length on; shorter ones stay serial.
inline constexpr std::size_t vector_parallel_min = std::size_t{1} << 16U;

/// dst = src, in one slice per thread for long vectors (the run loop's copies of whole
/// states: a serial memcpy there caps the speed-up of a step). The same bytes either way.
void assign_parallel(std::vector<Real>& dst, std::span<const Real> src);

/// Contiguous share [first, last) of n items for the calling thread of a parallel region.
[[nodiscard]] inline std::pair<std::size_t, std::size_t> thread_slice(std::size_t n) {
  const auto t = static_cast<std::size_t>(omp_get_thread_num());
  const auto nt = static_cast<std::size_t>(omp_get_num_threads());
  return {n * t / nt, n * (t + 1) / nt};
}

/// solver.solve() on contiguous slices of the batch, one batched call per thread; one call
/// for batches of at most `serial_below` interfaces. Each flux depends on its interface
/// only, and the failure reported is the first failing interface of the whole batch, as
/// from a single call.
inline RiemannResult solve_in_slices(const RiemannSolver& solver, const RiemannBatch& b, std::size_t serial_below) {
  if (b.n <= serial_below || omp_get_max_threads() == 1) return solver.solve(b);
  RiemannResult result;
#pragma omp parallel
  {
    const auto [first, last] = thread_slice(b.n);
    if (last > first) {
      RiemannBatch part = b;
      part.n = last - first;
      part.rho_l += first;
      part.u_l += first;
      part.rho_r += first;
      part.u_r += first;
      part.s += first;
      part.mass_flux += first;
      part.momentum_flux += first;
      const RiemannResult r = solver.solve(part);
      if (!r.ok()) {
#pragma omp critical(pelton_solve_in_slices)
        result.failed = std::min(result.failed, first + r.failed);
      }
    }
  }
  return result;
}

}  // namespace pelton
