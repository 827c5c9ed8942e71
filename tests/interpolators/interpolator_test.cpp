// Interpolator plugins (shepard, mls) through the registry: the conformance checks, the
// properties the coupling relies on (docs/theory.md §7.5), and the checks themselves
// against broken interpolators.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <iostream>
#include <string>
#include <tuple>
#include <vector>

#include <fmt/format.h>

#include "load_interpolator.hpp"
#include "pelton/conformance.hpp"
#include "pelton/kernel.hpp"

namespace {

using pelton::CheckResult;
using pelton::InterpolationSources;
using pelton::Interpolator;
using pelton::Kernel;
using pelton::Real;
using pelton::SparseWeights;
using pelton::test::load;

/// splitmix64, for clouds that are the same on every platform.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  Real uniform() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return static_cast<Real>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t s_;
};

struct Cloud {
  int dim = 1;
  std::vector<Real> x, volume, h, tx;
  const Kernel* kernel = nullptr;
  [[nodiscard]] std::size_t n() const { return volume.size(); }
  [[nodiscard]] std::size_t m() const { return tx.size() / static_cast<std::size_t>(dim); }
  [[nodiscard]] InterpolationSources sources() const {
    InterpolationSources s;
    s.dim = dim;
    s.n = n();
    s.x = x.data();
    s.volume = volume.data();
    s.h = h.data();
    s.kernel = kernel;
    return s;
  }
  void add_source(std::initializer_list<Real> p, Real vol, Real hh) {
    x.insert(x.end(), p);
    volume.push_back(vol);
    h.push_back(hh);
  }
};

/// Jittered lattice on [0,1]^dim (per_axis points per axis), h = h_over_dx dx, targets in
/// the interior.
Cloud jittered(const Kernel& k, int dim, int per_axis, int targets, Real h_over_dx, std::uint64_t seed) {
  Rng rng(seed);
  Cloud c;
  c.dim = dim;
  c.kernel = &k;
  const Real dx = 1.0 / per_axis;
  const int ny = dim >= 2 ? per_axis : 1, nz = dim >= 3 ? per_axis : 1;
  for (int kz = 0; kz < nz; ++kz)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < per_axis; ++i) {
        const int idx[3] = {i, j, kz};
        for (int d = 0; d < dim; ++d) c.x.push_back((idx[d] + 0.5 + 0.6 * (rng.uniform() - 0.5)) * dx);
        c.volume.push_back(std::pow(dx, dim));
        c.h.push_back(h_over_dx * dx);
      }
  for (int t = 0; t < targets * dim; ++t) c.tx.push_back(0.25 + 0.5 * rng.uniform());
  return c;
}

/// max_t |interpolated - f(target)| for a field f(point).
template <class F>
Real max_error(const SparseWeights& sw, const Cloud& c, F f) {
  std::vector<Real> src(c.n()), out(c.m());
  for (std::size_t j = 0; j < c.n(); ++j) src[j] = f(&c.x[j * c.dim]);
  sw.apply(src.data(), out.data());
  Real e = 0;
  for (std::size_t t = 0; t < c.m(); ++t) e = std::max(e, std::abs(out[t] - f(&c.tx[t * c.dim])));
  return e;
}

Real max_row_sum_error(const SparseWeights& sw) {
  Real e = 0;
  for (std::size_t t = 0; t < sw.targets(); ++t) {
    Real s = 0;
    for (std::size_t k = sw.offset[t]; k < sw.offset[t + 1]; ++k) s += sw.weight[k];
    e = std::max(e, std::abs(s - 1));
  }
  return e;
}

// ---------------------------------------------------------------------------------------

using Config = std::tuple<std::string, std::string, std::string>;  // interpolator, keys, kernel

class Conformance : public ::testing::TestWithParam<Config> {};

TEST_P(Conformance, PassesEveryCheckOnJitteredCloudsIn1DAnd2D) {
  const auto& [name, keys, kernel_name] = GetParam();
  const auto interp = load<Interpolator>(name, keys);
  const auto kernel = load<Kernel>(kernel_name);
  const std::string label = name + (keys.empty() ? "" : " (" + keys + ")") + " / " + kernel_name;
  const auto results = pelton::check_interpolator(*interp, *kernel, label);
  EXPECT_EQ(results.size(), 1u + 2u * 5u);
  for (const auto& r : results) {
    std::cout << "  " << (r.passed ? "PASS " : "FAIL ") << label << " " << r.check << ": " << r.detail << "\n";
    EXPECT_TRUE(r.passed) << r.check << ": " << r.detail;
  }
}

