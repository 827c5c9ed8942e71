#pragma once
// Verlet pair list over the core's cell search (docs/adr/0008-core-point-and-mesh-layer.md):
// candidates within R (1 + skin), searched again only once an owned point has moved more
// than skin R / 2 since, and filtered to the pairs within R at the current positions at
// every use. Every pair closer than R now was closer than R (1 + skin) at the search, so
// the filtered list equals the one a fresh search would give: the same pairs in the same
// order, to the last bit of every sum over it.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <vector>

#include "pelton/layer/cell_grid.hpp"
#include "pelton/parallel.hpp"
#include "pelton/types.hpp"

namespace pelton::layer {

template <int D>
class VerletPairs {
 public:
  VerletPairs() = default;
  /// radius: the interaction radius R; skin in units of R (0: a search at every use). The
  /// candidate radius R (1 + skin) must fit 3 times into every periodic axis too, so the
  /// skin is reduced where it would not (and the search refuses an R that does not).
  VerletPairs(std::array<bool, D> periodic, std::array<Real, D> lower, std::array<Real, D> upper, Real radius,
              Real skin)
      : search_(periodic, lower, upper), radius_(radius) {
    skin_ = std::max<Real>(0.0, skin);
    for (int d = 0; d < D; ++d)
      if (periodic[d]) skin_ = std::min(skin_, search_.period(d) / (3.0 * radius_) - 1.0);
    skin_ = std::max<Real>(0.0, skin_);
  }

  [[nodiscard]] bool radius_fits() const { return search_.radius_fits(radius_); }
  [[nodiscard]] Real radius() const { return radius_; }
  [[nodiscard]] Real skin() const { return skin_; }
  /// The candidate radius R (1 + skin): halo points (boundary images) are needed this far.
  [[nodiscard]] Real reach() const { return radius_ * (1.0 + skin_); }
  /// Candidates exist and may be reused (reusable() was true at the last search).
  [[nodiscard]] bool valid() const { return valid_; }
  void invalidate() { valid_ = false; }
  [[nodiscard]] std::size_t searches() const { return searches_; }
  [[nodiscard]] const PairList<D>& candidates() const { return candidates_; }
  /// The owned points' positions at the last search (what the pair order depends on
  /// while candidates are reused: a checkpoint carries them).
  [[nodiscard]] const std::vector<Real>& reference() const { return x_ref_; }

  /// Whether some owned point (x: n_owned * D) moved more than skin R / 2 since the last
  /// search (minimum image on periodic axes; NaN counts as moved).
  [[nodiscard]] bool moved_beyond_skin(const Real* x, std::size_t n_owned, std::size_t parallel_min) const {
    const Real limit2 = 0.25 * skin_ * skin_ * radius_ * radius_;
    const auto& periodic = search_.periodic();
    bool moved = false;
#pragma omp parallel for schedule(static) reduction(|| : moved) if (n_owned > parallel_min)
    for (std::size_t i = 0; i < n_owned; ++i) {
      Real r2 = 0;
      for (int d = 0; d < D; ++d) {
        Real e = x[i * D + d] - x_ref_[i * D + d];
        if (periodic[d]) {
          const Real len = search_.period(d);
          e -= len * std::round(e / len);
        }
        r2 += e * e;
      }
      if (!(r2 <= limit2)) moved = true;  // NaN too
    }
    return moved;
  }

  /// New candidates among n points (owned first), at R (1 + skin). `reusable`: whether
  /// they may be reused by later uses (false when the halo changes at every use).
  void search(const Real* x, std::size_t n, std::size_t n_owned, bool reusable) {
    search_.build(x, n, n_owned, reach(), candidates_, false);
    ++searches_;
    x_ref_.assign(x, x + n_owned * D);
    valid_ = reusable;
  }

