#pragma once
// Loops over a pair list whose sums do not depend on the number of threads
// (docs/adr/0007-vectorised-batches-and-ordered-scatter.md, docs/adr/0008-core-point-and-mesh-layer.md).
//
// The pair list (PairSearch, VerletPairs) is sorted by i, each pair (i, j) once, i owned,
// j owned or halo. Every sum over a point's pairs is defined as the one of a serial loop
// over the list: point p receives the terms of the pairs where it is j (they have i < p,
// so they come first, in list order), then those of its own run as i.
//
//   PairIndex      per owned point its run as i and, as the transpose, its pairs as j in
//                  list order; one slice of owned points per thread; the points that get
//                  terms from another slice's pairs ("shared")
//   gather         for_each_owned + PairIndex::for_each_pair_of: a point sums over its
//                  pairs itself (needs the index's transpose; SPH-ALE scatters instead)
//   OrderedScatter each pair computed once, its terms added to both points: a slice's
//                  pairs add into the slice's own points, terms for shared points go
//                  through per-slice spill lists added after the loop in slice order
//
// One thread: one slice, nothing shared, the serial loop itself.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "pelton/types.hpp"

/// For the small functions of a pair loop's body (the per-pair physics, the scatter's
/// emitter, gather lambdas): GCC stops inlining into large loop functions (2D/3D) and a
/// call per pair costs more than the pair's arithmetic.
#define PELTON_ALWAYS_INLINE __attribute__((always_inline))

