#pragma once
// Minimal 1D domains, kernel and interpolators for testing the coupling manager without
// the solver plugins. They implement the coupling hooks faithfully and have trivially
// checkable dynamics:
// - MockParticles: positions move with a prescribed speed, densities follow a prescribed
//   rate (e.g. the exact solution of an advection problem), velocities are fixed;
// - MockMesh: first-order upwind advection of rho with speed `a` > 0 on a uniform mesh,
//   its left ghost taken from the coupling (or transmissive at a global boundary).
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "pelton/coupling.hpp"
#include "pelton/domain.hpp"
#include "pelton/interpolator.hpp"
#include "pelton/kernel.hpp"

namespace pelton::testing {

/// 1D Wendland C2, support 2h: W = 5/(8h) (1 - q/2)^3 (1.5 q + 1).
class MockWendland final : public RadialKernel<MockWendland> {
 public:
  static constexpr Real radius = 2.0;
  [[nodiscard]] Real f(Real q, int) const {
    const Real a = 1 - 0.5 * q;
    return a * a * a * (1.5 * q + 1);
  }
  [[nodiscard]] Real dfdq(Real q, int) const {
    const Real a = 1 - 0.5 * q;
    return -3.0 * q * a * a;
  }
  [[nodiscard]] Real sigma(int) const { return 5.0 / 8.0; }
};

/// 1D linear MLS (docs/theory.md §7.5 closed form), brute force over all sources.
class MockMls1 final : public Interpolator {
 public:
  [[nodiscard]] int order() const override { return 1; }
  [[nodiscard]] SparseWeights build(const InterpolationSources& s, std::size_t m,
                                    const Real* tx) const override {
    SparseWeights out;
    for (std::size_t t = 0; t < m; ++t) {
      Real m0 = 0, m1 = 0, m2 = 0;
      std::vector<std::pair<std::size_t, Real>> a;
      for (std::size_t j = 0; j < s.n; ++j) {
        const Real d = s.x[j] - tx[t];
        const Real wj = s.volume[j] * s.kernel->value(1, s.h[j], std::abs(d));
        if (wj <= 0) continue;
        a.emplace_back(j, wj);
        m0 += wj, m1 += wj * d, m2 += wj * d * d;
      }
      const Real det = m0 * m2 - m1 * m1;
      for (auto [j, wj] : a) {
        const Real d = s.x[j] - tx[t];
        out.source.push_back(j);
        out.weight.push_back(wj * (m2 - m1 * d) / det);
      }
      out.offset.push_back(out.source.size());
    }
    return out;
  }
};

/// Shepard (reproduces constants only), brute force.
class MockShepard final : public Interpolator {
 public:
  [[nodiscard]] int order() const override { return 0; }
  [[nodiscard]] SparseWeights build(const InterpolationSources& s, std::size_t m,
                                    const Real* tx) const override {
    SparseWeights out;
    for (std::size_t t = 0; t < m; ++t) {
      const std::size_t first = out.source.size();
      Real sum = 0;
      for (std::size_t j = 0; j < s.n; ++j) {
        const Real wj = s.volume[j] * s.kernel->value(1, s.h[j], std::abs(s.x[j] - tx[t]));
        if (wj <= 0) continue;
        out.source.push_back(j);
        out.weight.push_back(wj);
        sum += wj;
      }
      for (std::size_t k = first; k < out.source.size(); ++k) out.weight[k] /= sum;
      out.offset.push_back(out.source.size());
    }
    return out;
  }
};

class MockParticles final : public Domain, public ParticleCoupling {
 public:
  /// n particles tiling [lo, hi] uniformly, h = h_over_dx * dx.
  MockParticles(std::size_t n, Real lo, Real hi, Real h_over_dx, Real rho, Real u)
      : n_(n), state_(4 * n), h_(n) {
    const Real dx = (hi - lo) / static_cast<Real>(n);
    for (std::size_t i = 0; i < n; ++i) {
      x()[i] = lo + (static_cast<Real>(i) + 0.5) * dx;
      w()[i] = dx;
      r()[i] = rho;
      v()[i] = u;
      h_[i] = h_over_dx * dx;
    }
  }

  // Prescribed dynamics.
  Real move_speed = 0;                           ///< dx/dt of every particle
  std::function<Real(Real x, Real t)> rho_rate;  ///< d rho / dt at (x, t); empty: 0
  Real dt_limit = 1.0;                           ///< stable_dt(cfl) = cfl * dt_limit