  /// The candidates closer than R at positions x (minimum image), in candidate order, with
  /// displacement and distance. One thread: filter_serial(). Several: each thread filters
  /// a contiguous slice of the candidates: it counts its pairs, then writes them after
  /// those of the slices before it. The same list either way.
  void filter(const Real* x, PairList<D>& pairs, std::size_t parallel_min) {
    const std::size_t nc = candidates_.size();
    const Real r2max = radius_ * radius_;
    const std::array<bool, D> periodic = search_.periodic();  // local copies: registers
    std::array<Real, D> period{};
    for (int d = 0; d < D; ++d) period[d] = search_.period(d);
    const std::uint32_t* __restrict ci = candidates_.i.data();
    const std::uint32_t* __restrict cj = candidates_.j.data();
    const auto separation = [x, ci, cj, periodic, period](std::size_t k, std::array<Real, D>& e) {
      const std::size_t a = ci[k], b = cj[k];
      Real r2 = 0;
      for (int d = 0; d < D; ++d) {
        e[d] = x[b * D + d] - x[a * D + d];
        if (periodic[d]) e[d] -= period[d] * std::round(e[d] / period[d]);
        r2 += e[d] * e[d];
      }
      return r2;
    };
    const auto within = [r2max](Real r2) { return r2 < r2max && r2 > 0; };  // false for NaN
    if (nc <= parallel_min || omp_get_max_threads() == 1) {
      filter_serial(pairs, separation, within);
      return;
    }
    slice_start_.assign(static_cast<std::size_t>(omp_get_max_threads()) + 1, 0);
    bool too_many = false;
#pragma omp parallel if (nc > parallel_min)
    {
      const auto [k0, k1] = thread_slice(nc);
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      std::array<Real, D> e;
      std::size_t count = 0;
      for (std::size_t k = k0; k < k1; ++k) count += within(separation(k, e)) ? 1 : 0;
      slice_start_[t + 1] = count;
#pragma omp barrier
#pragma omp single
      {
        const auto nt = static_cast<std::size_t>(omp_get_num_threads());
        for (std::size_t q = 0; q < nt; ++q) slice_start_[q + 1] += slice_start_[q];
        // The pair index (PairIndex) numbers pairs in 32 bits. No throw inside the
        // parallel region: an exception may not leave it.
        too_many = slice_start_[nt] > std::numeric_limits<std::uint32_t>::max();
        const std::size_t np = too_many ? 0 : slice_start_[nt];
        pairs.i.resize(np);
        pairs.j.resize(np);
        pairs.dx.resize(np * D);
        pairs.r.resize(np);
      }
      std::uint32_t* __restrict oi = pairs.i.data();
      std::uint32_t* __restrict oj = pairs.j.data();
      Real* __restrict odx = pairs.dx.data();
      Real* __restrict orr = pairs.r.data();
      std::size_t out = slice_start_[t];
      for (std::size_t k = k0; k < k1 && !too_many; ++k) {
        const Real r2 = separation(k, e);
        if (!within(r2)) continue;
        oi[out] = ci[k];
        oj[out] = cj[k];
        for (int d = 0; d < D; ++d) odx[out * D + d] = e[d];
        orr[out] = std::sqrt(r2);
        ++out;
      }
    }
    if (too_many) throw std::length_error("pair list: more than 2^32 pairs");
  }

  [[nodiscard]] std::size_t bytes() const {
    return (candidates_.i.capacity() + candidates_.j.capacity()) * sizeof(std::uint32_t) +
           (candidates_.dx.capacity() + candidates_.r.capacity() + x_ref_.capacity()) * sizeof(Real);
  }

 private:
  PairSearch<D> search_;
  Real radius_ = 0, skin_ = 0;
  PairList<D> candidates_;   // within R (1 + skin) at the last search
  std::vector<Real> x_ref_;  // owned points' positions at the last search
  bool valid_ = false;
  std::size_t searches_ = 0;
  std::vector<std::size_t> slice_start_;  // filter(): output offset per thread

  /// filter() on one thread, in one pass: the pairs are written into the list's present
  /// capacity as they are found; should they not fit, the rest of the candidates is
  /// counted and the list grows to the exact size (as the two-pass filter would).
  template <class Separation, class Within>
  void filter_serial(PairList<D>& pairs, const Separation& separation, const Within& within) const {
    const std::size_t nc = candidates_.size();
    const auto resize = [&pairs](std::size_t np) {
      pairs.i.resize(np);
      pairs.j.resize(np);
      pairs.dx.resize(np * D);
      pairs.r.resize(np);
    };
    std::size_t cap = std::min({pairs.i.capacity(), pairs.j.capacity(), pairs.dx.capacity() / D, pairs.r.capacity()});
    resize(cap);  // no allocation
    const std::uint32_t* ci = candidates_.i.data();
    const std::uint32_t* cj = candidates_.j.data();
    std::uint32_t* oi = pairs.i.data();
    std::uint32_t* oj = pairs.j.data();
    Real* odx = pairs.dx.data();
    Real* orr = pairs.r.data();
    std::array<Real, D> e;
    std::size_t out = 0;
    for (std::size_t k = 0; k < nc; ++k) {
      const Real r2 = separation(k, e);
      if (!within(r2)) continue;
      if (out == cap) {
        std::array<Real, D> e2;
        std::size_t more = 1;
        for (std::size_t q = k + 1; q < nc; ++q) more += within(separation(q, e2)) ? 1 : 0;
        // The pair index (PairIndex) numbers pairs in 32 bits.
        if (out + more > std::numeric_limits<std::uint32_t>::max())
          throw std::length_error("pair list: more than 2^32 pairs");
        cap = out + more;
        resize(cap);
        oi = pairs.i.data();
        oj = pairs.j.data();
        odx = pairs.dx.data();
        orr = pairs.r.data();
      }
      oi[out] = ci[k];
      oj[out] = cj[k];
      for (int d = 0; d < D; ++d) odx[out * D + d] = e[d];
      orr[out] = std::sqrt(r2);
      ++out;
    }
    resize(out);
  }
};

}  // namespace pelton::layer