namespace pelton::layer {

/// f(p) for p in [0, n), on all threads with a static schedule when n > parallel_min.
template <class F>
void for_each_owned(std::size_t n, std::size_t parallel_min, F&& f) {
#pragma omp parallel for schedule(static) if (n > parallel_min)
  for (std::size_t p = 0; p < n; ++p) f(p);
}

class PairIndex {
 public:
  /// Index of the pair list (pi, pj) over n_owned owned points; threads (one slice each)
  /// when the list is longer than parallel_min. The index refers to pi and pj until the
  /// next build: they must not change in between. `transpose`: also each point's pairs
  /// as j, for for_each_pair_of() (an OrderedScatter needs only the runs, the slices and
  /// the shared marks).
  void build(std::span<const std::uint32_t> pi, std::span<const std::uint32_t> pj, std::size_t n_owned,
             std::size_t parallel_min, bool transpose = true) {
    pi_ = pi;
    pj_ = pj;
    n_ = n_owned;
    transposed_ = transpose;
    const std::size_t npair = pi.size();
    const bool par = npair > parallel_min;
    ifirst_.resize(n_ + 1);
    if (transpose) {
      jfirst_.assign(n_ + 1, 0);
    } else {
      jfirst_.clear();
      jpairs_.clear();
    }
    // ifirst_: where each point's run of the sorted list starts (points without pairs get
    // the start of the next run). Each k fills a disjoint range.
    std::size_t reach = 0;
    if (!transpose && (!par || omp_get_max_threads() == 1)) {
      // One slice, no transpose: the run starts alone (reach is for slices and the
      // transpose). ifirst_[p] = the first pair with i >= p, as below.
      std::size_t k = 0;
      for (std::size_t p = 0; p <= n_; ++p) {
        while (k < npair && pi[k] < p) ++k;
        ifirst_[p] = static_cast<std::uint32_t>(k);
      }
      slice_first_.assign({0, n_});
      shared_.assign(n_, 0);
      slice_total_.assign(1, 0);
      jfill_.resize(1);
      return;
    }
#pragma omp parallel for schedule(static) reduction(max : reach) if (par)
    for (std::size_t k = 0; k <= npair; ++k) {
      const std::size_t lo = k == 0 ? 0 : pi[k - 1] + 1;
      const std::size_t hi = k == npair ? n_ : pi[k];
      for (std::size_t p = lo; p <= hi; ++p) ifirst_[p] = static_cast<std::uint32_t>(k);
      if (k < npair && pj[k] < n_) reach = std::max<std::size_t>(reach, pj[k] - pi[k]);
    }
    const int threads = par ? omp_get_max_threads() : 1;
    const auto nt = static_cast<std::size_t>(threads);
    slice_first_.resize(nt + 1);
    for (std::size_t t = 0; t <= nt; ++t) slice_first_[t] = n_ * t / nt;
    shared_.resize(n_);
    slice_total_.assign(nt, 0);
    jfill_.resize(nt);
    if (!transpose) {
      // The shared marks alone: one slice has none; more slices scan, per slice, the
      // earlier slices' pairs that can reach it (i >= p0 minus the largest j - i).
      std::fill(shared_.begin(), shared_.end(), 0);
      if (nt == 1) return;
#pragma omp parallel for schedule(static, 1) num_threads(threads)
      for (std::size_t t = 0; t < nt; ++t) {
        const std::size_t p0 = slice_first_[t], p1 = slice_first_[t + 1];
        const std::size_t kb = ifirst_[p0 > reach ? p0 - reach : 0], own = ifirst_[p0];
        for (std::size_t k = kb; k < own; ++k) {
          const std::size_t j = pj[k];
          if (j >= p0 && j < p1) shared_[j] = 1;
        }
      }
      return;
    }
    // Transpose built by the owners: slice t, points [p0, p1), scans in list order the
    // pairs that can have a j there, [kb, ke) (i >= p0 minus the largest j - i): it counts
    // and then files them itself, so no atomics and no sort, and list order by
    // construction. The same scan marks its points that are the j of a pair from an
    // earlier slice (shared_). Loops over slices, so that a team smaller than asked for
    // (nested parallelism) still covers them all; each phase ends with the loop's barrier.
    const auto bounds = [&](std::size_t t) {
      const std::size_t p0 = slice_first_[t], p1 = slice_first_[t + 1];
      return std::array<std::size_t, 4>{p0, p1, ifirst_[p0 > reach ? p0 - reach : 0], ifirst_[p1]};
    };
#pragma omp parallel num_threads(threads) if (threads > 1)
    {
#pragma omp for schedule(static, 1)
      for (std::size_t t = 0; t < nt; ++t) {
        const auto [p0, p1, kb, ke] = bounds(t);
        std::fill(shared_.begin() + static_cast<std::ptrdiff_t>(p0), shared_.begin() + static_cast<std::ptrdiff_t>(p1),
                  0);
        const std::size_t own = ifirst_[p0];  // pairs before it belong to earlier slices
        for (std::size_t k = kb; k < ke; ++k) {
          const std::size_t j = pj[k];
          if (j < p0 || j >= p1) continue;
          ++jfirst_[j + 1];
          if (k < own) shared_[j] = 1;
        }
        for (std::size_t p = p0 + 1; p < p1; ++p) jfirst_[p + 1] += jfirst_[p];  // prefix within
        slice_total_[t] = p1 > p0 ? jfirst_[p1] : 0;
      }
#pragma omp for schedule(static, 1)
      for (std::size_t t = 0; t < nt; ++t) {
        const auto [p0, p1, kb, ke] = bounds(t);
        std::uint32_t offset = 0;
        for (std::size_t u = 0; u < t; ++u) offset += slice_total_[u];
        for (std::size_t p = p0 + 1; p <= p1; ++p) jfirst_[p] += offset;
      }
#pragma omp single
      jpairs_.resize(jfirst_[n_]);
#pragma omp for schedule(static, 1)
      for (std::size_t t = 0; t < nt; ++t) {
        const auto [p0, p1, kb, ke] = bounds(t);
        std::vector<std::uint32_t>& fill = jfill_[t];
        fill.assign(p1 - p0, 0);
        for (std::size_t k = kb; k < ke; ++k) {
          const std::size_t j = pj[k];
          if (j >= p0 && j < p1) jpairs_[jfirst_[j] + fill[j - p0]++] = static_cast<std::uint32_t>(k);
        }
      }
    }
  }

