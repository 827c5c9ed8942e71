// The core's cell list (pelton/layer/cell_grid.hpp, verlet.hpp): every search against brute
// force in 1D/2D/3D with periodic axes, and the pair order as a function of the positions
// alone (not of the grid, the box hint, the thread count or the Verlet reuse).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "pelton/layer/cell_grid.hpp"
#include "pelton/layer/verlet.hpp"

namespace {

using pelton::Real;
using pelton::layer::BoxGrid;
using pelton::layer::PairList;
using pelton::layer::PairSearch;
using pelton::layer::ReachGrid;
using pelton::layer::VerletPairs;

template <int D>
struct Cloud {
  std::array<Real, D> lo{}, hi{};
  std::array<bool, D> periodic{};
  std::vector<Real> x;
};

/// n points in [lo, hi] (lo = -0.5 + 0.1 d, hi = 1 + 0.2 d); non-periodic axes also a
/// little outside the box (halo-like), periodic ones a little outside [lo, hi) as
/// Lagrangian particles are between wraps.
template <int D>
Cloud<D> cloud(std::array<bool, D> periodic, std::size_t n, unsigned seed) {
  Cloud<D> c;
  c.periodic = periodic;
  for (int d = 0; d < D; ++d) {
    c.lo[d] = -0.5 + 0.1 * d;
    c.hi[d] = 1.0 + 0.2 * d;
  }
  std::mt19937 gen(seed);
  std::uniform_real_distribution<Real> u01(0.0, 1.0);
  c.x.resize(n * D);
  for (std::size_t p = 0; p < n; ++p)
    for (int d = 0; d < D; ++d) {
      const Real span = c.hi[d] - c.lo[d];
      c.x[p * D + d] = periodic[d] ? c.lo[d] - 0.02 * span + 1.04 * span * u01(gen)
                                   : c.lo[d] - 0.2 + (span + 0.4) * u01(gen);
    }
  return c;
}

/// Brute-force pairs (a < b, a active) with minimum-image displacement.
template <int D>
std::map<std::pair<std::size_t, std::size_t>, std::array<Real, D>> brute_pairs(const Cloud<D>& c, std::size_t n,
                                                                                std::size_t n_active, Real radius) {
  std::map<std::pair<std::size_t, std::size_t>, std::array<Real, D>> out;
  for (std::size_t a = 0; a < n_active; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      std::array<Real, D> e{};
      Real r2 = 0;
      for (int d = 0; d < D; ++d) {
        e[d] = c.x[b * D + d] - c.x[a * D + d];
        if (c.periodic[d]) {
          const Real len = c.hi[d] - c.lo[d];
          e[d] -= len * std::round(e[d] / len);
        }
        r2 += e[d] * e[d];
      }
      if (r2 < radius * radius && r2 > 0) out[{a, b}] = e;
    }
  return out;
}

template <int D>
void expect_same_list(const PairList<D>& a, const PairList<D>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.i[k], b.i[k]) << k;
    ASSERT_EQ(a.j[k], b.j[k]) << k;
  }
  ASSERT_EQ(a.dx.size(), b.dx.size());
  for (std::size_t k = 0; k < a.dx.size(); ++k) ASSERT_EQ(a.dx[k], b.dx[k]) << k;  // bitwise
  ASSERT_EQ(a.r.size(), b.r.size());
  for (std::size_t k = 0; k < a.r.size(); ++k) ASSERT_EQ(a.r[k], b.r[k]) << k;
}

template <int D>
void compare_with_brute_force(std::array<bool, D> periodic, std::size_t n, std::size_t n_active, Real radius,
                              unsigned seed) {
  const Cloud<D> c = cloud<D>(periodic, n, seed);
  PairList<D> pairs;
  PairSearch<D> search(periodic, c.lo, c.hi);
  search.build(c.x.data(), n, n_active, radius, pairs);
  const auto brute = brute_pairs(c, n, n_active, radius);

  ASSERT_EQ(pairs.size(), brute.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto it = brute.find({pairs.i[k], pairs.j[k]});
    ASSERT_NE(it, brute.end()) << "pair " << pairs.i[k] << "," << pairs.j[k] << " not within radius";
    Real r2 = 0;
    for (int d = 0; d < D; ++d) {
      EXPECT_NEAR(pairs.dx[k * D + d], it->second[d], 1e-14);
      r2 += it->second[d] * it->second[d];
    }
    EXPECT_NEAR(pairs.r[k], std::sqrt(r2), 1e-14);
    if (k > 0) {  // sorted by i, then j
      EXPECT_TRUE(pairs.i[k - 1] < pairs.i[k] || (pairs.i[k - 1] == pairs.i[k] && pairs.j[k - 1] < pairs.j[k]));
    }
  }
}

