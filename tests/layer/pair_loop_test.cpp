// The ordered pair loops of the core's point layer (pelton/layer/pair_loop.hpp): the scatter
// and the gather give the sums of one serial loop over the pair list, bit for bit, on 1 to
// 4 threads; the first failing pair is the one a serial loop meets first.
#include <gtest/gtest.h>
#include <omp.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pelton/layer/cell_grid.hpp"
#include "pelton/layer/pair_loop.hpp"

namespace {

using pelton::Real;
using pelton::layer::OrderedScatter;
using pelton::layer::PairIndex;
using pelton::layer::PairList;
using pelton::layer::PairSearch;

/// What a pair adds to a point: two values, summed with +=.
struct Terms {
  Real a = 0, b = 0;
  Terms& operator+=(const Terms& o) {
    a += o.a;
    b += o.b;
    return *this;
  }
};

struct Sink {
  std::vector<Real>* a;
  std::vector<Real>* b;
  void zero(std::size_t p) const { (*a)[p] = (*b)[p] = 0; }
  [[nodiscard]] Terms load(std::size_t p) const { return {(*a)[p], (*b)[p]}; }
  void store(std::size_t p, const Terms& t) const {
    (*a)[p] = t.a;
    (*b)[p] = t.b;
  }
  void add(std::size_t p, const Terms& t) const {
    (*a)[p] += t.a;
    (*b)[p] += t.b;
  }
};

struct Scratch {
  std::vector<Real> value;  // one per pair of the block, as a Riemann batch would hold
};

/// A point cloud with a halo (the last points) and its pair list, and per pair values of
/// very different magnitudes, so that any change of the summation order changes bits.
template <int D>
struct Problem {
  std::size_t n = 0, owned = 0;
  std::vector<Real> x;
  PairList<D> pairs;
  std::vector<Real> value;

  Problem(std::size_t points, std::size_t n_owned, Real radius, unsigned seed) : n(points), owned(n_owned) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<Real> u(0.0, 1.0);
    x.resize(n * D);
    for (auto& c : x) c = u(gen);
    PairSearch<D> s({}, {}, {});
    s.build(x.data(), n, owned, radius, pairs);
    value.resize(pairs.size());
    for (auto& v : value) v = std::ldexp(u(gen) - 0.3, static_cast<int>(60 * u(gen)) - 30);
  }
  [[nodiscard]] Terms term_i(std::size_t k) const { return {-value[k], 0.5 * value[k] * value[k]}; }
  [[nodiscard]] Terms term_j(std::size_t k) const { return {value[k] * 1.25, -std::sqrt(std::abs(value[k]))}; }
};