  [[nodiscard]] std::size_t owned() const { return n_; }
  /// Whether the last build made the transpose (for_each_pair_of()).
  [[nodiscard]] bool transposed() const { return transposed_; }
  /// Owned point p's run as i: pairs [run_begin(p), run_begin(p + 1)).
  [[nodiscard]] std::size_t run_begin(std::size_t p) const { return ifirst_[p]; }
  /// f(k, i, j, other) for every pair k = (i, j) of owned point p, in the order of a serial
  /// loop over the list: the pairs where p is j (other = i), then p's own run (other = j).
  /// Needs the transpose (build(..., transpose = true)).
  template <class F>
  void for_each_pair_of(std::size_t p, F&& f) const {
    for (std::size_t q = jfirst_[p]; q < jfirst_[p + 1]; ++q) {
      const std::size_t k = jpairs_[q];
      const std::size_t i = pi_[k];
      f(k, i, p, i);
    }
    for (std::size_t k = ifirst_[p]; k < ifirst_[p + 1]; ++k) {
      const std::size_t j = pj_[k];
      f(k, p, j, j);
    }
  }

  [[nodiscard]] std::size_t slices() const { return slice_first_.size() - 1; }
  /// Owned points [slice_begin(t), slice_begin(t + 1)) form slice t.
  [[nodiscard]] std::size_t slice_begin(std::size_t t) const { return slice_first_[t]; }
  /// Point p gets terms from the pairs of a slice other than its own.
  [[nodiscard]] bool shared(std::size_t p) const { return shared_[p] != 0; }
  /// The marks of shared(), one per owned point.
  [[nodiscard]] const char* shared_marks() const { return shared_.data(); }

  [[nodiscard]] std::size_t bytes() const {
    std::size_t b = (ifirst_.capacity() + jfirst_.capacity() + jpairs_.capacity() + slice_total_.capacity()) *
                        sizeof(std::uint32_t) +
                    slice_first_.capacity() * sizeof(std::size_t) + shared_.capacity();
    for (const auto& f : jfill_) b += f.capacity() * sizeof(std::uint32_t);
    return b;
  }

 private:
  std::span<const std::uint32_t> pi_, pj_;
  std::size_t n_ = 0;
  bool transposed_ = true;
  std::vector<std::uint32_t> ifirst_, jfirst_;  // run starts; transpose offsets
  std::vector<std::uint32_t> jpairs_;           // transpose: pair indices by j, in list order
  std::vector<std::uint32_t> slice_total_;      // j entries per slice
  std::vector<std::vector<std::uint32_t>> jfill_;  // per-slice cursors
  std::vector<std::size_t> slice_first_;        // first point per slice
  std::vector<char> shared_;                    // terms from several slices
};

/// The ordered scatter of a pair loop. Terms is what a pair adds to one point: a small
/// value type with `+=` (e.g. mass, volume and momentum rates). A Sink holds the owned
/// points' sums: `zero(p)`, `Terms load(p)`, `store(p, Terms)`, `add(p, Terms)`. Scratch
/// is the per-thread work space of a block of pairs (e.g. a Riemann batch).
///
/// run() cuts each slice's pairs into blocks of `block_pairs`; per block it calls
/// `block(k0, k1, scratch)`, which prepares the block (and may fail: it returns the first
/// failing pair's offset in the block, or k1 - k0 or more when none failed), and then
/// `pair(k, i, j, o, scratch, to_j)` for each pair k = (i, j) (o = k - k0), which returns
/// the terms of i and, when `to_j.owned()`, hands those of j to `to_j(terms)`. A point's sum is the serial loop's: its own run
/// is summed in registers from the value already in the sink, the terms it gets as j are
/// added where they come, and a shared point gets all its terms through the spill lists.
/// Adding a term equals the serial `+=`, so subtracting is done by adding the negated
/// term (exact). Returns the first failing pair of the whole list, or the list's size.
template <class Terms, class Scratch>
class OrderedScatter {
 public:
  static constexpr std::size_t block_pairs = 1024;

  struct Spill {
    std::uint32_t p;
    Terms t;
  };