TEST(LayerPairSearch, MatchesBruteForce1D) { compare_with_brute_force<1>({false}, 400, 300, 0.02, 1); }
TEST(LayerPairSearch, MatchesBruteForcePeriodic1D) { compare_with_brute_force<1>({true}, 400, 400, 0.03, 2); }
TEST(LayerPairSearch, MatchesBruteForce2D) { compare_with_brute_force<2>({false, false}, 800, 700, 0.08, 3); }
TEST(LayerPairSearch, MatchesBruteForcePeriodic2D) { compare_with_brute_force<2>({true, false}, 800, 700, 0.08, 4); }
TEST(LayerPairSearch, MatchesBruteForceDoublyPeriodic2D) {
  compare_with_brute_force<2>({true, true}, 900, 900, 0.1, 5);
}
TEST(LayerPairSearch, MatchesBruteForce3D) { compare_with_brute_force<3>({false, false, false}, 1000, 900, 0.2, 6); }
TEST(LayerPairSearch, MatchesBruteForcePeriodic3D) { compare_with_brute_force<3>({true, false, true}, 1000, 900, 0.2, 7); }
TEST(LayerPairSearch, MatchesBruteForceTriplyPeriodic3D) {
  compare_with_brute_force<3>({true, true, true}, 1200, 1200, 0.25, 8);
}

// The periodic axis exactly 3 radii long: the smallest the search accepts.
TEST(LayerPairSearch, MatchesBruteForceOnTheShortestPeriodicAxis) {
  compare_with_brute_force<2>({true, false}, 300, 300, 1.5 / 3.0, 9);
}

TEST(LayerPairSearch, RefusesPeriodicAxisShorterThanThreeRadii) {
  PairSearch<1> s({true}, {0.0}, {1.0});
  EXPECT_TRUE(s.radius_fits(1.0 / 3.0));
  EXPECT_FALSE(s.radius_fits(0.34));
  std::vector<Real> x{0.1, 0.5};
  PairList<1> p;
  EXPECT_THROW(s.build(x.data(), 2, 2, 0.5, p), std::invalid_argument);
}

TEST(LayerPairSearch, StrayAndNonFinitePointsNeitherBreakNorBloatTheGrid) {
  // A point far away and a NaN must not make the grid huge or crash; the others pair.
  std::vector<Real> x{0.1, 0.1, 0.15, 0.1, 1e12, 0.0, std::numeric_limits<Real>::quiet_NaN(), 0.2,
                      std::numeric_limits<Real>::infinity(), 0.1};
  PairList<2> pairs;
  PairSearch<2> search({false, false}, {0.0, 0.0}, {1.0, 1.0});
  search.build(x.data(), 5, 5, 0.1, pairs);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs.i[0], 0u);
  EXPECT_EQ(pairs.j[0], 1u);
}

// Determinism of the pair order: the list is a function of the positions alone. The box
// hint of non-periodic axes and the radius' share of the grid change the cells, not the
// list; building twice gives the same bits.
TEST(LayerPairSearch, PairOrderDoesNotDependOnTheGrid) {
  const Cloud<3> c = cloud<3>({false, true, false}, 2000, 11);
  PairList<3> a, b, again;
  PairSearch<3> s1({false, true, false}, c.lo, c.hi);
  std::array<Real, 3> lo2 = c.lo, hi2 = c.hi;
  lo2[0] -= 3.0;  // a hint far from the points: the non-periodic grid follows the points
  hi2[2] += 7.0;
  PairSearch<3> s2({false, true, false}, lo2, {hi2[0], c.hi[1], hi2[2]});
  s1.build(c.x.data(), 2000, 1500, 0.15, a);
  s2.build(c.x.data(), 2000, 1500, 0.15, b);
  s1.build(c.x.data(), 2000, 1500, 0.15, again);
  expect_same_list(a, b);
  expect_same_list(a, again);
  // The same points found at a larger radius and filtered to 0.15 by the Verlet list.
  VerletPairs<3> v({false, true, false}, c.lo, c.hi, 0.15, 0.4);
  v.search(c.x.data(), 2000, 1500, true);
  PairList<3> filtered;
  v.filter(c.x.data(), filtered, 0);
  expect_same_list(a, filtered);
}

