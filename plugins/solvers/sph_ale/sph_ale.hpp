#pragma once
// SPH-ALE (Vila 1999) particle domain, docs/theory.md §2 and §7 (paper eqs 5, 10).
//
// State vector (combined linearly by the core's Integrator), n particles, dimension D:
//     [ x (n*D) | w (n) | m = w rho (n) | m v (n*D) ]
// Positions and vectors are stored interleaved per particle (x0 y0 x1 y1 ...), which is
// what ParticleCoupling exposes; every other field is its own contiguous array (SoA).
//
// Per right-hand side, all interactions go through one pair list (each pair i < j once):
// "points" are the real particles [0, n), then ghost particles mirrored across the
// non-periodic faces, then external points (FV cells in a coupling overlap). Ghosts and
// external points are neighbours only: a pair with j >= n updates i alone.
// Reconstructed left/right states go to RiemannSolver::solve() in blocks of 1024 pairs
// per slice of particles (docs/adr/0007); the flux is added to i and subtracted from j with the same product w_i w_j, so total
// mass and momentum are conserved to round-off (periodic faces: minimum image, no ghosts).
// The pair list is a Verlet list (cell search with a skin, reused while particles move
// less than half the skin), filtered at every stage, so it always equals a fresh search.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "neighbours.hpp"
#include "pelton/boundary.hpp"
#include "pelton/domain.hpp"
#include "pelton/kernel.hpp"
#include "pelton/limiter.hpp"
#include "pelton/parallel.hpp"
#include "pelton/riemann.hpp"

namespace pelton::sph {

enum class Transport { lagrangian, eulerian, prescribed };

struct Settings {
  Index particles = 100;  ///< along x; other axes get the same spacing (rounded to fit)
  Transport transport = Transport::lagrangian;
  std::array<Real, 3> transport_velocity{0, 0, 0};  ///< prescribed: constant v0
  Real h_over_dx = 2.0;
  Limiter limiter = Limiter::minmod;
  bool renormalise = false;
  /// Verlet skin of the neighbour list, in units of the support radius (0: new cell
  /// search at every stage). Results do not depend on it.
  Real skin = 0.15;
};

/// Initial particle lattice: `particles` along x (spacing dx = Lx / particles); along the
/// other axes round(L/dx) particles (at least 1) with spacing L/count, so the lattice
/// fills the box exactly. Particles sit at the centres of their lattice cells.
struct Lattice {
  std::array<Index, 3> count{1, 1, 1};
  std::array<Real, 3> spacing{1, 1, 1};
  /// Saturates at the largest Index instead of overflowing (absurd scenes are refused
  /// on this number, so it must not wrap around to a small one).
  [[nodiscard]] Index total(int dim) const {
    Index t = 1;
    for (int d = 0; d < dim; ++d)
      if (__builtin_mul_overflow(t, count[d], &t)) return std::numeric_limits<Index>::max();
    return t;
  }
};

inline Lattice make_lattice(int dim, const Box& b, Index particles) {
  Lattice l;
  const Real dx = (b.upper[0] - b.lower[0]) / static_cast<Real>(particles);
  for (int d = 0; d < dim; ++d) {
    const Real len = b.upper[d] - b.lower[d];
    // llround of a ratio beyond the Index range is undefined: clamp it first.
    const Real ratio = std::clamp<Real>(len / dx, 1.0, 0.5 * static_cast<Real>(std::numeric_limits<Index>::max()));
    l.count[d] = d == 0 ? particles : std::max<Index>(1, std::llround(ratio));
    l.spacing[d] = len / static_cast<Real>(l.count[d]);
  }
  return l;
}

/// Parameter problems a schema cannot express: (key, message) of the first one.
/// `support` is the kernel support radius in units of h.
inline std::optional<std::pair<std::string, std::string>> validate(const Settings& s, const Context& ctx,
                                                                   Real support,
                                                                   std::size_t velocity_entries) {
  if (ctx.dim < 1 || ctx.dim > 3)
    return std::pair{std::string("particles"), std::string("dimension must be 1, 2 or 3")};
  if (s.transport == Transport::prescribed && velocity_entries == 0)
    return std::pair{std::string("transport"),
                     "transport = \"prescribed\" needs transport_velocity (one entry per dimension)"};
  if (s.transport == Transport::prescribed && velocity_entries != static_cast<std::size_t>(ctx.dim))
    return std::pair{std::string("transport_velocity"), "transport_velocity needs one entry per dimension (" +
                                                            std::to_string(ctx.dim) + "), got " +
                                                            std::to_string(velocity_entries)};
  if (s.transport != Transport::prescribed && velocity_entries > 0)
    return std::pair{std::string("transport_velocity"),
                     std::string("transport_velocity is only used with transport = \"prescribed\"")};
  const Lattice l = make_lattice(ctx.dim, ctx.bounds, s.particles);
  const Real h = s.h_over_dx * l.spacing[0];
  const Real radius = support * h;
  if (static_cast<double>(l.total(ctx.dim)) >= 4.0e9)
    return std::pair{std::string("particles"), std::string("too many particles (limit 4e9)")};
  static const char* axis = "xyz";
  for (int d = 0; d < ctx.dim; ++d) {
    const Real len = ctx.bounds.upper[d] - ctx.bounds.lower[d];
    if (ctx.boundaries[static_cast<std::size_t>(2 * d)].type == BoundaryType::periodic && len < 3.0 * radius)
      return std::pair{std::string("particles"),
                       std::string("periodic ") + axis[d] + " axis of length " + std::to_string(len) +
                           " is shorter than 3 kernel supports (" + std::to_string(3.0 * radius) +
                           "); use more particles or a smaller h_over_dx"};
  }
  return std::nullopt;
}

/// Loops shorter than this stay serial: starting the threads would cost more.
inline constexpr std::size_t parallel_min = 10000;

template <int D>
class SphAle final : public Domain, public ParticleCoupling {
 public:
  using V = Vec<D>;
  using M = Eigen::Matrix<Real, D, D>;

  SphAle(const Settings& s, const Context& ctx, std::shared_ptr<const Kernel> kernel,
         std::shared_ptr<const RiemannSolver> riemann)
      : set_(s),
        eos_(ctx.eos),
        bounds_(ctx.bounds),
        kernel_(std::move(kernel)),
        riemann_(std::move(riemann)),
        search_(periodic_axes(ctx), lower_of(ctx.bounds), upper_of(ctx.bounds)) {
    if (ctx.dim != D) throw std::invalid_argument("sph-ale: context dimension differs from the template");
    if (!kernel_ || !riemann_) throw std::invalid_argument("sph-ale: kernel and Riemann solver required");
    if (!ctx.initial) throw std::invalid_argument("sph-ale: no initial condition");
    for (int f = 0; f < 2 * D; ++f)
      bc_[static_cast<std::size_t>(f)] = ctx.boundaries[static_cast<std::size_t>(f)];
    for (int d = 0; d < D; ++d) {
      periodic_[d] = bc_[static_cast<std::size_t>(2 * d)].type == BoundaryType::periodic;
      gravity_[d] = ctx.gravity[static_cast<std::size_t>(d)];
      v0_prescribed_[d] = s.transport_velocity[static_cast<std::size_t>(d)];
    }
    // Faces near which particles do not follow the flow (see transport_ramp()).
    for (int f = 0; f < 2 * D; ++f) {
      const BoundaryType t = bc_[static_cast<std::size_t>(f)].type;
      const bool open =
          t == BoundaryType::transmissive || t == BoundaryType::inlet || t == BoundaryType::outlet;
      buffered_[static_cast<std::size_t>(f)] =
          t != BoundaryType::periodic && (s.transport == Transport::prescribed || open);
    }

    const Lattice lat = make_lattice(D, bounds_, s.particles);
    n_ = static_cast<std::size_t>(lat.total(D));
    h_ = s.h_over_dx * lat.spacing[0];
    radius_ = kernel_->support() * h_;
    if (!search_.radius_fits(radius_))
      throw std::invalid_argument("sph-ale: periodic axis shorter than 3 kernel supports");
    // The candidate search radius R (1 + skin) must fit 3 times into periodic axes too.
    skin_ = std::max<Real>(0.0, s.skin);
    for (int d = 0; d < D; ++d)
      if (periodic_[d])
        skin_ = std::min(skin_, (bounds_.upper[d] - bounds_.lower[d]) / (3.0 * radius_) - 1.0);
    skin_ = std::max<Real>(0.0, skin_);
    Real w0 = 1;
    for (int d = 0; d < D; ++d) w0 *= lat.spacing[d];

    state_.assign(n_ * (2 * D + 2), 0.0);
    std::array<Index, 3> k{0, 0, 0};
    for (std::size_t p = 0; p < n_; ++p) {
      std::array<Real, 3> x{0, 0, 0}, v{0, 0, 0};
      for (int d = 0; d < D; ++d) x[d] = bounds_.lower[d] + (static_cast<Real>(k[d]) + 0.5) * lat.spacing[d];
      Real rho = 0;
      ctx.initial(x.data(), rho, v.data());
      for (int d = 0; d < D; ++d) state_[p * D + d] = x[d];
      state_[ow() + p] = w0;
      state_[om() + p] = w0 * rho;
      for (int d = 0; d < D; ++d) state_[op() + p * D + d] = w0 * rho * v[d];
      for (int d = 0; d < D; ++d) {  // x fastest
        if (++k[d] < lat.count[d]) break;
        k[d] = 0;
      }
    }
    state_changed(0.0);
  }

