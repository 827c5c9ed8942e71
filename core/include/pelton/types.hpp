#pragma once
// Basic numeric types shared by the core and every plugin.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace pelton {

using Real = double;
using Index = std::int64_t;

/// Fixed-size vector for dimension-generic numerics (D = 1, 2, 3).
template <int D>
using Vec = Eigen::Matrix<Real, D, 1>;

/// Axis-aligned box; only the first `dim` entries are meaningful.
struct Box {
  std::array<Real, 3> lower{0, 0, 0};
  std::array<Real, 3> upper{0, 0, 0};
  [[nodiscard]] bool contains(const Real* x, int dim) const {
    for (int d = 0; d < dim; ++d)
      if (x[d] < lower[d] || x[d] > upper[d]) return false;
    return true;
  }
};

}  // namespace pelton