std::vector<Config> configs() {
  std::vector<Config> out;
  for (const char* kernel : {"cubic-spline", "quintic-spline", "wendland-c2", "wendland-c4"})
    for (const auto& [interp, keys] : {std::pair{"shepard", ""}, std::pair{"mls", ""}, std::pair{"mls", "order = 2"}})
      out.emplace_back(interp, keys, kernel);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Interpolators, Conformance, ::testing::ValuesIn(configs()), [](const auto& tp) {
  std::string s = std::get<0>(tp.param) + (std::get<1>(tp.param).empty() ? "" : "_order2") + "_" +
                  std::get<2>(tp.param);
  for (char& ch : s)
    if (ch == '-') ch = '_';
  return s;
});

// ---------------------------------------------------------------------------------------
// Broken interpolators: each conformance check must be able to fail.

/// Forwards to a real interpolator, then breaks the result in one way.
class Broken final : public Interpolator {
 public:
  enum class Defect { claims_higher_order, claims_lower_order, unnormalised, empty_row, bad_index, falls_back };
  Broken(std::shared_ptr<Interpolator> inner, Defect d) : inner_(std::move(inner)), d_(d) {}
  [[nodiscard]] int order() const override {
    if (d_ == Defect::claims_higher_order) return inner_->order() + 1;
    if (d_ == Defect::claims_lower_order) return inner_->order() - 1;
    return inner_->order();
  }
  [[nodiscard]] SparseWeights build(const InterpolationSources& src, std::size_t m, const Real* tx) const override {
    SparseWeights sw = inner_->build(src, m, tx);
    switch (d_) {
      case Defect::unnormalised:
        for (Real& w : sw.weight) w *= 1.0 + 1e-9;
        break;
      case Defect::empty_row: {
        const std::size_t drop = sw.offset[1];
        sw.source.erase(sw.source.begin(), sw.source.begin() + static_cast<std::ptrdiff_t>(drop));
        sw.weight.erase(sw.weight.begin(), sw.weight.begin() + static_cast<std::ptrdiff_t>(drop));
        for (std::size_t& o : sw.offset) o = o > drop ? o - drop : 0;
        break;
      }
      case Defect::bad_index:
        sw.source.back() = src.n;
        break;
      case Defect::falls_back:
        sw.fallbacks = 1;
        break;
      default:
        break;
    }
    return sw;
  }

 private:
  std::shared_ptr<Interpolator> inner_;
  Defect d_;
};

std::vector<std::string> failed_checks(const Interpolator& interp) {
  const auto kernel = load<Kernel>("wendland-c2");
  std::vector<std::string> out;
  for (const auto& r : pelton::check_interpolator(interp, *kernel, "broken"))
    if (!r.passed) out.push_back(r.check);
  return out;
}

using Defect = Broken::Defect;

TEST(InterpolatorChecks, ReproductionFailsWhenShepardClaimsLinear) {
  EXPECT_EQ(failed_checks(Broken(load<Interpolator>("shepard"), Defect::claims_higher_order)),
            (std::vector<std::string>{"reproduces-order-1-1d", "reproduces-order-1-2d"}));
}

TEST(InterpolatorChecks, NextOrderFailsWhenQuadraticMlsClaimsLinear) {
  EXPECT_EQ(failed_checks(Broken(load<Interpolator>("mls", "order = 2"), Defect::claims_lower_order)),
            (std::vector<std::string>{"next-order-error-1d", "next-order-error-2d"}));
}

TEST(InterpolatorChecks, PartitionOfUnityFailsOnWeightsOffByOnePartPerBillion) {
  const auto failed = failed_checks(Broken(load<Interpolator>("mls"), Defect::unnormalised));
  EXPECT_EQ(failed, (std::vector<std::string>{"partition-of-unity-1d", "reproduces-order-1-1d",
                                              "partition-of-unity-2d", "reproduces-order-1-2d"}));
}

TEST(InterpolatorChecks, StructureFailsOnAnEmptyRowOrAnOutOfRangeSource) {
  EXPECT_EQ(failed_checks(Broken(load<Interpolator>("shepard"), Defect::empty_row)),
            std::vector<std::string>{"weights-structure-1d"});
  EXPECT_EQ(failed_checks(Broken(load<Interpolator>("shepard"), Defect::bad_index)),
            std::vector<std::string>{"weights-structure-1d"});
}

