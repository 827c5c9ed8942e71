#pragma once
// Cell-linked neighbour search (points binned by a counting sort into cells at least one
// search radius wide), producing each pair once. Periodic axes wrap (minimum image).
//
// Points [0, n_active) are the ones that get updated (real particles); the others (ghost
// particles, external points) only act as neighbours, so a pair needs at least one active
// point, and pairs are emitted as (a, b) with a < b, a active, sorted by a.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "pelton/types.hpp"

namespace pelton::sph {

/// Pairs (i, j), i < j, with displacement x_j - x_i (minimum image) and distance.
template <int D>
struct PairList {
  std::vector<std::uint32_t> i, j;
  std::vector<Real> dx;  ///< D per pair
  std::vector<Real> r;
  [[nodiscard]] std::size_t size() const { return i.size(); }
  void clear() {
    i.clear();
    j.clear();
    dx.clear();
    r.clear();
  }
};

template <int D>
class NeighbourSearch {
 public:
  /// Periodic axes: [lower, upper) wraps. Other axes: the box is only a hint; the grid
  /// covers the bounding box of the points.
  NeighbourSearch(std::array<bool, D> periodic, std::array<Real, D> lower, std::array<Real, D> upper)
      : periodic_(periodic), lower_(lower), upper_(upper) {}

  /// Smallest period over periodic axes must hold 3 cells of the radius: otherwise a point
  /// could meet two images of the same neighbour.
  [[nodiscard]] bool radius_fits(Real radius) const {
    for (int d = 0; d < D; ++d)
      if (periodic_[d] && (upper_[d] - lower_[d]) < 3.0 * radius) return false;
    return true;
  }

  /// Every pair with |x_b - x_a| < radius (and > 0). x holds n * D coordinates.
  /// `geometry` false: out.dx and out.r stay empty (a Verlet candidate list, whose
  /// distances are recomputed at every use, needs only the indices).
  void build(const Real* x, std::size_t n, std::size_t n_active, Real radius, PairList<D>& out,
             bool geometry = true) {
    if (!radius_fits(radius))
      throw std::invalid_argument("neighbour search: periodic axis shorter than 3 search radii");
    out.clear();
    if (n == 0) return;
    setup_grid(x, n, radius);
    bin(x, n);
    const Real r2max = radius * radius;
    std::array<Real, D> period{};
    for (int d = 0; d < D; ++d) period[d] = upper_[d] - lower_[d];

    for (std::size_t a = 0; a < n_active; ++a) {
      const std::array<Index, D> ca = coords_[a];
      // Stencil of 3^D cells around a's cell.
      std::array<int, D> off{};
      for (int d = 0; d < D; ++d) off[d] = -1;
      while (true) {
        bool inside = true;
        std::size_t cell = 0;
        for (int d = D - 1; d >= 0; --d) {
          Index c = ca[d] + off[d];
          if (periodic_[d]) {
            c = (c + ncell_[d]) % ncell_[d];
          } else if (c < 0 || c >= ncell_[d]) {
            inside = false;
            break;
          }
          cell = cell * static_cast<std::size_t>(ncell_[d]) + static_cast<std::size_t>(c);
        }
        if (inside) {
          for (std::size_t k = start_[cell]; k < start_[cell + 1]; ++k) {
            const std::size_t b = sorted_[k];
            if (b <= a) continue;
            std::array<Real, D> dv;
            Real r2 = 0;
            for (int d = 0; d < D; ++d) {
              Real e = x[b * D + d] - x[a * D + d];
              if (periodic_[d]) e -= period[d] * std::round(e / period[d]);
              dv[d] = e;
              r2 += e * e;
            }
            if (!(r2 < r2max && r2 > 0)) continue;  // also drops NaN
            out.i.push_back(static_cast<std::uint32_t>(a));
            out.j.push_back(static_cast<std::uint32_t>(b));
            if (!geometry) continue;
            for (int d = 0; d < D; ++d) out.dx.push_back(dv[d]);
            out.r.push_back(std::sqrt(r2));
          }
        }
        int d = 0;
        while (d < D && off[d] == 1) off[d++] = -1;
        if (d == D) break;
        ++off[d];
      }
    }
    // Pairs found from a's stencil come cell by cell; sort each a's run by b so that the
    // list does not depend on the binning and scatter loops walk memory forward.
    sort_runs(out);
  }