  /// Asked every stop_every_blocks blocks of pairs (Context::stop_requested): true ends
  /// run() early with partial sums, and stopped() says so. Empty: never asked.
  void set_stop(std::function<bool()> stop) { stop_ = std::move(stop); }
  /// Whether the last run() ended early at a stop request (its sums are then unfinished).
  [[nodiscard]] bool stopped() const {
    int v = 0;
#pragma omp atomic read
    v = stopped_;
    return v != 0;
  }
  static constexpr std::size_t stop_every_blocks = 64;  // 65536 pairs: a few milliseconds

  template <class Sink, class Prepare, class Block, class Pair>
  std::size_t run(const PairIndex& index, std::span<const std::uint32_t> pi, std::span<const std::uint32_t> pj,
                  Sink& sink, Prepare&& prepare, Block&& block, Pair&& pair) {
    stopped_ = 0;  // before the parallel region
    const std::size_t np = pi.size();
    const std::size_t n = index.owned();
    const std::size_t nslice = index.slices();
    scratch_.resize(nslice);
    spills_.resize(nslice);
    std::size_t failed = np;
#pragma omp parallel num_threads(static_cast<int>(nslice)) if (nslice > 1)
    {
      // Scratch per thread, spill list per slice: a team smaller than asked for (nested
      // parallelism) takes several slices per thread, in order, with the same result.
      Scratch& scratch = scratch_[static_cast<std::size_t>(omp_get_thread_num())];
      prepare(scratch);
      // Per-thread copies of the sink and the pair function (small value types): their
      // members then stay in registers across the pair loop.
      Sink my_sink = sink;
      auto my_pair = pair;
#pragma omp for schedule(static, 1)
      for (std::size_t t = 0; t < nslice; ++t) {
        std::vector<Spill>& spill = spills_[t];
        spill.clear();
        const std::size_t p0 = index.slice_begin(t), p1 = index.slice_begin(t + 1);
        for (std::size_t p = p0; p < p1; ++p) sink.zero(p);
        const std::size_t kend = index.run_begin(p1);
        std::size_t blocks = 0;
        for (std::size_t k0 = index.run_begin(p0); k0 < kend; k0 += block_pairs) {
          if (stop_ && ++blocks % stop_every_blocks == 0 && (stopped() || stop_())) {
#pragma omp atomic write
            stopped_ = 1;
            break;
          }
          const std::size_t k1 = std::min(kend, k0 + block_pairs);
          const std::size_t bad = block(k0, k1, scratch);
          if (bad < k1 - k0) {
#pragma omp critical(pelton_layer_scatter_failure)
            failed = std::min(failed, k0 + bad);
          }
          if (nslice == 1) {
            scatter_alone(pi, pj, n, k0, k1, scratch, my_sink, my_pair);
          } else {
            scatter(index, pi, pj, n, k0, k1, scratch, spill, my_sink, my_pair);
          }
        }
      }
    }
    // Shared points: their terms in list order (slice order, each slice's in order).
    for (std::size_t p = 0; p < n; ++p)
      if (index.shared(p)) sink.zero(p);
    for (const std::vector<Spill>& spill : spills_)
      for (const Spill& e : spill) sink.add(e.p, e.t);
    return failed;
  }

  [[nodiscard]] std::vector<Scratch>& scratch() { return scratch_; }
  [[nodiscard]] const std::vector<Scratch>& scratch() const { return scratch_; }
  [[nodiscard]] std::size_t spill_bytes() const {
    std::size_t b = 0;
    for (const auto& s : spills_) b += s.capacity() * sizeof(Spill);
    return b;
  }

 private:
  /// Where the terms of a pair's j go (the `to_j` argument of the per-pair function):
  /// added to the sink, or spilled if j is shared. Only for pairs whose j is owned
  /// (owned()); the terms of i are the pair function's result.
  template <class Sink>
  class ToJ {
   public:
    PELTON_ALWAYS_INLINE ToJ(const char* shared, Sink& sink, std::vector<Spill>& spilled, std::size_t j, bool owned)
        : shared_(shared), sink_(sink), spilled_(spilled), j_(j), owned_(owned) {}
    [[nodiscard]] PELTON_ALWAYS_INLINE bool owned() const { return owned_; }
    PELTON_ALWAYS_INLINE void operator()(const Terms& t) const {
      if (shared_[j_] != 0) {
        spilled_.push_back({static_cast<std::uint32_t>(j_), t});
      } else {
        sink_.add(j_, t);
      }
    }

