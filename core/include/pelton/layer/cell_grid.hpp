#pragma once
// The core's one cell list (docs/adr/0008-core-point-and-mesh-layer.md): points binned by a
// stable counting sort into a uniform grid, and the three searches built on it.
//
//   PairSearch<D>  every pair closer than a radius, once, sorted by (i, j), periodic axes
//                  by the minimum image: the pair list of SPH-ALE (with VerletPairs on top)
//   ReachGrid<D>   the points whose own reach covers a target (interpolation sources)
//   BoxGrid<D>     the boxes that may intersect a query box (the FV cells of the overlap)
//
// Each search keeps the cell sizes and the visiting order it had as a separate cell list
// (sph_ale/neighbours.hpp, shepard/source_grid.hpp, overlap::CellBins): the pair list is
// sorted, so its grid does not matter, but the reach and box queries visit cells in order
// (z, then y, then x fastest; by point index within a cell) and their callers sum in that
// order, so the grid shape is part of their results' last bits.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "pelton/types.hpp"

namespace pelton::layer {

/// A uniform grid: cell k along axis d covers [origin + k size, origin + (k + 1) size).
template <int D>
struct GridShape {
  std::array<Real, D> origin{};
  std::array<Real, D> size{};     ///< cell width per axis
  std::array<Index, D> count{};   ///< cells per axis (at least 1)
  std::array<bool, D> periodic{};

  [[nodiscard]] std::size_t cells() const {
    std::size_t t = 1;
    for (int d = 0; d < D; ++d) t *= static_cast<std::size_t>(count[d]);
    return t;
  }
  /// The cell of coordinate x along d: wrapped on periodic axes, clamped to the grid on
  /// the others (points outside it, and NaN, go to the edge cells).
  [[nodiscard]] Index coord(Real x, int d) const {
    const Real f = std::floor((x - origin[d]) / size[d]);
    if (periodic[d]) {
      const Index c = std::isfinite(f) && std::abs(f) < 1e15 ? static_cast<Index>(f) : 0;
      return ((c % count[d]) + count[d]) % count[d];
    }
    if (!(f > 0)) return 0;
    return f < static_cast<Real>(count[d] - 1) ? static_cast<Index>(f) : count[d] - 1;
  }
  [[nodiscard]] std::array<Index, D> coords(const Real* x) const {
    std::array<Index, D> c{};
    for (int d = 0; d < D; ++d) c[d] = coord(x[d], d);
    return c;
  }
  /// Linear cell index, x fastest.
  [[nodiscard]] std::size_t flat(const std::array<Index, D>& c) const {
    std::size_t k = 0;
    for (int d = D - 1; d >= 0; --d) k = k * static_cast<std::size_t>(count[d]) + static_cast<std::size_t>(c[d]);
    return k;
  }
};

/// Points binned into a GridShape (CSR: each cell's points by increasing index).
template <int D>
class CellGrid {
 public:
  /// x: n * D coordinates (interleaved per point).
  void bin(const GridShape<D>& shape, const Real* x, std::size_t n) {
    shape_ = shape;
    const std::size_t total = shape_.cells();
    coords_.resize(n);
    cell_of_.resize(n);
    start_.assign(total + 1, 0);
    for (std::size_t p = 0; p < n; ++p) {
      coords_[p] = shape_.coords(x + p * D);
      cell_of_[p] = shape_.flat(coords_[p]);
      ++start_[cell_of_[p] + 1];
    }
    for (std::size_t c = 0; c < total; ++c) start_[c + 1] += start_[c];
    fill_.assign(start_.begin(), start_.end() - 1);
    sorted_.resize(n);
    for (std::size_t p = 0; p < n; ++p) sorted_[fill_[cell_of_[p]]++] = p;
  }

  [[nodiscard]] const GridShape<D>& shape() const { return shape_; }
  [[nodiscard]] std::size_t points() const { return coords_.size(); }
  /// The cell of binned point p.
  [[nodiscard]] const std::array<Index, D>& cell(std::size_t p) const { return coords_[p]; }

  /// f(p) for the points of the cells lo..hi (inclusive on every axis, inside the grid),
  /// z outermost and x fastest, each cell's points by increasing index.
  template <class F>
  void for_each_in_block(const std::array<Index, D>& lo, const std::array<Index, D>& hi, F&& f) const {
    std::array<Index, 3> a{0, 0, 0}, b{0, 0, 0};
    for (int d = 0; d < D; ++d) {
      a[static_cast<std::size_t>(d)] = lo[d];
      b[static_cast<std::size_t>(d)] = hi[d];
    }
    std::array<Index, D> c{};
    for (Index z = a[2]; z <= b[2]; ++z)
      for (Index y = a[1]; y <= b[1]; ++y)
        for (Index x = a[0]; x <= b[0]; ++x) {
          c[0] = x;
          if constexpr (D > 1) c[1] = y;
          if constexpr (D > 2) c[2] = z;
          const std::size_t k = shape_.flat(c);
          for (std::size_t s = start_[k]; s < start_[k + 1]; ++s) f(sorted_[s]);
        }
  }

