// Interpolator contract (conformance.hpp) on deterministically jittered clouds in 1D and
// 2D with variable volumes and smoothing lengths.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "pelton/conformance.hpp"

namespace pelton {
namespace {

constexpr Real kSumTol = 1e-12;       // |sum_k w_k - 1|
constexpr Real kReproTol = 1e-10;     // polynomials up to order()
constexpr Real kNextOrderMin = 1e-9;  // the next degree must visibly not be reproduced
constexpr int kMaxOrder = 4;

/// splitmix64: the same sequence on every platform (std distributions are not portable).
class Jitter {
 public:
  explicit Jitter(std::uint64_t seed) : s_(seed) {}
  Real uniform() {  // [0, 1)
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<Real>(z >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t s_;
};

struct Cloud {
  int dim = 1;
  std::vector<Real> x, volume, h, tx;
  [[nodiscard]] std::size_t n() const { return volume.size(); }
  [[nodiscard]] std::size_t m() const { return tx.size() / static_cast<std::size_t>(dim); }
};

/// Lattice of spacing dx on [0, 1]^dim, each point moved by up to +-0.3 dx per axis;
/// volumes dx^dim (+-10 %), reach support * h = 3.2 dx (+-10 %). Targets jittered in
/// [0.15, 0.85]^dim, where every source neighbourhood is complete.
Cloud make_cloud(int dim, int per_axis, int targets, Real support, std::uint64_t seed) {
  Jitter rng(seed);
  Cloud c;
  c.dim = dim;
  const Real dx = 1.0 / per_axis;
  const Real vol = std::pow(dx, dim);
  const int ny = dim >= 2 ? per_axis : 1;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < per_axis; ++i) {
      c.x.push_back((i + 0.5 + 0.6 * (rng.uniform() - 0.5)) * dx);
      if (dim >= 2) c.x.push_back((j + 0.5 + 0.6 * (rng.uniform() - 0.5)) * dx);
      c.volume.push_back(vol * (1.0 + 0.2 * (rng.uniform() - 0.5)));
      c.h.push_back(3.2 * dx / support * (1.0 + 0.2 * (rng.uniform() - 0.5)));
    }
  for (int t = 0; t < targets; ++t)
    for (int d = 0; d < dim; ++d) c.tx.push_back(0.15 + 0.7 * rng.uniform());
  return c;
}

/// Monomials (x - 0.37)^a (y - 0.61)^b of total degree `degree`, evaluated at point p.
std::vector<std::pair<int, int>> monomials(int dim, int degree) {
  std::vector<std::pair<int, int>> out;
  if (dim == 1) return {{degree, 0}};
  for (int a = degree; a >= 0; --a) out.emplace_back(a, degree - a);
  return out;
}
Real monomial(const Real* p, int dim, std::pair<int, int> ab) {
  Real v = std::pow(p[0] - 0.37, ab.first);
  if (dim >= 2) v *= std::pow(p[1] - 0.61, ab.second);
  return v;
}

/// Max over targets and monomials of the given degree of |interpolated - exact|.
Real degree_error(const SparseWeights& sw, const Cloud& c, int degree) {
  const int dim = c.dim;
  std::vector<Real> f(c.n()), out(c.m());
  Real worst = 0;
  for (const auto& ab : monomials(dim, degree)) {
    for (std::size_t j = 0; j < c.n(); ++j) f[j] = monomial(&c.x[j * dim], dim, ab);
    sw.apply(f.data(), out.data());
    for (std::size_t t = 0; t < c.m(); ++t)
      worst = std::max(worst, std::abs(out[t] - monomial(&c.tx[t * dim], dim, ab)));
  }
  return worst;
}

}  // namespace

std::vector<CheckResult> check_interpolator(const Interpolator& interp, const Kernel& kernel,
                                            const std::string& name) {
  std::vector<CheckResult> out;
  const int order = interp.order();
  {
    CheckResult c{"order", order >= 0 && order <= kMaxOrder,
                  fmt::format("{} claims order {} (must be in 0..{})", name, order, kMaxOrder)};
    out.push_back(c);
    if (!c.passed) return out;
  }
  for (int dim = 1; dim <= 2; ++dim) {
    const Cloud c = dim == 1 ? make_cloud(1, 80, 61, kernel.support(), 0x5eed0001ULL)
                             : make_cloud(2, 24, 50, kernel.support(), 0x5eed0002ULL);
    InterpolationSources src;
    src.dim = dim;
    src.n = c.n();
    src.x = c.x.data();
    src.volume = c.volume.data();
    src.h = c.h.data();
    src.kernel = &kernel;
    const SparseWeights sw = interp.build(src, c.m(), c.tx.data());

    // Structure first: apply() on malformed rows would read out of bounds.
    {
      bool ok = sw.offset.size() == c.m() + 1 && sw.offset.front() == 0 &&
                sw.offset.back() == sw.source.size() && sw.source.size() == sw.weight.size();
      for (std::size_t t = 0; ok && t + 1 < sw.offset.size(); ++t) ok = sw.offset[t] <= sw.offset[t + 1];
      for (std::size_t k = 0; ok && k < sw.source.size(); ++k) ok = sw.source[k] < c.n();
      std::size_t empty = 0;
      for (std::size_t t = 0; ok && t < c.m(); ++t) empty += sw.offset[t] == sw.offset[t + 1];
      const bool passed = ok && empty == 0;
      out.push_back({fmt::format("weights-structure-{}d", dim), passed,
                     fmt::format("{} targets, {} sources, {} weights ({:.1f} per target), "
                                 "{} empty rows, {} fallbacks; CSR {}",
                                 c.m(), c.n(), sw.weight.size(),
                                 static_cast<Real>(sw.weight.size()) / static_cast<Real>(c.m()), empty,
                                 sw.fallbacks, ok ? "well formed" : "MALFORMED")});
      // Malformed or empty rows make the remaining checks meaningless (or unsafe).
      if (!passed) return out;
    }
    {
      Real worst = 0;
      for (std::size_t t = 0; t < c.m(); ++t) {
        Real s = 0;
        for (std::size_t k = sw.offset[t]; k < sw.offset[t + 1]; ++k) s += sw.weight[k];
        worst = std::max(worst, std::abs(s - 1.0));
      }
      out.push_back({fmt::format("partition-of-unity-{}d", dim), worst <= kSumTol,
                     fmt::format("max |sum of weights - 1| = {:.2e}, tol {:.0e}", worst, kSumTol)});
    }
    {
      std::string errs;
      Real worst = 0;
      for (int k = 0; k <= order; ++k) {
        const Real e = degree_error(sw, c, k);
        worst = std::max(worst, e);
        errs += fmt::format("{}degree {}: {:.2e}", k ? ", " : "", k, e);
      }
      out.push_back({fmt::format("reproduces-order-{}-{}d", order, dim), worst <= kReproTol,
                     fmt::format("max error on monomials ({}), tol {:.0e}", errs, kReproTol)});
    }
    {
      const Real e = degree_error(sw, c, order + 1);
      out.push_back({fmt::format("next-order-error-{}d", dim), e >= kNextOrderMin,
                     fmt::format("max error on degree-{} monomials {:.2e} (must be >= {:.0e}: the "
                                 "claimed order is tight and the cloud is not trivial)",
                                 order + 1, e, kNextOrderMin)});
    }
    out.push_back({fmt::format("no-fallback-{}d", dim), sw.fallbacks == 0,
                   fmt::format("{} of {} targets fell back to a lower order on a well-spread cloud",
                               sw.fallbacks, c.m())});
  }
  return out;
}

}  // namespace pelton