// The Verlet list equals a fresh search at the current positions, to the bit, while the
// points move less than skin R / 2; then it asks for a new search. Filtering on 1 to 4
// threads gives the same list.
TEST(LayerVerletPairs, FilteredCandidatesEqualAFreshSearchOnAnyThreadCount) {
  Cloud<2> c = cloud<2>({true, false}, 3000, 12);
  const Real radius = 0.05, skin = 0.2;
  VerletPairs<2> v(c.periodic, c.lo, c.hi, radius, skin);
  EXPECT_EQ(v.skin(), skin);
  EXPECT_EQ(v.reach(), radius * (1.0 + skin));
  v.search(c.x.data(), 3000, 2500, true);
  EXPECT_TRUE(v.valid());
  EXPECT_EQ(v.searches(), 1u);
  std::mt19937 gen(13);
  std::uniform_real_distribution<Real> step(-1.0, 1.0);
  const Real max_move = 0.49 * skin * radius / std::sqrt(2.0);
  for (std::size_t p = 0; p < 3000; ++p)
    for (int d = 0; d < 2; ++d) c.x[p * 2 + d] += max_move * step(gen);
  EXPECT_FALSE(v.moved_beyond_skin(c.x.data(), 2500, 0));
  PairList<2> fresh;
  PairSearch<2>(c.periodic, c.lo, c.hi).build(c.x.data(), 3000, 2500, radius, fresh);
  const int threads = omp_get_max_threads();
  for (int t = 1; t <= 4; ++t) {
    omp_set_num_threads(t);
    PairList<2> filtered;
    v.filter(c.x.data(), filtered, 0);
    expect_same_list(fresh, filtered);
  }
  omp_set_num_threads(threads);
  c.x[7 * 2] += 0.6 * skin * radius;
  EXPECT_TRUE(v.moved_beyond_skin(c.x.data(), 2500, 0));
}

// A periodic axis too short for R (1 + skin) takes a smaller skin.
TEST(LayerVerletPairs, SkinShrinksToFitPeriodicAxes) {
  VerletPairs<1> v({true}, {0.0}, {1.0}, 0.3, 0.5);
  EXPECT_NEAR(v.reach(), 1.0 / 3.0, 1e-15);
  EXPECT_TRUE(v.radius_fits());
  VerletPairs<1> w({true}, {0.0}, {1.0}, 0.4, 0.5);
  EXPECT_EQ(w.skin(), 0.0);
  EXPECT_FALSE(w.radius_fits());
}

template <int D>
void reach_against_brute_force(unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  const std::size_t n = 600;
  std::vector<Real> x(n * D), reach(n);
  for (auto& v : x) v = u(gen);
  for (auto& r : reach) r = 0.02 + 0.1 * u(gen) * u(gen);  // reach varies per point
  const ReachGrid<D> grid(x.data(), n, reach.data());
  for (int t = 0; t < 300; ++t) {
    std::array<Real, D> target{};
    for (auto& v : target) v = -0.2 + 1.4 * u(gen);
    std::map<std::size_t, Real> found;
    grid.for_each_in_reach(target.data(), [&](std::size_t j, Real r) {
      EXPECT_TRUE(found.emplace(j, r).second) << "point " << j << " visited twice";
    });
    std::size_t expected = 0;
    for (std::size_t j = 0; j < n; ++j) {
      Real r2 = 0;
      for (int d = 0; d < D; ++d) r2 += (x[j * D + d] - target[d]) * (x[j * D + d] - target[d]);
      if (std::sqrt(r2) < reach[j]) {
        ++expected;
        ASSERT_TRUE(found.count(j)) << "point " << j << " in reach not found";
        EXPECT_EQ(found[j], std::sqrt(r2));
      }
    }
    EXPECT_EQ(found.size(), expected);
  }
}

TEST(LayerReachGrid, FindsEveryPointWhoseReachCoversTheTarget1D) { reach_against_brute_force<1>(21); }
TEST(LayerReachGrid, FindsEveryPointWhoseReachCoversTheTarget2D) { reach_against_brute_force<2>(22); }
TEST(LayerReachGrid, FindsEveryPointWhoseReachCoversTheTarget3D) { reach_against_brute_force<3>(23); }

