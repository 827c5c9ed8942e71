// Kernel plugins (splines, wendland) against the kernel contract, docs/theory.md §2.6
// and §8, and the conformance checks themselves against broken kernels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "load_kernel.hpp"
#include "pelton/conformance.hpp"

namespace {

using pelton::CheckResult;
using pelton::Kernel;
using pelton::Real;

const std::vector<std::string> kKernels{"cubic-spline", "quintic-spline", "wendland-c2", "wendland-c4"};

const CheckResult* find(const std::vector<CheckResult>& results, const std::string& check) {
  for (const auto& r : results)
    if (r.check == check) return &r;
  return nullptr;
}

class EveryKernel : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryKernel, PassesEveryConformanceCheckAtItsSchemaDefault) {
  const auto k = pelton::test::load_kernel(GetParam());
  ASSERT_TRUE(k.kernel);
  const auto results = pelton::check_kernel(*k.kernel, GetParam(), k.default_h_over_dx);
  // support + 5 checks x 3 dimensions + lattice moment
  EXPECT_EQ(results.size(), 1u + 15u + 1u);
  for (const auto& r : results) {
    std::cout << "  " << (r.passed ? "PASS " : "FAIL ") << GetParam() << " " << r.check << ": " << r.detail << "\n";
    EXPECT_TRUE(r.passed) << r.check << ": " << r.detail;
  }
  ASSERT_NE(find(results, "lattice-first-moment"), nullptr);
}

TEST_P(EveryKernel, SchemaDeclaresHOverDxInOneToFourWithDocumentedFirstMoment) {
  const auto k = pelton::test::load_kernel(GetParam());
  ASSERT_NE(k.h_over_dx, nullptr);
  EXPECT_EQ(k.h_over_dx->type, pelton::ParamType::real);
  ASSERT_TRUE(k.h_over_dx->min && k.h_over_dx->max);
  EXPECT_EQ(*k.h_over_dx->min, 1.0);
  EXPECT_EQ(*k.h_over_dx->max, 4.0);
  EXPECT_GE(k.default_h_over_dx, 1.0);
  EXPECT_LE(k.default_h_over_dx, 4.0);
  // The doc states M1 at the default; the number written there must be the measured one.
  const Real m1 = pelton::lattice_first_moment(*k.kernel, k.default_h_over_dx);
  const auto at = k.h_over_dx->doc.find("M1 = ");
  ASSERT_NE(at, std::string::npos) << k.h_over_dx->doc;
  EXPECT_NEAR(std::stod(k.h_over_dx->doc.substr(at + 5)), m1, 1e-5) << k.h_over_dx->doc;
}

