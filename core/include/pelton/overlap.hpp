#pragma once
// Geometry of the SPH-ALE / FV overlap (docs/theory.md §7.2, paper eqs 8-9), as pure functions so
// that they can be unit-tested without domains.
//
// A particle of volume w at x is represented by the axis-aligned box of side w^(1/D)
// centred at x (in 1D the segment [x - w/2, x + w/2]). Its intersection with FV cell l
// has measure V_il and centroid x_il. The part not covered by cells has
//     w_bar = max(0, w - sum_l V_il),   x_bar = (x w - sum_l x_il V_il) / w_bar.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "pelton/types.hpp"

namespace pelton::overlap {

/// Below this fraction of w the remainder is treated as round-off: the particle is covered.
inline constexpr Real covered_fraction = 1e-10;

template <int D>
struct AaBox {
  Vec<D> lo = Vec<D>::Zero();
  Vec<D> hi = Vec<D>::Zero();
};

/// The box standing for a particle of volume w centred at x.
template <int D>
AaBox<D> particle_box(const Vec<D>& x, Real w) {
  const Real half = 0.5 * (D == 1 ? w : std::pow(w, 1.0 / D));
  return {x.array() - half, x.array() + half};
}

/// Measure of the intersection of a and b (0 if they only touch or are disjoint); if it
/// is positive and `centroid` is given, the intersection's centroid is written there.
template <int D>
Real intersection(const AaBox<D>& a, const AaBox<D>& b, Vec<D>* centroid = nullptr) {
  Real measure = 1;
  Vec<D> c;
  for (int d = 0; d < D; ++d) {
    const Real lo = std::max(a.lo[d], b.lo[d]);
    const Real hi = std::min(a.hi[d], b.hi[d]);
    if (hi <= lo) return 0;
    measure *= hi - lo;
    c[d] = 0.5 * (lo + hi);
  }
  if (centroid) *centroid = c;
  return measure;
}

/// Uniform bins over a set of fixed boxes (FV cells), for finding the cells that
/// intersect a query box without visiting all of them. Each cell is stored in the bin of
/// its centre; bins are at least as wide as the widest cell, so a query only has to
/// widen its box by half that width to see every cell it intersects.
template <int D>
class CellBins {
 public:
  CellBins() = default;
  /// lower/upper: n * D cell extents.
  CellBins(std::size_t n, const Real* lower, const Real* upper) { build(n, lower, upper); }

  void build(std::size_t n, const Real* lower, const Real* upper) {
    cells_.resize(n);
    for (std::size_t l = 0; l < n; ++l)
      for (int d = 0; d < D; ++d) {
        cells_[l].lo[d] = lower[l * D + d];
        cells_[l].hi[d] = upper[l * D + d];
      }
    if (n == 0) return;
    bounds_ = cells_[0];
    Vec<D> widest = Vec<D>::Zero();
    for (const auto& c : cells_) {
      bounds_.lo = bounds_.lo.cwiseMin(c.lo);
      bounds_.hi = bounds_.hi.cwiseMax(c.hi);
      widest = widest.cwiseMax(c.hi - c.lo);
    }
    half_widest_ = 0.5 * widest;
    // About one cell per bin for a uniform mesh, capped so that a degenerate mesh (one
    // huge cell among tiny ones) cannot ask for an absurd bin count.
    const Real cap = std::pow(static_cast<Real>(4 * n + 16), 1.0 / D);
    std::size_t total = 1;
    for (int d = 0; d < D; ++d) {
      const Real extent = bounds_.hi[d] - bounds_.lo[d];
      const Real want = widest[d] > 0 ? std::floor(extent / widest[d]) : 1.0;
      nbin_[d] = static_cast<std::size_t>(std::clamp(want, 1.0, cap));
      bin_size_[d] = extent > 0 ? extent / static_cast<Real>(nbin_[d]) : 1.0;
      total *= nbin_[d];
    }
    start_.assign(total + 1, 0);
    std::vector<std::size_t> bin_of(n);
    for (std::size_t l = 0; l < n; ++l) {
      const Vec<D> centre = 0.5 * (cells_[l].lo + cells_[l].hi);
      bin_of[l] = flat(bin_coords(centre));
      ++start_[bin_of[l] + 1];
    }
    for (std::size_t b = 0; b < total; ++b) start_[b + 1] += start_[b];
    order_.resize(n);
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t l = 0; l < n; ++l) order_[fill[bin_of[l]]++] = l;
  }

