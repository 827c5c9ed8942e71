#pragma once
// Scattered-data interpolation from particles to arbitrary target points (FV ghost
// cells), split as in preCICE into compute (geometry changed) and apply (data changed):
// build() returns sparse weights; the core applies them to any field every step.
#include <cstddef>
#include <vector>

#include "pelton/kernel.hpp"
#include "pelton/params.hpp"
#include "pelton/types.hpp"

namespace pelton {

/// Compressed sparse rows: value at target t = sum_{k in [offset[t], offset[t+1])}
/// weight[k] * source_field[source[k]].
struct SparseWeights {
  std::vector<std::size_t> offset{0};
  std::vector<std::size_t> source;
  std::vector<Real> weight;
  std::size_t fallbacks = 0;  ///< targets where a lower-order formula had to be used

  [[nodiscard]] std::size_t targets() const { return offset.size() - 1; }
  /// out[t] = sum_k w_k f[src_k]; f may be dim-strided with `stride` components, component c.
  void apply(const Real* f, Real* out, std::size_t stride = 1, std::size_t c = 0) const {
    for (std::size_t t = 0; t + 1 < offset.size(); ++t) {
      Real acc = 0;
      for (std::size_t k = offset[t]; k < offset[t + 1]; ++k) acc += weight[k] * f[source[k] * stride + c];
      out[t] = acc;
    }
  }
};

/// Source points: n particles with dim-strided positions, volumes and smoothing lengths.
struct InterpolationSources {
  int dim = 1;
  std::size_t n = 0;
  const Real* x = nullptr;       ///< n * dim
  const Real* volume = nullptr;  ///< n
  const Real* h = nullptr;       ///< n
  const Kernel* kernel = nullptr;
};

class Interpolator {
 public:
  static constexpr Category category = Category::interpolator;
  virtual ~Interpolator() = default;
  /// Polynomial degree reproduced exactly (0: constants, 1: linear, 2: quadratic).
  [[nodiscard]] virtual int order() const = 0;
  /// Weights for the m targets at dim-strided positions tx. A target with no source in
  /// reach gets an empty row; the caller must treat that as an error.
  [[nodiscard]] virtual SparseWeights build(const InterpolationSources& src, std::size_t m,
                                            const Real* tx) const = 0;
};

}  // namespace pelton
