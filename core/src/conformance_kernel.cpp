// Kernel contract (conformance.hpp). Every check measures and reports its numbers; none is
// a formality, and tests/kernels proves each one can fail on a broken kernel.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "pelton/conformance.hpp"

namespace pelton {
namespace {

constexpr Real kNormTol = 1e-6;        // |integral - 1|
constexpr Real kDerivTol = 1e-5;       // max |dW/dr - FD| / max |dW/dr|
constexpr Real kMomentTol = 5e-3;      // |M1 - 1| on the uniform lattice
constexpr std::array<Real, 2> kH{1.0, 0.37};  // two h: catches a wrong h^d scaling

Real sphere_measure(int dim, Real r) {
  switch (dim) {
    case 1: return 2.0;
    case 2: return 2.0 * std::numbers::pi * r;
    default: return 4.0 * std::numbers::pi * r * r;
  }
}

/// Integral of W over R^dim: composite 5-point Gauss-Legendre on [0, support h] in r.
Real integrate(const Kernel& k, int dim, Real h) {
  static constexpr std::array<Real, 5> node{-0.9061798459386640, -0.5384693101056831, 0.0,
                                            0.5384693101056831, 0.9061798459386640};
  static constexpr std::array<Real, 5> weight{0.2369268850561891, 0.4786286704993665,
                                              0.5688888888888889, 0.4786286704993665,
                                              0.2369268850561891};
  constexpr int panels = 4096;
  const Real R = k.support() * h;
  const Real len = R / panels;
  std::array<Real, 5> r{}, w{};
  Real sum = 0;
  for (int p = 0; p < panels; ++p) {
    const Real mid = (p + 0.5) * len;
    for (int g = 0; g < 5; ++g) r[g] = mid + 0.5 * len * node[g];
    k.evaluate(dim, h, r.size(), r.data(), w.data(), nullptr);
    for (int g = 0; g < 5; ++g) sum += weight[g] * 0.5 * len * w[g] * sphere_measure(dim, r[g]);
  }
  return sum;
}

/// Points in (0, support h), offset so that none falls on a knot at integer q.
std::vector<Real> samples(Real R, int n) {
  std::vector<Real> r(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) r[static_cast<std::size_t>(i)] = (i + 0.5) / n * R;
  return r;
}

}  // namespace

Real lattice_first_moment(const Kernel& kernel, Real h_over_dx) {
  // dx = 1, particle i at 0, neighbours at +-j: (x_j - x_i) dW/dx_i = -r dW/dr for both.
  const Real h = h_over_dx;
  const auto J = static_cast<int>(std::ceil(kernel.support() * h)) + 1;
  Real m1 = 0;
  for (int j = 1; j <= J; ++j) {
    const auto r = static_cast<Real>(j);
    m1 -= 2.0 * r * kernel.derivative(1, h, r);
  }
  return m1;
}

std::vector<CheckResult> check_kernel(const Kernel& kernel, const std::string& name,
                                      Real h_over_dx) {
  std::vector<CheckResult> out;
  const Real S = kernel.support();
  {
    CheckResult c{"support", std::isfinite(S) && S > 0 && S <= 100,
                  fmt::format("{}: support = {} h (must be finite, in (0, 100])", name, S)};
    out.push_back(c);
    if (!c.passed) return out;
  }

  for (int dim = 1; dim <= 3; ++dim) {
    // Normalisation.
    {
      std::array<Real, kH.size()> integral{};
      Real worst = 0;
      for (std::size_t i = 0; i < kH.size(); ++i) {
        integral[i] = integrate(kernel, dim, kH[i]);
        worst = std::max(worst, std::abs(integral[i] - 1.0));
      }
      out.push_back({fmt::format("normalisation-{}d", dim), worst <= kNormTol,
                     fmt::format("integral = {:.10f} (h = {}), {:.10f} (h = {}); |err| = {:.2e}, tol {:.0e}",
                                 integral[0], kH[0], integral[1], kH[1], worst, kNormTol)});
    }
    // Derivative against central differences; also the batched call against single outputs.
    {
      Real worst = 0, batch_diff = 0;
      for (const Real h : kH) {
        const auto r = samples(S * h, 997);
        std::vector<Real> w(r.size()), dw(r.size()), w_only(r.size()), dw_only(r.size());
        kernel.evaluate(dim, h, r.size(), r.data(), w.data(), dw.data());
        kernel.evaluate(dim, h, r.size(), r.data(), w_only.data(), nullptr);
        kernel.evaluate(dim, h, r.size(), r.data(), nullptr, dw_only.data());
        const Real eps = 1e-6 * h;
        Real scale = 0, err = 0;
        for (std::size_t i = 0; i < r.size(); ++i) {
          const Real fd = (kernel.value(dim, h, r[i] + eps) - kernel.value(dim, h, r[i] - eps)) / (2 * eps);
          scale = std::max(scale, std::abs(dw[i]));
          err = std::max(err, std::abs(dw[i] - fd));
          batch_diff = std::max({batch_diff, std::abs(w[i] - w_only[i]), std::abs(dw[i] - dw_only[i])});
        }
        worst = std::max(worst, scale > 0 ? err / scale : err);
      }
      out.push_back({fmt::format("derivative-{}d", dim), worst <= kDerivTol && batch_diff == 0,
                     fmt::format("max |dW/dr - central FD| / max |dW/dr| = {:.2e}, tol {:.0e}; "
                                 "batched vs single-output difference {:.1e}",
                                 worst, kDerivTol, batch_diff)});
    }
    // Non-negative, positive at the centre, monotone non-increasing inside the support.
    {
      const Real h = 1.0;
      const auto r = samples(S * h, 4001);
      std::vector<Real> w(r.size()), dw(r.size());
      kernel.evaluate(dim, h, r.size(), r.data(), w.data(), dw.data());
      const Real w0 = kernel.value(dim, h, 0.0);
      const Real wmin = *std::min_element(w.begin(), w.end());
      out.push_back({fmt::format("non-negative-{}d", dim), wmin >= 0 && w0 > 0,
                     fmt::format("W(0) = {:.6g}, min W on [0, {} h) = {:.3e}", w0, S, wmin)});
      Real rise = std::max<Real>(0, w[0] - w0), dw_max = -INFINITY, dw_scale = 0;
      for (std::size_t i = 0; i < r.size(); ++i) {
        if (i > 0) rise = std::max(rise, w[i] - w[i - 1]);
        dw_max = std::max(dw_max, dw[i]);
        dw_scale = std::max(dw_scale, std::abs(dw[i]));
      }
      const bool mono = rise <= 1e-14 * w0 && dw_max <= 1e-14 * dw_scale;
      out.push_back({fmt::format("monotone-{}d", dim), mono,
                     fmt::format("largest increase of W between samples {:.2e} (W(0) = {:.3g}), "
                                 "max dW/dr = {:.2e} (must be <= 0)",
                                 rise, w0, dw_max)});
    }
    // Compact support. Clearly outside the support W and dW/dr must be exactly 0; at
    // r = support * h itself q = r / h may round just below the support, so there they
    // only have to be negligible (1e-12 of the peak values).
    {
      Real at_edge = 0, outside = 0;
      for (const Real h : kH) {
        const Real R = S * h;
        const std::array<Real, 6> r{R, std::nextafter(R, INFINITY), 1.001 * R, 1.5 * R, 2.0 * R, 10.0 * R};
        std::array<Real, 6> w{}, dw{};
        kernel.evaluate(dim, h, r.size(), r.data(), w.data(), dw.data());
        const auto inside = samples(R, 997);
        std::vector<Real> wi(inside.size()), dwi(inside.size());
        kernel.evaluate(dim, h, inside.size(), inside.data(), wi.data(), dwi.data());
        Real wmax = kernel.value(dim, h, 0.0), dwmax = 0;
        for (std::size_t i = 0; i < inside.size(); ++i) {
          wmax = std::max(wmax, std::abs(wi[i]));
          dwmax = std::max(dwmax, std::abs(dwi[i]));
        }
        for (std::size_t i = 0; i < 2; ++i)
          at_edge = std::max({at_edge, std::abs(w[i]) / wmax, dwmax > 0 ? std::abs(dw[i]) / dwmax : std::abs(dw[i])});
        for (std::size_t i = 2; i < r.size(); ++i) outside = std::max({outside, std::abs(w[i]), std::abs(dw[i])});
      }
      out.push_back({fmt::format("compact-support-{}d", dim), outside == 0 && at_edge <= 1e-12,
                     fmt::format("max |W|, |dW/dr| beyond {} h: {:.3e} (must be 0); at r = {} h, relative to "
                                 "the peak: {:.3e} (tol 1e-12)",
                                 S, outside, S, at_edge)});
    }
  }

  if (h_over_dx > 0) {
    const Real m1 = lattice_first_moment(kernel, h_over_dx);
    out.push_back({"lattice-first-moment", std::abs(m1 - 1.0) <= kMomentTol,
                   fmt::format("M1 = {:.6f} on a uniform 1D lattice at h/dx = {} (|M1 - 1| = {:.2e}, tol {:.0e})",
                               m1, h_over_dx, std::abs(m1 - 1.0), kMomentTol)});
  }
  return out;
}

}  // namespace pelton
