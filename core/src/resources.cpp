#include "pelton/resources.hpp"

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

namespace pelton {

std::optional<std::uint64_t> available_memory() {
  std::optional<std::uint64_t> out;
  std::ifstream in("/proc/meminfo");
  for (std::string key; in >> key;) {
    std::uint64_t kib = 0;
    if (!(in >> kib)) break;
    if (key == "MemAvailable:") {
      out = kib * 1024;
      break;
    }
    in.ignore(256, '\n');
  }
  rlimit lim{};
  if (::getrlimit(RLIMIT_AS, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY) {
    const auto as = static_cast<std::uint64_t>(lim.rlim_cur);
    out = out ? std::min(*out, as) : as;
  }
  return out;
}

std::string format_bytes(double bytes) {
  constexpr double kKiB = 1024.0, kMiB = 1024.0 * kKiB, kGiB = 1024.0 * kMiB;
  if (bytes < kKiB) return fmt::format("{:.0f} B", bytes);
  if (bytes < kMiB) return fmt::format("{:.3g} KiB", bytes / kKiB);
  if (bytes < kGiB) return fmt::format("{:.3g} MiB", bytes / kMiB);
  const double gib = bytes / kGiB;
  // Whole numbers from 1000 GiB on: "1863 GiB" reads better than "1.86e+03 GiB".
  if (gib >= 1000.0 && gib < 1e15) return fmt::format("{:.0f} GiB", gib);
  return fmt::format("{:.3g} GiB", gib);
}

std::optional<std::string> check_allocation(std::size_t bytes, std::uint64_t available) {
  if (static_cast<std::uint64_t>(bytes) <= available) return std::nullopt;
  return fmt::format("needs about {}, more than the {} available", format_bytes(static_cast<double>(bytes)),
                     format_bytes(static_cast<double>(available)));
}

std::optional<std::string> check_allocation(std::size_t bytes) {
  const auto available = available_memory();
  if (!available) return std::nullopt;
  return check_allocation(bytes, *available);
}

// Peak resident memory of the seed solvers (Release, /usr/bin/time %M, minus the 7.5 MB of
// an empty run; wendland-c2, h_over_dx = 1.97, i.e. r = 3.94 spacings), two steps and the
// final.csv + failed_state.csv written at the end:
//   sph-ale 1D 1e6 particles 562 B each (7.9 neighbours), 2D 400 x 100 2024 B (48.8),
//   3D 60 x 15 x 15 11345 B (256): about 300 + 45 per neighbour;
//   fv 1D 1e6 cells 334 B each; the Cartesian-block fv (bench_memory memory/fv-run,
//   memory/fv-2d-run, memory/fv-3d-run: whole runs with final.csv, marginal per cell) 1D
//   1e6 cells 178 B, 2D 3162 x 316 171 B, 3D 464 x 46 x 46 232 B (stepping alone 128,
//   113 and 158 B).
// The constants below are 1.5 to 1.8 times that (1D/2D/3D: 920, 3667 and 17825 B at r = 4;
// 500 B per cell in 1D and 2D, 600 B in 3D: 1.5 times the old 1D figure, 2.6 to 2.9 times
// the block figures), so that the check refuses what would not fit and only that.
std::size_t bytes_per_particle(int dim, double support_in_spacings) {
  constexpr double kPi = 3.14159265358979323846;
  const double r = std::clamp(support_in_spacings, 1.0, 64.0);
  const double neighbours = dim <= 1 ? 2.0 * r : dim == 2 ? kPi * r * r : 4.0 / 3.0 * kPi * r * r * r;
  return static_cast<std::size_t>(400.0 + 65.0 * neighbours);
}

std::size_t bytes_per_cell(int dim) { return dim <= 2 ? 500 : 600; }

}  // namespace pelton
