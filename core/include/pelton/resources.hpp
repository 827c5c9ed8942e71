#pragma once
// Resource checks made before a large allocation, so that an absurd request (a scene asking
// for 1e12 particles) is refused with a message instead of ending in std::bad_alloc or in
// the kernel's OOM killer halfway through building a domain.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace pelton {

/// Memory this process can still obtain: MemAvailable of /proc/meminfo, lowered to the
/// address-space limit (RLIMIT_AS) when one is set. nullopt where neither is known.
[[nodiscard]] std::optional<std::uint64_t> available_memory();

/// nullopt when `bytes` fits into `available`; otherwise the reason, worded to follow a
/// "WHAT " prefix: "needs about 1863 GiB, more than the 22.4 GiB available".
[[nodiscard]] std::optional<std::string> check_allocation(std::size_t bytes, std::uint64_t available);
/// Same against available_memory(); always nullopt when that is unknown.
[[nodiscard]] std::optional<std::string> check_allocation(std::size_t bytes);

/// Upper bounds of the memory one point costs, for estimates made before allocating
/// (docs/scenes.md, "Resource checks"). A particle's cost is dominated by its neighbour
/// pairs: about 2 r, pi r^2 or 4/3 pi r^3 neighbours within a support radius of r initial
/// spacings (r = 4 for the default kernels: support 2 h, h = 2 dx).
[[nodiscard]] std::size_t bytes_per_particle(int dim, double support_in_spacings = 4.0);
[[nodiscard]] std::size_t bytes_per_cell(int dim);

/// "1.5 GiB", "1863 GiB", "512 MiB", "18.3 KiB", "96 B": two or three significant digits.
[[nodiscard]] std::string format_bytes(double bytes);

}  // namespace pelton