 private:
  void setup_grid(const Real* x, std::size_t n, Real radius) {
    total_ = 1;
    for (int d = 0; d < D; ++d) {
      if (periodic_[d]) {
        const Real len = upper_[d] - lower_[d];
        ncell_[d] = std::max<Index>(1, static_cast<Index>(std::floor(len / radius)));
        origin_[d] = lower_[d];
        size_[d] = len / static_cast<Real>(ncell_[d]);
      } else {
        // Non-finite coordinates (a blown-up state, reported by check() after the step)
        // are binned into cell 0 instead of stretching the grid.
        Real lo = std::numeric_limits<Real>::max(), hi = std::numeric_limits<Real>::lowest();
        for (std::size_t p = 0; p < n; ++p) {
          const Real c = x[p * D + d];
          if (!std::isfinite(c)) continue;
          lo = std::min(lo, c);
          hi = std::max(hi, c);
        }
        if (!(lo <= hi)) lo = hi = 0;
        // Cells at least one radius wide; wider when a few stray points would make the
        // grid much larger than the point count.
        const Real max_cells = 4.0 * static_cast<Real>(n) + 16.0;
        origin_[d] = lo;
        size_[d] = std::max(radius, (hi - lo) / max_cells);
        ncell_[d] = static_cast<Index>(std::floor((hi - lo) / size_[d])) + 1;
      }
      total_ *= static_cast<std::size_t>(ncell_[d]);
    }
  }

  void bin(const Real* x, std::size_t n) {
    coords_.resize(n);
    cell_of_.resize(n);
    start_.assign(total_ + 1, 0);
    for (std::size_t p = 0; p < n; ++p) {
      std::size_t cell = 0;
      for (int d = D - 1; d >= 0; --d) {
        const Real f = std::floor((x[p * D + d] - origin_[d]) / size_[d]);
        Index c = std::isfinite(f) && std::abs(f) < 1e15 ? static_cast<Index>(f) : 0;
        if (periodic_[d]) c = ((c % ncell_[d]) + ncell_[d]) % ncell_[d];
        c = std::clamp<Index>(c, 0, ncell_[d] - 1);  // round-off at the upper edge
        coords_[p][d] = c;
        cell = cell * static_cast<std::size_t>(ncell_[d]) + static_cast<std::size_t>(c);
      }
      cell_of_[p] = cell;
      ++start_[cell + 1];
    }
    for (std::size_t c = 0; c < total_; ++c) start_[c + 1] += start_[c];
    fill_ = start_;
    sorted_.resize(n);
    for (std::size_t p = 0; p < n; ++p) sorted_[fill_[cell_of_[p]]++] = p;
  }

  void sort_runs(PairList<D>& out) {
    const std::size_t np = out.size();
    const bool geometry = !out.r.empty();
    std::size_t begin = 0;
    while (begin < np) {
      std::size_t end = begin + 1;
      while (end < np && out.i[end] == out.i[begin]) ++end;
      bool sorted = true;
      for (std::size_t k = begin + 1; k < end; ++k)
        if (out.j[k] < out.j[k - 1]) {
          sorted = false;
          break;
        }
      if (!sorted) {
        perm_.resize(end - begin);
        for (std::size_t k = 0; k < perm_.size(); ++k) perm_[k] = begin + k;
        std::sort(perm_.begin(), perm_.end(),
                  [&](std::size_t p, std::size_t q) { return out.j[p] < out.j[q]; });
        tmp_j_.resize(perm_.size());
        for (std::size_t k = 0; k < perm_.size(); ++k) tmp_j_[k] = out.j[perm_[k]];
        for (std::size_t k = 0; k < perm_.size(); ++k) out.j[begin + k] = tmp_j_[k];
        if (geometry) {
          tmp_r_.resize(perm_.size());
          tmp_dx_.resize(perm_.size() * D);
          for (std::size_t k = 0; k < perm_.size(); ++k) {
            tmp_r_[k] = out.r[perm_[k]];
            for (int d = 0; d < D; ++d) tmp_dx_[k * D + d] = out.dx[perm_[k] * D + d];
          }
          for (std::size_t k = 0; k < perm_.size(); ++k) {
            out.r[begin + k] = tmp_r_[k];
            for (int d = 0; d < D; ++d) out.dx[(begin + k) * D + d] = tmp_dx_[k * D + d];
          }
        }
      }
      begin = end;
    }
  }

  std::array<bool, D> periodic_;
  std::array<Real, D> lower_, upper_;
  std::array<Real, D> origin_{}, size_{};
  std::array<Index, D> ncell_{};
  std::size_t total_ = 0;
  std::vector<std::array<Index, D>> coords_;
  std::vector<std::size_t> cell_of_, start_, fill_, sorted_, perm_;
  std::vector<std::uint32_t> tmp_j_;
  std::vector<Real> tmp_r_, tmp_dx_;
};

}  // namespace pelton::sph