  // ---- Domain ---------------------------------------------------------------------------
  [[nodiscard]] std::string method() const override { return "sph"; }
  [[nodiscard]] std::size_t points() const override { return n_; }
  [[nodiscard]] std::span<Real> state() override { return state_; }

  void state_changed(Real /*t*/) override {
    update_primitives();
    if (overlap_active_) {
      geometry_dirty_ = true;  // the coupling's set_overlap() comes before the next rhs
    } else {
      build_geometry();
    }
  }

  [[nodiscard]] std::optional<Failure> rhs(Real t, std::span<Real> dudt) override {
    if (dudt.size() != state_.size()) throw std::invalid_argument("sph-ale: rhs size mismatch");
    if (geometry_dirty_ || geometry_overlap_ != overlap_active_) build_geometry();
    ghost_states(t);
    if (set_.limiter != Limiter::none) gradients();
    std::size_t failed = 0;
    switch (set_.limiter) {
      case Limiter::none: failed = pair_fluxes<Limiter::none>(dudt); break;
      case Limiter::minmod: failed = pair_fluxes<Limiter::minmod>(dudt); break;
      case Limiter::van_leer: failed = pair_fluxes<Limiter::van_leer>(dudt); break;
      case Limiter::superbee: failed = pair_fluxes<Limiter::superbee>(dudt); break;
      case Limiter::unlimited: failed = pair_fluxes<Limiter::unlimited>(dudt); break;
    }
    if (failed < pairs_.size()) return failure(pairs_.i[failed], "vacuum in Riemann problem");
    finish_rhs(dudt);
    return std::nullopt;
  }

  /// docs/theory.md §6.2.
  /// cfl * min_i h_i / max_i (c_i + |v_i - v0_i|): the signal speed relative to the
  /// particle's own motion (the Riemann problems are solved in frames moving with v0).
  [[nodiscard]] Real stable_dt(Real cfl) const override {
    Real smax = 0;
    // max is exact, so the reduction does not depend on the thread count.
#pragma omp parallel for schedule(static) reduction(max : smax) if (n_ > parallel_min)
    for (std::size_t i = 0; i < n_; ++i) {
      const Real c = eos_.sound_speed(prho_[i]);
      Real rel2 = 0;
      for (int d = 0; d < D; ++d) {
        const Real e = pv_[i * D + d] - pv0_[i * D + d];
        rel2 += e * e;
      }
      smax = std::max(smax, c + std::sqrt(rel2));
    }
    return smax > 0 ? cfl * h_ / smax : std::numeric_limits<Real>::infinity();
  }

  /// Wraps positions back into the box along periodic axes (only between steps: inside
  /// a step the integrator combines positions linearly, which a jump by a period breaks).
  void end_step(Real t) override {
    bool moved = false;
    for (std::size_t i = 0; i < n_; ++i)
      for (int d = 0; d < D; ++d) {
        if (!periodic_[d]) continue;
        Real& x = state_[i * D + d];
        const Real len = bounds_.upper[d] - bounds_.lower[d];
        if (x < bounds_.lower[d] || x >= bounds_.upper[d]) {
          x -= len * std::floor((x - bounds_.lower[d]) / len);
          if (x >= bounds_.upper[d]) x = bounds_.lower[d];
          moved = true;
        }
      }
    if (moved) state_changed(t);
  }

  /// The positions of the last neighbour search while its candidates are being reused:
  /// the pair order (hence every sum, to the last bit) depends on them.
  [[nodiscard]] std::vector<Real> checkpoint_extra() const override {
    if (!candidates_valid_) return {};
    return x_ref_;
  }

  void restore(Real t, std::span<const Real> extra) override {
    if (!extra.empty()) {
      if (extra.size() != n_ * D)
        throw std::invalid_argument("sph-ale: checkpoint holds " + std::to_string(extra.size()) +
                                    " reference positions for " + std::to_string(n_ * D));
      // Redo that search at those positions (it depends on nothing else), then come
      // back to the current ones: the candidates are reused from there, as they were.
      const std::vector<Real> now(state_.begin(), state_.begin() + static_cast<std::ptrdiff_t>(n_ * D));
      std::copy(extra.begin(), extra.end(), state_.begin());
      candidates_valid_ = false;
      update_primitives();
      build_geometry();
      std::copy(now.begin(), now.end(), state_.begin());
    } else {
      candidates_valid_ = false;
    }
    state_changed(t);
  }

  [[nodiscard]] Totals totals() const override {
    Totals tot;
    for (std::size_t i = 0; i < n_; ++i) tot.mass += state_[om() + i];
    for (std::size_t i = 0; i < n_; ++i)
      for (int d = 0; d < D; ++d) tot.momentum[static_cast<std::size_t>(d)] += state_[op() + i * D + d];
    return tot;
  }

  [[nodiscard]] Samples samples() const override {
    Samples s;
    s.dim = D;
    s.x.assign(state_.begin(), state_.begin() + static_cast<std::ptrdiff_t>(n_ * D));
    s.weight.assign(state_.begin() + static_cast<std::ptrdiff_t>(ow()),
                    state_.begin() + static_cast<std::ptrdiff_t>(ow() + n_));
    s.rho.resize(n_);
    s.p.resize(n_);
    s.v.resize(n_ * D);
    for (std::size_t i = 0; i < n_; ++i) {
      const Real m = state_[om() + i];
      s.rho[i] = m / state_[ow() + i];
      s.p[i] = eos_.pressure(s.rho[i]);
      for (int d = 0; d < D; ++d) s.v[i * D + d] = state_[op() + i * D + d] / m;
    }
    return s;
  }

  [[nodiscard]] std::optional<Failure> check() const override {
    for (std::size_t i = 0; i < n_; ++i) {
      bool finite = std::isfinite(state_[ow() + i]) && std::isfinite(state_[om() + i]);
      for (int d = 0; d < D; ++d)
        finite = finite && std::isfinite(state_[i * D + d]) && std::isfinite(state_[op() + i * D + d]);
      if (!finite) return failure(i, "non-finite state");
      if (!(state_[ow() + i] > 0)) return failure(i, "non-positive volume");
      const Real rho = state_[om() + i] / state_[ow() + i];
      if (!(rho > 0)) return failure(i, "non-positive density");
      if (rho < eos_.vacuum_density()) return failure(i, "vacuum (cavitation): density below 1 % of rho0");
    }
    return std::nullopt;
  }

  [[nodiscard]] ParticleCoupling* particle_coupling() override { return this; }