TEST(InterpolatorChecks, NoFallbackFailsWhenATargetFellBack) {
  EXPECT_EQ(failed_checks(Broken(load<Interpolator>("mls"), Defect::falls_back)),
            (std::vector<std::string>{"no-fallback-1d", "no-fallback-2d"}));
}

// ---------------------------------------------------------------------------------------

TEST(Mls, SchemaDefaultsAreLinearWithRcondOneInTenToTheEight) {
  const auto p = pelton::test::defaults("mls");
  EXPECT_EQ(p.integer("order"), 1);
  EXPECT_EQ(p.real("rcond"), 1e-8);
  EXPECT_EQ(load<Interpolator>("mls")->order(), 1);
  EXPECT_EQ(load<Interpolator>("mls", "order = 2")->order(), 2);
  EXPECT_EQ(load<Interpolator>("shepard")->order(), 0);
  EXPECT_THROW(load<Interpolator>("mls", "order = 3"), pelton::SceneError);
}

TEST(Mls, QuadraticReproducesSecondDegreeFieldsWhereLinearDoesNotIn1D2D3D) {
  const auto kernel = load<Kernel>("wendland-c2");
  const auto linear = load<Interpolator>("mls");
  const auto quadratic = load<Interpolator>("mls", "order = 2");
  struct Case {
    int dim, per_axis;
    const char* field;
    Real (*f)(const Real*);
  };
  const std::vector<Case> cases{
      {1, 100, "x^2", [](const Real* p) { return p[0] * p[0]; }},
      {2, 30, "x^2", [](const Real* p) { return p[0] * p[0]; }},
      {2, 30, "x y", [](const Real* p) { return p[0] * p[1]; }},
      {2, 30, "y^2 - 2 x y + x", [](const Real* p) { return p[1] * p[1] - 2 * p[0] * p[1] + p[0]; }},
      {3, 12, "x z", [](const Real* p) { return p[0] * p[2]; }},
      {3, 12, "z^2 + y", [](const Real* p) { return p[2] * p[2] + p[1]; }},
  };
  for (const auto& c : cases) {
    const Cloud cloud = jittered(*kernel, c.dim, c.per_axis, 40, 1.6, 42 + static_cast<std::uint64_t>(c.dim));
    const auto sw1 = linear->build(cloud.sources(), cloud.m(), cloud.tx.data());
    const auto sw2 = quadratic->build(cloud.sources(), cloud.m(), cloud.tx.data());
    const Real e1 = max_error(sw1, cloud, c.f), e2 = max_error(sw2, cloud, c.f);
    std::cout << fmt::format("  {}D {:<16} linear MLS error {:.3e}, quadratic {:.3e} (fallbacks {} / {})\n", c.dim,
                             c.field, e1, e2, sw1.fallbacks, sw2.fallbacks);
    EXPECT_GT(e1, 1e-6) << c.dim << "D " << c.field;
    EXPECT_LT(e2, 1e-10) << c.dim << "D " << c.field;
    EXPECT_EQ(sw1.fallbacks + sw2.fallbacks, 0u);
    EXPECT_LT(max_row_sum_error(sw2), 1e-12);
  }
}

TEST(Mls, FallsBackToShepardOnCollinearSourcesIn2DAndCountsIt) {
  const auto kernel = load<Kernel>("cubic-spline");
  Cloud c;
  c.dim = 2;
  c.kernel = kernel.get();
  Rng rng(7);
  for (int j = 0; j < 40; ++j) {
    const Real s = (j + 0.5 * rng.uniform()) / 40.0;  // unevenly spaced along the line
    c.add_source({s, 0.2 + 0.5 * s}, 1.0 / 40, 0.05);
  }
  for (int t = 0; t < 10; ++t) {
    const Real s = 0.3 + 0.04 * t;
    c.tx.push_back(s);
    c.tx.push_back(0.2 + 0.5 * s + (t % 2 ? 0.01 : 0.0));  // on and just off the line
  }
  for (const char* keys : {"", "order = 2"}) {
    const auto mls = load<Interpolator>("mls", keys);
    const auto sw = mls->build(c.sources(), c.m(), c.tx.data());
    const auto shepard = load<Interpolator>("shepard")->build(c.sources(), c.m(), c.tx.data());
    EXPECT_EQ(sw.fallbacks, c.m()) << keys;
    EXPECT_LT(max_row_sum_error(sw), 1e-12);
    ASSERT_EQ(sw.source, shepard.source);
    for (std::size_t k = 0; k < sw.weight.size(); ++k) EXPECT_NEAR(sw.weight[k], shepard.weight[k], 1e-15);
  }
}

