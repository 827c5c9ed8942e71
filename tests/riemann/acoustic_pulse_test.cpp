// The linear-acoustics reference of a Gaussian pressure pulse (AcousticPulse, docs/theory.md
// §9.5) and the Taylor-Green vortex (TaylorGreen, §9.6): the 2D Hankel quadrature against
// 30-digit values, the initial pulse, energy conservation and the PDE residual in 1D, 2D and
// 3D, and the steadiness of the 2D vortex.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "pelton/exact.hpp"

namespace {

using pelton::AcousticPulse;
using pelton::Real;

// (r, tau, P, U) of the 2D pulse, from tests/riemann/acoustic_pulse_values.py (mpmath, 30
// digits): the Hankel integrals with mpmath's Bessel functions, checked there against an
// independent form without Bessel functions (J0, J1 as angle integrals, the q integral in
// closed form with Dawson's function), which agrees to 1e-28 or better. Entries at r = 12,
// tau <= 3 are 0 to the 30-digit working precision (the true values are below 1e-30).
struct PulseValue {
  Real r, tau, P, U;
};
constexpr PulseValue kPulse2d[] = {
    {0, 0, 1.0, 0.0},
    {0, 0.5, 0.57556361649797770407, 0.0},
    {0, 1, -0.076159013825536838273, 0.0},
    {0, 3, -0.069626183663349724056, 0.0},
    {0, 8, -0.0080031793208542067079, 0.0},
    {0, 20, -0.0012547170561468778798, 0.0},
    {0.3, 0, 0.91393118527122818675, 0.0},
    {0.3, 0.5, 0.5555455533860112304, 0.19832932275443448793},
    {0.3, 1, -0.030167500409095334095, 0.13632402969319649924},
    {0.3, 3, -0.071658554075402860986, -0.0094614243014566247914},
    {0.3, 8, -0.008021097567227117071, -0.00030827152447228156671},
    {0.3, 20, -0.0012551443967259521092, -0.000018898409698053920422},
    {1, 0, 0.3678794411714423216, 0.0},
    {1, 0.5, 0.35446358191791343678, 0.30968692250737507328},
    {1, 1, 0.22364313890228452427, 0.34522237362123595373},
    {1, 3, -0.094492334197471019602, -0.039998911673391267555},
    {1, 8, -0.008206236734940557721, -0.0010517170370288007365},
    {1, 20, -0.0012594790173364015567, -0.000063212805507946527558},
    {2.5, 0, 0.0019304541362277092422, 0.0},
    {2.5, 0.5, 0.0082807572685714863274, 0.0085256076415465855734},
    {2.5, 1, 0.041192814281702607859, 0.043650105309823531784},
    {2.5, 3, 0.00028955306568756170566, 0.04768609193370325598},
    {2.5, 8, -0.0094363372886508764626, -0.0030315051662570126546},
    {2.5, 20, -0.0012849837098432329302, -0.00016124049697732209949},
    {5, 0, 1.3887943864964020595e-11, 0.0},
    {5, 0.5, 7.6169192988273812345e-10, 7.6993475659051430612e-10},
    {5, 1, 5.0365013077716310451e-8, 5.098171047928510067e-8},
    {5, 3, 0.0058401395287006267241, 0.0059772461499471315478},
    {5, 8, -0.018658717250821900766, -0.012243815818631644411},
    {5, 20, -0.0013835428955077222059, -0.00034728363328447536033},
    {12, 0, 0.0, 0.0},
    {12, 0.5, 0.0, 0.0},
    {12, 1, 0.0, 0.0},
    {12, 3, 0.0, 0.0},
    {12, 8, 3.2567955395991083263e-8, 3.2734671204281098466e-8},
    {12, 20, -0.0024769169739416015777, -0.0014950837016735959118},
};

TEST(AcousticPulse, TwoDimensionalQuadratureMatchesThirtyDigitValues) {
  Real worst = 0;
  for (const PulseValue& v : kPulse2d) {
    const auto pr = AcousticPulse::profile(2, v.r, v.tau);
    EXPECT_NEAR(pr.P, v.P, 2e-15) << "r = " << v.r << ", tau = " << v.tau;
    EXPECT_NEAR(pr.U, v.U, 2e-15) << "r = " << v.r << ", tau = " << v.tau;
    if (v.r > 0) {
      EXPECT_NEAR(pr.U_over_r * v.r, pr.U, 1e-15 * (1.0 + std::abs(pr.U)));
    }
    worst = std::max({worst, std::abs(pr.P - v.P), std::abs(pr.U - v.U)});
  }
  std::printf("largest error of the 2D quadrature against the 30-digit values: %.3g (in units of the amplitude)\n",
              worst);
}

TEST(AcousticPulse, CentreOfTheTwoDimensionalPulseIsOneMinusTwoTauDawson) {
  // P(0, tau) = 1 - 2 tau F(tau), F Dawson's function: F(1) = 0.538079506912768419136,
  // F(2) = 0.301340388923791966035, F(5) = 0.102134074424276835439 (mpmath).
  const std::array<std::pair<Real, Real>, 3> dawson{{{1.0, 0.538079506912768419136},
                                                     {2.0, 0.301340388923791966035},
                                                     {5.0, 0.102134074424276835439}}};
  for (const auto& [tau, F] : dawson) {
    const auto pr = AcousticPulse::profile(2, 0.0, tau);
    EXPECT_NEAR(pr.P, 1.0 - 2.0 * tau * F, 1e-15) << tau;
    EXPECT_EQ(pr.U, 0.0);
    // U / r at the centre: the limit of J1(2qr) / r = q.
    const auto near = AcousticPulse::profile(2, 1e-7, tau);
    EXPECT_NEAR(near.U_over_r, pr.U_over_r, 1e-12 * (1.0 + std::abs(pr.U_over_r)));
  }
}

TEST(AcousticPulse, EqualsTheInitialPulseAtTimeZeroInEveryDimension) {
  for (int dim = 1; dim <= 3; ++dim) {
    Real worst = 0;
    for (Real r = 0; r <= 8.0; r += 0.01) {
      const auto pr = AcousticPulse::profile(dim, r, 0.0);
      const Real exact = std::exp(-r * r);
      worst = std::max(worst, std::abs(pr.P - exact));
      // Relative to the local value where it is not below the round-off of the sum.
      if (r <= 2.0) {
        EXPECT_NEAR(pr.P, exact, 1e-10 * exact) << dim << "D, r = " << r;
      }
      EXPECT_EQ(pr.U, 0.0) << dim << "D, r = " << r;
    }
    EXPECT_LT(worst, 1e-10) << dim << "D: largest error relative to the amplitude";
    std::printf("%dD: largest |P(r, 0) - exp(-r^2)| = %.3g\n", dim, worst);
  }
}

/// int_0^R f(r) r^(dim-1) dr by composite 16-point Gauss-Legendre (panels of at most 0.25:
/// the profiles oscillate at most at 12 / width in r, the Gaussian bounds their spectrum).
template <class F>
Real radial_integral(int dim, Real R, F f) {
  static constexpr std::array<Real, 8> x{0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                                         0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                                         0.9445750230732326, 0.9894009349916499};
  static constexpr std::array<Real, 8> w{0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                                         0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                                         0.0622535239386479, 0.0271524594117541};
  const int panels = static_cast<int>(std::ceil(R / 0.25));
  const Real h = R / panels;
  Real sum = 0;
  for (int i = 0; i < panels; ++i) {
    const Real mid = (i + 0.5) * h;
    for (std::size_t k = 0; k < x.size(); ++k)
      for (const Real side : {-1.0, 1.0}) {
        const Real r = mid + side * 0.5 * h * x[k];
        sum += w[k] * f(r) * std::pow(r, dim - 1);
      }
  }
  return 0.5 * h * sum;
}

TEST(AcousticPulse, ConservesTheAcousticEnergyInEveryDimension) {
  // E = int (p'^2 / (2 rho0 c0^2) + rho0 |v|^2 / 2) dV, in units of A^2 / (rho0 c0^2) and
  // widths: int (P^2 + U^2) r^(dim-1) dr is constant (1D: over the whole line).
  for (int dim = 1; dim <= 3; ++dim) {
    const auto energy = [dim](Real tau) {
      const auto f = [&](Real r) {
        const auto pr = AcousticPulse::profile(dim, r, tau);
        return pr.P * pr.P + pr.U * pr.U;
      };
      const Real R = tau + 9.0;
      return dim == 1 ? 2.0 * radial_integral(1, R, f) : radial_integral(dim, R, f);
    };
    const Real e0 = energy(0.0);
    const Real exact = dim == 1 ? std::sqrt(std::numbers::pi / 2.0)
                       : dim == 2 ? 0.25
                                  : 0.25 * std::sqrt(std::numbers::pi / 8.0);
    EXPECT_NEAR(e0, exact, 1e-13 * exact) << dim << "D";
    Real worst = 0;
    for (const Real tau : {0.3, 1.0, 2.5, 6.0, 15.0}) {
      const Real e = energy(tau);
      EXPECT_NEAR(e, e0, 1e-13 * e0) << dim << "D, tau = " << tau;
      worst = std::max(worst, std::abs(e / exact - 1.0));
    }
    std::printf("%dD: acoustic energy conserved to %.2g (relative) up to tau = 15\n", dim, worst);
  }
}

TEST(AcousticPulse, SatisfiesTheLinearAcousticEquations) {
  // U_tau + P_r = 0 and P_tau + U_r + (dim - 1) U / r = 0 (dimensionless), by fourth-order
  // central differences of step 1e-3 (truncation ~1e-13, round-off ~1e-13; measured 4e-12).
  const Real h = 1e-3;
  const auto d = [h](auto f, Real x) {
    return (f(x - 2 * h) - 8 * f(x - h) + 8 * f(x + h) - f(x + 2 * h)) / (12 * h);
  };
  Real worst = 0;
  for (int dim = 1; dim <= 3; ++dim) {
    for (const Real r : {0.4, 1.0, 2.2, 4.5}) {
      for (const Real tau : {0.3, 1.1, 3.0, 6.5}) {
        const auto pr = AcousticPulse::profile(dim, r, tau);
        const Real P_r = d([&](Real x) { return AcousticPulse::profile(dim, x, tau).P; }, r);
        const Real U_r = d([&](Real x) { return AcousticPulse::profile(dim, x, tau).U; }, r);
        const Real P_t = d([&](Real s) { return AcousticPulse::profile(dim, r, s).P; }, tau);
        const Real U_t = d([&](Real s) { return AcousticPulse::profile(dim, r, s).U; }, tau);
        EXPECT_NEAR(U_t + P_r, 0.0, 1e-10) << dim << "D, r = " << r << ", tau = " << tau;
        EXPECT_NEAR(P_t + U_r + (dim - 1) * pr.U / r, 0.0, 1e-10) << dim << "D, r = " << r << ", tau = " << tau;
        worst = std::max({worst, std::abs(U_t + P_r), std::abs(P_t + U_r + (dim - 1) * pr.U / r)});
      }
    }
  }
  std::printf("largest residual of the linear acoustic equations (fourth-order differences): %.2g\n", worst);
}

TEST(AcousticPulse, ThreeDimensionalCentreAndSmallRadiiAreWellConditioned) {
  // P(0, tau) = (1 - 2 tau^2) exp(-tau^2) (= g'(tau)), and the series branch near r = 0
  // continues the direct formula.
  for (const Real tau : {0.0, 0.5, 1.0, 3.0}) {
    const auto c = AcousticPulse::profile(3, 0.0, tau);
    EXPECT_NEAR(c.P, (1 - 2 * tau * tau) * std::exp(-tau * tau), 1e-15);
    EXPECT_EQ(c.U, 0.0);
  }
  for (const Real tau : {0.5, 2.0}) {
    const Real r_switch = 0.5 / tau;  // a = 2 r tau = 1, exactly
    const auto below = AcousticPulse::profile(3, std::nextafter(r_switch, 0.0), tau);
    const auto above = AcousticPulse::profile(3, r_switch, tau);
    EXPECT_NEAR(below.P, above.P, 1e-15);
    EXPECT_NEAR(below.U, above.U, 1e-15);
    EXPECT_NEAR(below.U_over_r, above.U_over_r, 1e-14);
  }
}

TEST(AcousticPulse, SampleGivesDensityAndRadialVelocityInSIUnits) {
  const pelton::Tait eos{1000.0, 1450.0, 7.0};
  const Real A = 1e5, width = 0.05;
  const AcousticPulse pulse(eos, 2, A, width, {0.5, 0.25, 0.0});
  const Real x[2] = {0.5 + 0.03, 0.25 + 0.04};  // r = 0.05 = one width
  Real p = 0, rho = 0, v[2] = {0, 0};
  pulse.sample(x, 0.0, p, rho, v);
  EXPECT_NEAR(p, A * std::exp(-1.0), 1e-10 * A);
  EXPECT_DOUBLE_EQ(rho, 1000.0 + p / (1450.0 * 1450.0));
  EXPECT_EQ(v[0], 0.0);
  EXPECT_EQ(v[1], 0.0);
  const Real t = 2.0 * width / 1450.0;  // tau = 2
  pulse.sample(x, t, p, rho, v);
  const auto pr = AcousticPulse::profile(2, 1.0, 2.0);
  EXPECT_NEAR(p, A * pr.P, 1e-12 * A);
  const Real ur = A / (1000.0 * 1450.0) * pr.U;
  EXPECT_NEAR(v[0], ur * 0.6, 1e-14);
  EXPECT_NEAR(v[1], ur * 0.8, 1e-14);
}

TEST(AcousticPulse, TwoDimensionalTableIsAsAccurateAsTheQuadrature) {
  Real worst = 0;
  for (const Real tau : {0.0, 0.7, 3.0, 20.0}) {
    for (const Real r_max : {3.0, 12.0, 40.0}) {
      const auto t0 = std::chrono::steady_clock::now();
      const AcousticPulse::Table table(tau, r_max);
      const double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (int i = 0; i <= 251; ++i) {
        const Real r = r_max * i / 251.0;
        const auto direct = AcousticPulse::profile(2, r, tau);
        const auto tab = table(r);
        worst = std::max({worst, std::abs(tab.P - direct.P), std::abs(tab.U - direct.U)});
        EXPECT_NEAR(tab.P, direct.P, 1e-13) << "tau " << tau << " r " << r;
        EXPECT_NEAR(tab.U, direct.U, 1e-13) << "tau " << tau << " r " << r;
        EXPECT_NEAR(tab.U_over_r, direct.U_over_r, 1e-13 * (1.0 + std::abs(direct.U_over_r)))
            << "tau " << tau << " r " << r;
      }
      if (tau == 20.0 && r_max == 40.0)
        std::printf("2D table, tau = 20 on [0, 40] widths: degree %zu, built in %.3f s\n", table.degree(), build);
    }
  }
  std::printf("largest |table - quadrature| of P and U: %.3g (in units of the amplitude)\n", worst);
}

TEST(AcousticPulse, SampleTabulatesEachNewTimeAndAgreesWithTheQuadrature) {
  const pelton::Tait eos{1000.0, 1450.0, 7.0};
  const Real A = 1e4, width = 0.04;
  const AcousticPulse tabulated(eos, 2, A, width, {0.0, 0.0, 0.0}, 1.5);
  const AcousticPulse direct(eos, 2, A, width, {0.0, 0.0, 0.0});
  for (const Real t : {0.0, 2e-4, 5e-4}) {
    for (int i = 0; i < 50; ++i) {
      const Real x[2] = {0.02 * i, -0.013 * i};
      Real pa = 0, ra = 0, va[2], pb = 0, rb = 0, vb[2];
      tabulated.sample(x, t, pa, ra, va);
      direct.sample(x, t, pb, rb, vb);
      EXPECT_NEAR(pa, pb, 1e-13 * A);
      EXPECT_NEAR(va[0], vb[0], 1e-13 * A / (1000.0 * 1450.0));
      EXPECT_NEAR(va[1], vb[1], 1e-13 * A / (1000.0 * 1450.0));
    }
  }
}

TEST(TaylorGreen, TwoDimensionalVortexIsDivergenceFreeAndSteadyForIncompressibleEuler) {
  // div v = 0 and (v . grad) v + grad p / rho_b = 0, by central differences.
  const pelton::Tait eos{1000.0, 1450.0, 7.0};
  const Real U = 1.0, L = 1.0;
  const pelton::TaylorGreen tg(eos, 2, U, L, 1000.0, {0.0, 0.0, 0.0});
  const Real h = 1e-4;
  const auto at = [&](Real x, Real y, Real& p, Real* v) {
    const Real pos[2] = {x, y};
    Real rho = 0;
    tg.sample(pos, p, rho, v);
  };
  for (const Real x : {0.1, 0.37, 0.8})
    for (const Real y : {0.05, 0.5, 0.71}) {
      Real p, v[2], pxp, pxm, pyp, pym, vxp[2], vxm[2], vyp[2], vym[2];
      at(x, y, p, v);
      at(x + h, y, pxp, vxp);
      at(x - h, y, pxm, vxm);
      at(x, y + h, pyp, vyp);
      at(x, y - h, pym, vym);
      const Real div = (vxp[0] - vxm[0] + vyp[1] - vym[1]) / (2 * h);
      EXPECT_NEAR(div, 0.0, 1e-7);
      for (int c = 0; c < 2; ++c) {
        const Real conv = v[0] * (vxp[c] - vxm[c]) / (2 * h) + v[1] * (vyp[c] - vym[c]) / (2 * h);
        const Real grad = (c == 0 ? pxp - pxm : pyp - pym) / (2 * h) / 1000.0;
        EXPECT_NEAR(conv + grad, 0.0, 1e-6) << x << " " << y << " component " << c;
      }
      // The density is the Tait density of the pressure (p_b = p(rho_b) = 0 here).
      Real rho = 0;
      const Real pos[2] = {x, y};
      tg.sample(pos, p, rho, v);
      EXPECT_NEAR(eos.pressure(rho), p, 1e-6 * (1.0 + std::abs(p)));
    }
}

TEST(TaylorGreen, ThreeDimensionalFieldIsTheClassicInitialCondition) {
  const pelton::Tait eos{1000.0, 1450.0, 7.0};
  const pelton::TaylorGreen tg(eos, 3, 2.0, 2.0, 1000.0, {-1.0, -1.0, -1.0});
  const Real x[3] = {-1.0 + 0.25, -1.0 + 0.5, -1.0 + 0.0};  // kx = pi/4, ky = pi/2, kz = 0
  Real p = 0, rho = 0, v[3];
  tg.sample(x, p, rho, v);
  EXPECT_NEAR(v[0], 2.0 * std::sin(std::numbers::pi / 4) * std::cos(std::numbers::pi / 2), 1e-15);
  EXPECT_NEAR(v[1], -2.0 * std::cos(std::numbers::pi / 4), 1e-15);
  EXPECT_EQ(v[2], 0.0);
  EXPECT_NEAR(p, 1000.0 * 4.0 / 16.0 * (std::cos(std::numbers::pi / 2) + std::cos(std::numbers::pi)) * 3.0, 1e-9);
}

}  // namespace