  // ---- ParticleCoupling -------------------------------------------------------------------
  [[nodiscard]] std::size_t count() const override { return n_; }
  [[nodiscard]] std::span<const Real> positions() const override { return {state_.data(), n_ * D}; }
  [[nodiscard]] std::span<const Real> volumes() const override { return {state_.data() + ow(), n_}; }
  [[nodiscard]] std::span<const Real> smoothing_lengths() const override {
    // Filled on first use: only couplings ask, and h is one constant.
    if (h_all_.size() != n_) h_all_.assign(n_, h_);
    return h_all_;
  }
  [[nodiscard]] std::span<const Real> densities() const override { return {prho_.data(), n_}; }
  [[nodiscard]] std::span<const Real> velocities() const override { return {pv_.data(), n_ * D}; }
  [[nodiscard]] const Kernel& kernel() const override { return *kernel_; }

  void set_overlap(Overlap o) override {
    if (!o.w_bar.empty() && (o.w_bar.size() != n_ || o.x_bar.size() != n_ * D))
      throw std::invalid_argument("sph-ale: overlap w_bar/x_bar sizes do not match the particles");
    const std::size_t ne = o.cells.size();
    if (o.cells.x.size() != ne * D || o.cells.rho.size() != ne || o.cells.v.size() != ne * D)
      throw std::invalid_argument("sph-ale: overlap cell arrays have inconsistent sizes");
    overlap_ = std::move(o);
    overlap_active_ = !overlap_.w_bar.empty() || ne > 0;
    if (overlap_active_ || geometry_overlap_) geometry_dirty_ = true;
  }

  /// Blocks made at the first right-hand side: their expected size before that.
  static MemoryUse at_first_step(MemoryUse u, std::size_t expected) {
    if (u.bytes == 0 && expected > 0) {
      u.bytes = expected;
      u.why += "; allocated at the first step";
    }
    return u;
  }
  static std::string short_number(Real v) {
    std::array<char, 32> b{};
    std::snprintf(b.data(), b.size(), "%g", v);
    return b.data();
  }

  [[nodiscard]] std::vector<MemoryUse> memory() const override {
    const bool muscl = set_.limiter != Limiter::none;
    std::vector<MemoryUse> out = {
        {"state (x, w, m, m v) and smoothing lengths", capacity_bytes(state_, h_all_), "always"},
        {"points: positions, volumes, rho, v, v0 (particles, ghosts, cells)", capacity_bytes(px_, pvol_, prho_, pv_, pv0_),
         "always"},
        {"wall/periodic ghosts", capacity_bytes(ghosts_), "boundary faces within a kernel support"},
        {"Verlet candidates (i, j) and their reference positions",
         capacity_bytes(candidates_.i, candidates_.j, candidates_.dx, candidates_.r, x_ref_),
         "skin = " + short_number(set_.skin) + " (reused until a particle moves skin R / 2)"},
        {"pairs (i, j, normal, r), kernel gradients, pair index",
         capacity_bytes(pairs_.i, pairs_.j, pairs_.dx, pairs_.r, g_, ifirst_, jfirst_, jpairs_) + [this] {
           std::size_t b = 0;
           for (const auto& f : jfill_) b += capacity_bytes(f);
           return b;
         }(),
         "always"},
        {"particle slices, shared-particle marks", capacity_bytes(slice_first_, shared_), "always"},
        at_first_step({"MUSCL gradients of rho and v", capacity_bytes(grho_, gvel_),
                       muscl ? "limiter = " + std::string(limiter_names[static_cast<int>(set_.limiter)]) + " (MUSCL)"
                             : "not allocated: limiter = none"},
                      muscl ? px_.size() * (1 + D) * sizeof(Real) : 0),
        {"renormalisation matrices L_i", capacity_bytes(lmat_),
         set_.renormalise ? "renormalise = true" : "not allocated: renormalise = false"},
        {"overlap: w_bar, x_bar, cells, pressure difference terms",
         capacity_bytes(overlap_.w_bar, overlap_.x_bar, overlap_.cells.x, overlap_.cells.volume, overlap_.cells.rho,
                        overlap_.cells.v, pown_),
         overlap_active_ ? "FV cells overlap the particles" : "not allocated: no overlap"},
    };
    std::size_t scratch = 0;
    for (const auto& b : blocks_) scratch += capacity_bytes(b.rl, b.ul, b.rr, b.ur, b.s, b.mf, b.pf, b.vl, b.vr);
    for (const auto& sp : spills_) scratch += capacity_bytes(sp);
    out.push_back({"Riemann batch scratch (" + std::to_string(blocks_.size()) + " x " + std::to_string(block_pairs) +
                       " pairs) and shared-particle terms",
                   scratch, "one block per thread"});
    return out;
  }

  // ---- introspection (tests, diagnostics) ---------------------------------------------
  [[nodiscard]] Real smoothing_length() const { return h_; }
  [[nodiscard]] Real support_radius() const { return radius_; }
  [[nodiscard]] std::size_t pair_count() const { return pairs_.size(); }
  [[nodiscard]] std::size_t ghost_count() const { return ghosts_.size(); }
  /// Cell searches run so far (the Verlet list is reused in between).
  [[nodiscard]] std::size_t searches() const { return searches_; }
  /// Transport velocities of the particles (n * D), as used by the last rhs.
  [[nodiscard]] std::span<const Real> transport_velocities() const { return {pv0_.data(), n_ * D}; }

 private:
  struct Ghost {
    std::uint32_t parent;  ///< point index (a real particle or an earlier ghost)
    int face;
  };

  static std::array<bool, D> periodic_axes(const Context& ctx) {
    std::array<bool, D> p{};
    for (int d = 0; d < D; ++d)
      p[d] = ctx.boundaries[static_cast<std::size_t>(2 * d)].type == BoundaryType::periodic;
    return p;
  }
  static std::array<Real, D> lower_of(const Box& b) {
    std::array<Real, D> a{};
    for (int d = 0; d < D; ++d) a[d] = b.lower[d];
    return a;
  }
  static std::array<Real, D> upper_of(const Box& b) {
    std::array<Real, D> a{};
    for (int d = 0; d < D; ++d) a[d] = b.upper[d];
    return a;
  }

  /// Resize with slack, so that the pair count changing by a few between stages does not
  /// reallocate inside a step.
  static void grow(std::vector<Real>& b, std::size_t n) {
    if (b.capacity() < n) b.reserve(n + n / 8 + 64);
    b.resize(n);
  }
  static Eigen::Map<V> vec(Real* p) { return Eigen::Map<V>(p); }
  static Eigen::Map<M> mat(Real* p) { return Eigen::Map<M>(p); }

  [[nodiscard]] std::size_t ow() const { return n_ * D; }
  [[nodiscard]] std::size_t om() const { return n_ * D + n_; }
  [[nodiscard]] std::size_t op() const { return n_ * D + 2 * n_; }
  [[nodiscard]] std::size_t n_points() const { return pvol_.size(); }

  [[nodiscard]] Failure failure(std::size_t i, std::string what) const {
    Failure f;
    f.what = std::move(what);
    f.index = i;
    const Real m = state_[om() + i];
    f.rho = m / state_[ow() + i];
    for (int d = 0; d < D; ++d) {
      f.x[static_cast<std::size_t>(d)] = state_[i * D + d];
      f.v[static_cast<std::size_t>(d)] = state_[op() + i * D + d] / m;
    }
    return f;
  }

  /// docs/theory.md §2.4.
  /// Weight of the flow velocity in v0 near buffered faces: v0 = 0 within one kernel
  /// support of the face, rising linearly to full weight at two supports. Lagrangian
  /// particles then never leave through (or open a gap at) an open boundary, and
  /// prescribed motion never pushes particles through any face; the ALE equations stay
  /// consistent for any v0 field.
  [[nodiscard]] Real transport_ramp(const Real* x) const {
    Real dmin = std::numeric_limits<Real>::infinity();
    for (int d = 0; d < D; ++d) {
      if (buffered_[static_cast<std::size_t>(2 * d)]) dmin = std::min(dmin, x[d] - bounds_.lower[d]);
      if (buffered_[static_cast<std::size_t>(2 * d + 1)]) dmin = std::min(dmin, bounds_.upper[d] - x[d]);
    }
    return std::clamp(dmin / radius_ - 1.0, 0.0, 1.0);
  }

