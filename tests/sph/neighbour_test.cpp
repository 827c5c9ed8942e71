// The cell-list neighbour search must find exactly the pairs a brute-force O(N^2) search
// finds, with the same minimum-image displacements, in 1D, 2D and 3D, periodic or not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <utility>

#include "neighbours.hpp"

namespace {

using pelton::Real;
using pelton::sph::NeighbourSearch;
using pelton::sph::PairList;

template <int D>
void compare_with_brute_force(std::array<bool, D> periodic, std::size_t n, std::size_t n_active, Real radius,
                              unsigned seed) {
  std::array<Real, D> lo{}, hi{};
  for (int d = 0; d < D; ++d) {
    lo[d] = -0.5 + 0.1 * d;
    hi[d] = 1.0 + 0.2 * d;
  }
  std::mt19937 gen(seed);
  std::uniform_real_distribution<Real> u01(0.0, 1.0);
  std::vector<Real> x(n * D);
  for (std::size_t p = 0; p < n; ++p)
    for (int d = 0; d < D; ++d) {
      // Non-periodic axes: some points outside the box (ghost-like); periodic: a few just
      // outside [lo, hi) as Lagrangian particles are between wraps.
      const Real span = hi[d] - lo[d];
      x[p * D + d] =
          periodic[d] ? lo[d] - 0.02 * span + 1.04 * span * u01(gen) : lo[d] - 0.2 + (span + 0.4) * u01(gen);
    }

  PairList<D> pairs;
  NeighbourSearch<D> search(periodic, lo, hi);
  search.build(x.data(), n, n_active, radius, pairs);

  std::map<std::pair<std::size_t, std::size_t>, std::array<Real, D>> brute;
  for (std::size_t a = 0; a < n_active; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      std::array<Real, D> e{};
      Real r2 = 0;
      for (int d = 0; d < D; ++d) {
        e[d] = x[b * D + d] - x[a * D + d];
        if (periodic[d]) {
          const Real len = hi[d] - lo[d];
          e[d] -= len * std::round(e[d] / len);
        }
        r2 += e[d] * e[d];
      }
      if (r2 < radius * radius && r2 > 0) brute[{a, b}] = e;
    }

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
      EXPECT_TRUE(pairs.i[k - 1] < pairs.i[k] ||
                  (pairs.i[k - 1] == pairs.i[k] && pairs.j[k - 1] < pairs.j[k]));
    }
  }
}

TEST(NeighbourSearch, MatchesBruteForceOnRandomPoints1D) {
  compare_with_brute_force<1>({false}, 800, 800, 0.013, 1);
  compare_with_brute_force<1>({false}, 800, 500, 0.05, 2);
}

TEST(NeighbourSearch, MatchesBruteForceOnRandomPointsPeriodic1D) {
  compare_with_brute_force<1>({true}, 700, 650, 0.02, 3);
  compare_with_brute_force<1>({true}, 300, 300, 0.49, 4);  // 3 cells exactly
}

TEST(NeighbourSearch, MatchesBruteForceOnRandomPoints2D) {
  compare_with_brute_force<2>({false, false}, 1500, 1200, 0.06, 5);
  compare_with_brute_force<2>({true, false}, 1500, 1500, 0.07, 6);
  compare_with_brute_force<2>({true, true}, 1500, 1000, 0.1, 7);
}

TEST(NeighbourSearch, MatchesBruteForceOnRandomPoints3D) {
  compare_with_brute_force<3>({false, false, false}, 1500, 1500, 0.15, 8);
  compare_with_brute_force<3>({true, false, true}, 1500, 1300, 0.2, 9);
}

TEST(NeighbourSearch, StrayAndNonFinitePointsNeitherBreakNorBloatTheGrid) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<Real> u01(0.0, 1.0);
  const std::size_t n = 400;
  std::vector<Real> x(2 * n);
  for (auto& c : x) c = u01(gen);
  x[2 * 17] = 1e12;  // far away: would need 1e13 cells of the radius
  x[2 * 33 + 1] = std::nan("");
  x[2 * 34] = std::numeric_limits<Real>::infinity();
  PairList<2> pairs;
  NeighbourSearch<2> search({false, false}, {0.0, 0.0}, {1.0, 1.0});
  search.build(x.data(), n, n, 0.08, pairs);
  std::size_t brute = 0;
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      const Real dx = x[2 * b] - x[2 * a], dy = x[2 * b + 1] - x[2 * a + 1];
      const Real r2 = dx * dx + dy * dy;
      if (r2 < 0.08 * 0.08 && r2 > 0) ++brute;
    }
  EXPECT_EQ(pairs.size(), brute);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_TRUE(std::isfinite(pairs.r[k]));
    EXPECT_NE(pairs.i[k], 17u);
    EXPECT_NE(pairs.i[k], 33u);
    EXPECT_NE(pairs.j[k], 34u);
  }
}

TEST(NeighbourSearch, RefusesPeriodicAxisShorterThanThreeRadii) {
  NeighbourSearch<1> s({true}, {0.0}, {1.0});
  EXPECT_TRUE(s.radius_fits(1.0 / 3.0));
  EXPECT_FALSE(s.radius_fits(0.34));
  std::vector<Real> x{0.1, 0.5};
  PairList<1> p;
  EXPECT_THROW(s.build(x.data(), 2, 2, 0.4, p), std::invalid_argument);
}

}  // namespace