template <int D>
void expect_serial_sums(const Problem<D>& pb, std::size_t block_failure_at = static_cast<std::size_t>(-1)) {
  // The reference: one serial loop over the list, each pair adding to i and (owned) j.
  std::vector<Real> ra(pb.owned, 0.0), rb(pb.owned, 0.0);
  for (std::size_t k = 0; k < pb.pairs.size(); ++k) {
    const std::size_t i = pb.pairs.i[k], j = pb.pairs.j[k];
    const Terms ti = pb.term_i(k);
    ra[i] += ti.a;
    rb[i] += ti.b;
    if (j < pb.owned) {
      const Terms tj = pb.term_j(k);
      ra[j] += tj.a;
      rb[j] += tj.b;
    }
  }
  // The gather: each point sums over its own pairs in the index's order.
  std::vector<Real> ga(pb.owned, 0.0);
  const int before = omp_get_max_threads();
  for (int threads = 1; threads <= 4; ++threads) {
    omp_set_num_threads(threads);
    PairIndex index;
    index.build(pb.pairs.i, pb.pairs.j, pb.owned, 0);  // slices from the first pair on
    // One slice per thread (a list without pairs stays serial).
    EXPECT_EQ(index.slices(), pb.pairs.size() > 0 ? static_cast<std::size_t>(threads) : 1u);
    std::vector<Real> sa(pb.owned, 7.0), sb(pb.owned, -7.0);  // garbage: the scatter zeroes
    Sink sink{&sa, &sb};
    OrderedScatter<Terms, Scratch> scatter;
    const std::size_t failed = scatter.run(
        index, pb.pairs.i, pb.pairs.j, sink, [](Scratch& s) { s.value.resize(decltype(scatter)::block_pairs); },
        [&](std::size_t k0, std::size_t k1, Scratch& s) {
          std::size_t bad = static_cast<std::size_t>(-1);
          for (std::size_t k = k0; k < k1; ++k) {
            s.value[k - k0] = pb.value[k];
            if (k >= block_failure_at && bad == static_cast<std::size_t>(-1)) bad = k - k0;
          }
          return bad;
        },
        [&](std::size_t k, std::size_t i, std::size_t j, std::size_t o, const Scratch& s, auto to_j) {
          EXPECT_EQ(i, pb.pairs.i[k]);
          EXPECT_EQ(j, pb.pairs.j[k]);
          EXPECT_EQ(s.value[o], pb.value[k]);
          EXPECT_EQ(to_j.owned(), pb.pairs.j[k] < pb.owned);
          if (to_j.owned()) to_j(pb.term_j(k));
          return pb.term_i(k);
        });
    EXPECT_EQ(failed, std::min(block_failure_at, pb.pairs.size())) << threads << " threads";
    for (std::size_t p = 0; p < pb.owned; ++p) {
      ASSERT_EQ(sa[p], ra[p]) << "point " << p << ", " << threads << " threads";  // bitwise
      ASSERT_EQ(sb[p], rb[p]) << "point " << p << ", " << threads << " threads";
    }
    // Without the transpose (what a scatter-only user builds): the same runs, slices and
    // shared marks, so the same scatter; also on the one-slice path (parallel_min above
    // the list).
    for (const std::size_t pmin : {std::size_t{0}, pb.pairs.size() + 1}) {
      PairIndex full, bare;
      full.build(pb.pairs.i, pb.pairs.j, pb.owned, pmin);
      bare.build(pb.pairs.i, pb.pairs.j, pb.owned, pmin, /*transpose=*/false);
      EXPECT_TRUE(full.transposed());
      EXPECT_FALSE(bare.transposed());
      ASSERT_EQ(bare.slices(), full.slices()) << threads << " threads";
      for (std::size_t t = 0; t <= bare.slices(); ++t) ASSERT_EQ(bare.slice_begin(t), full.slice_begin(t));
      for (std::size_t p = 0; p <= pb.owned; ++p) ASSERT_EQ(bare.run_begin(p), full.run_begin(p)) << p;
      for (std::size_t p = 0; p < pb.owned; ++p) ASSERT_EQ(bare.shared(p), full.shared(p)) << p;
      EXPECT_LE(bare.bytes(), full.bytes());
    }
    // The gather in list order: the same sums of a quantity symmetric in the pair.
    std::vector<Real> gathered(pb.owned, 0.0);
    pelton::layer::for_each_owned(pb.owned, 0, [&](std::size_t p) {
      Real s = 0;
      index.for_each_pair_of(p, [&](std::size_t k, std::size_t i, std::size_t j, std::size_t other) {
        EXPECT_EQ(i, pb.pairs.i[k]);
        EXPECT_EQ(j, pb.pairs.j[k]);
        EXPECT_TRUE((i == p && j == other) || (j == p && i == other));
        s += pb.value[k];
      });
      gathered[p] = s;
    });
    if (threads == 1) {
      std::vector<Real> serial(pb.owned, 0.0);
      for (std::size_t k = 0; k < pb.pairs.size(); ++k) {
        serial[pb.pairs.i[k]] += pb.value[k];
        if (pb.pairs.j[k] < pb.owned) serial[pb.pairs.j[k]] += pb.value[k];
      }
      for (std::size_t p = 0; p < pb.owned; ++p) ASSERT_EQ(gathered[p], serial[p]) << p;
      ga = gathered;
    } else {
      for (std::size_t p = 0; p < pb.owned; ++p) ASSERT_EQ(gathered[p], ga[p]) << p << ", " << threads << " threads";
    }
  }
  omp_set_num_threads(before);
}

TEST(LayerOrderedScatter, GivesTheSerialSumsOnOneToFourThreads1D) { expect_serial_sums(Problem<1>(5000, 4500, 0.003, 1)); }
TEST(LayerOrderedScatter, GivesTheSerialSumsOnOneToFourThreads2D) { expect_serial_sums(Problem<2>(4000, 3600, 0.05, 2)); }
TEST(LayerOrderedScatter, GivesTheSerialSumsOnOneToFourThreads3D) { expect_serial_sums(Problem<3>(3000, 2800, 0.15, 3)); }

TEST(LayerOrderedScatter, ReportsTheFirstFailingPairOfTheList) {
  const Problem<2> pb(3000, 3000, 0.05, 4);
  ASSERT_GT(pb.pairs.size(), 5000u);
  expect_serial_sums(pb, 4321);
}