  /// f(p) for the points of the 3^D cells around cell c, x offset fastest; periodic axes
  /// wrap, other axes stop at the grid's edge. A periodic axis needs 3 cells or more
  /// (fewer would visit a cell twice).
  template <class F>
  void for_each_in_stencil(const std::array<Index, D>& c, F&& f) const {
    std::array<int, D> off{};
    for (int d = 0; d < D; ++d) off[d] = -1;
    while (true) {
      bool inside = true;
      std::size_t cell = 0;
      for (int d = D - 1; d >= 0; --d) {
        Index q = c[d] + off[d];
        if (shape_.periodic[d]) {
          q = (q + shape_.count[d]) % shape_.count[d];
        } else if (q < 0 || q >= shape_.count[d]) {
          inside = false;
          break;
        }
        cell = cell * static_cast<std::size_t>(shape_.count[d]) + static_cast<std::size_t>(q);
      }
      if (inside)
        for (std::size_t k = start_[cell]; k < start_[cell + 1]; ++k) f(sorted_[k]);
      int d = 0;
      while (d < D && off[d] == 1) off[d++] = -1;
      if (d == D) break;
      ++off[d];
    }
  }

  [[nodiscard]] std::size_t bytes() const {
    return coords_.capacity() * sizeof(std::array<Index, D>) +
           (cell_of_.capacity() + start_.capacity() + fill_.capacity() + sorted_.capacity()) * sizeof(std::size_t);
  }

 private:
  GridShape<D> shape_{};
  std::vector<std::array<Index, D>> coords_;
  std::vector<std::size_t> cell_of_, start_, fill_, sorted_;
};

// ---- pairs -------------------------------------------------------------------------------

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

/// Every pair of points closer than a radius. Points [0, n_active) are the ones that get
/// updated (owned points); the others (halo: boundary images, external points) only act
/// as neighbours, so a pair needs at least one active point. Pairs come out as (a, b),
/// a < b, a active, sorted by a and then by b: the list is a function of the positions
/// alone, whatever the grid or the number of threads.
template <int D>
class PairSearch {
 public:
  PairSearch() = default;
  /// Periodic axes: [lower, upper) wraps. Other axes: the box is only a hint; the grid
  /// covers the bounding box of the points.
  PairSearch(std::array<bool, D> periodic, std::array<Real, D> lower, std::array<Real, D> upper)
      : periodic_(periodic), lower_(lower), upper_(upper) {}

  /// Smallest period over periodic axes must hold 3 cells of the radius: otherwise a point
  /// could meet two images of the same neighbour.
  [[nodiscard]] bool radius_fits(Real radius) const {
    for (int d = 0; d < D; ++d)
      if (periodic_[d] && (upper_[d] - lower_[d]) < 3.0 * radius) return false;
    return true;
  }
  [[nodiscard]] const std::array<bool, D>& periodic() const { return periodic_; }
  [[nodiscard]] Real period(int d) const { return upper_[d] - lower_[d]; }

  /// Every pair with 0 < |x_b - x_a| < radius. x holds n * D coordinates.
  /// `geometry` false: out.dx and out.r stay empty (a Verlet candidate list, whose
  /// distances are recomputed at every use, needs only the indices).
  void build(const Real* x, std::size_t n, std::size_t n_active, Real radius, PairList<D>& out,
             bool geometry = true) {
    if (!radius_fits(radius))
      throw std::invalid_argument("neighbour search: periodic axis shorter than 3 search radii");
    out.clear();
    if (n == 0) return;
    grid_.bin(shape(x, n, radius), x, n);
    const Real r2max = radius * radius;
    std::array<Real, D> period{};
    for (int d = 0; d < D; ++d) period[d] = upper_[d] - lower_[d];

    for (std::size_t a = 0; a < n_active; ++a) {
      grid_.for_each_in_stencil(grid_.cell(a), [&](std::size_t b) {
        if (b <= a) return;
        std::array<Real, D> dv;
        Real r2 = 0;
        for (int d = 0; d < D; ++d) {
          Real e = x[b * D + d] - x[a * D + d];
          if (periodic_[d]) e -= period[d] * std::round(e / period[d]);
          dv[d] = e;
          r2 += e * e;
        }
        if (!(r2 < r2max && r2 > 0)) return;  // also drops NaN
        out.i.push_back(static_cast<std::uint32_t>(a));
        out.j.push_back(static_cast<std::uint32_t>(b));
        if (!geometry) return;
        for (int d = 0; d < D; ++d) out.dx.push_back(dv[d]);
        out.r.push_back(std::sqrt(r2));
      });
    }
    // Pairs found from a's stencil come cell by cell; sort each a's run by b so that the
    // list does not depend on the binning and scatter loops walk memory forward.
    sort_runs(out);
  }