TEST(LayerReachGrid, RefusesNonFinitePositionsAndTakesEmptySets) {
  std::vector<Real> x{0.0, std::numeric_limits<Real>::quiet_NaN()}, reach{1.0, 1.0};
  EXPECT_THROW(ReachGrid<1>(x.data(), 2, reach.data()), std::invalid_argument);
  const ReachGrid<2> empty(nullptr, 0, nullptr);
  const Real t[2] = {0, 0};
  int calls = 0;
  empty.for_each_in_reach(t, [&](std::size_t, Real) { ++calls; });
  EXPECT_EQ(calls, 0);
}

template <int D>
void boxes_against_brute_force(unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  // A mesh-like set of boxes of widths varying by 50x (not a partition: any boxes).
  const std::size_t n = 500;
  std::vector<Real> lo(n * D), hi(n * D);
  for (std::size_t l = 0; l < n; ++l)
    for (int d = 0; d < D; ++d) {
      const Real w = 0.002 + 0.1 * u(gen) * u(gen);
      lo[l * D + d] = u(gen);
      hi[l * D + d] = lo[l * D + d] + w;
    }
  BoxGrid<D> grid;
  grid.build(n, lo.data(), hi.data());
  for (int q = 0; q < 500; ++q) {
    std::array<Real, D> qlo{}, qhi{};
    for (int d = 0; d < D; ++d) {
      const Real c = -0.1 + 1.2 * u(gen), half = 0.2 * u(gen) * u(gen);
      qlo[d] = c - half;
      qhi[d] = c + half;
    }
    std::set<std::size_t> cand;
    grid.for_each_candidate(qlo.data(), qhi.data(), [&](std::size_t l) {
      EXPECT_TRUE(cand.insert(l).second) << "box " << l << " visited twice";
    });
    for (std::size_t l = 0; l < n; ++l) {
      bool meets = true;
      for (int d = 0; d < D; ++d)
        meets = meets && std::min(qhi[d], hi[l * D + d]) > std::max(qlo[d], lo[l * D + d]);
      if (meets) {
        EXPECT_TRUE(cand.count(l)) << "box " << l << " intersects the query but was not visited";
      }
    }
  }
}

TEST(LayerBoxGrid, VisitsEveryBoxThatIntersectsTheQuery1D) { boxes_against_brute_force<1>(31); }
TEST(LayerBoxGrid, VisitsEveryBoxThatIntersectsTheQuery2D) { boxes_against_brute_force<2>(32); }
TEST(LayerBoxGrid, VisitsEveryBoxThatIntersectsTheQuery3D) { boxes_against_brute_force<3>(33); }

// A cell list visits the points of a block of cells z-major, x fastest, each cell's points
// by increasing index: the order the reach and box queries' callers sum in.
TEST(LayerCellGrid, BlockOrderIsCellMajorWithPointsByIndex) {
  pelton::layer::GridShape<2> s;
  s.origin = {0.0, 0.0};
  s.size = {1.0, 1.0};
  s.count = {3, 2};
  // Points (x, y): cell (floor x, floor y), flat index x + 3 y.
  const std::vector<Real> x{2.5, 0.5, 0.5, 0.5, 1.5, 1.5, 0.2, 0.9, 2.5, 1.5, 0.7, 0.1};
  pelton::layer::CellGrid<2> grid;
  grid.bin(s, x.data(), 6);
  std::vector<std::size_t> order;
  grid.for_each_in_block({0, 0}, {2, 1}, [&](std::size_t p) { order.push_back(p); });
  // cells: (0,0): 1, 3, 5; (1,0): none; (2,0): 0; (0,1): none; (1,1): 2; (2,1): 4
  EXPECT_EQ(order, (std::vector<std::size_t>{1, 3, 5, 0, 2, 4}));
  order.clear();
  grid.for_each_in_block({1, 0}, {2, 1}, [&](std::size_t p) { order.push_back(p); });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 2, 4}));
  EXPECT_EQ(s.coord(-5.0, 0), 0);
  EXPECT_EQ(s.coord(7.0, 0), 2);
  EXPECT_EQ(s.coord(std::numeric_limits<Real>::quiet_NaN(), 1), 0);
  s.periodic = {true, false};
  EXPECT_EQ(s.coord(-0.5, 0), 2);
  EXPECT_EQ(s.coord(3.5, 0), 0);
}

}  // namespace
