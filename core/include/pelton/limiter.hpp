#pragma once
// Slope limiters for MUSCL reconstruction, shared by the SPH-ALE and FV solvers
// (docs/theory.md §5). phi(a, b): a = gradient-based increment, b = neighbour difference.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string_view>

#include "pelton/types.hpp"

namespace pelton {

enum class Limiter { none, minmod, van_leer, superbee, unlimited };
/// "none" = first order (no reconstruction); "unlimited" = central slope, unlimited.
inline std::optional<Limiter> limiter_from_string(std::string_view s) {
  if (s == "none") return Limiter::none;
  if (s == "minmod") return Limiter::minmod;
  if (s == "van-leer") return Limiter::van_leer;
  if (s == "superbee") return Limiter::superbee;
  if (s == "unlimited") return Limiter::unlimited;
  return std::nullopt;
}
inline constexpr const char* limiter_names[] = {"none", "minmod", "van-leer", "superbee", "unlimited"};

// docs/theory.md §5.2.
inline Real minmod(Real a, Real b) {
  if (a * b <= 0) return 0;
  return std::abs(a) < std::abs(b) ? a : b;
}
inline Real van_leer(Real a, Real b) {
  const Real ab = a * b;
  return ab <= 0 ? 0 : 2.0 * ab / (a + b);
}
inline Real superbee(Real a, Real b) {
  if (a * b <= 0) return 0;
  const Real s = a > 0 ? 1.0 : -1.0;
  const Real aa = std::abs(a), bb = std::abs(b);
  return s * std::max(std::min(2 * aa, bb), std::min(aa, 2 * bb));
}
/// Limited increment phi(a, b). For none: 0 (first order).
inline Real limit(Limiter l, Real a, Real b) {
  switch (l) {
    case Limiter::none: return 0;
    case Limiter::minmod: return minmod(a, b);
    case Limiter::van_leer: return van_leer(a, b);
    case Limiter::superbee: return superbee(a, b);
    case Limiter::unlimited: return a;
  }
  return 0;
}

}  // namespace pelton