TEST(Mls, FallsBackWhenTooFewSourcesAreInReachOnOneSide) {
  // 1D sources at 0, 0.1, ..., 1 with reach 2h = 0.2: the target at 1.15 sees only the
  // last source (too few for linear), the target at 1.05 sees two (too few for quadratic).
  const auto kernel = load<Kernel>("cubic-spline");
  Cloud c;
  c.kernel = kernel.get();
  for (int j = 0; j <= 10; ++j) c.add_source({0.1 * j}, 0.1, 0.1);
  c.tx = {1.15, 1.05, 0.5};
  const auto sw1 = load<Interpolator>("mls")->build(c.sources(), c.m(), c.tx.data());
  const auto sw2 = load<Interpolator>("mls", "order = 2")->build(c.sources(), c.m(), c.tx.data());
  EXPECT_EQ(sw1.offset[1] - sw1.offset[0], 1u);
  EXPECT_EQ(sw2.offset[2] - sw2.offset[1], 2u);
  EXPECT_EQ(sw1.fallbacks, 1u);  // 1.15 only
  EXPECT_EQ(sw2.fallbacks, 2u);  // 1.15 and 1.05
  EXPECT_LT(max_row_sum_error(sw1), 1e-12);
  EXPECT_LT(max_row_sum_error(sw2), 1e-12);
  // A one-sided cloud with enough sources is not degenerate: linear MLS extrapolates
  // linear fields exactly there (1.05 sees 1.0 and 0.9) and does not fall back.
  const Real e = max_error(sw1, c, [](const Real* p) { return 3 * p[0] - 1; });
  std::vector<Real> f(c.n()), out(c.m());
  for (std::size_t j = 0; j < c.n(); ++j) f[j] = 3 * c.x[j] - 1;
  sw1.apply(f.data(), out.data());
  EXPECT_NEAR(out[1], 3 * 1.05 - 1, 1e-12);
  EXPECT_NEAR(out[2], 3 * 0.5 - 1, 1e-12);
  EXPECT_GT(e, 0.1);  // the fallen-back target (Shepard from one source) is not exact
}

TEST(Mls, RcondParameterDecidesWhenANearlyCollinearCloudFallsBack) {
  // Sources on a line with perpendicular jitter of 1e-3 h: M is nearly singular.
  const auto kernel = load<Kernel>("wendland-c2");
  Cloud c;
  c.dim = 2;
  c.kernel = kernel.get();
  Rng rng(11);
  for (int j = 0; j < 60; ++j) {
    const Real s = j / 60.0;
    c.add_source({s, 0.5 + 5e-5 * (rng.uniform() - 0.5)}, 1.0 / 60, 0.05);
  }
  c.tx = {0.4, 0.5, 0.5, 0.5, 0.6, 0.5};
  const auto strict = load<Interpolator>("mls", "rcond = 1e-4")->build(c.sources(), c.m(), c.tx.data());
  const auto lax = load<Interpolator>("mls", "rcond = 0.0")->build(c.sources(), c.m(), c.tx.data());
  const auto dflt = load<Interpolator>("mls")->build(c.sources(), c.m(), c.tx.data());
  std::cout << fmt::format("  fallbacks with rcond 1e-4: {}, 1e-8 (default): {}, 0: {}\n", strict.fallbacks,
                           dflt.fallbacks, lax.fallbacks);
  EXPECT_EQ(strict.fallbacks, c.m());
  EXPECT_EQ(lax.fallbacks, 0u);
  EXPECT_LT(max_row_sum_error(lax), 1e-6);
}

