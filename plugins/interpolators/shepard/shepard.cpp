#include "shepard.hpp"

#include <vector>

#include "source_grid.hpp"

namespace pelton::interpolators {

// Shepard: weights w_j W_j / sum_k w_k W_k, docs/theory.md §7.5.
SparseWeights Shepard::build(const InterpolationSources& src, std::size_t m, const Real* tx) const {
  const SourceGrid grid(src);
  const int dim = src.dim;
  SparseWeights out;
  out.offset.reserve(m + 1);
  std::vector<std::size_t> nb;
  std::vector<Real> a;
  for (std::size_t t = 0; t < m; ++t) {
    nb.clear();
    a.clear();
    Real sum = 0;
    grid.for_each_in_reach(&tx[t * dim], [&](std::size_t j, Real r) {
      Real w = 0;
      src.kernel->evaluate(dim, src.h[j], 1, &r, &w, nullptr);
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

}  // namespace pelton::interpolators
