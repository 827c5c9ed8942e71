// OpenMP set-up of the core.
//
// Thread count: OMP_NUM_THREADS when it is set (a positive whole number, at most
// thread_limit(); anything else gives 1 thread, with a warning); one thread when it is not. OpenMP's own
// default (every core) oversubscribes a machine whose cores other programs are using (a
// parallel test run, several simulations at once), and an OpenMP barrier with a thread
// descheduled costs more than the small loops it parallelises: the FV tests ran 10 times
// slower that way. Parallel runs are asked for explicitly: OMP_NUM_THREADS=2 pelton run ...
//
// The solver plugins run OpenMP loops, so libgomp must belong to the core, which stays
// loaded: a libgomp that came in with a plugin would be unloaded by the plugin's dlclose
// under its idle worker threads, which then crash. Referencing OpenMP here makes libgomp
// a dependency of libpelton_core (the linker drops unused libraries).
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <climits>
#include <cstdlib>
#include <string>
#include <string_view>
#include <thread>

#include "pelton/parallel.hpp"
#include "pelton/user_input.hpp"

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

int thread_limit() {
  const int hw = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  return std::min(256, 4 * hw);
}

namespace {

/// OMP_NUM_THREADS read here, before the first parallel region: libgomp takes any number
/// (5000 threads fail to be created, exit 1) and ignores what it cannot parse (then it
/// would use every core). Unset: 1. A positive whole number (or the first of a list
/// "N,M"): N, at most thread_limit(). Anything else: 1. Both with a warning.
std::string& setup_warning() {
  static std::string w;
  return w;
}

const bool threads_configured = [] {
  const char* env = std::getenv("OMP_NUM_THREADS");
  std::string_view v = env ? std::string_view(env) : std::string_view();
  while (!v.empty() && std::isspace(static_cast<unsigned char>(v.front()))) v.remove_prefix(1);
  while (!v.empty() && std::isspace(static_cast<unsigned char>(v.back()))) v.remove_suffix(1);
  if (v.empty()) {
    omp_set_num_threads(1);
    return true;
  }
  const std::string_view first = v.substr(0, v.find(','));
  long long n = 0;
  const auto [ptr, ec] = std::from_chars(first.data(), first.data() + first.size(), n);
  const bool number = ec == std::errc() && ptr == first.data() + first.size() && n > 0;
  if (!number && ec == std::errc::result_out_of_range && !first.empty() && first.front() != '-') n = LLONG_MAX;
  else if (!number) {
    setup_warning() = fmt::format(
        "OMP_NUM_THREADS='{}' is not a positive whole number; using 1 thread (give OMP_NUM_THREADS=N, N from 1 to {})",
        escape_user(env), thread_limit());
    omp_set_num_threads(1);
    return true;
  }
  const int limit = thread_limit();
  if (n > limit) {
    setup_warning() = fmt::format(
        "OMP_NUM_THREADS={} is more than this machine can use: using {} threads (the limit: 4 per hardware thread, "
        "{} here, and at most 256)",
        escape_user(first), limit, std::thread::hardware_concurrency());
    n = limit;
  }
  omp_set_num_threads(static_cast<int>(n));
  return true;
}();

}  // namespace

const std::string& thread_setup_warning() {
  (void)threads_configured;
  return setup_warning();
}

}  // namespace pelton