  [[nodiscard]] std::size_t bytes() const {
    return grid_.bytes() + perm_.capacity() * sizeof(std::size_t) + tmp_j_.capacity() * sizeof(std::uint32_t) +
           (tmp_r_.capacity() + tmp_dx_.capacity()) * sizeof(Real);
  }

 private:
  /// Periodic axes: whole cells of at least the radius over the period. Others: the
  /// bounding box of the finite coordinates (a blown-up state, reported by the solver's
  /// check() after the step, goes to the edge cells instead of stretching the grid),
  /// cells at least one radius wide, wider when a few stray points would make the grid
  /// much larger than the point count.
  GridShape<D> shape(const Real* x, std::size_t n, Real radius) const {
    GridShape<D> s;
    s.periodic = periodic_;
    for (int d = 0; d < D; ++d) {
      if (periodic_[d]) {
        const Real len = upper_[d] - lower_[d];
        s.count[d] = std::max<Index>(1, static_cast<Index>(std::floor(len / radius)));
        s.origin[d] = lower_[d];
        s.size[d] = len / static_cast<Real>(s.count[d]);
      } else {
        Real lo = std::numeric_limits<Real>::max(), hi = std::numeric_limits<Real>::lowest();
        for (std::size_t p = 0; p < n; ++p) {
          const Real c = x[p * D + d];
          if (!std::isfinite(c)) continue;
          lo = std::min(lo, c);
          hi = std::max(hi, c);
        }
        if (!(lo <= hi)) lo = hi = 0;
        const Real max_cells = 4.0 * static_cast<Real>(n) + 16.0;
        s.origin[d] = lo;
        s.size[d] = std::max(radius, (hi - lo) / max_cells);
        s.count[d] = static_cast<Index>(std::floor((hi - lo) / s.size[d])) + 1;
      }
    }
    return s;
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
        std::sort(perm_.begin(), perm_.end(), [&](std::size_t p, std::size_t q) { return out.j[p] < out.j[q]; });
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

  std::array<bool, D> periodic_{};
  std::array<Real, D> lower_{}, upper_{};
  CellGrid<D> grid_;
  std::vector<std::size_t> perm_;
  std::vector<std::uint32_t> tmp_j_;
  std::vector<Real> tmp_r_, tmp_dx_;
};

// ---- points within their own reach of a target ------------------------------------------

/// Points with a reach each (interpolation sources: support * h_j). Cells have the size of
/// the largest reach, grown by 1.5 until there are at most 4 n + 64 of them (one huge reach
/// or a sparse cloud cannot blow up memory), over the bounding box of the points. Every
/// point that can reach a target then lies in the 3^D cells around it: building is O(n)
/// and a query costs the points of those cells. No periodic axes.
template <int D>
class ReachGrid {
 public:
  /// x: n * D finite coordinates; reach: n values. Both must outlive the grid.
  ReachGrid(const Real* x, std::size_t n, const Real* reach) : x_(x), n_(n), reach_(reach) {
    if (n == 0) return;
    Real max_reach = 0;
    for (std::size_t j = 0; j < n; ++j) max_reach = std::max(max_reach, reach[j]);
    std::array<Real, D> lo{}, hi{};
    for (int d = 0; d < D; ++d) {
      lo[d] = hi[d] = x[d];
      for (std::size_t j = 1; j < n; ++j) {
        lo[d] = std::min(lo[d], x[j * D + d]);
        hi[d] = std::max(hi[d], x[j * D + d]);
      }
    }
    for (std::size_t k = 0; k < n * static_cast<std::size_t>(D); ++k)
      if (!std::isfinite(x[k])) throw std::invalid_argument("non-finite point position");
    Real cell = max_reach > 0 ? max_reach : 1.0;
    const auto cap = static_cast<Real>(4 * n + 64);
    for (;;) {
      Real cells = 1;
      for (int d = 0; d < D; ++d) cells *= std::floor((hi[d] - lo[d]) / cell) + 1;
      if (cells <= cap) break;
      cell *= 1.5;
    }
    GridShape<D> s;
    for (int d = 0; d < D; ++d) {
      s.origin[d] = lo[d];
      s.size[d] = cell;
      s.count[d] = static_cast<Index>(std::floor((hi[d] - lo[d]) / cell)) + 1;
    }
    grid_.bin(s, x, n);
  }

