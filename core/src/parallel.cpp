// OpenMP set-up of the core.
//
// Thread count: OMP_NUM_THREADS when it is set; one thread when it is not. OpenMP's own
// default (every core) oversubscribes a machine whose cores other programs are using (a
// parallel test run, several simulations at once), and an OpenMP barrier with a thread
// descheduled costs more than the small loops it parallelises: the FV tests ran 10 times
// slower that way. Parallel runs are asked for explicitly: OMP_NUM_THREADS=2 pelton run ...
//
// The solver plugins run OpenMP loops, so libgomp must belong to the core, which stays
// loaded: a libgomp that came in with a plugin would be unloaded by the plugin's dlclose
// under its idle worker threads, which then crash. Referencing OpenMP here makes libgomp
// a dependency of libpelton_core (the linker drops unused libraries).
#include <algorithm>
#include <cstdlib>

#include "pelton/parallel.hpp"

namespace pelton {

int max_threads() { return omp_get_max_threads(); }

void assign_parallel(std::vector<Real>& dst, std::span<const Real> src) {
  dst.resize(src.size());
#pragma omp parallel if (src.size() > vector_parallel_min && omp_get_max_threads() > 1)
  {
    const auto [a, b] = thread_slice(src.size());
    std::copy(src.begin() + static_cast<std::ptrdiff_t>(a), src.begin() + static_cast<std::ptrdiff_t>(b),
              dst.begin() + static_cast<std::ptrdiff_t>(a));
  }
}

namespace {

const bool serial_by_default = [] {
  if (std::getenv("OMP_NUM_THREADS") == nullptr) omp_set_num_threads(1);
  return true;
}();

}  // namespace

}  // namespace pelton