  /// The transport field v0 at a point with flow velocity v (same rule for particles and
  /// for external points, which are quadrature points of the particles' ALE integrals).
  void transport_of(const Real* x, const Real* v, Real* v0) const {
    switch (set_.transport) {
      case Transport::eulerian:
        for (int d = 0; d < D; ++d) v0[d] = 0.0;
        return;
      case Transport::lagrangian: {
        const Real a = transport_ramp(x);
        for (int d = 0; d < D; ++d) v0[d] = a * v[d];
        return;
      }
      case Transport::prescribed: {
        const Real a = transport_ramp(x);
        for (int d = 0; d < D; ++d) v0[d] = a * v0_prescribed_[d];
        return;
      }
    }
  }

  void update_primitives() {
    prho_.resize(n_);
    pv_.resize(n_ * D);
    pv0_.resize(n_ * D);
    const Real* w = state_.data() + ow();
    const Real* m = state_.data() + om();
    const Real* mom = state_.data() + op();
#pragma omp parallel for schedule(static) if (n_ > parallel_min)
    for (std::size_t i = 0; i < n_; ++i) {
      prho_[i] = m[i] / w[i];
      for (int d = 0; d < D; ++d) pv_[i * D + d] = mom[i * D + d] / m[i];
    }
    switch (set_.transport) {
      case Transport::eulerian:
        std::fill(pv0_.begin(), pv0_.end(), 0.0);
        break;
      case Transport::lagrangian:
#pragma omp parallel for schedule(static) if (n_ > parallel_min)
        for (std::size_t i = 0; i < n_; ++i) {
          const Real a = transport_ramp(state_.data() + i * D);
          for (int d = 0; d < D; ++d) pv0_[i * D + d] = a * pv_[i * D + d];
        }
        break;
      case Transport::prescribed:
        for (std::size_t i = 0; i < n_; ++i) {
          const Real a = transport_ramp(state_.data() + i * D);
          for (int d = 0; d < D; ++d) pv0_[i * D + d] = a * v0_prescribed_[d];
        }
        break;
    }
  }

  // ---- geometry: points, ghosts, pairs, kernel gradients --------------------------------
  /// Points, ghosts and the pair list with kernel gradients. The cell search runs with
  /// the radius R (1 + skin) and its candidate pairs (and ghost set) are reused until some
  /// particle has moved more than skin R / 2 since (Verlet list): every pair closer than R
  /// now was closer than R (1 + skin) then. Each call filters the candidates at the current
  /// positions, so the pair list equals that of a fresh search.
  void build_geometry() {
    const bool cut = overlap_active_ && !overlap_.w_bar.empty();
    px_.resize(n_ * D);
    pvol_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      const bool shifted = cut && overlap_.w_bar[i] > 0;
      for (int d = 0; d < D; ++d) px_[i * D + d] = shifted ? overlap_.x_bar[i * D + d] : state_[i * D + d];
      pvol_[i] = cut ? std::max<Real>(0.0, overlap_.w_bar[i]) : state_[ow() + i];
    }
    const Real reach = radius_ * (1.0 + skin_);
    // Coupled geometry (x_bar, cells) changes every stage: no reuse.
    const bool rebuild = !candidates_valid_ || overlap_active_ || geometry_overlap_ || moved_beyond_skin();
    if (rebuild) {
      make_ghosts(reach);
      n_ext_ = overlap_active_ ? overlap_.cells.size() : 0;
      for (std::size_t l = 0; l < n_ext_; ++l) {
        for (int d = 0; d < D; ++d) px_.push_back(overlap_.cells.x[l * D + d]);
        pvol_.push_back(overlap_.cells.volume[l]);
      }
    } else {
      move_ghosts();
    }
    const std::size_t np = n_points();
    prho_.resize(np);
    pv_.resize(np * D);
    pv0_.resize(np * D);
    for (std::size_t l = 0; l < n_ext_; ++l) {
      const std::size_t p = n_ + ghosts_.size() + l;
      prho_[p] = overlap_.cells.rho[l];
      for (int d = 0; d < D; ++d) pv_[p * D + d] = overlap_.cells.v[l * D + d];
      transport_of(&px_[p * D], &pv_[p * D], &pv0_[p * D]);
    }
    if (rebuild) {
      search_.build(px_.data(), np, n_, reach, candidates_, false);
      ++searches_;
      x_ref_.assign(px_.begin(), px_.begin() + static_cast<std::ptrdiff_t>(n_ * D));
      candidates_valid_ = !overlap_active_;
    }
    filter_candidates();

    const std::size_t npair = pairs_.size();
    grow(g_, npair);
    // One batched kernel call per thread, on a contiguous slice of the pairs.
#pragma omp parallel if (npair > parallel_min)
    {
      const auto [k0, k1] = thread_slice(npair);
      if (k1 > k0) kernel_->evaluate(D, h_, k1 - k0, pairs_.r.data() + k0, nullptr, g_.data() + k0);
    }
    // Stored as g = -dW/dr >= 0 and unit normals n = (x_j - x_i)/r, so gradW_ij = g n.
#pragma omp parallel for schedule(static) if (npair > parallel_min)
    for (std::size_t k = 0; k < npair; ++k) {
      g_[k] = -g_[k];
      const Real inv = 1.0 / pairs_.r[k];
      for (int d = 0; d < D; ++d) pairs_.dx[k * D + d] *= inv;
    }
    index_pairs();
    if (set_.renormalise) renormalisation();
    mark_touched();
    geometry_dirty_ = false;
    geometry_overlap_ = overlap_active_;
  }

