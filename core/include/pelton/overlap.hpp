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

#include "pelton/layer/cell_grid.hpp"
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

/// The FV cells of the overlap, for finding the cells that intersect a query box without
/// visiting all of them: the core's box search (layer::BoxGrid: cells binned by centre,
/// bins at least as wide as the widest cell), plus the intersection measure and centroid.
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
    grid_.build(n, lower, upper);
    for (int d = 0; d < D; ++d) {
      bounds_.lo[d] = grid_.lower()[d];
      bounds_.hi[d] = grid_.upper()[d];
    }
  }

  [[nodiscard]] std::size_t size() const { return cells_.size(); }
  [[nodiscard]] const AaBox<D>& cell(std::size_t l) const { return cells_[l]; }
  /// Bounding box of all cells.
  [[nodiscard]] const AaBox<D>& bounds() const { return bounds_; }

  /// Calls f(l, V, centroid) for every cell l whose intersection with q has V > 0, in the
  /// bin order of the search (callers sum in this order).
  template <class F>
  void for_each_intersecting(const AaBox<D>& q, F&& f) const {
    grid_.for_each_candidate(q.lo.data(), q.hi.data(), [&](std::size_t l) {
      Vec<D> c;
      const Real v = intersection<D>(q, cells_[l], &c);
      if (v > 0) f(l, v, c);
    });
  }

 private:
  std::vector<AaBox<D>> cells_;
  AaBox<D> bounds_;
  layer::BoxGrid<D> grid_;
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
/// `fluid_box`, when given, bounds where fluid can be (the global box, unbounded along
/// periodic axes): the part of a particle's box beyond it (past a wall) counts as covered
/// too, when the particle touches a mesh, since the mesh's fluid continues there as the
/// mirror image of its cells (docs/theory.md §7.2). Without it a particle of a block that
/// meets a wall keeps that part as an uncovered remainder, with its barycentre beyond the
/// wall.
template <int D>
CutResult cut_particles(std::size_t n, const Real* x, const Real* w,
                        const std::vector<const CellBins<D>*>& meshes, const AaBox<D>* fluid_box = nullptr) {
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
    if (fluid_box && vol > 0) {
      // The box beyond a wall: its measure and first moment (the whole box has none about x_i).
      Vec<D> c;
      const Real whole = intersection<D>(box, box);
      const Real inside = intersection<D>(box, *fluid_box, &c);
      if (inside < whole) {
        vol += whole - inside;
        if (inside > 0) moment -= inside * (c - xi);
      }
    }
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