TEST(Mls, LinearMatchesTheNumericsClosedFormIn1D) {
  // f(x) = (m2 s0 - m1 s1) / (m0 m2 - m1^2), m_k = sum w W (x_j - x)^k, s_k = sum w W (x_j - x)^k f_j.
  const auto kernel = load<Kernel>("cubic-spline");
  Cloud c = jittered(*kernel, 1, 50, 30, 1.3, 99);
  Rng rng(5);
  std::vector<Real> f(c.n()), out(c.m());
  for (Real& v : f) v = rng.uniform();
  const auto sw = load<Interpolator>("mls")->build(c.sources(), c.m(), c.tx.data());
  sw.apply(f.data(), out.data());
  Real worst = 0;
  for (std::size_t t = 0; t < c.m(); ++t) {
    Real m0 = 0, m1 = 0, m2 = 0, s0 = 0, s1 = 0;
    for (std::size_t j = 0; j < c.n(); ++j) {
      const Real d = c.x[j] - c.tx[t];
      const Real a = c.volume[j] * kernel->value(1, c.h[j], std::abs(d));
      m0 += a, m1 += a * d, m2 += a * d * d, s0 += a * f[j], s1 += a * d * f[j];
    }
    worst = std::max(worst, std::abs(out[t] - (m2 * s0 - m1 * s1) / (m0 * m2 - m1 * m1)));
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(Shepard, WeightsAreTheNormalisedKernelWeightsOfTheSourcesInReach) {
  const auto kernel = load<Kernel>("quintic-spline");
  Cloud c = jittered(*kernel, 2, 20, 15, 1.1, 3);
  const auto sw = load<Interpolator>("shepard")->build(c.sources(), c.m(), c.tx.data());
  std::size_t rows_checked = 0;
  for (std::size_t t = 0; t < c.m(); ++t) {
    Real sum = 0;
    std::vector<Real> a(c.n());
    std::size_t in_reach = 0;
    for (std::size_t j = 0; j < c.n(); ++j) {
      const Real r = std::hypot(c.x[2 * j] - c.tx[2 * t], c.x[2 * j + 1] - c.tx[2 * t + 1]);
      a[j] = c.volume[j] * kernel->value(2, c.h[j], r);
      sum += a[j];
      in_reach += a[j] > 0;
    }
    ASSERT_EQ(sw.offset[t + 1] - sw.offset[t], in_reach);
    for (std::size_t k = sw.offset[t]; k < sw.offset[t + 1]; ++k)
      EXPECT_NEAR(sw.weight[k], a[sw.source[k]] / sum, 1e-15);
    ++rows_checked;
  }
  EXPECT_EQ(rows_checked, c.m());
}

TEST(Interpolators, GiveAnEmptyRowWhereNoSourceIsInReachAndIgnoreZeroVolumes) {
  const auto kernel = load<Kernel>("wendland-c2");
  Cloud c;
  c.kernel = kernel.get();
  for (int j = 0; j < 20; ++j) c.add_source({0.05 * j}, j == 10 ? 0.0 : 0.05, 0.05);
  c.tx = {0.5, 5.0, -0.2};
  for (const char* keys : {"", "order = 2"}) {
    for (const char* name : {"shepard", "mls"}) {
      if (std::string(name) == "shepard" && *keys) continue;
      const auto sw = load<Interpolator>(name, keys)->build(c.sources(), c.m(), c.tx.data());
      ASSERT_EQ(sw.targets(), 3u);
      EXPECT_GT(sw.offset[1], 0u) << name;
      EXPECT_EQ(sw.offset[2], sw.offset[1]) << name << ": target 5.0 has no source in reach";
      EXPECT_EQ(sw.offset[3], sw.offset[2]) << name << ": target -0.2 has no source in reach";
      for (std::size_t k = 0; k < sw.source.size(); ++k) EXPECT_NE(sw.source[k], 10u) << name;
    }
  }
}

TEST(Interpolators, BuildCostGrowsLinearlyNotWithSourcesTimesTargets) {
  // 4e5 sources, 4e4 targets: an all-pairs search would be 1.6e10 distance tests.
  const auto kernel = load<Kernel>("cubic-spline");
  const int n = 400000, m = 40000;
  Cloud c;
  c.kernel = kernel.get();
  c.x.resize(n);
  c.volume.assign(n, 1.0 / n);
  c.h.assign(n, 1.5 / n);
  Rng rng(1);
  for (int j = 0; j < n; ++j) c.x[static_cast<std::size_t>(j)] = (j + 0.5 + 0.6 * (rng.uniform() - 0.5)) / n;
  for (int t = 0; t < m; ++t) c.tx.push_back(0.01 + 0.98 * rng.uniform());
  for (const char* name : {"shepard", "mls"}) {
    const auto interp = load<Interpolator>(name);
    const auto t0 = std::chrono::steady_clock::now();
    const auto sw = interp->build(c.sources(), c.m(), c.tx.data());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << fmt::format("  {} build, n = {}, m = {}: {:.3f} s, {:.1f} weights per target\n", name, n, m, s,
                             static_cast<double>(sw.weight.size()) / m);
    EXPECT_LT(s, 3.0) << name;
    EXPECT_EQ(sw.targets(), static_cast<std::size_t>(m));
  }
}

}  // namespace