  /// docs/theory.md §7.4 (ADR 0005).
  /// Own pressure of particles whose neighbour sums the overlap changes (a neighbour is a
  /// cell, cut or covered, or the particle is cut itself), 0 elsewhere. There the
  /// volumes do not partition the kernel support (sum_j V_j gradW_ij != 0), and the
  /// pressure term uses p_E - p_i so that a uniform pressure exerts no force. This gives
  /// up exact momentum conservation on those particles. Keeping both would need a
  /// partition-correcting gradient that stays antisymmetric, e.g. gradW_ij + (b_i - b_j)
  /// W_ij with b from a graph-Laplacian solve over the overlap (not done).
  void mark_touched() {
    if (!overlap_active_) {
      pown_.clear();
      return;
    }
    pown_.assign(n_, 0.0);
    const Real* w = state_.data() + ow();
    const std::size_t n_solid = n_ + ghosts_.size();
    auto changed = [&](std::size_t p) { return p >= n_solid || (p < n_ && pvol_[p] != w[p]); };
    std::vector<char> touched(n_, 0);
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const std::size_t i = pairs_.i[k], j = pairs_.j[k];
      if (changed(i) || changed(j)) {
        touched[i] = 1;
        if (j < n_) touched[j] = 1;
      }
    }
    // Renormalised gradients use (L_i + L_j) / 2, and L_j differs from the lattice value
    // for every touched j: their neighbours lose the partition property too.
    if (set_.renormalise) {
      const std::vector<char> first = touched;
      for (std::size_t k = 0; k < pairs_.size(); ++k) {
        const std::size_t i = pairs_.i[k], j = pairs_.j[k];
        if (j >= n_) continue;
        if (first[j]) touched[i] = 1;
        if (first[i]) touched[j] = 1;
      }
    }
    // At a shock the difference form's loss of conservation moves the shock: there the
    // conservative form is kept, where the pressure jumps to a neighbour by more than
    // 0.3 % of the absolute pressure p + B (a resolved acoustic wave jumps by ~1e-4).
    // Measured on the seed shock tube at 2e-4 s / the 1.5 GPa shock leaving the mesh:
    // L1(rho) 0.345 / 2.13 without the switch, 0.327 / 1.74 at 0.3 %, 0.354 / 1.85 at 1 %,
    // 0.452 / 1.72 at 0.1 % (SPH alone: 0.335 / 1.84).
    std::vector<Real> jump(n_, 0.0);
    const Real B = eos_.B();
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const std::size_t i = pairs_.i[k], j = pairs_.j[k];
      if (!touched[i] && (j >= n_ || !touched[j])) continue;
      const Real dp = std::abs(eos_.pressure(prho_[j]) - eos_.pressure(prho_[i]));
      jump[i] = std::max(jump[i], dp);
      if (j < n_) jump[j] = std::max(jump[j], dp);
    }
    for (std::size_t i = 0; i < n_; ++i) {
      if (!touched[i]) continue;  // most particles: no pressure to compute
      const Real p = eos_.pressure(prho_[i]);
      if (jump[i] <= 3e-3 * (p + B)) pown_[i] = p;
    }
  }

  [[nodiscard]] bool moved_beyond_skin() const {
    const Real limit2 = 0.25 * skin_ * skin_ * radius_ * radius_;
    bool moved = false;
#pragma omp parallel for schedule(static) reduction(|| : moved) if (n_ > parallel_min)
    for (std::size_t i = 0; i < n_; ++i) {
      Real r2 = 0;
      for (int d = 0; d < D; ++d) {
        Real e = px_[i * D + d] - x_ref_[i * D + d];
        if (periodic_[d]) {
          const Real len = bounds_.upper[d] - bounds_.lower[d];
          e -= len * std::round(e / len);
        }
        r2 += e * e;
      }
      if (!(r2 <= limit2)) moved = true;  // NaN too
    }
    return moved;
  }

  /// Per real particle, its pairs: as i the range [ifirst_[p], ifirst_[p + 1]) (the list
  /// is sorted by i), as j the pair indices jpairs_[jfirst_[p] .. jfirst_[p + 1]) in list
  /// order. Sums over a particle's pairs then run in the order of a serial scatter loop
  /// over the list (pairs with p as j have i < p, so they come first), whatever the
  /// number of threads: the results do not depend on it.
  ///
  /// jfirst_/jpairs_ are the transpose of the list, built by the owners: the particles
  /// are cut into one slice per thread (slice_first_), and each slice scans, in list
  /// order, the pairs that can have a j in it (i >= its first particle minus the largest
  /// j - i). It counts and then files them itself: no atomics and no sort, and list order
  /// by construction. The same scan marks its particles that are the j of a pair from an
  /// earlier slice (shared_): pair_fluxes() uses these slices.
  void index_pairs() {
    const std::size_t npair = pairs_.size();
    const bool par = npair > parallel_min;
    ifirst_.resize(n_ + 1);
    jfirst_.assign(n_ + 1, 0);
    // ifirst_: where each particle's run of the sorted list starts (particles without
    // pairs get the start of the next run). Each k fills a disjoint range.
    std::size_t reach = 0;
#pragma omp parallel for schedule(static) reduction(max : reach) if (par)
    for (std::size_t k = 0; k <= npair; ++k) {
      const std::size_t lo = k == 0 ? 0 : pairs_.i[k - 1] + 1;
      const std::size_t hi = k == npair ? n_ : pairs_.i[k];
      for (std::size_t p = lo; p <= hi; ++p) ifirst_[p] = static_cast<std::uint32_t>(k);
      if (k < npair && pairs_.j[k] < n_) reach = std::max<std::size_t>(reach, pairs_.j[k] - pairs_.i[k]);
    }
    const int threads = par ? omp_get_max_threads() : 1;
    const auto nt = static_cast<std::size_t>(threads);
    slice_first_.resize(nt + 1);
    for (std::size_t t = 0; t <= nt; ++t) slice_first_[t] = n_ * t / nt;
    shared_.resize(n_);
    slice_total_.assign(nt, 0);
    jfill_.resize(nt);
    // Slice t: particles [p0, p1) and the pairs that can have a j there, [kb, ke). Loops
    // over slices, so that a team smaller than asked for (nested parallelism) still
    // covers them all; each phase ends with the loop's barrier.
    const auto bounds = [&](std::size_t t) {
      const std::size_t p0 = slice_first_[t], p1 = slice_first_[t + 1];
      return std::array<std::size_t, 4>{p0, p1, ifirst_[p0 > reach ? p0 - reach : 0], ifirst_[p1]};
    };
#pragma omp parallel num_threads(threads) if (threads > 1)
    {
#pragma omp for schedule(static, 1)
      for (std::size_t t = 0; t < nt; ++t) {
        const auto [p0, p1, kb, ke] = bounds(t);
        std::fill(shared_.begin() + static_cast<std::ptrdiff_t>(p0), shared_.begin() + static_cast<std::ptrdiff_t>(p1), 0);
        const std::size_t own = ifirst_[p0];  // pairs before it belong to earlier slices
        for (std::size_t k = kb; k < ke; ++k) {
          const std::size_t j = pairs_.j[k];
          if (j < p0 || j >= p1) continue;
          ++jfirst_[j + 1];
          if (k < own) shared_[j] = 1;
        }
        for (std::size_t p = p0 + 1; p < p1; ++p) jfirst_[p + 1] += jfirst_[p];  // prefix within
        slice_total_[t] = p1 > p0 ? jfirst_[p1] : 0;
      }
#pragma omp for schedule(static, 1)
      for (std::size_t t = 0; t < nt; ++t) {
        const auto [p0, p1, kb, ke] = bounds(t);
        std::uint32_t offset = 0;
        for (std::size_t u = 0; u < t; ++u) offset += slice_total_[u];
        for (std::size_t p = p0 + 1; p <= p1; ++p) jfirst_[p] += offset;
      }
#pragma omp single
      jpairs_.resize(jfirst_[n_]);
#pragma omp for schedule(static, 1)
      for (std::size_t t = 0; t < nt; ++t) {
        const auto [p0, p1, kb, ke] = bounds(t);
        std::vector<std::uint32_t>& fill = jfill_[t];
        fill.assign(p1 - p0, 0);
        for (std::size_t k = kb; k < ke; ++k) {
          const std::size_t j = pairs_.j[k];
          if (j >= p0 && j < p1) jpairs_[jfirst_[j] + fill[j - p0]++] = static_cast<std::uint32_t>(k);
        }
      }
    }
  }

  /// Pairs of the candidate list closer than R at the current positions (minimum image),
  /// in candidate order. Each thread filters a contiguous slice of the candidates: it
  /// counts its pairs, then writes them after those of the slices before it.
  void filter_candidates() {
    const std::size_t nc = candidates_.size();
    const Real r2max = radius_ * radius_;
    std::array<Real, D> period{};
    for (int d = 0; d < D; ++d) period[d] = bounds_.upper[d] - bounds_.lower[d];
    const auto separation = [&](std::size_t k, std::array<Real, D>& e) {
      const std::size_t a = candidates_.i[k], b = candidates_.j[k];
      Real r2 = 0;
      for (int d = 0; d < D; ++d) {
        e[d] = px_[b * D + d] - px_[a * D + d];
        if (periodic_[d]) e[d] -= period[d] * std::round(e[d] / period[d]);
        r2 += e[d] * e[d];
      }
      return r2;
    };
    const auto within = [r2max](Real r2) { return r2 < r2max && r2 > 0; };  // false for NaN
    slice_start_.assign(static_cast<std::size_t>(omp_get_max_threads()) + 1, 0);
    bool too_many = false;
#pragma omp parallel if (nc > parallel_min)
    {
      const auto [k0, k1] = thread_slice(nc);
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      std::array<Real, D> e;
      std::size_t count = 0;
      for (std::size_t k = k0; k < k1; ++k) count += within(separation(k, e)) ? 1 : 0;
      slice_start_[t + 1] = count;
#pragma omp barrier
#pragma omp single
      {
        const auto nt = static_cast<std::size_t>(omp_get_num_threads());
        for (std::size_t q = 0; q < nt; ++q) slice_start_[q + 1] += slice_start_[q];
        // The pair index (index_pairs()) numbers pairs in 32 bits. No throw inside the
        // parallel region: an exception may not leave it.
        too_many = slice_start_[nt] > std::numeric_limits<std::uint32_t>::max();
        const std::size_t np = too_many ? 0 : slice_start_[nt];
        pairs_.i.resize(np);
        pairs_.j.resize(np);
        pairs_.dx.resize(np * D);
        pairs_.r.resize(np);
      }
      std::size_t out = slice_start_[t];
      for (std::size_t k = k0; k < k1 && !too_many; ++k) {
        const Real r2 = separation(k, e);
        if (!within(r2)) continue;
        pairs_.i[out] = candidates_.i[k];
        pairs_.j[out] = candidates_.j[k];
        for (int d = 0; d < D; ++d) pairs_.dx[out * D + d] = e[d];
        pairs_.r[out] = std::sqrt(r2);
        ++out;
      }
    }
    if (too_many) throw std::length_error("sph-ale: more than 2^32 particle pairs");
  }

  /// docs/theory.md §2.8.
  /// Ghosts mirrored across each non-periodic face from every point (real or an earlier
  /// axis' ghost, which gives edge and corner ghosts) within `reach` of the face.
  void make_ghosts(Real reach) {
    ghosts_.clear();
    for (int d = 0; d < D; ++d) {
      if (periodic_[d]) continue;
      const std::size_t candidates = n_ + ghosts_.size();
      for (int side = 0; side < 2; ++side) {
        const int face = 2 * d + side;
        const Real plane = side ? bounds_.upper[d] : bounds_.lower[d];
        for (std::size_t p = 0; p < candidates; ++p) {
          const Real xd = px_[p * D + d];
          const Real dist = side ? plane - xd : xd - plane;
          if (dist < 0 || dist >= reach) continue;
          ghosts_.push_back({static_cast<std::uint32_t>(p), face});
          px_.resize(px_.size() + D);
          pvol_.push_back(0.0);
          place_ghost(ghosts_.size() - 1);
        }
      }
    }
  }

  /// Position and volume of ghost gi from its parent (which comes before it).
  void place_ghost(std::size_t gi) {
    const Ghost& gh = ghosts_[gi];
    const std::size_t p = gh.parent, q = n_ + gi;
    const int d = gh.face / 2;
    const Real plane = gh.face % 2 ? bounds_.upper[d] : bounds_.lower[d];
    for (int e = 0; e < D; ++e) px_[q * D + e] = px_[p * D + e];
    px_[q * D + d] = 2.0 * plane - px_[p * D + d];
    pvol_[q] = pvol_[p];
  }

  /// Same ghost set as at the last rebuild, following the parents.
  void move_ghosts() {
    px_.resize((n_ + ghosts_.size()) * D);
    pvol_.resize(n_ + ghosts_.size());
    for (std::size_t gi = 0; gi < ghosts_.size(); ++gi) place_ghost(gi);
  }

  /// docs/theory.md §2.7.
  /// L_i = [sum_j vol_j gradW_ij (x) (x_j - x_i)]^-1 (exact gradients of linear fields).
  void renormalisation() {
    const std::size_t np = n_points();
    lmat_.assign(np * D * D, 0.0);
    const auto nn_of = [this](std::size_t k) {
      const Eigen::Map<const V> n(&pairs_.dx[k * D]);
      return M((g_[k] * pairs_.r[k]) * (n * n.transpose()));
    };
#pragma omp parallel for schedule(static) if (n_ > parallel_min)
    for (std::size_t i = 0; i < n_; ++i) {
      M a = M::Zero();
      for (std::size_t q = jfirst_[i]; q < jfirst_[i + 1]; ++q) {
        const std::size_t k = jpairs_[q];
        a += pvol_[pairs_.i[k]] * nn_of(k);
      }
      for (std::size_t k = ifirst_[i]; k < ifirst_[i + 1]; ++k) a += pvol_[pairs_.j[k]] * nn_of(k);
      const Real det = a.determinant();
      Real scale = 0;
      for (int d = 0; d < D; ++d) scale = std::max(scale, std::abs(a(d, d)));
      // A particle with too few neighbours keeps the plain gradient.
      if (!(std::abs(det) > 1e-6 * std::pow(scale, D))) {
        a.setIdentity();
      } else {
        const M inv = a.inverse();
        a = 0.5 * (inv + inv.transpose());  // exactly symmetric
      }
      mat(&lmat_[i * D * D]) = a;
    }
    for (std::size_t gi = 0; gi < ghosts_.size(); ++gi) {
      const Ghost& gh = ghosts_[gi];
      const int d = gh.face / 2;
      M l = Eigen::Map<const M>(&lmat_[gh.parent * D * D]);
      l.row(d) *= -1.0;
      l.col(d) *= -1.0;
      mat(&lmat_[(n_ + gi) * D * D]) = l;
    }
    for (std::size_t l = 0; l < n_ext_; ++l) mat(&lmat_[(n_ + ghosts_.size() + l) * D * D]).setIdentity();
  }

  // ---- per right-hand side ----------------------------------------------------------------
  void ghost_states(Real t) {
    for (std::size_t gi = 0; gi < ghosts_.size(); ++gi) {
      const Ghost& gh = ghosts_[gi];
      const std::size_t p = gh.parent, q = n_ + gi;
      const int d = gh.face / 2;
      Real rho_g = 0, un_g = 0;
      ghost_state(bc_[static_cast<std::size_t>(gh.face)], gh.face, eos_, t, prho_[p], pv_[p * D + d], rho_g,
                  un_g);
      prho_[q] = rho_g;
      for (int e = 0; e < D; ++e) {
        pv_[q * D + e] = pv_[p * D + e];
        pv0_[q * D + e] = pv0_[p * D + e];
      }
      pv_[q * D + d] = un_g;
      pv0_[q * D + d] = -pv0_[p * D + d];  // the mirror image moves mirrored
    }
  }

  /// docs/theory.md §5.1 (paper eq. 2 in difference form).
  /// MUSCL gradients of rho and v: sum_j vol_j (Phi_j - Phi_i) gradW_ij (times L_i when
  /// renormalised). Ghost gradients are the mirror images of their parents' (zero for
  /// inlet/outlet ghosts, whose state is imposed), external points have none.
  void gradients() {
    const std::size_t np = n_points();
    // Every particle and ghost gets its gradient below; external points (cells) have none.
    const std::size_t n_solid = n_ + ghosts_.size();
    grho_.resize(np * D);
    gvel_.resize(np * D * D);
    std::fill(grho_.begin() + static_cast<std::ptrdiff_t>(n_solid * D), grho_.end(), 0.0);
    std::fill(gvel_.begin() + static_cast<std::ptrdiff_t>(n_solid * D * D), gvel_.end(), 0.0);
    const bool renormalise = set_.renormalise;
#pragma omp parallel for schedule(static) if (n_ > parallel_min)
    for (std::size_t p = 0; p < n_; ++p) {
      V gr = V::Zero();
      M gv = M::Zero();
      // Pair terms: drho gradW and dv (x) gradW, dv_a gradW_b, weighted with the other
      // point's volume; the same for i and j (both differences and gradW flip sign).
      const auto add = [&](std::size_t k, std::size_t other) {
        const std::size_t i = pairs_.i[k], j = pairs_.j[k];
        const V gw = g_[k] * Eigen::Map<const V>(&pairs_.dx[k * D]);
        const Real drho = prho_[j] - prho_[i];
        const V dv = Eigen::Map<const V>(&pv_[j * D]) - Eigen::Map<const V>(&pv_[i * D]);
        const M dg = dv * gw.transpose();
        gr += (pvol_[other] * drho) * gw;
        gv += pvol_[other] * dg;
      };
      for (std::size_t q = jfirst_[p]; q < jfirst_[p + 1]; ++q) add(jpairs_[q], pairs_.i[jpairs_[q]]);
      for (std::size_t k = ifirst_[p]; k < ifirst_[p + 1]; ++k) add(k, pairs_.j[k]);
      if (renormalise) {
        const Eigen::Map<const M> l(&lmat_[p * D * D]);
        const V gr_new = l * gr;
        const M gv_new = gv * l.transpose();
        vec(&grho_[p * D]) = gr_new;
        mat(&gvel_[p * D * D]) = gv_new;
      } else {
        vec(&grho_[p * D]) = gr;
        mat(&gvel_[p * D * D]) = gv;
      }
    }
    for (std::size_t gi = 0; gi < ghosts_.size(); ++gi) {
      const Ghost& gh = ghosts_[gi];
      const std::size_t p = gh.parent, q = n_ + gi;
      const int d = gh.face / 2;
      const BoundaryType type = bc_[static_cast<std::size_t>(gh.face)].type;
      Eigen::Map<V> gr(&grho_[q * D]);
      Eigen::Map<M> gv(&gvel_[q * D * D]);
      if (type == BoundaryType::inlet || type == BoundaryType::outlet) {
        gr.setZero();
        gv.setZero();
        continue;
      }
      // rho_g(x) = rho_p(Mx); v_g(x) = S v_p(Mx), S flips v_d at walls only.
      gr = Eigen::Map<const V>(&grho_[p * D]);
      gr[d] = -gr[d];
      gv = Eigen::Map<const M>(&gvel_[p * D * D]);
      gv.col(d) *= -1.0;
      if (type == BoundaryType::wall) gv.row(d) *= -1.0;
    }
  }

  template <Limiter L>
  static Real lim(Real a, Real b) {
    if constexpr (L == Limiter::minmod) return minmod(a, b);
    if constexpr (L == Limiter::van_leer) return van_leer(a, b);
    if constexpr (L == Limiter::superbee) return superbee(a, b);
    if constexpr (L == Limiter::unlimited) return a;
    return 0.0;
  }

  /// A pair term for a particle shared between slices (pair_fluxes()).
  struct Spill {
    std::uint32_t p;
    Real m, w;
    std::array<Real, D> mv;
  };
  /// Riemann batch of one block of pairs (per-thread scratch, so the batch stays in cache).
  struct Block {
    std::vector<Real> rl, ul, rr, ur, s, mf, pf, vl, vr;
  };
  static constexpr std::size_t block_pairs = 1024;

  /// Fluxes of every pair, block by block: reconstruction, one batched Riemann call, and
  /// the pair's terms added to both particles' right-hand sides (scatter()). Returns the
  /// first pair whose Riemann problem failed, or pairs_.size().
  ///
  /// The sums come out the same, to the bit, for any number of threads: they are those of
  /// one serial loop over the pair list, which adds each particle's terms in list order.
  /// The particles are cut into one slice per thread; slice t's pairs are those of its
  /// particles [P_t, P_t+1) (the list is sorted by i), and they add into its own
  /// particles. A particle that also gets terms from another slice's pairs (a j of a pair
  /// across a slice boundary; shared_, marked by index_pairs()) receives all its terms through per-slice
  /// spill lists instead, which are added after the parallel loop in slice order, i.e. in
  /// list order. One thread: one slice, no spill, the serial loop itself.
  template <Limiter L>
  std::size_t pair_fluxes(std::span<Real> dudt) {
    const std::size_t np = pairs_.size();
    Real* dw = dudt.data() + ow();
    Real* dm = dudt.data() + om();
    Real* dp = dudt.data() + op();
    // The slices of index_pairs(), one per thread.
    const std::size_t nslice = slice_first_.size() - 1;
    blocks_.resize(nslice);
    spills_.resize(nslice);
    const bool difference = !pown_.empty();  // see mark_touched()
    const auto zero = [&](std::size_t p) {
      dm[p] = 0;
      dw[p] = 0;
      for (int d = 0; d < D; ++d) dp[p * D + d] = 0;
    };
    std::size_t failed = np;
#pragma omp parallel num_threads(static_cast<int>(nslice)) if (nslice > 1)
    {
      // Scratch per thread, spill list per slice: a team smaller than asked for (nested
      // parallelism) takes several slices per thread, in order, with the same result.
      Block& blk = blocks_[static_cast<std::size_t>(omp_get_thread_num())];
      for (auto* v : {&blk.rl, &blk.ul, &blk.rr, &blk.ur, &blk.s, &blk.mf, &blk.pf}) v->resize(block_pairs);
      if constexpr (D > 1) {
        blk.vl.resize(block_pairs * D);
        blk.vr.resize(block_pairs * D);
      }
#pragma omp for schedule(static, 1)
      for (std::size_t t = 0; t < nslice; ++t) {
        std::vector<Spill>& spill = spills_[t];
        spill.clear();
        const std::size_t p0 = slice_first_[t], p1 = slice_first_[t + 1];
        for (std::size_t p = p0; p < p1; ++p) zero(p);
        const std::size_t kend = ifirst_[p1];
        for (std::size_t k0 = ifirst_[p0]; k0 < kend; k0 += block_pairs) {
          const std::size_t k1 = std::min(kend, k0 + block_pairs);
          fill_batch<L>(k0, k1, blk);
          RiemannBatch b;
          b.n = k1 - k0;
          b.rho_l = blk.rl.data();
          b.u_l = blk.ul.data();
          b.rho_r = blk.rr.data();
          b.u_r = blk.ur.data();
          b.s = blk.s.data();
          b.mass_flux = blk.mf.data();
          b.momentum_flux = blk.pf.data();
          const RiemannResult res = riemann_->solve(b);
          if (!res.ok()) {
#pragma omp critical(sph_ale_riemann_failure)
            failed = std::min(failed, k0 + res.failed);
          }
          if (set_.renormalise && difference)
            scatter<true, true>(k0, k1, blk, spill, dm, dw, dp);
          else if (set_.renormalise)
            scatter<true, false>(k0, k1, blk, spill, dm, dw, dp);
          else if (difference)
            scatter<false, true>(k0, k1, blk, spill, dm, dw, dp);
          else
            scatter<false, false>(k0, k1, blk, spill, dm, dw, dp);
        }
      }
    }
    // Shared particles: their terms in list order (slice order, each slice's in order).
    for (std::size_t p = 0; p < n_; ++p)
      if (shared_[p]) zero(p);
    for (const std::vector<Spill>& spill : spills_)
      for (const Spill& e : spill) {
        dm[e.p] += e.m;
        dw[e.p] += e.w;
        for (int d = 0; d < D; ++d) dp[e.p * D + d] += e.mv[static_cast<std::size_t>(d)];
      }
    return failed;
  }

  /// docs/theory.md §2.5 and §5.1.
  /// Left (i) and right (j) states reconstructed to the pair midpoint, normal velocities,
  /// and the interface velocity s = v0_ij . n, for pairs [k0, k1).
  template <Limiter L>
  void fill_batch(std::size_t k0, std::size_t k1, Block& blk) const {
    // Local restrict pointers: the block's stores cannot alias the particle data, so the
    // loads need not be repeated after each store.
    const std::uint32_t* __restrict pi = pairs_.i.data();
    const std::uint32_t* __restrict pj = pairs_.j.data();
    const Real* __restrict nrm = pairs_.dx.data();
    const Real* __restrict dist = pairs_.r.data();
    const Real* __restrict rho = prho_.data();
    const Real* __restrict vel = pv_.data();
    const Real* __restrict vel0 = pv0_.data();
    const Real* __restrict grho = grho_.data();
    const Real* __restrict gvel = gvel_.data();
    Real* __restrict rl = blk.rl.data();
    Real* __restrict rr = blk.rr.data();
    Real* __restrict ul = blk.ul.data();
    Real* __restrict ur = blk.ur.data();
    Real* __restrict sv = blk.s.data();
    Real* __restrict vl = blk.vl.data();
    Real* __restrict vr = blk.vr.data();
    for (std::size_t k = k0; k < k1; ++k) {
      const std::size_t i = pi[k], j = pj[k], o = k - k0;
      const Eigen::Map<const V> n(nrm + k * D);
      const Eigen::Map<const V> vi(vel + i * D), vj(vel + j * D);
      Real rho_l = rho[i], rho_r = rho[j];
      V v_l = vi, v_r = vj;
      if constexpr (L != Limiter::none) {
        const V dxv = dist[k] * n;
        const Real drho = rho_r - rho_l;
        rho_l += 0.5 * lim<L>(Eigen::Map<const V>(grho + i * D).dot(dxv), drho);
        rho_r -= 0.5 * lim<L>(Eigen::Map<const V>(grho + j * D).dot(dxv), drho);
        const Eigen::Map<const M> gi(gvel + i * D * D), gj(gvel + j * D * D);
        const V ai = gi * dxv, aj = gj * dxv;
        for (int a = 0; a < D; ++a) {
          const Real dva = vj[a] - vi[a];
          v_l[a] += 0.5 * lim<L>(ai[a], dva);
          v_r[a] -= 0.5 * lim<L>(aj[a], dva);
        }
      }
      rl[o] = rho_l;
      rr[o] = rho_r;
      ul[o] = v_l.dot(n);
      ur[o] = v_r.dot(n);
      sv[o] = 0.5 * (Eigen::Map<const V>(vel0 + i * D) + Eigen::Map<const V>(vel0 + j * D)).dot(n);
      if constexpr (D > 1) {
        Eigen::Map<V>(vl + o * D) = v_l;
        Eigen::Map<V>(vr + o * D) = v_r;
      }
    }
  }

  /// docs/theory.md §2.2-§2.3 (paper eq. 5); with an overlap §7.3 (paper eq. 10) and §7.4.
  /// d(w Phi)_i/dt = -w_i sum_j vol_j 2 F_ij . gradW_ij; dw_i/dt = w_i sum_j vol_j
  /// (v0_j - v0_i) . gradW_ij; dx_i/dt = v0_i; gravity m_i g. With renormalisation
  /// gradW_ij -> (L_i + L_j)/2 gradW_ij (antisymmetric, so still conservative); the
  /// Riemann flux acts along n, so only the component n . gradW enters the fluxes.
  /// Per pair, once for both particles: the mass term 2 (n . gradW) F_m, the ALE volume
  /// term (v0_j - v0_i) . gradW and the momentum flux vector, added to i with weight
  /// w_i vol_j and to j with w_j vol_i (into dm, dw, dp, or the slice's spill list for
  /// shared particles: pair_fluxes()).
  ///
  /// Particle i's own terms are summed in registers over its run of pairs (the list is
  /// sorted by i; the j terms it receives come from pairs before its run), from the
  /// value already in dm/dw/dp: the same additions in the same order as one at a time.
  template <bool Renorm, bool Difference>
  void scatter(std::size_t k0, std::size_t k1, const Block& blk, std::vector<Spill>& spilled, Real* dm, Real* dw,
               Real* dp) const {
    const std::size_t n_solid = n_ + ghosts_.size();
    const Real* w = state_.data() + ow();
    constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
    std::size_t cur = none;  // particle i of the current run, its sums unless shared
    bool cur_shared = false;
    Real sm = 0, sw = 0;
    V sp = V::Zero();
    const auto flush = [&] {
      if (cur == none || cur_shared) return;
      dm[cur] = sm;
      dw[cur] = sw;
      vec(dp + cur * D) = sp;
    };
    const auto spill = [&](std::size_t q, Real m_q, Real w_q, const V& p_q) {
      Spill e{static_cast<std::uint32_t>(q), m_q, w_q, {}};
      for (int d = 0; d < D; ++d) e.mv[static_cast<std::size_t>(d)] = p_q[d];
      spilled.push_back(e);
    };
    for (std::size_t k = k0; k < k1; ++k) {
      const std::size_t i = pairs_.i[k], j = pairs_.j[k], o = k - k0;
      if (i != cur) {
        flush();
        cur = i;
        cur_shared = shared_[i] != 0;
        if (!cur_shared) {
          sm = dm[i];
          sw = dw[i];
          sp = Eigen::Map<const V>(dp + i * D);
        }
      }
      const Eigen::Map<const V> n(&pairs_.dx[k * D]);
      V gw = g_[k] * n;
      Real gn = g_[k];
      if constexpr (Renorm) {
        const Eigen::Map<const M> li(&lmat_[i * D * D]);
        const M lsum = j < n_solid ? M(li + Eigen::Map<const M>(&lmat_[j * D * D])) : M(2.0 * li);
        gw = 0.5 * (lsum * gw);
        gn = n.dot(gw);
      }
      const Real mf = blk.mf[o];
      V fp = (2.0 * gn * blk.pf[o]) * n;
      if constexpr (D > 1) {
        // Tangential velocity upwinded with the sign of the mass flux.
        const V up = mf >= 0 ? V(Eigen::Map<const V>(&blk.vl[o * D])) : V(Eigen::Map<const V>(&blk.vr[o * D]));
        const V vt = up - up.dot(n) * n;
        fp += (2.0 * gn * mf) * vt;
      }
      const Real fm = 2.0 * gn * mf;
      const Real tv = (Eigen::Map<const V>(&pv0_[j * D]) - Eigen::Map<const V>(&pv0_[i * D])).dot(gw);
      // The momentum flux as particle q sees it: with p_E - p_q where q is touched.
      const auto flux = [&](std::size_t q) -> V {
        if constexpr (Difference) return fp - ((2.0 * gn) * pown_[q]) * n;
        return fp;
      };
      // i subtracts the fluxes, j adds them; the ALE term enters both with +. A spilled
      // term is stored negated for i (negation is exact: adding it equals subtracting).
      const Real a_i = w[i] * pvol_[j];
      if (cur_shared) {
        spill(i, -(a_i * fm), a_i * tv, V(-(a_i * flux(i))));
      } else {
        sm -= a_i * fm;
        sw += a_i * tv;
        sp -= a_i * flux(i);
      }
      if (j >= n_) continue;
      const Real a_j = w[j] * pvol_[i];
      if (shared_[j]) {
        spill(j, a_j * fm, a_j * tv, V(a_j * flux(j)));
      } else {
        dm[j] += a_j * fm;
        dw[j] += a_j * tv;
        vec(dp + j * D) += a_j * flux(j);
      }
    }
    flush();
  }

  /// dx/dt = v0 and gravity, after the pair sums.
  void finish_rhs(std::span<Real> dudt) const {
    Real* dx = dudt.data();
    Real* dp = dudt.data() + op();
    const Real* m = state_.data() + om();
#pragma omp parallel for schedule(static) if (n_ > parallel_min)
    for (std::size_t p = 0; p < n_; ++p) {
      for (int d = 0; d < D; ++d) dx[p * D + d] = pv0_[p * D + d];
      Eigen::Map<V> sp(dp + p * D);
      sp += m[p] * gravity_;
    }
  }

  Settings set_;
  Tait eos_;
  Box bounds_;
  std::array<BoundarySpec, 2 * D> bc_{};
  std::array<bool, D> periodic_{};
  std::array<bool, 2 * D> buffered_{};
  V gravity_ = V::Zero();
  V v0_prescribed_ = V::Zero();
  std::shared_ptr<const Kernel> kernel_;
  std::shared_ptr<const RiemannSolver> riemann_;
  NeighbourSearch<D> search_;

  std::size_t n_ = 0;
  Real h_ = 0, radius_ = 0, skin_ = 0;
  std::vector<Real> state_;
  mutable std::vector<Real> h_all_;

  // Points: real [0, n), ghosts, external. Position and volume are the effective ones
  // (x_bar, w_bar) when an overlap is set.
  std::vector<Real> px_, pvol_, prho_, pv_, pv0_;
  std::vector<Real> grho_, gvel_, lmat_;
  std::vector<Real> pown_;  // see mark_touched()
  std::vector<Ghost> ghosts_;
  std::size_t n_ext_ = 0;

  PairList<D> candidates_;   // within R (1 + skin) at the last rebuild
  std::vector<Real> x_ref_;  // real particles' positions at the last rebuild
  bool candidates_valid_ = false;
  std::size_t searches_ = 0;
  PairList<D> pairs_;  // within R; dx holds unit normals after build_geometry()
  std::vector<Real> g_;
  std::vector<std::uint32_t> ifirst_, jfirst_;  // see index_pairs()
  std::vector<std::uint32_t> jpairs_;
  std::vector<std::uint32_t> slice_total_;             // index_pairs(): j entries per slice
  std::vector<std::vector<std::uint32_t>> jfill_;      // index_pairs(): per-slice cursors
  std::vector<std::size_t> slice_start_;  // filter_candidates(): output offset per thread
  std::vector<std::size_t> slice_first_;  // index_pairs(): first particle per slice
  std::vector<char> shared_;               // index_pairs(): terms from several slices
  std::vector<Block> blocks_;                // Riemann scratch, one per thread
  std::vector<std::vector<Spill>> spills_;   // pair_fluxes(): one per particle slice

  Overlap overlap_;
  bool overlap_active_ = false;
  bool geometry_overlap_ = false;
  bool geometry_dirty_ = true;
};

}  // namespace pelton::sph