  // Recorded coupling calls.
  std::size_t overlap_calls = 0;
  Overlap last_overlap;

  std::span<Real> x() { return {state_.data(), n_}; }
  std::span<Real> w() { return {state_.data() + n_, n_}; }
  std::span<Real> r() { return {state_.data() + 2 * n_, n_}; }
  std::span<Real> v() { return {state_.data() + 3 * n_, n_}; }

  // Domain
  [[nodiscard]] std::string method() const override { return "sph"; }
  [[nodiscard]] std::size_t points() const override { return n_; }
  [[nodiscard]] std::span<Real> state() override { return state_; }
  void state_changed(Real) override {}
  [[nodiscard]] std::optional<Failure> rhs(Real t, std::span<Real> dudt) override {
    std::fill(dudt.begin(), dudt.end(), 0.0);
    for (std::size_t i = 0; i < n_; ++i) {
      dudt[i] = move_speed;
      if (rho_rate) dudt[2 * n_ + i] = rho_rate(state_[i], t);
    }
    return std::nullopt;
  }
  [[nodiscard]] Real stable_dt(Real cfl) const override { return cfl * dt_limit; }
  [[nodiscard]] Totals totals() const override {
    Totals t;
    for (std::size_t i = 0; i < n_; ++i) {
      t.mass += state_[2 * n_ + i] * state_[n_ + i];
      t.momentum[0] += state_[2 * n_ + i] * state_[n_ + i] * state_[3 * n_ + i];
    }
    return t;
  }
  [[nodiscard]] Samples samples() const override {
    Samples s;
    s.x.assign(state_.begin(), state_.begin() + static_cast<std::ptrdiff_t>(n_));
    s.weight.assign(state_.begin() + static_cast<std::ptrdiff_t>(n_), state_.begin() + static_cast<std::ptrdiff_t>(2 * n_));
    s.rho.assign(state_.begin() + static_cast<std::ptrdiff_t>(2 * n_), state_.begin() + static_cast<std::ptrdiff_t>(3 * n_));
    s.p.assign(n_, 0.0);
    s.v.assign(state_.begin() + static_cast<std::ptrdiff_t>(3 * n_), state_.end());
    return s;
  }
  [[nodiscard]] std::optional<Failure> check() const override { return std::nullopt; }
  [[nodiscard]] ParticleCoupling* particle_coupling() override { return this; }

  // ParticleCoupling
  [[nodiscard]] std::size_t count() const override { return n_; }
  [[nodiscard]] std::span<const Real> positions() const override { return {state_.data(), n_}; }
  [[nodiscard]] std::span<const Real> volumes() const override { return {state_.data() + n_, n_}; }
  [[nodiscard]] std::span<const Real> smoothing_lengths() const override { return h_; }
  [[nodiscard]] std::span<const Real> densities() const override { return {state_.data() + 2 * n_, n_}; }
  [[nodiscard]] std::span<const Real> velocities() const override { return {state_.data() + 3 * n_, n_}; }
  [[nodiscard]] const Kernel& kernel() const override { return kernel_; }
  void set_overlap(Overlap o) override {
    ++overlap_calls;
    last_overlap = std::move(o);
  }

 private:
  std::size_t n_;
  std::vector<Real> state_;  // x | w | rho | u
  std::vector<Real> h_;
  MockWendland kernel_;
};

class MockMesh final : public Domain, public MeshCoupling {
 public:
  /// `cells` uniform cells on [lo, hi] inside the global domain [glo, ghi]; two ghost
  /// layers on each side, coupled where the face is not a global boundary.
  MockMesh(Real lo, Real hi, std::size_t cells, Real glo, Real ghi, Real rho, Real u)
      : lo_(lo), hi_(hi), n_(cells), dx_((hi - lo) / static_cast<Real>(cells)), state_(2 * cells) {
    for (std::size_t l = 0; l < n_; ++l) {
      centres_.push_back(lo + (static_cast<Real>(l) + 0.5) * dx_);
      lower_.push_back(lo + static_cast<Real>(l) * dx_);
      upper_.push_back(lo + static_cast<Real>(l + 1) * dx_);
      state_[l] = rho;
      state_[n_ + l] = u;
    }
    upper_.back() = hi;
    volumes_.assign(n_, dx_);
    left_coupled_ = lo > glo;
    right_coupled_ = hi < ghi;
    // Order: left ghosts nearest first, then right ghosts nearest first.
    if (left_coupled_) ghosts_.insert(ghosts_.end(), {lo - 0.5 * dx_, lo - 1.5 * dx_});
    if (right_coupled_) ghosts_.insert(ghosts_.end(), {hi + 0.5 * dx_, hi + 1.5 * dx_});
  }

