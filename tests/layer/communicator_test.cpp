// The communicator (pelton/communicator.hpp): the serial implementation, the exact sum
// behind every reduction over ranks (correctly rounded, independent of order and of the
// split into per-rank partials), halo exchange, and the default of pelton::Context.
#include "pelton/communicator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "pelton/domain.hpp"

namespace {

using pelton::ExactSum;
using pelton::Real;
using pelton::SerialCommunicator;

Real exact_sum(const std::vector<Real>& v) {
  ExactSum s;
  for (Real x : v) s += x;
  return s.value();
}

TEST(SerialCommunicator, IsOneRankOwningEverything) {
  const SerialCommunicator c;
  EXPECT_EQ(c.name(), "serial");
  EXPECT_EQ(c.rank(), 0);
  EXPECT_EQ(c.size(), 1);
  const Real x[3] = {1, 2, 3};
  EXPECT_EQ(c.owner(x, 3), 0);
  EXPECT_EQ(c.first_global_id(1000), 0u);
  EXPECT_TRUE(c.any(true));
  EXPECT_FALSE(c.any(false));
}

// One rank: every reduction returns its input, to the bit (the run loop's time step and
// totals are what they were before the communicator).
TEST(SerialCommunicator, ReductionsOfOneRankReturnTheirInputBitForBit) {
  const SerialCommunicator c;
  std::mt19937_64 gen(1);
  std::uniform_real_distribution<Real> u(-1, 1);
  for (int k = 0; k < 2000; ++k) {
    const Real v = std::ldexp(u(gen), static_cast<int>(gen() % 2000) - 1000);
    EXPECT_EQ(c.min(v), v);
    EXPECT_EQ(c.max(v), v);
    const Real s = c.sum(v);
    EXPECT_EQ(std::memcmp(&s, &v, sizeof v), 0) << v;
  }
  for (Real v : {0.0, -0.0, std::numeric_limits<Real>::denorm_min(), -std::numeric_limits<Real>::denorm_min(),
                 std::numeric_limits<Real>::min(), std::numeric_limits<Real>::max(),
                 -std::numeric_limits<Real>::max(), std::numeric_limits<Real>::infinity(),
                 -std::numeric_limits<Real>::infinity()}) {
    const Real s = c.sum(v);
    EXPECT_EQ(std::memcmp(&s, &v, sizeof v), 0) << v;
  }
  EXPECT_TRUE(std::isnan(c.sum(std::numeric_limits<Real>::quiet_NaN())));
  std::vector<Real> many{1.5, -2.25, 3e300};
  const std::vector<Real> copy = many;
  c.sum(std::span<Real>(many));
  EXPECT_EQ(many, copy);
  const pelton::Totals t{1.25, {2.5, -0.0, 3.0}};
  const pelton::Totals r = pelton::sum_over_ranks(c, t);
  EXPECT_EQ(r.mass, t.mass);
  EXPECT_EQ(r.momentum, t.momentum);
  EXPECT_TRUE(std::signbit(r.momentum[1]));
}

// IEEE addition of two doubles is correctly rounded: the exact sum of two values must be
// their floating-point sum, ties and subnormals included. With the rounding error of a
// TwoSum, a + b - fl(a + b) is exactly that error.
TEST(ExactSum, RoundsCorrectly) {
  std::mt19937_64 gen(2);
  std::uniform_real_distribution<Real> u(-1, 1);
  for (int k = 0; k < 20000; ++k) {
    const Real a = std::ldexp(u(gen), static_cast<int>(gen() % 200) - 100);
    const Real b = std::ldexp(u(gen), static_cast<int>(gen() % 200) - 100);
    ASSERT_EQ(exact_sum({a, b}), a + b) << a << " + " << b;
    const Real s = a + b;
    const Real bv = s - a, av = s - bv;
    const Real err = (a - av) + (b - bv);  // TwoSum: a + b = s + err exactly
    ASSERT_EQ(exact_sum({a, b, -s}), err) << a << " + " << b;
  }
  // Ties to even, at the scale of 1 and of the subnormals.
  EXPECT_EQ(exact_sum({1.0, std::ldexp(1.0, -53)}), 1.0);
  EXPECT_EQ(exact_sum({1.0, std::ldexp(1.0, -53), std::ldexp(1.0, -160)}), 1.0 + std::ldexp(1.0, -52));
  EXPECT_EQ(exact_sum({1.0 + std::ldexp(1.0, -52), std::ldexp(1.0, -53)}), 1.0 + std::ldexp(1.0, -51));
  const Real tiny = std::numeric_limits<Real>::denorm_min();
  EXPECT_EQ(exact_sum({tiny, tiny, tiny}), 3 * tiny);
  EXPECT_EQ(exact_sum({std::numeric_limits<Real>::min(), -tiny}), std::numeric_limits<Real>::min() - tiny);
}

TEST(ExactSum, IsExactWhereSequentialSumsLoseEverything) {
  EXPECT_EQ(exact_sum({1e100, 1.0, -1e100}), 1.0);
  EXPECT_EQ(exact_sum({std::numeric_limits<Real>::max(), std::numeric_limits<Real>::max(),
                       -std::numeric_limits<Real>::max()}),
            std::numeric_limits<Real>::max());
  // The doubles 0.1 + 0.2 - 0.3 sum to exactly 2^-55; the sequential sum gives 2^-54.
  EXPECT_EQ(exact_sum({0.1, 0.2, -0.3}), std::ldexp(1.0, -55));
  EXPECT_EQ(exact_sum({3.0, -3.0}), 0.0);
  EXPECT_FALSE(std::signbit(exact_sum({3.0, -3.0})));
  EXPECT_TRUE(std::signbit(exact_sum({-0.0, -0.0})));
  EXPECT_FALSE(std::signbit(exact_sum({-0.0, 0.0})));
  EXPECT_FALSE(std::signbit(exact_sum({})));
  EXPECT_EQ(exact_sum({std::numeric_limits<Real>::max(), std::numeric_limits<Real>::max()}),
            std::numeric_limits<Real>::infinity());
  EXPECT_EQ(exact_sum({1.0, std::numeric_limits<Real>::infinity()}), std::numeric_limits<Real>::infinity());
  EXPECT_EQ(exact_sum({-std::numeric_limits<Real>::infinity(), 1.0}), -std::numeric_limits<Real>::infinity());
  EXPECT_TRUE(std::isnan(exact_sum({std::numeric_limits<Real>::infinity(), -std::numeric_limits<Real>::infinity()})));
  EXPECT_TRUE(std::isnan(exact_sum({1.0, std::numeric_limits<Real>::quiet_NaN()})));
}

// What makes sums over ranks rank-count independent: accumulators of any split of the
// values, added in any order, give the same bits as one accumulator over all of them.
TEST(ExactSum, AnySplitIntoPartialsAndAnyOrderGiveTheSameBits) {
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<Real> u(-1, 1);
  std::vector<Real> v(20000);
  for (auto& x : v) x = std::ldexp(u(gen), static_cast<int>(gen() % 120) - 60);
  const Real whole = exact_sum(v);
  for (int ranks : {1, 2, 3, 7, 64}) {
    std::vector<Real> shuffled = v;
    std::shuffle(shuffled.begin(), shuffled.end(), gen);
    std::vector<ExactSum> partial(static_cast<std::size_t>(ranks));
    for (std::size_t k = 0; k < shuffled.size(); ++k) partial[gen() % partial.size()] += shuffled[k];
    ExactSum total;
    for (std::size_t r = partial.size(); r-- > 0;) total += partial[r];
    EXPECT_EQ(total.value(), whole) << ranks << " partials";
    EXPECT_EQ(total.count(), v.size());
  }
  // And it is the correctly rounded sum: within half an ulp of a compensated sum.
  long double ref = 0;
  for (Real x : v) ref += static_cast<long double>(x);
  EXPECT_NEAR(whole, static_cast<Real>(ref), 4 * std::abs(whole) * std::numeric_limits<Real>::epsilon());
}

TEST(ExactSum, SurvivesManyAdditionsWithoutOverflow) {
  ExactSum s;
  const Real big = std::ldexp(1.0, 1000);
  for (int k = 0; k < 100000; ++k) s += big;
  for (int k = 0; k < 100000; ++k) s += -big;
  s += 0.5;
  EXPECT_EQ(s.value(), 0.5);
}

TEST(SerialCommunicator, HaloExchangeCopiesOwnRankLinksInOrder) {
  const SerialCommunicator c;
  // Points 0..2 owned (2 components each), 3..5 halo.
  std::vector<Real> f{1, 2, 3, 4, 5, 6, 0, 0, 0, 0, 0, 0};
  pelton::HaloPlan plan;
  plan.links = {{3, 0, 2}, {4, 0, 0}, {5, 0, 3}};  // 5 copies 3 after 3 got its value
  c.exchange(plan, f, 2);
  EXPECT_EQ(f, (std::vector<Real>{1, 2, 3, 4, 5, 6, 5, 6, 1, 2, 5, 6}));
  c.exchange(pelton::HaloPlan{}, f, 2);  // nothing to do
  pelton::HaloPlan remote;
  remote.links = {{3, 1, 0}};
  EXPECT_THROW(c.exchange(remote, f, 2), std::logic_error);
  pelton::HaloPlan outside;
  outside.links = {{6, 0, 0}};
  EXPECT_THROW(c.exchange(outside, f, 2), std::out_of_range);
}

TEST(SerialCommunicator, IsTheDefaultOfEveryContext) {
  const pelton::Context a, b;
  ASSERT_NE(a.comm, nullptr);
  EXPECT_EQ(a.comm, b.comm);
  EXPECT_EQ(a.comm, pelton::serial_communicator());
  EXPECT_EQ(a.comm->size(), 1);
}

}  // namespace