   private:
    const char* shared_;
    Sink& sink_;
    std::vector<Spill>& spilled_;
    std::size_t j_;
    bool owned_;
  };

  /// Where the terms of a pair's j go when there is one slice (no shared points, no
  /// spills): added to the sink.
  template <class Sink>
  class ToJAlone {
   public:
    PELTON_ALWAYS_INLINE ToJAlone(Sink& sink, std::size_t j, bool owned) : sink_(sink), j_(j), owned_(owned) {}
    [[nodiscard]] PELTON_ALWAYS_INLINE bool owned() const { return owned_; }
    PELTON_ALWAYS_INLINE void operator()(const Terms& t) const { sink_.add(j_, t); }

   private:
    Sink& sink_;
    std::size_t j_;
    bool owned_;
  };

  /// scatter() for one slice: nothing is shared, so no spill (and no call in the loop,
  /// which lets the compiler keep the run's sums in registers). The same additions in
  /// the same order.
  template <class Sink, class Pair>
  [[gnu::noinline]] static void scatter_alone(std::span<const std::uint32_t> pi, std::span<const std::uint32_t> pj,
                                              std::size_t n, std::size_t k0, std::size_t k1, const Scratch& scratch,
                                              Sink& sink, Pair& pair) {
    const std::uint32_t* __restrict ii = pi.data();
    const std::uint32_t* __restrict jj = pj.data();
    std::size_t k = k0;
    while (k < k1) {
      const std::size_t i = ii[k];
      Terms acc = sink.load(i);
      do {
        const std::size_t j = jj[k];
        acc += pair(k, i, j, k - k0, scratch, ToJAlone<Sink>(sink, j, j < n));
      } while (++k < k1 && ii[k] == i);
      sink.store(i, acc);
    }
  }

  /// One block's pairs (its own function, as small as the pair function allows: inlined
  /// into the parallel region, GCC stops inlining the pair function in 2D and 3D).
  template <class Sink, class Pair>
  [[gnu::noinline]] static void scatter(const PairIndex& index, std::span<const std::uint32_t> pi, std::span<const std::uint32_t> pj,
                      std::size_t n, std::size_t k0, std::size_t k1, const Scratch& scratch, std::vector<Spill>& spilled,
                      Sink& sink, Pair& pair) {
    constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
    std::size_t cur = none;  // point i of the current run, its sums unless shared
    bool cur_shared = false;
    Terms acc{};
    const char* shared = index.shared_marks();
    const std::uint32_t* __restrict ii = pi.data();
    const std::uint32_t* __restrict jj = pj.data();
    for (std::size_t k = k0; k < k1; ++k) {
      const std::size_t i = ii[k], j = jj[k];
      if (i != cur) {
        if (cur != none && !cur_shared) sink.store(cur, acc);
        cur = i;
        cur_shared = shared[i] != 0;
        if (!cur_shared) acc = sink.load(i);
      }
      // j's terms go out inside pair(); i's come back (summed in registers, or spilled):
      // for any one point its terms keep the list order either way.
      const Terms ti = pair(k, i, j, k - k0, scratch, ToJ<Sink>(shared, sink, spilled, j, j < n));
      if (cur_shared) {
        spilled.push_back({static_cast<std::uint32_t>(i), ti});
      } else {
        acc += ti;
      }
    }
    if (cur != none && !cur_shared) sink.store(cur, acc);
  }

  std::function<bool()> stop_;
  int stopped_ = 0;  // written and read with omp atomic inside run()'s parallel region
  std::vector<Scratch> scratch_;             // one per thread
  std::vector<std::vector<Spill>> spills_;   // one per slice
};

}  // namespace pelton::layer
