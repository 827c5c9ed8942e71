#pragma once
// Cell list over interpolation sources whose reach (support * h_j) varies per source.
// Cells have the size of the largest reach, so every source that can touch a target lies
// in the 3^D cells around it: building is O(n) and each query costs the sources of those
// cells, not all n. Shared by the shepard and mls interpolators.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "pelton/interpolator.hpp"

namespace pelton::interpolators {

class SourceGrid {
 public:
  explicit SourceGrid(const InterpolationSources& src) : src_(src) {
    if (src.dim < 1 || src.dim > 3) throw std::invalid_argument("interpolator: dimension must be 1, 2 or 3");
    if (src.kernel == nullptr) throw std::invalid_argument("interpolator: no kernel given");
    if (src.n == 0) return;
    const int dim = src.dim;
    const Real support = src.kernel->support();
    reach_.resize(src.n);
    Real max_reach = 0;
    for (std::size_t j = 0; j < src.n; ++j) {
      reach_[j] = support * src.h[j];
      max_reach = std::max(max_reach, reach_[j]);
    }
    for (int d = 0; d < dim; ++d) {
      lo_[d] = hi_[d] = src.x[d];
      for (std::size_t j = 1; j < src.n; ++j) {
        lo_[d] = std::min(lo_[d], src.x[j * dim + d]);
        hi_[d] = std::max(hi_[d], src.x[j * dim + d]);
      }
    }
    for (std::size_t k = 0; k < src.n * static_cast<std::size_t>(dim); ++k)
      if (!std::isfinite(src.x[k])) throw std::invalid_argument("interpolator: non-finite source position");
    // Cap the cell count near n so that one huge reach or a sparse cloud cannot blow up memory.
    Real cell = max_reach > 0 ? max_reach : 1.0;
    const auto cap = static_cast<Real>(4 * src.n + 64);
    for (;;) {
      Real cells = 1;
      for (int d = 0; d < dim; ++d) cells *= std::floor((hi_[d] - lo_[d]) / cell) + 1;
      if (cells <= cap) break;
      cell *= 1.5;
    }
    cell_ = cell;
    std::size_t total = 1;
    for (int d = 0; d < dim; ++d) {
      count_[d] = static_cast<std::int64_t>(std::floor((hi_[d] - lo_[d]) / cell_)) + 1;
      total *= static_cast<std::size_t>(count_[d]);
    }
    // Counting sort of the sources by cell (CSR).
    start_.assign(total + 1, 0);
    std::vector<std::size_t> cell_of(src.n);
    for (std::size_t j = 0; j < src.n; ++j) {
      cell_of[j] = linear(cell_coords(&src.x[j * dim]));
      ++start_[cell_of[j] + 1];
    }
    for (std::size_t c = 0; c < total; ++c) start_[c + 1] += start_[c];
    order_.resize(src.n);
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t j = 0; j < src.n; ++j) order_[fill[cell_of[j]]++] = j;
  }

  /// Calls fn(j, r) for every source j with r = |x - x_j| < support * h_j.
  template <class Fn>
  void for_each_in_reach(const Real* x, Fn&& fn) const {
    if (src_.n == 0) return;
    const int dim = src_.dim;
    std::array<std::int64_t, 3> lo{0, 0, 0}, hi{0, 0, 0};
    for (int d = 0; d < dim; ++d) {
      const Real cr = std::floor((x[d] - lo_[d]) / cell_);
      // Farther than one cell outside the cloud (or not finite): nothing in reach.
      if (!(cr >= -1.0 && cr <= static_cast<Real>(count_[d]))) return;
      const auto c = static_cast<std::int64_t>(cr);
      lo[d] = std::max<std::int64_t>(c - 1, 0);
      hi[d] = std::min<std::int64_t>(c + 1, count_[d] - 1);
    }
    std::array<std::int64_t, 3> c{lo[0], lo[1], lo[2]};
    for (c[2] = lo[2]; c[2] <= hi[2]; ++c[2])
      for (c[1] = lo[1]; c[1] <= hi[1]; ++c[1])
        for (c[0] = lo[0]; c[0] <= hi[0]; ++c[0]) {
          const std::size_t cl = linear(c);
          for (std::size_t k = start_[cl]; k < start_[cl + 1]; ++k) {
            const std::size_t j = order_[k];
            Real r2 = 0;
            for (int d = 0; d < dim; ++d) {
              const Real dx = src_.x[j * dim + d] - x[d];
              r2 += dx * dx;
            }
            const Real r = std::sqrt(r2);
            if (r < reach_[j]) fn(j, r);
          }
        }
  }

 private:
  [[nodiscard]] std::array<std::int64_t, 3> cell_coords(const Real* x) const {
    std::array<std::int64_t, 3> c{0, 0, 0};
    for (int d = 0; d < src_.dim; ++d)
      c[d] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((x[d] - lo_[d]) / cell_)), 0,
                                      count_[d] - 1);
    return c;
  }
  [[nodiscard]] std::size_t linear(const std::array<std::int64_t, 3>& c) const {
    return static_cast<std::size_t>(c[0] + count_[0] * (c[1] + count_[1] * c[2]));
  }

  const InterpolationSources& src_;
  std::vector<Real> reach_;
  std::array<Real, 3> lo_{0, 0, 0}, hi_{0, 0, 0};
  std::array<std::int64_t, 3> count_{1, 1, 1};
  Real cell_ = 1;
  std::vector<std::size_t> start_;  ///< CSR offsets per cell into order_
  std::vector<std::size_t> order_;  ///< source indices sorted by cell
};

}  // namespace pelton::interpolators