  Real a = 0;  ///< advection speed (> 0: information enters through the left face)

  struct GhostRecord {
    Real t;
    std::vector<Real> rho, v;
  };
  std::vector<GhostRecord> ghost_log;  ///< ghost values seen by each rhs call
  std::vector<Real> ghost_rho, ghost_v;

  [[nodiscard]] Real dx() const { return dx_; }
  std::span<Real> r() { return {state_.data(), n_}; }

  // Domain
  [[nodiscard]] std::string method() const override { return "fv"; }
  [[nodiscard]] std::size_t points() const override { return n_; }
  [[nodiscard]] std::span<Real> state() override { return state_; }
  void state_changed(Real) override {}
  [[nodiscard]] std::optional<Failure> rhs(Real t, std::span<Real> dudt) override {
    ghost_log.push_back({t, ghost_rho, ghost_v});
    std::fill(dudt.begin(), dudt.end(), 0.0);
    if (a == 0) return std::nullopt;
    const Real inflow = left_coupled_ ? ghost_rho.at(0) : state_[0];
    for (std::size_t l = 0; l < n_; ++l) {
      const Real left = l == 0 ? inflow : state_[l - 1];
      dudt[l] = -a * (state_[l] - left) / dx_;
    }
    return std::nullopt;
  }
  [[nodiscard]] Real stable_dt(Real cfl) const override {
    return a > 0 ? cfl * dx_ / a : 1.0;
  }
  [[nodiscard]] Totals totals() const override {
    Totals t;
    for (std::size_t l = 0; l < n_; ++l) {
      t.mass += state_[l] * dx_;
      t.momentum[0] += state_[l] * state_[n_ + l] * dx_;
    }
    return t;
  }
  [[nodiscard]] Samples samples() const override {
    Samples s;
    s.x = centres_;
    s.weight = volumes_;
    s.rho.assign(state_.begin(), state_.begin() + static_cast<std::ptrdiff_t>(n_));
    s.p.assign(n_, 0.0);
    s.v.assign(state_.begin() + static_cast<std::ptrdiff_t>(n_), state_.end());
    return s;
  }
  [[nodiscard]] std::optional<Failure> check() const override { return std::nullopt; }
  [[nodiscard]] MeshCoupling* mesh_coupling() override { return this; }

  // MeshCoupling
  [[nodiscard]] Box region() const override {
    Box b;
    b.lower[0] = lo_;
    b.upper[0] = hi_;
    return b;
  }
  [[nodiscard]] std::size_t count() const override { return n_; }
  [[nodiscard]] std::span<const Real> centres() const override { return centres_; }
  [[nodiscard]] std::span<const Real> volumes() const override { return volumes_; }
  [[nodiscard]] std::span<const Real> lower_faces() const override { return lower_; }
  [[nodiscard]] std::span<const Real> upper_faces() const override { return upper_; }
  [[nodiscard]] std::span<const Real> densities() const override { return {state_.data(), n_}; }
  [[nodiscard]] std::span<const Real> velocities() const override { return {state_.data() + n_, n_}; }
  [[nodiscard]] std::span<const Real> coupled_ghost_positions() const override { return ghosts_; }
  void set_ghost_values(std::span<const Real> rho, std::span<const Real> v) override {
    if (rho.size() != ghosts_.size() || v.size() != ghosts_.size())
      throw std::invalid_argument("MockMesh::set_ghost_values: wrong size");
    ghost_rho.assign(rho.begin(), rho.end());
    ghost_v.assign(v.begin(), v.end());
  }

 private:
  Real lo_, hi_;
  std::size_t n_;
  Real dx_;
  std::vector<Real> state_;  // rho | u
  std::vector<Real> centres_, volumes_, lower_, upper_, ghosts_;
  bool left_coupled_ = false, right_coupled_ = false;
};

}  // namespace pelton::testing