// A stop request (Context::stop_requested) ends the loop at its next poll, every
// stop_every_blocks blocks: the blocks after it are not computed and stopped() says so; the
// next run without a request is whole and gives the sums of a run that was never stopped.
TEST(LayerOrderedScatter, StopRequestEndsTheLoopEarlyAndTheNextRunIsWhole) {
  const Problem<2> pb(20000, 20000, 0.02, 8);
  using Scatter = OrderedScatter<Terms, Scratch>;
  const std::size_t blocks = (pb.pairs.size() + Scatter::block_pairs - 1) / Scatter::block_pairs;
  ASSERT_GT(blocks, 3 * Scatter::stop_every_blocks);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  PairIndex index;
  index.build(pb.pairs.i, pb.pairs.j, pb.owned, 0, /*transpose=*/false);
  std::size_t computed = 0;
  const auto run = [&](Scatter& scatter, std::vector<Real>& sa, std::vector<Real>& sb) {
    Sink sink{&sa, &sb};
    computed = 0;
    (void)scatter.run(
        index, pb.pairs.i, pb.pairs.j, sink, [](Scratch&) {},
        [&](std::size_t, std::size_t, Scratch&) {
          ++computed;
          return static_cast<std::size_t>(-1);
        },
        [&](std::size_t k, std::size_t, std::size_t, std::size_t, const Scratch&, auto to_j) {
          if (to_j.owned()) to_j(pb.term_j(k));
          return pb.term_i(k);
        });
  };
  std::vector<Real> ra(pb.owned), rb(pb.owned), a(pb.owned), b(pb.owned);
  Scatter never;
  run(never, ra, rb);
  EXPECT_FALSE(never.stopped());
  EXPECT_EQ(computed, blocks);

  bool request = true;
  std::size_t asked = 0;
  Scatter scatter;
  scatter.set_stop([&] {
    ++asked;
    return request;
  });
  run(scatter, a, b);
  EXPECT_TRUE(scatter.stopped());
  EXPECT_EQ(asked, 1u);
  EXPECT_EQ(computed, Scatter::stop_every_blocks - 1) << "the first poll ends the loop";
  request = false;
  run(scatter, a, b);
  EXPECT_FALSE(scatter.stopped());
  EXPECT_EQ(computed, blocks);
  EXPECT_EQ(asked, 1 + blocks / Scatter::stop_every_blocks);
  for (std::size_t p = 0; p < pb.owned; ++p) {
    ASSERT_EQ(a[p], ra[p]) << p;  // bitwise
    ASSERT_EQ(b[p], rb[p]) << p;
  }
  omp_set_num_threads(before);
}

// Few points, many threads: slices without pairs or without points still work.
TEST(LayerOrderedScatter, HandlesSlicesWithoutPairs) {
  expect_serial_sums(Problem<1>(12, 10, 0.2, 5));
  expect_serial_sums(Problem<2>(3, 3, 0.01, 6));  // no pairs at all
}

// A team smaller than the slices (nested parallelism: the inner region gets one thread)
// takes several slices per thread in order, with the same sums.
TEST(LayerOrderedScatter, NestedInAParallelRegionGivesTheSameSums) {
  const Problem<2> pb(4000, 3600, 0.05, 7);
  omp_set_num_threads(3);
  PairIndex index;
  index.build(pb.pairs.i, pb.pairs.j, pb.owned, 0);
  std::vector<Real> ref_a(pb.owned), ref_b(pb.owned), a(pb.owned), b(pb.owned);
  const auto run = [&](std::vector<Real>& sa, std::vector<Real>& sb) {
    Sink sink{&sa, &sb};
    OrderedScatter<Terms, Scratch> scatter;
    (void)scatter.run(
        index, pb.pairs.i, pb.pairs.j, sink, [](Scratch&) {},
        [](std::size_t, std::size_t, Scratch&) { return static_cast<std::size_t>(-1); },
        [&](std::size_t k, std::size_t, std::size_t, std::size_t, const Scratch&, auto to_j) {
          if (to_j.owned()) to_j(pb.term_j(k));
          return pb.term_i(k);
        });
  };
  run(ref_a, ref_b);
#pragma omp parallel num_threads(2)
  {
#pragma omp single
    run(a, b);
  }
  omp_set_num_threads(1);
  for (std::size_t p = 0; p < pb.owned; ++p) {
    ASSERT_EQ(a[p], ref_a[p]) << p;
    ASSERT_EQ(b[p], ref_b[p]) << p;
  }
}

}  // namespace