  /// Calls f(j, r) for every point j with r = |target - x_j| < reach_j, cell by cell.
  template <class F>
  void for_each_in_reach(const Real* target, F&& f) const {
    if (n_ == 0) return;
    const GridShape<D>& s = grid_.shape();
    std::array<Index, D> lo{}, hi{};
    for (int d = 0; d < D; ++d) {
      const Real cr = std::floor((target[d] - s.origin[d]) / s.size[d]);
      // Farther than one cell outside the cloud (or not finite): nothing in reach.
      if (!(cr >= -1.0 && cr <= static_cast<Real>(s.count[d]))) return;
      const auto c = static_cast<Index>(cr);
      lo[d] = std::max<Index>(c - 1, 0);
      hi[d] = std::min<Index>(c + 1, s.count[d] - 1);
    }
    grid_.for_each_in_block(lo, hi, [&](std::size_t j) {
      Real r2 = 0;
      for (int d = 0; d < D; ++d) {
        const Real dx = x_[j * D + d] - target[d];
        r2 += dx * dx;
      }
      const Real r = std::sqrt(r2);
      if (r < reach_[j]) f(j, r);
    });
  }

 private:
  const Real* x_;
  std::size_t n_;
  const Real* reach_;
  CellGrid<D> grid_;
};

// ---- boxes that may intersect a query box ------------------------------------------------

/// Fixed boxes (FV cells) binned by their centres. Bins are at least as wide as the widest
/// box, so a query widened by half that width sees every box it may intersect. About one
/// box per bin for a uniform mesh, at most (4 n + 16)^(1/D) bins per axis (a degenerate
/// mesh, one huge cell among tiny ones, cannot ask for an absurd bin count).
template <int D>
class BoxGrid {
 public:
  /// lower/upper: n * D box extents.
  void build(std::size_t n, const Real* lower, const Real* upper) {
    n_ = n;
    if (n == 0) return;
    std::array<Real, D> widest{};
    for (int d = 0; d < D; ++d) {
      lo_[d] = lower[d];
      hi_[d] = upper[d];
      widest[d] = 0;
    }
    for (std::size_t l = 0; l < n; ++l)
      for (int d = 0; d < D; ++d) {
        lo_[d] = std::min(lo_[d], lower[l * D + d]);
        hi_[d] = std::max(hi_[d], upper[l * D + d]);
        widest[d] = std::max(widest[d], upper[l * D + d] - lower[l * D + d]);
      }
    const Real cap = std::pow(static_cast<Real>(4 * n + 16), 1.0 / D);
    GridShape<D> s;
    for (int d = 0; d < D; ++d) {
      half_widest_[d] = 0.5 * widest[d];
      const Real extent = hi_[d] - lo_[d];
      const Real want = widest[d] > 0 ? std::floor(extent / widest[d]) : 1.0;
      s.count[d] = static_cast<Index>(std::clamp(want, 1.0, cap));
      s.origin[d] = lo_[d];
      s.size[d] = extent > 0 ? extent / static_cast<Real>(s.count[d]) : 1.0;
    }
    centres_.resize(n * D);
    for (std::size_t l = 0; l < n; ++l)
      for (int d = 0; d < D; ++d) centres_[l * D + d] = 0.5 * (lower[l * D + d] + upper[l * D + d]);
    grid_.bin(s, centres_.data(), n);
  }

  [[nodiscard]] std::size_t size() const { return n_; }
  /// Bounding box of all boxes.
  [[nodiscard]] const std::array<Real, D>& lower() const { return lo_; }
  [[nodiscard]] const std::array<Real, D>& upper() const { return hi_; }

  /// f(l) for every box binned where it may intersect [qlo, qhi] (none if the query misses
  /// the bounding box), bin by bin; the caller tests the intersection itself.
  template <class F>
  void for_each_candidate(const Real* qlo, const Real* qhi, F&& f) const {
    if (n_ == 0) return;
    for (int d = 0; d < D; ++d)
      if (qhi[d] <= lo_[d] || qlo[d] >= hi_[d]) return;
    const GridShape<D>& s = grid_.shape();
    std::array<Index, D> a{}, b{};
    for (int d = 0; d < D; ++d) {
      a[d] = s.coord(qlo[d] - half_widest_[d], d);
      b[d] = s.coord(qhi[d] + half_widest_[d], d);
    }
    grid_.for_each_in_block(a, b, std::forward<F>(f));
  }

 private:
  std::size_t n_ = 0;
  std::array<Real, D> lo_{}, hi_{}, half_widest_{};
  std::vector<Real> centres_;
  CellGrid<D> grid_;
};

}  // namespace pelton::layer