  [[nodiscard]] std::size_t size() const { return cells_.size(); }
  [[nodiscard]] const AaBox<D>& cell(std::size_t l) const { return cells_[l]; }
  /// Bounding box of all cells.
  [[nodiscard]] const AaBox<D>& bounds() const { return bounds_; }

  /// Calls f(l, V, centroid) for every cell l whose intersection with q has V > 0.
  template <class F>
  void for_each_intersecting(const AaBox<D>& q, F&& f) const {
    if (cells_.empty()) return;
    for (int d = 0; d < D; ++d)
      if (q.hi[d] <= bounds_.lo[d] || q.lo[d] >= bounds_.hi[d]) return;
    const auto lo = bin_coords(q.lo - half_widest_);
    const auto hi = bin_coords(q.hi + half_widest_);
    std::array<std::size_t, 3> b{lo[0], D > 1 ? lo[1] : 0, D > 2 ? lo[2] : 0};
    for (b[2] = D > 2 ? lo[2] : 0; b[2] <= (D > 2 ? hi[2] : 0); ++b[2])
      for (b[1] = D > 1 ? lo[1] : 0; b[1] <= (D > 1 ? hi[1] : 0); ++b[1])
        for (b[0] = lo[0]; b[0] <= hi[0]; ++b[0]) {
          const std::size_t k = flat(b);
          for (std::size_t s = start_[k]; s < start_[k + 1]; ++s) {
            const std::size_t l = order_[s];
            Vec<D> c;
            const Real v = intersection<D>(q, cells_[l], &c);
            if (v > 0) f(l, v, c);
          }
        }
  }

 private:
  [[nodiscard]] std::array<std::size_t, 3> bin_coords(const Vec<D>& x) const {
    std::array<std::size_t, 3> b{0, 0, 0};
    for (int d = 0; d < D; ++d) {
      const Real s = std::floor((x[d] - bounds_.lo[d]) / bin_size_[d]);
      b[d] = static_cast<std::size_t>(std::clamp(s, 0.0, static_cast<Real>(nbin_[d] - 1)));
    }
    return b;
  }
  [[nodiscard]] std::size_t flat(const std::array<std::size_t, 3>& b) const {
    std::size_t k = 0;
    for (int d = D - 1; d >= 0; --d) k = k * nbin_[d] + b[d];
    return k;
  }

  std::vector<AaBox<D>> cells_;
  AaBox<D> bounds_;
  Vec<D> half_widest_ = Vec<D>::Zero();
  std::array<std::size_t, 3> nbin_{1, 1, 1};
  Vec<D> bin_size_ = Vec<D>::Ones();
  std::vector<std::size_t> start_, order_;
};

/// Result of cutting particles by one or more non-overlapping cell sets.
struct CutResult {
  std::vector<Real> w_bar;   ///< n
  std::vector<Real> x_bar;   ///< n * D
  std::vector<Real> covered_volume;  ///< n: sum_l V_il
  std::size_t cut = 0;       ///< 0 < w_bar < w
  std::size_t covered = 0;   ///< w_bar = 0
};

/// Cuts n particles (positions x: n * D, volumes w) by every cell of every bin set.
/// The cell sets must not overlap each other (the coupling manager refuses such layouts).
template <int D>
CutResult cut_particles(std::size_t n, const Real* x, const Real* w,
                        const std::vector<const CellBins<D>*>& meshes) {
  CutResult r;
  r.w_bar.resize(n);
  r.x_bar.resize(n * D);
  r.covered_volume.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec<D> xi = Eigen::Map<const Vec<D>>(x + i * D);
    const AaBox<D> box = particle_box<D>(xi, w[i]);
    Real vol = 0;
    // First moment relative to x_i: the remainder's barycentre is computed as an offset,
    // which stays accurate when the remainder is a small fraction of the particle.
    Vec<D> moment = Vec<D>::Zero();
    for (const auto* m : meshes)
      m->for_each_intersecting(box, [&](std::size_t, Real v, const Vec<D>& c) {
        vol += v;
        moment += v * (c - xi);
      });
    r.covered_volume[i] = vol;
    // w_bar (paper eq. 8) and x_bar (paper eq. 9): docs/theory.md §7.2.
    Real wb = std::max<Real>(0, w[i] - vol);
    Vec<D> xb = xi;
    if (wb <= covered_fraction * w[i]) {
      wb = 0;
      ++r.covered;
    } else if (vol > 0) {
      ++r.cut;
      xb = (xi - moment / wb).cwiseMax(box.lo).cwiseMin(box.hi);
    }
    r.w_bar[i] = wb;
    for (int d = 0; d < D; ++d) r.x_bar[i * D + d] = xb[d];
  }
  return r;
}

}  // namespace pelton::overlap