// The default must be the best h/dx on a 0.01 grid of the practical range [1, 2]:
// M1 != 1 scales every wave speed by M1 (docs/theory.md §2.6).
TEST_P(EveryKernel, DefaultHOverDxGivesFirstMomentClosestToOneOnPracticalRange) {
  const auto k = pelton::test::load_kernel(GetParam());
  const Real at_default = std::abs(pelton::lattice_first_moment(*k.kernel, k.default_h_over_dx) - 1.0);
  Real best = INFINITY, best_h = 0;
  for (int i = 0; i <= 100; ++i) {
    const Real h = 1.0 + 0.01 * i;
    const Real dev = std::abs(pelton::lattice_first_moment(*k.kernel, h) - 1.0);
    if (dev < best) best = dev, best_h = h;
  }
  std::cout << fmt::format("  {}: default h/dx = {}, |M1 - 1| = {:.2e}; best on grid {} ({:.2e})\n",
                           GetParam(), k.default_h_over_dx, at_default, best_h, best);
  EXPECT_LE(at_default, best + 1e-12);
  EXPECT_LE(at_default, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Kernels, EveryKernel, ::testing::ValuesIn(kKernels),
                         [](const auto& tp) {
                           std::string s = tp.param;
                           for (char& c : s)
                             if (c == '-') c = '_';
                           return s;
                         });

TEST(LatticeFirstMoment, MatchesNumericsTableForCubicAndWendlandC2) {
  struct Row {
    const char* kernel;
    Real h_over_dx, m1;
  };
  const std::vector<Row> table{{"cubic-spline", 1.2, 1.0224},  {"cubic-spline", 1.5, 0.98765},
                               {"cubic-spline", 2.0, 1.000},   {"wendland-c2", 1.2, 0.9796},
                               {"wendland-c2", 1.3, 1.0100},   {"wendland-c2", 2.0, 0.9961}};
  for (const auto& row : table) {
    const auto k = pelton::test::load_kernel(row.kernel);
    const Real m1 = pelton::lattice_first_moment(*k.kernel, row.h_over_dx);
    EXPECT_NEAR(m1, row.m1, 1e-4) << row.kernel << " at h/dx = " << row.h_over_dx;
  }
  std::cout << "  M1 on a uniform 1D lattice\n  kernel          h/dx=1.2  1.3       1.5       2.0\n";
  for (const auto& name : kKernels) {
    const auto k = pelton::test::load_kernel(name);
    std::string line = fmt::format("  {:<15}", name);
    for (const Real h : {1.2, 1.3, 1.5, 2.0}) line += fmt::format(" {:.6f}", pelton::lattice_first_moment(*k.kernel, h));
    std::cout << line << "\n";
  }
}

TEST(LatticeFirstMoment, CheckFailsAtAnHOverDxWithTwoPercentMomentError) {
  const auto k = pelton::test::load_kernel("cubic-spline");
  const auto results = pelton::check_kernel(*k.kernel, "cubic-spline", 1.2);
  const CheckResult* m1 = find(results, "lattice-first-moment");
  ASSERT_NE(m1, nullptr);
  EXPECT_FALSE(m1->passed) << m1->detail;
  EXPECT_NE(m1->detail.find("1.022"), std::string::npos) << m1->detail;
  // Without a lattice ratio the check is not run.
  EXPECT_EQ(find(pelton::check_kernel(*k.kernel, "cubic-spline"), "lattice-first-moment"), nullptr);
}

TEST(KernelValues, MatchTheClosedFormsOfNumericsSection7) {
  // Centre values sigma_d f(0) / h^d at h = 0.5 and one point per piece.
  const Real pi = std::numbers::pi, h = 0.5;
  struct Case {
    const char* kernel;
    int dim;
    Real q, expected;  // W(q h, h) * h^dim
  };
  const std::vector<Case> cases{
      {"cubic-spline", 1, 0.0, 2.0 / 3.0},
      {"cubic-spline", 2, 0.5, 10.0 / (7 * pi) * (1 - 1.5 * 0.25 + 0.75 * 0.125)},
      {"cubic-spline", 3, 1.5, 1.0 / pi * 0.25 * 0.125},
      {"quintic-spline", 1, 0.0, (243.0 - 6 * 32 + 15) / 120.0},
      {"quintic-spline", 3, 2.5, std::pow(0.5, 5) / (120 * pi)},
      {"quintic-spline", 2, 1.5, 7.0 / (478 * pi) * (std::pow(1.5, 5) - 6 * std::pow(0.5, 5))},
      {"wendland-c2", 1, 1.0, 5.0 / 8.0 * 0.125 * 2.5},
      {"wendland-c2", 3, 1.0, 21.0 / (16 * pi) * 0.0625 * 3.0},
      {"wendland-c4", 1, 1.0, 0.75 * std::pow(0.5, 5) * 5.5},
      {"wendland-c4", 2, 1.0, 9.0 / (4 * pi) * std::pow(0.5, 6) * (35.0 / 12 + 4)},
  };
  for (const auto& c : cases) {
    const auto k = pelton::test::load_kernel(c.kernel);
    const Real w = k.kernel->value(c.dim, h, c.q * h) * std::pow(h, c.dim);
    EXPECT_NEAR(w, c.expected, 1e-14) << c.kernel << " " << c.dim << "D at q = " << c.q;
  }
}

// ---------------------------------------------------------------------------------------
// Broken kernels: each conformance check must be able to fail.

/// Cubic spline with overridable defects.
struct Defects {
  Real sigma3 = 1.0 / std::numbers::pi;
  Real dfdq_factor = 1.0;
  Real negative_lobe = 0.0;  ///< subtracted near the tail
  Real bump = 0.0;           ///< added around q = 0.8 (non-monotone)
};

class BrokenCubic final : public Kernel {
 public:
  explicit BrokenCubic(Defects d, Real tail = 0.0) : d_(d), tail_(tail) {}
  [[nodiscard]] Real support() const override { return 2.0; }
  void evaluate(int dim, Real h, std::size_t n, const Real* r, Real* w, Real* dwdr) const override {
    const Real sigma = dim == 1 ? 2.0 / 3.0 : dim == 2 ? 10.0 / (7 * std::numbers::pi) : d_.sigma3;
    const Real norm = sigma / std::pow(h, dim);
    for (std::size_t i = 0; i < n; ++i) {
      const Real q = r[i] / h;
      Real f = 0, df = 0;
      if (q < 1) {
        f = 1 - 1.5 * q * q + 0.75 * q * q * q;
        df = -3 * q + 2.25 * q * q;
      } else if (q < 2) {
        f = 0.25 * (2 - q) * (2 - q) * (2 - q);
        df = -0.75 * (2 - q) * (2 - q);
      }
      if (q > 1.8 && q < 2) f -= d_.negative_lobe;
      const Real b = std::exp(-std::pow((q - 0.8) / 0.05, 2));
      f += d_.bump * b;
      df += d_.bump * b * (-2 * (q - 0.8) / 0.0025);
      if (q >= 2) f = tail_;
      if (w) w[i] = norm * f;
      if (dwdr) dwdr[i] = norm / h * df * d_.dfdq_factor;
    }
  }

 private:
  Defects d_;
  Real tail_;
};

std::vector<std::string> failed_checks(const Kernel& k) {
  std::vector<std::string> out;
  for (const auto& r : pelton::check_kernel(k, "broken", 2.0))
    if (!r.passed) out.push_back(r.check);
  return out;
}

TEST(KernelChecks, PassOnTheUnbrokenReferenceImplementation) {
  EXPECT_TRUE(failed_checks(BrokenCubic({})).empty());
}

TEST(KernelChecks, NormalisationFailsWithTheMiscopied3DQuinticLikeConstantError) {
  Defects d;
  d.sigma3 = 1.0028 / std::numbers::pi;  // 0.28 % too large, like 3/(359 pi) for the quintic
  EXPECT_EQ(failed_checks(BrokenCubic(d)), std::vector<std::string>{"normalisation-3d"});
}

TEST(KernelChecks, DerivativeFailsWhenDWdrIsOffByOnePercent) {
  Defects d;
  d.dfdq_factor = 1.01;
  const auto failed = failed_checks(BrokenCubic(d));
  EXPECT_EQ(failed, (std::vector<std::string>{"derivative-1d", "derivative-2d", "derivative-3d",
                                              "lattice-first-moment"}));
}

TEST(KernelChecks, NonNegativeFailsOnANegativeLobe) {
  Defects d;
  d.negative_lobe = 1e-3;
  const auto failed = failed_checks(BrokenCubic(d));
  EXPECT_NE(std::find(failed.begin(), failed.end(), "non-negative-2d"), failed.end());
}

TEST(KernelChecks, MonotoneFailsOnABump) {
  Defects d;
  d.bump = 0.2;
  const auto failed = failed_checks(BrokenCubic(d));
  EXPECT_NE(std::find(failed.begin(), failed.end(), "monotone-1d"), failed.end());
}

TEST(KernelChecks, CompactSupportFailsOnANonZeroTail) {
  const auto failed = failed_checks(BrokenCubic({}, 1e-12));
  EXPECT_EQ(failed, (std::vector<std::string>{"compact-support-1d", "compact-support-2d", "compact-support-3d"}));
}

}  // namespace
