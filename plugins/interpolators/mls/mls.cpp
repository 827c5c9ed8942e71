#include "mls.hpp"

#include <Eigen/Eigenvalues>
#include <stdexcept>
#include <string>
#include <vector>

#include "pelton/layer/cell_grid.hpp"

namespace pelton::interpolators {
namespace {

/// Monomial basis of degree <= Order in D dimensions: 1, d_a, then d_a d_b (a <= b).
template <int D, int Order>
struct Basis {
  static constexpr int size = Order == 1 ? D + 1 : (D + 1) * (D + 2) / 2;
  using Vector = Eigen::Matrix<Real, size, 1>;
  static Vector eval(const Real* d) {
    Vector p;
    p[0] = 1.0;
    for (int a = 0; a < D; ++a) p[1 + a] = d[a];
    if constexpr (Order == 2) {
      int k = D + 1;
      for (int a = 0; a < D; ++a)
        for (int b = a; b < D; ++b) p[k++] = d[a] * d[b];
    }
    return p;
  }
};

template <int D, int Order>
SparseWeights build_mls(const InterpolationSources& src, std::size_t m, const Real* tx, Real rcond) {
  // f(x) = a_0 = e_0 . M^-1 sum_j w_j W_j p_j f_j: docs/theory.md §7.5.
  using B = Basis<D, Order>;
  using Matrix = Eigen::Matrix<Real, B::size, B::size>;
  // The sources in reach of a target: the core's reach search (pelton/layer/cell_grid.hpp).
  if (src.kernel == nullptr) throw std::invalid_argument("interpolator: no kernel given");
  const Real support = src.kernel->support();
  std::vector<Real> reach(src.n);
  for (std::size_t j = 0; j < src.n; ++j) reach[j] = support * src.h[j];
  const layer::ReachGrid<D> grid = [&] {
    try {
      return layer::ReachGrid<D>(src.x, src.n, reach.data());
    } catch (const std::invalid_argument&) {
      throw std::invalid_argument("interpolator: non-finite source position");
    }
  }();
  SparseWeights out;
  out.offset.reserve(m + 1);
  std::vector<std::size_t> nb;
  std::vector<Real> a;      // w_j W_j
  std::vector<Real> delta;  // (x_j - x), later scaled by h
  for (std::size_t t = 0; t < m; ++t) {
    const Real* x = &tx[t * D];
    nb.clear();
    a.clear();
    delta.clear();
    Real sum = 0, h_sum = 0;
    grid.for_each_in_reach(x, [&](std::size_t j, Real r) {
      Real w = 0;
      src.kernel->evaluate(D, src.h[j], 1, &r, &w, nullptr);
      const Real aj = src.volume[j] * w;
      if (aj > 0) {
        nb.push_back(j);
        a.push_back(aj);
        for (int d = 0; d < D; ++d) delta.push_back(src.x[j * D + d] - x[d]);
        sum += aj;
        h_sum += src.h[j];
      }
    });
    if (sum <= 0) {
      out.offset.push_back(out.source.size());
      continue;
    }
    // Scaling by h keeps M of order 1 whatever the units, so that rcond means the same
    // thing for every scene.
    const Real inv_h = static_cast<Real>(nb.size()) / h_sum;
    for (Real& d : delta) d *= inv_h;

    bool solved = false;
    if (nb.size() >= static_cast<std::size_t>(B::size)) {
      Matrix M = Matrix::Zero();
      for (std::size_t k = 0; k < nb.size(); ++k) {
        const typename B::Vector p = B::eval(&delta[k * D]);
        M.noalias() += a[k] * (p * p.transpose());
      }
      const Eigen::SelfAdjointEigenSolver<Matrix> eig(M);
      const auto& lambda = eig.eigenvalues();  // ascending
      if (eig.info() == Eigen::Success && lambda[B::size - 1] > 0 &&
          lambda[0] > rcond * lambda[B::size - 1]) {
        // c = M^-1 e_0, so that f(x) = a_0 = sum_j (w_j W_j c . p_j) f_j.
        const typename B::Vector c =
            eig.eigenvectors() * (eig.eigenvectors().row(0).transpose().cwiseQuotient(lambda));
        for (std::size_t k = 0; k < nb.size(); ++k) {
          out.source.push_back(nb[k]);
          out.weight.push_back(a[k] * c.dot(B::eval(&delta[k * D])));
        }
        solved = true;
      }
    }
    if (!solved) {
      ++out.fallbacks;
      for (std::size_t k = 0; k < nb.size(); ++k) {
        out.source.push_back(nb[k]);
        out.weight.push_back(a[k] / sum);
      }
    }
    out.offset.push_back(out.source.size());
  }
  return out;
}

template <int D>
SparseWeights build_dim(int order, const InterpolationSources& src, std::size_t m, const Real* tx,
                        Real rcond) {
  return order == 1 ? build_mls<D, 1>(src, m, tx, rcond) : build_mls<D, 2>(src, m, tx, rcond);
}

}  // namespace

Mls::Mls(int order, Real rcond) : order_(order), rcond_(rcond) {
  if (order != 1 && order != 2) throw std::invalid_argument("mls: order must be 1 or 2, got " + std::to_string(order));
  if (!(rcond >= 0 && rcond < 1)) throw std::invalid_argument("mls: rcond must be in [0, 1)");
}

SparseWeights Mls::build(const InterpolationSources& src, std::size_t m, const Real* tx) const {
  switch (src.dim) {
    case 1: return build_dim<1>(order_, src, m, tx, rcond_);
    case 2: return build_dim<2>(order_, src, m, tx, rcond_);
    case 3: return build_dim<3>(order_, src, m, tx, rcond_);
    default: throw std::invalid_argument("mls: dimension must be 1, 2 or 3");
  }
}

}  // namespace pelton::interpolators
