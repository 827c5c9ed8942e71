#pragma once
// Smoothing kernel interface. W(r, h) = sigma_d / h^d f(r/h), radially symmetric.
// docs/theory.md §8.1.
//
// Kernels are evaluated in batches when the neighbour list is built (SPHinXsys-style):
// the pair loops of the solvers read stored W and dW/dr and never call the kernel.
#include <cstddef>
#include <string>

#include "pelton/params.hpp"
#include "pelton/types.hpp"

namespace pelton {

class Kernel {
 public:
  static constexpr Category category = Category::kernel;
  virtual ~Kernel() = default;
  /// Support radius in units of h (W = 0 for r >= support() * h).
  [[nodiscard]] virtual Real support() const = 0;
  /// For n distances r[k] >= 0: w[k] = W(r, h), dwdr[k] = dW/dr (<= 0), in dimension dim.
  /// Either output may be null when not wanted.
  virtual void evaluate(int dim, Real h, std::size_t n, const Real* r, Real* w,
                        Real* dwdr) const = 0;

  /// Convenience pointwise calls (not for hot loops).
  [[nodiscard]] Real value(int dim, Real h, Real r) const {
    Real w = 0;
    evaluate(dim, h, 1, &r, &w, nullptr);
    return w;
  }
  [[nodiscard]] Real derivative(int dim, Real h, Real r) const {
    Real dw = 0;
    evaluate(dim, h, 1, &r, nullptr, &dw);
    return dw;
  }
};

/// CRTP adaptor: write `Real f(Real q, int dim)`, `Real dfdq(Real q, int dim)`, `Real sigma(int dim)` and
/// `static constexpr Real radius`; get the batched evaluation.
template <class Derived>
class RadialKernel : public Kernel {
 public:
  [[nodiscard]] Real support() const final { return Derived::radius; }
  void evaluate(int dim, Real h, std::size_t n, const Real* r, Real* w,
                Real* dwdr) const final {
    const auto& k = static_cast<const Derived&>(*this);
    Real hd = h;
    for (int d = 1; d < dim; ++d) hd *= h;
    const Real norm = k.sigma(dim) / hd;
    const Real inv_h = 1.0 / h;
    for (std::size_t i = 0; i < n; ++i) {
      const Real q = r[i] * inv_h;
      if (w) w[i] = q < Derived::radius ? norm * k.f(q, dim) : 0.0;
      if (dwdr) dwdr[i] = q < Derived::radius ? norm * inv_h * k.dfdq(q, dim) : 0.0;
    }
  }
};

}  // namespace pelton
