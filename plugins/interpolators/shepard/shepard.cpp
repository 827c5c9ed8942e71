#include "shepard.hpp"

#include <stdexcept>
#include <vector>

#include "pelton/layer/cell_grid.hpp"

namespace pelton::interpolators {
namespace {

// Shepard: weights w_j W_j / sum_k w_k W_k, docs/theory.md §7.5. The sources in reach of a
// target come from the core's reach search (pelton/layer/cell_grid.hpp), cell by cell.
template <int D>
SparseWeights build_shepard(const InterpolationSources& src, std::size_t m, const Real* tx) {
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
  std::vector<Real> a;
  for (std::size_t t = 0; t < m; ++t) {
    nb.clear();
    a.clear();
    Real sum = 0;
    grid.for_each_in_reach(&tx[t * D], [&](std::size_t j, Real r) {
      Real w = 0;
      src.kernel->evaluate(D, src.h[j], 1, &r, &w, nullptr);
      const Real aj = src.volume[j] * w;
      // Zero-volume sources act on nobody. (The coupling passes the particles' whole
      // volumes, so a particle covered by FV cells still feeds the ghost values.)
      if (aj > 0) {
        nb.push_back(j);
        a.push_back(aj);
        sum += aj;
      }
    });
    if (sum > 0) {
      for (std::size_t k = 0; k < nb.size(); ++k) {
        out.source.push_back(nb[k]);
        out.weight.push_back(a[k] / sum);
      }
    }
    out.offset.push_back(out.source.size());
  }
  return out;
}

}  // namespace

SparseWeights Shepard::build(const InterpolationSources& src, std::size_t m, const Real* tx) const {
  switch (src.dim) {
    case 1: return build_shepard<1>(src, m, tx);
    case 2: return build_shepard<2>(src, m, tx);
    case 3: return build_shepard<3>(src, m, tx);
    default: throw std::invalid_argument("interpolator: dimension must be 1, 2 or 3");
  }
}

}  // namespace pelton::interpolators
