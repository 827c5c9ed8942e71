#pragma once
// Samples for the VTK tests: point sets and Cartesian blocks with distinct values everywhere.
#include <cstddef>
#include <vector>

#include "pelton/domain.hpp"

namespace pelton_test {

using pelton::Real;
using pelton::Samples;

/// A point set of n points in `dim` dimensions with distinct values everywhere.
inline Samples points(int dim, std::size_t n, bool with_volume) {
  Samples s;
  s.dim = dim;
  const auto ud = static_cast<std::size_t>(dim);
  for (std::size_t i = 0; i < n; ++i) {
    const Real r = static_cast<Real>(i);
    for (std::size_t d = 0; d < ud; ++d) {
      s.x.push_back(0.1 * r + 10.0 * static_cast<Real>(d));
      s.v.push_back(-r - 100.0 * static_cast<Real>(d) - 0.5);
    }
    s.rho.push_back(1000.0 + r);
    s.p.push_back(5.0 * r - 3.0);
    s.weight.push_back(i % 3 == 0 ? 0.0 : 1e-3 * (r + 1));  // covered particles have weight 0
    if (with_volume) s.volume.push_back(2e-3 * (r + 1));
  }
  return s;
}

/// A block of cells on the given faces, cells numbered with x fastest.
inline Samples block(int dim, const std::vector<std::vector<Real>>& faces) {
  Samples s;
  s.dim = dim;
  std::size_t n = 1;
  for (std::size_t d = 0; d < faces.size(); ++d) {
    s.faces[d] = faces[d];
    n *= faces[d].size() - 1;
  }
  const auto ud = static_cast<std::size_t>(dim);
  for (std::size_t i = 0; i < n; ++i) {
    const Real r = static_cast<Real>(i);
    for (std::size_t d = 0; d < ud; ++d) s.x.push_back(r), s.v.push_back(r + 0.25 + static_cast<Real>(d));
    s.rho.push_back(990.0 + r);
    s.p.push_back(r * r);
    s.weight.push_back(1e-6 * (r + 1));
  }
  return s;
}

}  // namespace pelton_test
