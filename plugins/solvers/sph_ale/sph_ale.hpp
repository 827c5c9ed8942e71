#pragma once
// SPH-ALE (Vila 1999) particle domain, docs/theory.md §2 and §7 (paper eqs 5, 10).
//
// State vector (combined linearly by the core's Integrator), n particles, dimension D:
//     [ x (n*D) | w (n) | m = w rho (n) | m v (n*D) ]
// Positions and vectors are stored interleaved per particle (x0 y0 x1 y1 ...), which is
// what ParticleCoupling exposes; every other field is its own contiguous array (SoA).
//
// What is where (docs/adr/0008-core-point-and-mesh-layer.md):
// - the equations: physics.hpp, one function per term, citing theory.md;
// - the points, pairs and loops: the core's point layer (pelton/layer/). The points are a
//   layer::PointSet: the particles (owned, with global ids: the fluid particles, then,
//   with open_boundaries = "buffer", the particles of the open faces' buffers, theory
//   §2.10, whose count changes at step ends), then their mirror images across
//   non-periodic faces without a buffer (layer::MirrorImages, the ghost particles), then external
//   points (FV cells in a coupling overlap); images and external points are the halo,
//   neighbours only. The pair list (each pair i < j once, sorted by i) is a
//   layer::VerletPairs (cell search with a skin, reused while particles move less than
//   half of it, filtered at every use, so it always equals a fresh search). Per-particle
//   sums (moment matrices, MUSCL gradients, the fluxes) go through a
//   layer::OrderedScatter over the layer::PairIndex's slices (each pair once, its terms
//   added to both particles; for the fluxes reconstruction and one RiemannSolver::solve()
//   per block of 1024 pairs, docs/adr/0007): the serial loop's sums, to the bit, for any
//   number of threads.
// - this file: the state, the Domain and ParticleCoupling interfaces, and which physics
//   runs in which loop.
// A pair with a halo point updates the particle alone. The flux is added to i and
// subtracted from j with the same product w_i w_j, so total mass and momentum are
// conserved to round-off (periodic faces: minimum image, no images).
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

#include "pelton/boundary.hpp"
#include "pelton/communicator.hpp"
#include "pelton/domain.hpp"
#include "pelton/kernel.hpp"
#include "pelton/layer/pair_loop.hpp"
#include "pelton/layer/point_set.hpp"
#include "pelton/layer/verlet.hpp"
#include "pelton/limiter.hpp"
#include "pelton/parallel.hpp"
#include "pelton/riemann.hpp"
#include "pelton/simd.hpp"
#include "physics.hpp"
#include "settings.hpp"

namespace pelton::sph {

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
        comm_(ctx.comm ? ctx.comm : serial_communicator()),
        stop_(ctx.stop_requested),
        images_(image_faces(ctx, s), face_planes(ctx.bounds), true) {
    // A stop during a long step (Context::stop_requested) ends the pair loops early; rhs()
    // then returns a failure and the run rolls the step back.
    scatter_.set_stop(stop_);
    grad_scatter_.set_stop(stop_);
    moment_scatter_.set_stop(stop_);
    if (ctx.dim != D) throw std::invalid_argument("sph-ale: context dimension differs from the template");
    if (!kernel_ || !riemann_) throw std::invalid_argument("sph-ale: kernel and Riemann solver required");
    if (!ctx.initial) throw std::invalid_argument("sph-ale: no initial condition");
    for (int f = 0; f < 2 * D; ++f) {
      bc_[static_cast<std::size_t>(f)] = ctx.boundaries[static_cast<std::size_t>(f)];
      wall_[static_cast<std::size_t>(f)] = ctx.boundaries[static_cast<std::size_t>(f)].type == BoundaryType::wall;
    }
    for (int d = 0; d < D; ++d) {
      periodic_[d] = bc_[static_cast<std::size_t>(2 * d)].type == BoundaryType::periodic;
      gravity_[d] = ctx.gravity[static_cast<std::size_t>(d)];
      v0_prescribed_[d] = s.transport_velocity[static_cast<std::size_t>(d)];
    }
    // Faces near which particles do not follow the flow (see transport_ramp()), and the
    // open faces with a particle buffer beyond them instead (§2.10, ADR 0011).
    for (int f = 0; f < 2 * D; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      const BoundaryType t = bc_[fi].type;
      open_[fi] = has_buffer(s, t);
      any_open_ = any_open_ || open_[fi];
      buffered_[fi] = t != BoundaryType::periodic && !open_[fi] && (s.transport == Transport::prescribed || is_open(t));
    }

    const Lattice lat = make_lattice(D, bounds_, s.particles);
    const auto lattice_points = static_cast<std::size_t>(lat.total(D));
    h_ = s.h_over_dx * lat.spacing[0];
    radius_ = kernel_->support() * h_;
    verlet_ = layer::VerletPairs<D>(periodic_, lower_of(bounds_), upper_of(bounds_), radius_, s.skin);
    if (!layer::PairSearch<D>(periodic_, lower_of(bounds_), upper_of(bounds_)).radius_fits(radius_))
      throw std::invalid_argument("sph-ale: periodic axis shorter than 3 kernel supports");
    Real w0 = 1;
    for (int d = 0; d < D; ++d) w0 *= lat.spacing[d];

    // The lattice points in the fluid regions (all of them without regions), x fastest.
    const auto lattice_point = [&](std::size_t index) { return lat.point(bounds_, index, D); };
    std::vector<std::size_t> fluid_points;
    const bool all_fluid = s.fluid.empty() && s.obstacles.empty();
    // One pass over the lattice: fluid points outside the obstacles, and the wall points
    // (docs/theory.md §2.9): the points inside an obstacle and within the neighbour reach
    // of its surface (deeper ones are nobody's neighbours), with the normal of the nearest
    // surface point of the obstacle they lie deepest in. Fixed for the run: nothing of them
    // is checkpointed.
    obstacles_ = s.obstacles;
    if (!all_fluid) {
      for (std::size_t q = 0; q < lattice_points; ++q) {
        const std::array<Real, 3> x = lattice_point(q);
        const auto [depth, which] = deepest_obstacle(x.data());
        if (depth >= 0) {
          if (depth < verlet_.reach()) add_wall_point(x.data(), which);
        } else if (in_fluid(s.fluid, x.data(), D)) {
          fluid_points.push_back(q);
        }
      }
      if (fluid_points.empty())
        throw std::invalid_argument(s.obstacles.empty() ? "sph-ale: the fluid regions hold no lattice point"
                                                        : "sph-ale: every fluid lattice point lies inside an obstacle");
    }
    pts_.walls = wall_x_.size() / D;
    n_ = all_fluid ? lattice_points : fluid_points.size();
    nf_ = n_;
    pts_.owned = n_;
    pts_.number(comm_->first_global_id(n_));
    next_gid_ = pts_.gid.empty() ? comm_->first_global_id(0) : pts_.gid.back() + 1;
    for (int d = 0; d < D; ++d) spacing_[d] = lat.spacing[d], count_[d] = lat.count[d];
    w0_ = w0;
    buffer_width_ = 2.0 * radius_;
    state_.assign(n_ * (2 * D + 2), 0.0);
    for (std::size_t p = 0; p < n_; ++p) {
      const std::array<Real, 3> x = lattice_point(all_fluid ? p : fluid_points[p]);
      std::array<Real, 3> v{0, 0, 0};
      Real rho = 0;
      ctx.initial(x.data(), rho, v.data());
      for (int d = 0; d < D; ++d) state_[p * D + d] = x[d];
      state_[ow() + p] = w0;
      state_[om() + p] = w0 * rho;
      for (int d = 0; d < D; ++d) state_[op() + p * D + d] = w0 * rho * v[d];
    }
    if (any_open_) {
      update_primitives(0.0);
      (void)exchange_particles();  // the buffers' first particles (§2.10)
    }
    state_changed(0.0);
  }

  // ---- Domain ---------------------------------------------------------------------------
  [[nodiscard]] std::string method() const override { return "sph"; }
  [[nodiscard]] std::size_t points() const override { return nf_; }
  [[nodiscard]] std::span<Real> state() override { return state_; }

  void state_changed(Real t) override {
    update_primitives(t);
    if (overlap_active_) {
      geometry_dirty_ = true;  // the coupling's set_overlap() comes before the next rhs
    } else {
      build_geometry();
    }
  }

  [[nodiscard]] std::optional<Failure> rhs(Real t, std::span<Real> dudt) override {
    if (dudt.size() != state_.size()) throw std::invalid_argument("sph-ale: rhs size mismatch");
    if (geometry_dirty_ || geometry_overlap_ != overlap_active_) build_geometry();
    if (geometry_dirty_ || stop_requested()) return failure(0, "stopped at a stop request");
    pts_.exchange(*comm_, pts_.rho, 1);  // remote halo (none in a serial run)
    pts_.exchange(*comm_, pts_.v, D);
    pts_.exchange(*comm_, pts_.v0, D);
    wall_states();  // before the images: some mirror wall points
    ghost_states(t);
    if (set_.limiter != Limiter::none) gradients();
    if (grad_scatter_.stopped() || stop_requested()) return failure(0, "stopped at a stop request");
    std::size_t failed = 0;
    switch (set_.limiter) {
      case Limiter::none: failed = pair_fluxes<Limiter::none>(dudt); break;
      case Limiter::minmod: failed = pair_fluxes<Limiter::minmod>(dudt); break;
      case Limiter::van_leer: failed = pair_fluxes<Limiter::van_leer>(dudt); break;
      case Limiter::superbee: failed = pair_fluxes<Limiter::superbee>(dudt); break;
      case Limiter::unlimited: failed = pair_fluxes<Limiter::unlimited>(dudt); break;
    }
    if (scatter_.stopped()) return failure(0, "stopped at a stop request");
    if (failed < pairs_.size()) return failure(pairs_.i[failed], "vacuum in Riemann problem");
    finish_rhs(dudt);
    return std::nullopt;
  }

  /// docs/theory.md §6.2.
  /// cfl * min_i h_i / max_i (c_i + |v_i - v0_i|): the signal speed relative to the
  /// particle's own motion (the Riemann problems are solved in frames moving with v0).
  /// This rank's particles only: the run loop reduces over ranks (Communicator::min).
  [[nodiscard]] Real stable_dt(Real cfl) const override {
    Real smax = 0;
    const Real* rho = pts_.rho.data();
    const Real* v = pts_.v.data();
    const Real* v0 = pts_.v0.data();
    // max is exact, so the reduction does not depend on the thread count.
#pragma omp parallel for schedule(static) reduction(max : smax) if (n_ > parallel_min)
    for (std::size_t i = 0; i < n_; ++i) {
      const Real c = eos_.sound_speed(rho[i]);
      Real rel2 = 0;
      for (int d = 0; d < D; ++d) {
        const Real e = v[i * D + d] - v0[i * D + d];
        rel2 += e * e;
      }
      smax = std::max(smax, physics::signal_speed(c, rel2));
    }
    return smax > 0 ? cfl * h_ / smax : std::numeric_limits<Real>::infinity();
  }

  /// Wraps positions back into the box along periodic axes (only between steps: inside
  /// a step the integrator combines positions linearly, which a jump by a period breaks).
  void end_step(Real t) override {
    bool moved = any_open_ && exchange_particles();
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
  /// the pair order (hence every sum, to the last bit) depends on them through the image
  /// set. With an overlap, then the count and positions of the cells it searched with.
  /// With open-boundary buffers (§2.10) first the particle count, where the buffers begin,
  /// the next global id and the particles' ids: [n, n_fluid, next id, ids (n)], then the
  /// reference positions (n D, or none) and the searched cells (count, positions).
  [[nodiscard]] std::vector<Real> checkpoint_extra() const override {
    std::vector<Real> extra;
    if (any_open_) {
      extra = {static_cast<Real>(n_), static_cast<Real>(nf_), static_cast<Real>(next_gid_)};
      for (std::size_t i = 0; i < n_; ++i) extra.push_back(static_cast<Real>(pts_.gid[i]));
    }
    if (!verlet_.valid()) return extra;
    extra.insert(extra.end(), verlet_.reference().begin(), verlet_.reference().end());
    if (!geometry_overlap_) return extra;
    extra.push_back(static_cast<Real>(search_cells_x_.size() / D));
    extra.insert(extra.end(), search_cells_x_.begin(), search_cells_x_.end());
    return extra;
  }

  /// The checkpoint's particle count (open-boundary buffers change it during a run).
  bool resize_for_restore(std::size_t values, std::span<const Real> extra) override {
    if (!any_open_) return false;
    if (extra.size() < 3) throw std::invalid_argument("sph-ale: checkpoint without the open-boundary particle count");
    const auto n = static_cast<std::size_t>(extra[0]);
    if (values != n * (2 * D + 2))
      throw std::invalid_argument("sph-ale: checkpoint holds " + std::to_string(values) + " state values for " +
                                  std::to_string(n) + " particles");
    n_ = n;
    state_.assign(values, 0.0);
    return true;
  }

  void restore(Real t, std::span<const Real> extra) override {
    if (any_open_) extra = restore_particles(extra);
    if (!extra.empty()) {
      // [reference positions (n * D) | with an overlap: cell count, cell positions]
      const std::size_t nref = n_ * D;
      const std::size_t ncells = extra.size() > nref ? static_cast<std::size_t>(extra[nref]) : 0;
      if (extra.size() < nref || (extra.size() > nref && extra.size() != nref + 1 + ncells * D))
        throw std::invalid_argument("sph-ale: checkpoint holds " + std::to_string(extra.size()) +
                                    " neighbour-search values for " + std::to_string(nref) +
                                    " reference positions (and the searched cells)");
      // Redo that search at those positions (it depends on nothing else: the effective
      // positions and the cells' positions), then come back to the current ones: the
      // candidates are reused from there, as they were. The coupling sets the real
      // overlap before the next right-hand side.
      const std::vector<Real> now(state_.begin(), state_.begin() + static_cast<std::ptrdiff_t>(nref));
      std::copy(extra.begin(), extra.begin() + static_cast<std::ptrdiff_t>(nref), state_.begin());
      verlet_.invalidate();
      update_primitives(t);
      overlap_ = Overlap{};
      if (extra.size() > nref) {
        overlap_.cells.x.assign(extra.begin() + static_cast<std::ptrdiff_t>(nref + 1), extra.end());
        overlap_.cells.volume.assign(ncells, 1.0);
        overlap_.cells.rho.assign(ncells, eos_.rho0);
        overlap_.cells.v.assign(ncells * D, 0.0);
      }
      overlap_active_ = extra.size() > nref;
      build_geometry();
      std::copy(now.begin(), now.end(), state_.begin());
    } else {
      verlet_.invalidate();
    }
    state_changed(t);
  }

  [[nodiscard]] Totals totals() const override {
    Totals tot;  // the fluid particles: the buffers are boundary data (§2.10)
    for (std::size_t i = 0; i < nf_; ++i) tot.mass += state_[om() + i];
    for (std::size_t i = 0; i < nf_; ++i)
      for (int d = 0; d < D; ++d) tot.momentum[static_cast<std::size_t>(d)] += state_[op() + i * D + d];
    return tot;
  }

  [[nodiscard]] Samples samples() const override { return sample_range(0, nf_); }
  [[nodiscard]] std::array<std::vector<Real>, 3> block_faces() const override { return {}; }  // points

  [[nodiscard]] Samples sample_range(std::size_t begin, std::size_t end) const override {
    if (begin > end || end > nf_) throw std::out_of_range("sph-ale: sample_range beyond the particles");
    const std::size_t m_pts = end - begin;
    const auto at = [this](std::size_t i) { return state_.begin() + static_cast<std::ptrdiff_t>(i); };
    Samples s;
    s.dim = D;
    s.x.assign(at(begin * D), at(end * D));
    s.weight.assign(at(ow() + begin), at(ow() + end));
    s.rho.resize(m_pts);
    s.p.resize(m_pts);
    s.v.resize(m_pts * D);
    for (std::size_t k = 0; k < m_pts; ++k) {
      const std::size_t i = begin + k;
      const Real m = state_[om() + i];
      s.rho[k] = m / state_[ow() + i];
      s.p[k] = eos_.pressure(s.rho[k]);
      for (int d = 0; d < D; ++d) s.v[k * D + d] = state_[op() + i * D + d] / m;
    }
    return s;
  }

  [[nodiscard]] std::optional<Failure> check() const override {
    for (std::size_t i = 0; i < n_; ++i) {
      bool finite = std::isfinite(state_[ow() + i]) && std::isfinite(state_[om() + i]);
      for (int d = 0; d < D; ++d)
        finite = finite && std::isfinite(state_[i * D + d]) && std::isfinite(state_[op() + i * D + d]);
      if (!finite) return failure(i, "non-finite state");
      for (int d = 0; d < D; ++d) {
        if (periodic_[d] || i >= nf_) continue;  // buffer particles are beyond their face (§2.10)
        const Real x = state_[i * D + d];
        if (x < bounds_.lower[d] || x > bounds_.upper[d])
          return failure(i, std::string("particle left the box through the ") + "xyz"[d] +
                                (x < bounds_.lower[d] ? "min" : "max") + " face");
      }
      for (std::size_t k = 0; k < obstacles_.size(); ++k)
        // The lattice resolves a surface to dx/2 (a curved one has notches that deep between
        // its wall points): a particle more than dx inside has gone through.
        if (obstacles_[k].depth(&state_[i * D], D) > spacing_[0])
          return failure(i, "particle entered obstacle " + std::to_string(k) + " (more than dx inside it)");
      if (!(state_[ow() + i] > 0)) return failure(i, "non-positive volume");
      const Real rho = state_[om() + i] / state_[ow() + i];
      if (!(rho > 0)) return failure(i, "non-positive density");
      if (rho < eos_.vacuum_density()) return failure(i, "vacuum (cavitation): density below 1 % of rho0");
    }
    return std::nullopt;
  }

  [[nodiscard]] ParticleCoupling* particle_coupling() override { return this; }

  // ---- ParticleCoupling -------------------------------------------------------------------
  // The fluid particles [0, n_fluid): the buffers (§2.10) are not coupled.
  [[nodiscard]] std::size_t count() const override { return nf_; }
  [[nodiscard]] std::span<const Real> positions() const override { return {state_.data(), nf_ * D}; }
  [[nodiscard]] std::span<const Real> volumes() const override { return {state_.data() + ow(), nf_}; }
  [[nodiscard]] std::span<const Real> smoothing_lengths() const override {
    // Filled on first use: only couplings ask, and h is one constant.
    if (h_all_.size() != nf_) h_all_.assign(nf_, h_);
    return h_all_;
  }
  [[nodiscard]] std::span<const Real> densities() const override { return {pts_.rho.data(), nf_}; }
  [[nodiscard]] std::span<const Real> velocities() const override { return {pts_.v.data(), nf_ * D}; }
  [[nodiscard]] const Kernel& kernel() const override { return *kernel_; }

  void set_overlap(Overlap o) override {
    if (!o.w_bar.empty() && (o.w_bar.size() != nf_ || o.x_bar.size() != nf_ * D))
      throw std::invalid_argument("sph-ale: overlap w_bar/x_bar sizes do not match the particles");
    const std::size_t ne = o.cells.size();
    if (o.cells.x.size() != ne * D || o.cells.rho.size() != ne || o.cells.v.size() != ne * D)
      throw std::invalid_argument("sph-ale: overlap cell arrays have inconsistent sizes");
    if (!obstacles_.empty() && (!o.w_bar.empty() || ne > 0))
      throw std::invalid_argument(
          "sph-ale: a domain with obstacles cannot be coupled with FV blocks yet (the cells would need wall "
          "points too); remove the obstacles or the coupling");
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
        {"points: positions, volumes, rho, v, v0 (particles, ghosts, cells), global ids", pts_.bytes(), "always"},
        {"wall/periodic ghosts", images_.bytes() + capacity_bytes(image_massless_), "boundary faces within a kernel support"},
        {"obstacle wall points: positions, normals, pairs, Shepard sums",
         capacity_bytes(wall_x_, wall_n_) + wall_pairs_.capacity() * sizeof(std::uint32_t) +
             wall_sums_.capacity() * sizeof(physics::WallSums<D>),
         obstacles_.empty() ? "not allocated: no obstacles" : std::to_string(pts_.walls) + " wall points"},
        {"Verlet candidates (i, j) and their reference positions", verlet_.bytes(),
         "skin = " + short_number(set_.skin) + " (reused until a particle moves skin R / 2)"},
        {"pairs (i, j, normal, r), kernel gradients, pair index, particle slices, shared-particle marks",
         capacity_bytes(pairs_.i, pairs_.j, pairs_.dx, pairs_.r, g_) + index_.bytes(), "always"},
        at_first_step({"MUSCL gradients of rho and v", capacity_bytes(grho_, gvel_),
                       muscl ? "limiter = " + std::string(limiter_names[static_cast<int>(set_.limiter)]) + " (MUSCL)"
                             : "not allocated: limiter = none"},
                      muscl ? pts_.x.size() * (1 + D) * sizeof(Real) : 0),
        {"kernel values W per pair (wall points, shifting), shift sums", capacity_bytes(w_, shift_s_, shift_k_),
         pts_.walls > 0 || set_.shifting > 0 ? "obstacles or shifting > 0" : "not allocated: no obstacles, shifting = 0"},
        {"renormalisation matrices L_i", capacity_bytes(lmat_),
         set_.renormalise ? "renormalise = true" : "not allocated: renormalise = false"},
        {"overlap: w_bar, x_bar, cells, pressure difference terms",
         capacity_bytes(overlap_.w_bar, overlap_.x_bar, overlap_.cells.x, overlap_.cells.volume, overlap_.cells.rho,
                        overlap_.cells.v, pown_),
         overlap_active_ ? "FV cells overlap the particles" : "not allocated: no overlap"},
    };
    std::size_t scratch = scatter_.spill_bytes() + grad_scatter_.spill_bytes() + moment_scatter_.spill_bytes();
    for (const auto& b : scatter_.scratch()) scratch += capacity_bytes(b.rl, b.ul, b.rr, b.ur, b.s, b.mf, b.pf, b.vl, b.vr) +
                                                        capacity_bytes(b.sl, b.sr, b.al, b.ar);
    out.push_back({"Riemann batch scratch (" + std::to_string(scatter_.scratch().size()) + " x " +
                       std::to_string(Scatter::block_pairs) + " pairs) and shared-particle terms",
                   scratch, "one block per thread"});
    return out;
  }

  // ---- introspection (tests, diagnostics) ---------------------------------------------
  [[nodiscard]] Real smoothing_length() const { return h_; }
  [[nodiscard]] Real support_radius() const { return radius_; }
  [[nodiscard]] std::size_t pair_count() const { return pairs_.size(); }
  [[nodiscard]] std::size_t ghost_count() const { return images_.size(); }
  /// Cell searches run so far (the Verlet list is reused in between).
  [[nodiscard]] std::size_t searches() const { return verlet_.searches(); }
  /// Transport velocities of the particles (n * D), as used by the last rhs.
  [[nodiscard]] std::span<const Real> transport_velocities() const { return {pts_.v0.data(), n_ * D}; }
  /// The points as the pair loops see them (particles, ghosts, external points).
  [[nodiscard]] const layer::PointSet<D>& point_set() const { return pts_; }
  /// §2.10: fluid particles [0, fluid_count()), then the open-boundary buffers' particles.
  [[nodiscard]] std::size_t fluid_count() const { return nf_; }
  [[nodiscard]] std::size_t buffer_count() const { return n_ - nf_; }
  /// The global id the next created particle gets.
  [[nodiscard]] std::uint64_t next_global_id() const { return next_gid_; }
  [[nodiscard]] std::span<const std::uint64_t> global_ids() const { return pts_.gid; }

 private:
  using Rates = physics::Rates<D>;

  /// Riemann batch of one block of pairs (per-thread scratch, so the batch stays in cache).
  struct Block {
    std::vector<Real> rl, ul, rr, ur, s, mf, pf, vl, vr;
    std::vector<Real> sl, sr, al, ar;  // slopes along dx before limiting: rho, v (D per pair)
  };
  using Scatter = layer::OrderedScatter<Rates, Block>;
  struct NoScratch {};
  using GradientScatter = layer::OrderedScatter<physics::GradientTerms<D>, NoScratch>;

  /// A pair's term of one point's moment matrix (renormalisation()).
  struct MomentTerms {
    M a = M::Zero();
    PELTON_ALWAYS_INLINE MomentTerms& operator+=(const MomentTerms& o) {
      a += o.a;
      return *this;
    }
  };
  using MomentScatter = layer::OrderedScatter<MomentTerms, NoScratch>;
  struct MomentSink {
    Real* a;
    PELTON_ALWAYS_INLINE void zero(std::size_t p) const {
      for (int d = 0; d < D * D; ++d) a[p * D * D + d] = 0;
    }
    [[nodiscard]] PELTON_ALWAYS_INLINE MomentTerms load(std::size_t p) const {
      return {M(Eigen::Map<const M>(a + p * D * D))};
    }
    PELTON_ALWAYS_INLINE void store(std::size_t p, const MomentTerms& t) const { Eigen::Map<M>(a + p * D * D) = t.a; }
    PELTON_ALWAYS_INLINE void add(std::size_t p, const MomentTerms& t) const { Eigen::Map<M>(a + p * D * D) += t.a; }
  };

  /// The MUSCL gradient sums of the owned particles, as the ordered scatter adds into them.
  struct GradientSink {
    Real* gr;
    Real* gv;
    using T = physics::GradientTerms<D>;
    PELTON_ALWAYS_INLINE void zero(std::size_t p) const {
      for (int d = 0; d < D; ++d) gr[p * D + d] = 0;
      for (int d = 0; d < D * D; ++d) gv[p * D * D + d] = 0;
    }
    [[nodiscard]] PELTON_ALWAYS_INLINE T load(std::size_t p) const {
      return {V(Eigen::Map<const V>(gr + p * D)), M(Eigen::Map<const M>(gv + p * D * D))};
    }
    PELTON_ALWAYS_INLINE void store(std::size_t p, const T& t) const {
      Eigen::Map<V>(gr + p * D) = t.gr;
      Eigen::Map<M>(gv + p * D * D) = t.gv;
    }
    PELTON_ALWAYS_INLINE void add(std::size_t p, const T& t) const {
      Eigen::Map<V>(gr + p * D) += t.gr;
      Eigen::Map<M>(gv + p * D * D) += t.gv;
    }
  };

  /// The right-hand side of the owned particles, as the ordered scatter adds into it.
  struct RateSink {
    Real* dm;
    Real* dw;
    Real* dp;
    PELTON_ALWAYS_INLINE void zero(std::size_t p) const {
      dm[p] = 0;
      dw[p] = 0;
      for (int d = 0; d < D; ++d) dp[p * D + d] = 0;
    }
    [[nodiscard]] PELTON_ALWAYS_INLINE Rates load(std::size_t p) const { return {dm[p], dw[p], V(Eigen::Map<const V>(dp + p * D))}; }
    PELTON_ALWAYS_INLINE void store(std::size_t p, const Rates& r) const {
      dm[p] = r.m;
      dw[p] = r.w;
      Eigen::Map<V>(dp + p * D) = r.mv;
    }
    PELTON_ALWAYS_INLINE void add(std::size_t p, const Rates& r) const {
      dm[p] += r.m;
      dw[p] += r.w;
      Eigen::Map<V>(dp + p * D) += r.mv;
    }
  };

  static bool is_open(BoundaryType t) {
    return t == BoundaryType::transmissive || t == BoundaryType::inlet || t == BoundaryType::outlet;
  }
  /// §2.10: an open face of a Lagrangian domain with open_boundaries = "buffer".
  static bool has_buffer(const Settings& s, BoundaryType t) {
    return is_open(t) && s.open_boundaries == OpenBoundaries::buffer && s.transport == Transport::lagrangian;
  }
  /// Faces with mirror images: the non-periodic ones without a buffer.
  static std::array<bool, 2 * D> image_faces(const Context& ctx, const Settings& s) {
    std::array<bool, 2 * D> m{};
    for (std::size_t f = 0; f < 2 * D; ++f) {
      const BoundaryType t = ctx.boundaries[f].type;
      m[f] = t != BoundaryType::periodic && !has_buffer(s, t);
    }
    return m;
  }
  static std::array<Real, 2 * D> face_planes(const Box& b) {
    std::array<Real, 2 * D> p{};
    for (int d = 0; d < D; ++d) {
      p[static_cast<std::size_t>(2 * d)] = b.lower[d];
      p[static_cast<std::size_t>(2 * d + 1)] = b.upper[d];
    }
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

  [[nodiscard]] std::size_t ow() const { return n_ * D; }
  [[nodiscard]] std::size_t om() const { return n_ * D + n_; }
  [[nodiscard]] std::size_t op() const { return n_ * D + 2 * n_; }

  /// A stop request (Context::stop_requested): the step will be rolled back. A pair loop
  /// it ended early says so through its own stopped(), asked right after that loop (the
  /// flag stays set until the loop runs again, so asking it later would see an old stop).
  [[nodiscard]] bool stop_requested() const { return stop_ && stop_(); }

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

  /// docs/theory.md §2.4: the ramp at x, from the nearest buffered face (inlet, outlet and
  /// transmissive faces for lagrangian, every non-periodic face for prescribed). Lagrangian
  /// particles then never leave through (or open a gap at) an open boundary, and
  /// prescribed motion never pushes particles through any face.
  [[nodiscard]] Real transport_ramp(const Real* x) const {
    Real dmin = std::numeric_limits<Real>::infinity();
    for (int d = 0; d < D; ++d) {
      if (buffered_[static_cast<std::size_t>(2 * d)]) dmin = std::min(dmin, x[d] - bounds_.lower[d]);
      if (buffered_[static_cast<std::size_t>(2 * d + 1)]) dmin = std::min(dmin, bounds_.upper[d] - x[d]);
    }
    return physics::transport_ramp(dmin, radius_);
  }

  /// docs/theory.md §2.4: the transport field v0 at a point with flow velocity v (the same
  /// rule for particles and for external points, which are quadrature points of the
  /// particles' ALE integrals).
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

  /// rho, v and v0 of the particles from the state; the buffers' from their faces (§2.10).
  void update_primitives(Real t) {
    std::vector<Real>& prho = pts_.rho;
    std::vector<Real>& pv = pts_.v;
    std::vector<Real>& pv0 = pts_.v0;
    prho.resize(n_);
    pv.resize(n_ * D);
    pv0.resize(n_ * D);
    const Real* w = state_.data() + ow();
    const Real* m = state_.data() + om();
    const Real* mom = state_.data() + op();
    layer::for_each_owned(n_, parallel_min, [&](std::size_t i) {
      prho[i] = m[i] / w[i];
      for (int d = 0; d < D; ++d) pv[i * D + d] = mom[i * D + d] / m[i];
    });
    switch (set_.transport) {
      case Transport::eulerian:
        std::fill(pv0.begin(), pv0.end(), 0.0);
        break;
      case Transport::lagrangian:
        layer::for_each_owned(n_, parallel_min, [&](std::size_t i) {
          const Real a = transport_ramp(state_.data() + i * D);
          for (int d = 0; d < D; ++d) pv0[i * D + d] = a * pv[i * D + d];
        });
        break;
      case Transport::prescribed:
        for (std::size_t i = 0; i < n_; ++i) {
          const Real a = transport_ramp(state_.data() + i * D);
          for (int d = 0; d < D; ++d) pv0[i * D + d] = a * v0_prescribed_[d];
        }
        break;
    }
    if (any_open_) buffer_states(t);
  }

  // ---- §2.10 open-boundary buffers -----------------------------------------------------------
  /// The face whose buffer holds a particle at x (the first open face it lies beyond), or
  /// -1: a fluid particle.
  [[nodiscard]] int buffer_face_at(const Real* x) const {
    for (int f = 0; f < 2 * D; ++f)
      if (open_[static_cast<std::size_t>(f)] && physics::beyond_face(f, x[f / 2], images_.plane(f)) > 0) return f;
    return -1;
  }

  /// §2.10: the lattice column of face f (the lattice cells along the face's tangential
  /// axes, x fastest) that holds x; 0 in 1D.
  [[nodiscard]] std::size_t column_of(int f, const Real* x) const {
    std::size_t c = 0, stride = 1;
    for (int e = 0; e < D; ++e) {
      if (e == f / 2) continue;
      const auto count = static_cast<std::size_t>(count_[e]);
      const Real k = std::floor((x[e] - bounds_.lower[e]) / spacing_[e]);
      const std::size_t ke = k < 0 ? 0 : std::min(count - 1, static_cast<std::size_t>(k));
      c += ke * stride;
      stride *= count;
    }
    return c;
  }
  [[nodiscard]] std::size_t columns(int f) const {
    std::size_t n = 1;
    for (int e = 0; e < D; ++e)
      if (e != f / 2) n *= static_cast<std::size_t>(count_[e]);
    return n;
  }

  /// docs/theory.md §2.10 and §1.5: the state of each open face's buffer, column by column
  /// of the lattice along the face: the boundary state of the face (ghost_state) for the
  /// fluid particle of the column nearest the face (the first in index order at equal
  /// distance), with its tangential velocity. The buffer particles of the column take it
  /// and move with it (v0 = v). Columns without a fluid particle take rho0 at rest.
  void buffer_states(Real t) {
    std::vector<Real>& prho = pts_.rho;
    std::vector<Real>& pv = pts_.v;
    std::vector<Real>& pv0 = pts_.v0;
    for (int f = 0; f < 2 * D; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      if (!open_[fi]) continue;
      const int d = f / 2;
      const std::size_t nc = columns(f);
      std::vector<std::size_t> parent(nc, nf_);
      std::vector<Real> nearest(nc, -std::numeric_limits<Real>::infinity());
      for (std::size_t i = 0; i < nf_; ++i) {
        const std::size_t c = column_of(f, &state_[i * D]);
        const Real b = physics::beyond_face(f, state_[i * D + d], images_.plane(f));
        if (b > nearest[c]) nearest[c] = b, parent[c] = i;
      }
      buffer_rho_[fi].resize(nc);
      buffer_v_[fi].resize(nc * D);
      for (std::size_t c = 0; c < nc; ++c) {
        Real rho_p = eos_.rho0, un_p = 0;
        V v_p = V::Zero();
        if (parent[c] < nf_) {
          rho_p = prho[parent[c]];
          v_p = Eigen::Map<const V>(&pv[parent[c] * D]);
          un_p = v_p[d];
        }
        Real rho_g = 0, un_g = 0;
        ghost_state(bc_[fi], f, eos_, t, rho_p, un_p, rho_g, un_g);
        v_p[d] = un_g;
        buffer_rho_[fi][c] = rho_g;
        physics::vec<D>(&buffer_v_[fi][c * D]) = v_p;
      }
    }
    for (std::size_t i = nf_; i < n_; ++i) {
      const int f = buffer_face_[i - nf_];
      const auto fi = static_cast<std::size_t>(f);
      const std::size_t c = column_of(f, &state_[i * D]);
      prho[i] = buffer_rho_[fi][c];
      for (int d = 0; d < D; ++d) pv[i * D + d] = pv0[i * D + d] = buffer_v_[fi][c * D + d];
    }
  }

  /// docs/theory.md §2.10, at the end of a step (serial, in index order, so the result does
  /// not depend on the thread count): buffer particles now inside the box become fluid
  /// with their buffer's state, fluid particles beyond an open face join its buffer,
  /// buffer particles farther than the buffer width are removed, and each buffer gets new
  /// particles one lattice spacing beyond its outermost one (or beyond the fluid particle
  /// nearest the face) while they fall within the width. New particles take the face's
  /// state and volume w0, and the next global ids. The order: fluid particles (old
  /// order, then new ones), buffer particles (old order, then new ones). True if
  /// anything changed (the neighbour list is then rebuilt).
  bool exchange_particles() {
    struct Source {
      std::size_t old = 0;  // index of an existing particle, or
      int created = -1;     // the face of a new particle at x
      Real x[D] = {};
      int face = -1;        // its buffer, -1: fluid
    };
    std::vector<Source> fluid, buffer;
    bool changed = false;
    for (std::size_t i = 0; i < n_; ++i) {
      const int f = buffer_face_at(&state_[i * D]);
      if (f < 0) {
        if (i >= nf_) {  // entered the box: a fluid particle with its buffer's state
          changed = true;
          const Real m = state_[ow() + i] * pts_.rho[i];
          state_[om() + i] = m;
          for (int d = 0; d < D; ++d) state_[op() + i * D + d] = m * pts_.v[i * D + d];
        }
        fluid.push_back({.old = i, .face = -1});
        continue;
      }
      changed = changed || i < nf_;
      if (!physics::buffer_keeps(physics::beyond_face(f, state_[i * D + f / 2], images_.plane(f)), buffer_width_)) {
        changed = true;  // removed
        continue;
      }
      buffer.push_back({.old = i, .face = f});
    }
    std::size_t created = 0;
    for (int f = 0; f < 2 * D; ++f) {
      if (!open_[static_cast<std::size_t>(f)]) continue;
      const int d = f / 2;
      const Real plane = images_.plane(f);
      const auto coords = [&](const Source& q) { return q.created < 0 ? &state_[q.old * D] : q.x; };
      // Per lattice column along the face, the anchor: the outermost particle of the
      // buffer, else the fluid particle nearest the face.
      const std::size_t nc = columns(f);
      std::vector<const Source*> anchor(nc, nullptr);
      const auto farther = [&](const Source& q, const Source* a) {
        return !a || physics::beyond_face(f, coords(q)[d], plane) > physics::beyond_face(f, coords(*a)[d], plane);
      };
      for (const Source& q : buffer) {
        if (q.face != f) continue;
        const std::size_t c = column_of(f, coords(q));
        if (farther(q, anchor[c])) anchor[c] = &q;
      }
      std::vector<const Source*> nearest(nc, nullptr);
      for (const Source& q : fluid) {
        const std::size_t c = column_of(f, coords(q));
        if (!anchor[c] && farther(q, nearest[c])) nearest[c] = &q;
      }
      std::vector<Source> made;
      for (std::size_t c = 0; c < nc; ++c) {
        const Source* a = anchor[c] ? anchor[c] : nearest[c];
        if (!a) continue;  // a column without particles gets none
        Real x[D];
        for (int e = 0; e < D; ++e) x[e] = coords(*a)[e];
        for (;;) {
          x[d] = physics::next_buffer_position(f, x[d], spacing_[d]);
          const Real b = physics::beyond_face(f, x[d], plane);
          if (!physics::buffer_keeps(b, buffer_width_)) break;
          Source q{.old = 0, .created = f, .face = b > 0 ? f : -1};
          for (int e = 0; e < D; ++e) q.x[e] = x[e];
          made.push_back(q);
        }
      }
      // Appended after the anchors were used (the anchors point into the lists).
      for (const Source& q : made) (q.face >= 0 ? buffer : fluid).push_back(q);
      created += made.size();
    }
    if (!changed && created == 0) return false;

    const std::size_t n = fluid.size() + buffer.size();
    std::vector<Real> u(n * (2 * D + 2));
    std::vector<std::uint64_t> gid(n);
    buffer_face_.clear();
    const std::size_t uw = n * D, um = n * D + n, up = n * D + 2 * n;
    std::size_t k = 0;
    for (const auto* list : {&fluid, &buffer})
      for (const Source& q : *list) {
        if (q.created < 0) {
          const std::size_t i = q.old;
          for (int d = 0; d < D; ++d) u[k * D + d] = state_[i * D + d];
          u[uw + k] = state_[ow() + i];
          u[um + k] = state_[om() + i];
          for (int d = 0; d < D; ++d) u[up + k * D + d] = state_[op() + i * D + d];
          gid[k] = pts_.gid[i];
        } else {
          const auto fi = static_cast<std::size_t>(q.created);
          const std::size_t c = column_of(q.created, q.x);
          for (int d = 0; d < D; ++d) u[k * D + d] = q.x[d];
          u[uw + k] = w0_;
          gid[k] = next_gid_++;
          u[um + k] = w0_ * buffer_rho_[fi][c];  // the buffer's state (as below)
          for (int d = 0; d < D; ++d) u[up + k * D + d] = u[um + k] * buffer_v_[fi][c * D + d];
        }
        if (q.face >= 0) {
          // A buffer particle carries its buffer's state (boundary data, not evolved).
          const auto fi = static_cast<std::size_t>(q.face);
          const std::size_t c = column_of(q.face, &u[k * D]);
          u[um + k] = u[uw + k] * buffer_rho_[fi][c];
          for (int d = 0; d < D; ++d) u[up + k * D + d] = u[um + k] * buffer_v_[fi][c * D + d];
          buffer_face_.push_back(q.face);
        }
        ++k;
      }
    n_ = n;
    nf_ = fluid.size();
    pts_.owned = n_;
    pts_.gid = std::move(gid);
    state_ = std::move(u);
    verlet_.invalidate();
    return true;
  }

  /// restore() with buffers: the particle count, ids and buffers of checkpoint_extra();
  /// returns the rest (the reference positions, or nothing).
  std::span<const Real> restore_particles(std::span<const Real> extra) {
    if (extra.size() < 3 || static_cast<std::size_t>(extra[0]) != n_ ||
        static_cast<std::size_t>(extra[1]) > n_ || extra.size() < 3 + n_)
      throw std::invalid_argument("sph-ale: checkpoint's open-boundary particle data do not match its state");
    nf_ = static_cast<std::size_t>(extra[1]);
    next_gid_ = static_cast<std::uint64_t>(extra[2]);
    pts_.owned = n_;
    pts_.gid.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) pts_.gid[i] = static_cast<std::uint64_t>(extra[3 + i]);
    buffer_face_.clear();
    for (std::size_t i = nf_; i < n_; ++i) {
      const int f = buffer_face_at(&state_[i * D]);
      if (f < 0) throw std::invalid_argument("sph-ale: checkpoint has a buffer particle inside the box");
      buffer_face_.push_back(f);
    }
    h_all_.clear();
    return extra.subspan(3 + n_);
  }

  // ---- obstacles: wall points (docs/theory.md §2.9) ----------------------------------------
  /// The obstacle x lies deepest in and that depth (< 0: outside every obstacle).
  [[nodiscard]] std::pair<Real, std::size_t> deepest_obstacle(const Real* x) const {
    Real deepest = -std::numeric_limits<Real>::infinity();
    std::size_t which = 0;
    for (std::size_t k = 0; k < obstacles_.size(); ++k) {
      const Real depth = obstacles_[k].depth(x, D);
      if (depth > deepest) deepest = depth, which = k;
    }
    return {deepest, which};
  }

  /// A wall point at x, with the normal of obstacle `which`'s surface point nearest to it.
  void add_wall_point(const Real* x, std::size_t which) {
    std::array<Real, 3> nrm{0, 0, 0};
    obstacles_[which].normal(x, D, nrm.data());
    for (int d = 0; d < D; ++d) {
      wall_x_.push_back(x[d]);
      wall_n_.push_back(nrm[static_cast<std::size_t>(d)]);
    }
  }

  /// docs/theory.md §2.9 (eqs 2.9a-b): the wall points' states, from the fluid particles
  /// around each: the Shepard mean of their Tait columns continued to it, and their mean
  /// velocity and v0 mirrored across the surface. Summed serially in pair-list order (the
  /// same bits for any thread count); a wall point no particle reaches keeps rho0 at rest
  /// (no particle sees it either).
  void wall_states() {
    const std::size_t nw = pts_.walls;
    if (nw == 0) return;
    const std::size_t w0 = pts_.walls_begin();
    wall_sums_.assign(nw, physics::WallSums<D>{});
    const Real* x = pts_.x.data();
    for (const std::uint32_t k : wall_pairs_) {
      const std::size_t i = pairs_.i[k], q = pairs_.j[k] - w0;
      Real g_dx = 0;
      for (int d = 0; d < D; ++d) g_dx += gravity_[d] * (x[(w0 + q) * D + d] - x[i * D + d]);
      physics::add_to_wall_sums<D>(wall_sums_[q], w_[k], eos_, pts_.rho[i], g_dx, Eigen::Map<const V>(&pts_.v[i * D]),
                                   Eigen::Map<const V>(&pts_.v0[i * D]));
    }
    for (std::size_t q = 0; q < nw; ++q) {
      const std::size_t p = w0 + q;
      const physics::WallSums<D>& ws = wall_sums_[q];
      const Eigen::Map<const V> nrm(&wall_n_[q * D]);
      if (ws.w > 0) {
        pts_.rho[p] = ws.rho / ws.w;
        vec_at(pts_.v, p) = physics::mirrored_velocity<D>(ws.v / ws.w, nrm);
        vec_at(pts_.v0, p) = physics::mirrored_velocity<D>(ws.v0 / ws.w, nrm);
      } else {
        pts_.rho[p] = eos_.rho0;
        vec_at(pts_.v, p).setZero();
        vec_at(pts_.v0, p).setZero();
      }
    }
  }

  /// Which images carry no mass (docs/theory.md §2.8-2.9): those across a wall face, and
  /// every image whose chain of parents starts at a wall point (an obstacle's image
  /// beyond a box face is solid too, whatever that face is).
  void mark_massless_images() {
    const auto& ims = images_.images();
    image_massless_.assign(ims.size(), 0);
    std::vector<char> of_wall(ims.size(), 0);
    const std::size_t ib = pts_.images_begin();
    for (std::size_t g = 0; g < ims.size(); ++g) {
      const std::size_t p = ims[g].parent;
      of_wall[g] = pts_.is_wall(p) || (p >= ib && of_wall[p - ib]);
      image_massless_[g] = of_wall[g] || wall_[static_cast<std::size_t>(ims[g].face)];
    }
  }

  /// The pairs with a wall point (for wall_states(); their W is in w_).
  void find_wall_pairs() {
    wall_pairs_.clear();
    if (pts_.walls == 0) return;
    for (std::size_t k = 0; k < pairs_.size(); ++k)
      if (pts_.is_wall(pairs_.j[k])) wall_pairs_.push_back(static_cast<std::uint32_t>(k));
  }

  /// Particle shifting runs with this geometry (docs/theory.md §2.4; the scene checks
  /// refuse it with an FV block, and an overlap set by hand skips it).
  [[nodiscard]] bool shifting_now() const {
    return set_.shifting > 0 && set_.transport == Transport::lagrangian && !overlap_active_;
  }

  // ---- geometry: points, images, pairs, kernel gradients --------------------------------
  /// The points (particles at their effective x, w: x_bar, w_bar when an overlap is set;
  /// their images; the external points), the pair list and its kernel gradients. The
  /// Verlet candidates (and the image set) are reused until some particle has moved more
  /// than skin R / 2 (VerletPairs); with an overlap, its effective position (x_bar where
  /// cut: a particle that becomes cut or covered may jump), and while the overlap's cells
  /// are those of the search (they do not move; the set changes when the coupling retags).
  void build_geometry() {
    // At a stop request the step is rolled back: its geometry is not needed.
    if (stop_requested()) {
      geometry_dirty_ = true;
      return;
    }
    const bool cut = overlap_active_ && !overlap_.w_bar.empty();
    std::vector<Real>& px = pts_.x;
    std::vector<Real>& pvol = pts_.volume;
    px.resize(n_ * D);
    pvol.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      const bool coupled = cut && i < nf_;  // buffer particles are not coupled (§2.10)
      const bool shifted = coupled && overlap_.w_bar[i] > 0;
      for (int d = 0; d < D; ++d) px[i * D + d] = shifted ? overlap_.x_bar[i * D + d] : state_[i * D + d];
      pvol[i] = coupled ? std::max<Real>(0.0, overlap_.w_bar[i]) : state_[ow() + i];
    }
    // The remote halo (particles of other ranks; none in a serial run) comes before the
    // images, which mirror it too.
    px.resize(pts_.images_begin() * D);
    pvol.resize(pts_.images_begin());
    pts_.exchange(*comm_, px, D);
    pts_.exchange(*comm_, pvol, 1);
    // The obstacles' wall points (fixed) before the images, which mirror them too.
    std::copy(wall_x_.begin(), wall_x_.end(), px.begin() + static_cast<std::ptrdiff_t>(pts_.walls_begin() * D));
    std::fill(pvol.begin() + static_cast<std::ptrdiff_t>(pts_.walls_begin()), pvol.end(), w0_);  // the lattice's
    // The candidates are reused while no particle's effective position (x_bar where cut)
    // has moved skin R / 2 and the external points (the overlap's cells, fixed) are the ones
    // of the search: then every pair closer than R is a candidate, as without an overlap.
    const bool rebuild = !verlet_.valid() || overlap_active_ != geometry_overlap_ ||
                         (overlap_active_ && overlap_.cells.x != search_cells_x_) ||
                         verlet_.moved_beyond_skin(px.data(), n_, parallel_min);
    pts_.external = 0;
    if (rebuild) {
      images_.make(pts_, verlet_.reach());
      mark_massless_images();
      search_cells_x_ = overlap_active_ ? overlap_.cells.x : std::vector<Real>{};
    } else {
      images_.follow(pts_);
    }
    pts_.external = overlap_active_ ? overlap_.cells.size() : 0;
    for (std::size_t l = 0; l < pts_.external; ++l) {
      for (int d = 0; d < D; ++d) px.push_back(overlap_.cells.x[l * D + d]);
      pvol.push_back(overlap_.cells.volume[l]);
    }
    if (overlap_active_) make_cell_images(px, pvol);
    else cell_images_.clear();
    pts_.external += cell_images_.size();
    const std::size_t np = pts_.size();
    std::vector<Real>& prho = pts_.rho;
    std::vector<Real>& pv = pts_.v;
    std::vector<Real>& pv0 = pts_.v0;
    prho.resize(np);
    pv.resize(np * D);
    pv0.resize(np * D);
    const std::size_t ncells = pts_.external - cell_images_.size();
    for (std::size_t l = 0; l < ncells; ++l) {
      const std::size_t p = pts_.external_begin() + l;
      prho[p] = overlap_.cells.rho[l];
      for (int d = 0; d < D; ++d) pv[p * D + d] = overlap_.cells.v[l * D + d];
      transport_of(&px[p * D], &pv[p * D], &pv0[p * D]);
    }
    // Their images, after their parents (edge and corner images after the face ones).
    for (std::size_t g = 0; g < cell_images_.size(); ++g) {
      const auto& im = cell_images_[g];
      image_state(im.face, pts_.external_begin() + im.parent, pts_.external_begin() + ncells + g, 0.0);
    }
    if (rebuild) verlet_.search(px.data(), np, n_, true);
    verlet_.filter(px.data(), pairs_, parallel_min);
    find_wall_pairs();

    const std::size_t npair = pairs_.size();
    grow(g_, npair);
    // W itself only for the wall points' states and the shifting (one call gives both).
    Real* w = nullptr;
    if (pts_.walls > 0 || shifting_now()) {
      grow(w_, npair);
      w = w_.data();
    }
    // One batched kernel call per thread, on a contiguous slice of the pairs.
#pragma omp parallel if (npair > parallel_min)
    {
      const auto [k0, k1] = thread_slice(npair);
      if (k1 > k0) kernel_->evaluate(D, h_, k1 - k0, pairs_.r.data() + k0, w ? w + k0 : nullptr, g_.data() + k0);
    }
    // Stored as g = -dW/dr >= 0 and unit normals n = (x_j - x_i)/r, so gradW_ij = g n.
#pragma omp parallel for schedule(static) if (npair > parallel_min)
    for (std::size_t k = 0; k < npair; ++k) {
      g_[k] = -g_[k];
      const Real inv = 1.0 / pairs_.r[k];
      for (int d = 0; d < D; ++d) pairs_.dx[k * D + d] *= inv;
    }
    if (shifting_now()) shift_particles();
    index_.build(pairs_.i, pairs_.j, n_, parallel_min, /*transpose=*/false);  // every sum is a scatter
    if (set_.renormalise) renormalisation();
    if (set_.renormalise && moment_scatter_.stopped()) {
      geometry_dirty_ = true;  // partial matrices: the rhs fails, the step is rolled back
      return;
    }
    mark_touched();
    geometry_dirty_ = false;
    geometry_overlap_ = overlap_active_;
  }

  /// docs/theory.md §2.4 (eq. 2.4b): Lagrangian v0 with the shifting velocity, for the
  /// particles whose support is full (kernel sum >= kFullSupport; images and wall points
  /// complete it at walls). From the positions alone, so it is set with the geometry; the
  /// sums run serially over the pair list (the same bits for any thread count), and v0 is
  /// rebuilt from v each time (calling it twice changes nothing).
  void shift_particles() {
    const std::size_t npair = pairs_.size();
    shift_s_.assign(n_ * D, 0.0);
    shift_k_.assign(n_, 0.0);
    const Real* vol = pts_.volume.data();
    for (std::size_t k = 0; k < npair; ++k) {
      const std::size_t i = pairs_.i[k], j = pairs_.j[k];
      const V gw = g_[k] * Eigen::Map<const V>(&pairs_.dx[k * D]);
      vec_at(shift_s_, i) += vol[j] * gw;
      shift_k_[i] += vol[j] * w_[k];
      if (j < n_) {
        vec_at(shift_s_, j) -= vol[i] * gw;
        shift_k_[j] += vol[i] * w_[k];
      }
    }
    const Real w_self = kernel_->value(D, h_, 0.0);
    for (std::size_t i = 0; i < nf_; ++i) {  // buffer particles [nf_, n_) keep the boundary's v0
      if (shift_k_[i] + vol[i] * w_self < physics::kFullSupport) continue;
      const V dv = physics::shifting_velocity<D>(set_.shifting, h_, eos_.c0, Eigen::Map<const V>(&shift_s_[i * D]));
      const Real a = transport_ramp(state_.data() + i * D);
      vec_at(pts_.v0, i) = a * (Eigen::Map<const V>(&pts_.v[i * D]) + dv);
    }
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
    const std::vector<Real>& pvol = pts_.volume;
    const std::vector<Real>& prho = pts_.rho;
    const std::size_t n_solid = pts_.solid();
    auto changed = [&](std::size_t p) { return p >= n_solid || (p < n_ && pvol[p] != w[p]); };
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
    // conservative form is kept (physics::difference_form).
    std::vector<Real> jump(n_, 0.0);
    const Real B = eos_.B();
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const std::size_t i = pairs_.i[k], j = pairs_.j[k];
      if (!touched[i] && (j >= n_ || !touched[j])) continue;
      const Real dp = std::abs(eos_.pressure(prho[j]) - eos_.pressure(prho[i]));
      jump[i] = std::max(jump[i], dp);
      if (j < n_) jump[j] = std::max(jump[j], dp);
    }
    for (std::size_t i = 0; i < n_; ++i) {
      if (!touched[i]) continue;  // most particles: no pressure to compute
      const Real p = eos_.pressure(prho[i]);
      if (physics::difference_form(jump[i], p, B)) pown_[i] = p;
    }
  }

  /// docs/theory.md §2.7: L_i of every particle (a gather over its pairs, in list order),
  /// mirrored to the images, identity for external points.
  void renormalisation() {
    const std::size_t np = pts_.size();
    const std::vector<Real>& pvol = pts_.volume;
    lmat_.assign(np * D * D, 0.0);
    // The moment sums A_i: each pair once through the ordered scatter (its n n^T term
    // computed once, a term for each point), in the serial loop's order.
    MomentSink sink{.a = lmat_.data()};
    (void)moment_scatter_.run(
        index_, pairs_.i, pairs_.j, sink, [](NoScratch&) {},
        [](std::size_t, std::size_t, NoScratch&) { return std::numeric_limits<std::size_t>::max(); },
        [vol = pvol.data(), g = g_.data(), r = pairs_.r.data(), nrm = pairs_.dx.data()](
            std::size_t k, std::size_t i, std::size_t j, std::size_t, const NoScratch&,
            const auto& to_j) PELTON_ALWAYS_INLINE {
          const M mt = physics::moment_term<D>(g[k], r[k], Eigen::Map<const V>(nrm + k * D));
          if (to_j.owned()) to_j(MomentTerms{physics::moment_term_of<D>(vol[i], mt)});
          return MomentTerms{physics::moment_term_of<D>(vol[j], mt)};
        });
    layer::for_each_owned(n_, parallel_min, [&](std::size_t i) {
      const M a = Eigen::Map<const M>(&lmat_[i * D * D]);
      physics::mat<D>(&lmat_[i * D * D]) = physics::renormalisation_matrix<D>(a);
    });
    pts_.exchange(*comm_, lmat_, D * D);  // remote halo
    for (std::size_t q = 0; q < pts_.walls; ++q) physics::mat<D>(&lmat_[(pts_.walls_begin() + q) * D * D]).setIdentity();
    for (std::size_t g = 0; g < images_.size(); ++g) {
      const auto& im = images_.images()[g];
      physics::mirror_renormalisation<D>(im.face / 2, &lmat_[im.parent * D * D],
                                         &lmat_[(pts_.images_begin() + g) * D * D]);
    }
    for (std::size_t l = 0; l < pts_.external; ++l)
      physics::mat<D>(&lmat_[(pts_.external_begin() + l) * D * D]).setIdentity();
  }

  // ---- per right-hand side ----------------------------------------------------------------
  /// docs/theory.md §2.8 and §1.5: the images' states, in image order (a parent first):
  /// the boundary state of the face (ghost_state), the parent's tangential velocity, and
  /// the parent's v0 mirrored (the mirror image moves mirrored).
  void ghost_states(Real t) {
    for (std::size_t g = 0; g < images_.size(); ++g) {
      const auto& im = images_.images()[g];
      image_state(im.face, im.parent, pts_.images_begin() + g, t);
    }
  }

  /// docs/theory.md §1.5, §2.8: the state of image point q of point p across `face`: the
  /// boundary state of §1.5, under gravity at a wall the parent's hydrostatic column (eq.
  /// 2.8a), the parent's tangential velocity, v0 with its normal part negated.
  void image_state(int face, std::size_t p, std::size_t q, Real t) {
    std::vector<Real>& prho = pts_.rho;
    std::vector<Real>& pv = pts_.v;
    std::vector<Real>& pv0 = pts_.v0;
    const int d = face / 2;
    Real rho_g = 0, un_g = 0;
    const BoundarySpec& b = bc_[static_cast<std::size_t>(face)];
    ghost_state(b, face, eos_, t, prho[p], pv[p * D + d], rho_g, un_g);
    if (b.type == BoundaryType::wall && gravity_[d] != 0) {
      const Real* x = pts_.x.data();
      rho_g = physics::hydrostatic_image_density(eos_, prho[p], gravity_[d] * (x[q * D + d] - x[p * D + d]));
    }
    prho[q] = rho_g;
    for (int e = 0; e < D; ++e) {
      pv[q * D + e] = pv[p * D + e];
      pv0[q * D + e] = pv0[p * D + e];
    }
    pv[q * D + d] = un_g;
    pv0[q * D + d] = -pv0[p * D + d];
  }

  /// docs/theory.md §2.8, §7.3: mirror images of the overlap's cells (the external points
  /// [external_begin, +cells)) across the non-periodic faces within reach, appended to the
  /// external range, so that a covered particle next to a wall sees the block's fluid
  /// beyond it as any particle sees its neighbours' images (without them its support is
  /// empty beyond the wall and its pressure pushes it through). Images of earlier images
  /// give the edges and corners, as for particles.
  void make_cell_images(std::vector<Real>& px, std::vector<Real>& pvol) {
    cell_images_.clear();
    const std::size_t first = pts_.external_begin(), ncells = overlap_.cells.size();
    const Real reach = verlet_.reach();
    for (int d = 0; d < D; ++d) {
      if (periodic_[d]) continue;
      const std::size_t candidates = ncells + cell_images_.size();
      for (int side = 0; side < 2; ++side) {
        const int face = 2 * d + side;
        const Real plane = side ? bounds_.upper[d] : bounds_.lower[d];
        for (std::size_t c = 0; c < candidates; ++c) {
          const std::size_t p = first + c;
          const Real dist = side ? plane - px[p * D + d] : px[p * D + d] - plane;
          if (dist < 0 || dist >= reach) continue;
          cell_images_.push_back({static_cast<std::uint32_t>(c), face});
          std::array<Real, D> xi{};
          for (int e = 0; e < D; ++e) xi[static_cast<std::size_t>(e)] = px[p * D + e];
          xi[static_cast<std::size_t>(d)] = 2.0 * plane - xi[static_cast<std::size_t>(d)];
          for (int e = 0; e < D; ++e) px.push_back(xi[static_cast<std::size_t>(e)]);
          const Real vol = pvol[p];
          pvol.push_back(vol);
        }
      }
    }
  }

  /// docs/theory.md §5.1 (paper eq. 2 in difference form).
  /// MUSCL gradients of rho and v: sum_j vol_j (Phi_j - Phi_i) gradW_ij (times L_i when
  /// renormalised). Each pair once through the ordered scatter (its difference and
  /// outer product computed once, a term for each point), which sums in the order of the
  /// serial loop over the list: the gather's order, to the bit. Image gradients are the
  /// mirror images of their parents' (§2.8), external points have none.
  void gradients() {
    const std::size_t np = pts_.size();
    const std::size_t n_solid = pts_.solid();
    grho_.resize(np * D);
    gvel_.resize(np * D * D);
    std::fill(grho_.begin() + static_cast<std::ptrdiff_t>(n_solid * D), grho_.end(), 0.0);
    std::fill(gvel_.begin() + static_cast<std::ptrdiff_t>(n_solid * D * D), gvel_.end(), 0.0);
    GradientSink sink{.gr = grho_.data(), .gv = gvel_.data()};
    (void)grad_scatter_.run(
        index_, pairs_.i, pairs_.j, sink, [](NoScratch&) {},
        [](std::size_t, std::size_t, NoScratch&) { return std::numeric_limits<std::size_t>::max(); },
        [vol = pts_.volume.data(), rho = pts_.rho.data(), vel = pts_.v.data(), g = g_.data(),
         nrm = pairs_.dx.data()](std::size_t k, std::size_t i, std::size_t j, std::size_t, const NoScratch&,
                                 const auto& to_j) PELTON_ALWAYS_INLINE {
          const physics::GradientPair<D> gp =
              physics::gradient_pair<D>(g[k], Eigen::Map<const V>(nrm + k * D), rho[i], rho[j], vel + i * D, vel + j * D);
          if (to_j.owned()) to_j(physics::gradient_terms<D>(vol[i], gp));
          return physics::gradient_terms<D>(vol[j], gp);
        });
    if (set_.renormalise) {
      layer::for_each_owned(n_, parallel_min, [&](std::size_t p) {
        const V gr = Eigen::Map<const V>(&grho_[p * D]);
        const M gv = Eigen::Map<const M>(&gvel_[p * D * D]);
        physics::renormalise_gradients<D>(&lmat_[p * D * D], gr, gv, &grho_[p * D], &gvel_[p * D * D]);
      });
    }
    pts_.exchange(*comm_, grho_, D);  // remote halo
    pts_.exchange(*comm_, gvel_, D * D);
    // Wall points (§2.9): the column's gradient (zero without gravity), a uniform velocity.
    for (std::size_t q = 0; q < pts_.walls; ++q) {
      const std::size_t p = pts_.walls_begin() + q;
      vec_at(grho_, p) = physics::hydrostatic_gradient<D>(eos_, pts_.rho[p], gravity_);
      std::fill_n(gvel_.begin() + static_cast<std::ptrdiff_t>(p * D * D), D * D, 0.0);
    }
    for (std::size_t g = 0; g < images_.size(); ++g) {
      const auto& im = images_.images()[g];
      const std::size_t p = im.parent, q = pts_.images_begin() + g;
      const int d = im.face / 2;
      physics::mirror_gradients<D>(bc_[static_cast<std::size_t>(im.face)].type, d, &grho_[p * D],
                                   &gvel_[p * D * D], &grho_[q * D], &gvel_[q * D * D],
                                   physics::hydrostatic_image_slope(eos_, pts_.rho[p], gravity_[d]));
    }
    // External points (cells and their images) under gravity: the hydrostatic gradient,
    // the profile about which the FV block reconstructs (§3.7, §7.3); zero without gravity.
    if (gravity_ != V::Zero())
      for (std::size_t p = n_solid; p < np; ++p) vec_at(grho_, p) = physics::hydrostatic_gradient<D>(eos_, pts_.rho[p], gravity_);
  }
  static Eigen::Map<V> vec_at(std::vector<Real>& a, std::size_t p) { return Eigen::Map<V>(a.data() + p * D); }

  /// The pair terms of every pair through the layer's ordered scatter: per block of
  /// pairs the reconstruction and one batched Riemann call (fill_batch(), solve()), then
  /// per pair its terms for i and j (pair_rates()). Returns the first pair whose Riemann
  /// problem failed, or pairs_.size().
  template <Limiter L>
  std::size_t pair_fluxes(std::span<Real> dudt) {
    RateSink sink{.dm = dudt.data() + om(), .dw = dudt.data() + ow(), .dp = dudt.data() + op()};
    const bool difference = !pown_.empty();  // see mark_touched()
    if (set_.renormalise && difference) return scatter_pairs<L, true, true>(sink);
    if (set_.renormalise) return scatter_pairs<L, true, false>(sink);
    if (difference) return scatter_pairs<L, false, true>(sink);
    return scatter_pairs<L, false, false>(sink);
  }

  template <Limiter L, bool Renorm, bool Difference>
  std::size_t scatter_pairs(RateSink& sink) {
    return scatter_.run(
        index_, pairs_.i, pairs_.j, sink,
        [](Block& blk) {
          for (auto* v : {&blk.rl, &blk.ul, &blk.rr, &blk.ur, &blk.s, &blk.mf, &blk.pf}) v->resize(Scatter::block_pairs);
          if constexpr (L != Limiter::none && D == 2) {
            blk.sl.resize(Scatter::block_pairs);
            blk.sr.resize(Scatter::block_pairs);
            blk.al.resize(Scatter::block_pairs * D);
            blk.ar.resize(Scatter::block_pairs * D);
          }
          if (D > 1 || L != Limiter::none) {
            blk.vl.resize(Scatter::block_pairs * D);
            blk.vr.resize(Scatter::block_pairs * D);
          }
        },
        [this](std::size_t k0, std::size_t k1, Block& blk) {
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
          return riemann_->solve(b).failed;  // RiemannResult::none: none failed
        },
        [this, n_solid = pts_.solid(), w = state_.data() + ow()](std::size_t k, std::size_t i, std::size_t j,
                                                                std::size_t o, const Block& blk,
                                                                const auto& to_j) PELTON_ALWAYS_INLINE {
          return pair_rates<Renorm, Difference>(k, i, j, o, blk, n_solid, w, to_j);
        });
  }

  /// docs/theory.md §2.5 and §5.1.
  /// Left (i) and right (j) states reconstructed to the pair midpoint, normal velocities,
  /// and the interface velocity s = v0_ij . n, for pairs [k0, k1). With a limiter in two
  /// passes: the gathers (the points' states and their slopes along dx) pair by pair,
  /// then the limiting and the normal velocities over the block's arrays
  /// (limit_block(), a loop the compiler vectorises); the same operations on the same
  /// values as one pass.
  template <Limiter L>
  void fill_batch(std::size_t k0, std::size_t k1, Block& blk) const {
    // Two passes in 2D only: in 3D the limiter pass over interleaved triples does not
    // vectorise well (more instructions than one pass), in 1D the extra pass over the
    // block costs more time than the vector limiter saves (measured).
    if constexpr (D != 2 && L != Limiter::none) {
      fill_batch_one_pass<L>(k0, k1, blk);
    } else {
      fill_batch_two_pass<L>(k0, k1, blk);
    }
  }

  /// fill_batch() in two passes (also the first-order case, which has no second pass).
  template <Limiter L>
  void fill_batch_two_pass(std::size_t k0, std::size_t k1, Block& blk) const {
    // Local restrict pointers: the block's stores cannot alias the particle data, so the
    // loads need not be repeated after each store.
    const std::uint32_t* __restrict pi = pairs_.i.data();
    const std::uint32_t* __restrict pj = pairs_.j.data();
    const Real* __restrict nrm = pairs_.dx.data();
    const Real* __restrict dist = pairs_.r.data();
    const Real* __restrict rho = pts_.rho.data();
    const Real* __restrict vel = pts_.v.data();
    const Real* __restrict vel0 = pts_.v0.data();
    const Real* __restrict grho = grho_.data();
    const Real* __restrict gvel = gvel_.data();
    Real* __restrict rl = blk.rl.data();
    Real* __restrict rr = blk.rr.data();
    Real* __restrict ul = blk.ul.data();
    Real* __restrict ur = blk.ur.data();
    Real* __restrict sv = blk.s.data();
    Real* __restrict vl = blk.vl.data();
    Real* __restrict vr = blk.vr.data();
    Real* __restrict sl = blk.sl.data();
    Real* __restrict sr = blk.sr.data();
    Real* __restrict al = blk.al.data();
    Real* __restrict ar = blk.ar.data();
    for (std::size_t k = k0; k < k1; ++k) {
      const std::size_t i = pi[k], j = pj[k], o = k - k0;
      const Eigen::Map<const V> n(nrm + k * D);
      const Eigen::Map<const V> vi(vel + i * D), vj(vel + j * D);
      rl[o] = rho[i];
      rr[o] = rho[j];
      if constexpr (L != Limiter::none) {
        // Slopes along dx = x_j - x_i: grad rho . dx and (grad v_a) . dx.
        const V dxv = dist[k] * n;
        sl[o] = Eigen::Map<const V>(grho + i * D).dot(dxv);
        sr[o] = Eigen::Map<const V>(grho + j * D).dot(dxv);
        const Eigen::Map<const M> gi(gvel + i * D * D), gj(gvel + j * D * D);
        const V ai = gi * dxv, aj = gj * dxv;
        Eigen::Map<V>(al + o * D) = ai;
        Eigen::Map<V>(ar + o * D) = aj;
        Eigen::Map<V>(vl + o * D) = vi;
        Eigen::Map<V>(vr + o * D) = vj;
      } else {
        ul[o] = vi.dot(n);
        ur[o] = vj.dot(n);
        if constexpr (D > 1) {
          Eigen::Map<V>(vl + o * D) = vi;
          Eigen::Map<V>(vr + o * D) = vj;
        }
      }
      sv[o] = physics::interface_speed(Eigen::Map<const V>(vel0 + i * D), Eigen::Map<const V>(vel0 + j * D), n);
    }
    if constexpr (L != Limiter::none) limit_block<L>(k1 - k0, nrm + k0 * D, rl, rr, sl, sr, vl, vr, al, ar, ul, ur);
  }

  /// fill_batch() in one pass: per pair its gathers, slopes, limiting and normal
  /// velocities.
  template <Limiter L>
  void fill_batch_one_pass(std::size_t k0, std::size_t k1, Block& blk) const {
    const std::uint32_t* __restrict pi = pairs_.i.data();
    const std::uint32_t* __restrict pj = pairs_.j.data();
    const Real* __restrict nrm = pairs_.dx.data();
    const Real* __restrict dist = pairs_.r.data();
    const Real* __restrict rho = pts_.rho.data();
    const Real* __restrict vel = pts_.v.data();
    const Real* __restrict vel0 = pts_.v0.data();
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
        // Slopes along dx = x_j - x_i: grad rho . dx and (grad v_a) . dx.
        const V dxv = dist[k] * n;
        const Real drho = rho_r - rho_l;
        rho_l = physics::muscl_left<L>(rho_l, Eigen::Map<const V>(grho + i * D).dot(dxv), drho);
        rho_r = physics::muscl_right<L>(rho_r, Eigen::Map<const V>(grho + j * D).dot(dxv), drho);
        const Eigen::Map<const M> gi(gvel + i * D * D), gj(gvel + j * D * D);
        const V ai = gi * dxv, aj = gj * dxv;
        for (int a = 0; a < D; ++a) {
          const Real dva = vj[a] - vi[a];
          v_l[a] = physics::muscl_left<L>(v_l[a], ai[a], dva);
          v_r[a] = physics::muscl_right<L>(v_r[a], aj[a], dva);
        }
      }
      rl[o] = rho_l;
      rr[o] = rho_r;
      ul[o] = v_l.dot(n);
      ur[o] = v_r.dot(n);
      sv[o] = physics::interface_speed(Eigen::Map<const V>(vel0 + i * D), Eigen::Map<const V>(vel0 + j * D), n);
      if constexpr (D > 1) {
        Eigen::Map<V>(vl + o * D) = v_l;
        Eigen::Map<V>(vr + o * D) = v_r;
      }
    }
  }

  /// The second pass of fill_batch(): docs/theory.md §5.1, the MUSCL states of rho and of
  /// each velocity component (in place over the gathered values), and the normal
  /// velocities u = v . n (the dot product's order: ((v_0 n_0 + v_1 n_1) + v_2 n_2)).
  template <Limiter L>
  PELTON_SIMD_CLONES static void limit_block(std::size_t n, const Real* __restrict nrm, Real* __restrict rl,
                                             Real* __restrict rr, const Real* __restrict sl,
                                             const Real* __restrict sr, Real* __restrict vl, Real* __restrict vr,
                                             const Real* __restrict al, const Real* __restrict ar,
                                             Real* __restrict ul, Real* __restrict ur) {
    for (std::size_t o = 0; o < n; ++o) {
      const Real drho = rr[o] - rl[o];
      rl[o] = physics::muscl_left<L>(rl[o], sl[o], drho);
      rr[o] = physics::muscl_right<L>(rr[o], sr[o], drho);
      Real dl = 0, dr = 0;
      for (int a = 0; a < D; ++a) {
        const Real vla = vl[o * D + a], vra = vr[o * D + a];
        const Real dva = vra - vla;
        const Real l = physics::muscl_left<L>(vla, al[o * D + a], dva);
        const Real r = physics::muscl_right<L>(vra, ar[o * D + a], dva);
        vl[o * D + a] = l;
        vr[o * D + a] = r;
        const Real na = nrm[o * D + a];
        if (a == 0) {
          dl = l * na;
          dr = r * na;
        } else {
          dl += l * na;
          dr += r * na;
        }
      }
      ul[o] = dl;
      ur[o] = dr;
    }
  }

  /// docs/theory.md §2.2-§2.3 (paper eq. 5); with an overlap §7.3 (paper eq. 10) and §7.4.
  /// The terms of pair k (offset o in its block) for i and, when j is owned, for j: the kernel
  /// gradient (renormalised: §2.7), the Riemann flux along n, the ALE volume term, and the
  /// rates with weights w_i vol_j and w_j vol_i. Touched particles see p_E - p_q.
  template <bool Renorm, bool Difference, class ToJ>
  PELTON_ALWAYS_INLINE Rates pair_rates(std::size_t k, std::size_t i, std::size_t j, std::size_t o, const Block& blk,
                                        std::size_t n_solid, const Real* w, const ToJ& to_j) const {
    const Eigen::Map<const V> n(&pairs_.dx[k * D]);
    V gw = g_[k] * n;
    Real gn = g_[k];
    if constexpr (Renorm) {
      const Eigen::Map<const M> li(&lmat_[i * D * D]);
      const M lsum = j < n_solid ? M(li + Eigen::Map<const M>(&lmat_[j * D * D])) : M(2.0 * li);
      physics::renormalised_gradient<D>(lsum, n, gw, gn);
    }
    // Reconstructed velocities (for the tangential part): D > 1 only.
    const Real* v_l = D > 1 ? blk.vl.data() + o * D : nullptr;
    const Real* v_r = D > 1 ? blk.vr.data() + o * D : nullptr;
    // docs/theory.md §2.8-2.9: a wall is impermeable, its images and wall points exchange
    // no mass.
    const std::size_t g = j - pts_.images_begin();
    const std::size_t c = j - pts_.external_begin() - overlap_.cells.size();
    const bool wall = (g < pts_.images && image_massless_[g]) || pts_.is_wall(j) ||
                      (c < cell_images_.size() && wall_[cell_images_[c].face]);
    const physics::PairFlux<D> f = physics::pair_flux<D>(gn, wall ? 0.0 : blk.mf[o], blk.pf[o], n, v_l, v_r);
    const Real tv = physics::volume_rate(Eigen::Map<const V>(&pts_.v0[i * D]), Eigen::Map<const V>(&pts_.v0[j * D]), gw);
    const auto momentum = [&](std::size_t q) -> V {
      if constexpr (Difference) return physics::with_own_pressure<D>(f.momentum, gn, pown_[q], n);
      return f.momentum;
    };
    if (to_j.owned()) to_j(physics::rates_of_j<D>(w[j] * pts_.volume[i], f, tv, momentum(j)));
    return physics::rates_of_i<D>(w[i] * pts_.volume[j], f, tv, momentum(i));
  }

  /// docs/theory.md §2.2: dx/dt = v0 and gravity, after the pair sums.
  void finish_rhs(std::span<Real> dudt) const {
    Real* dx = dudt.data();
    Real* dp = dudt.data() + op();
    const Real* m = state_.data() + om();
    const Real* v0 = pts_.v0.data();
    layer::for_each_owned(n_, parallel_min, [&](std::size_t p) {
      physics::position_rate_and_gravity<D>(v0 + p * D, m[p], gravity_, dx + p * D, dp + p * D);
    });
    // §2.10: buffer particles move with their buffer's velocity and keep their state.
    for (std::size_t p = nf_; p < n_; ++p) {
      dudt[ow() + p] = 0;
      dudt[om() + p] = 0;
      for (int d = 0; d < D; ++d) dp[p * D + d] = 0;
    }
  }

  Settings set_;
  std::array<bool, 2 * D> wall_{};  ///< face f is a wall (its images carry no mass flux)
  /// Images of the overlap's cells (make_cell_images()): parent = cell index, or an earlier
  /// image's index + number of cells.
  std::vector<typename layer::MirrorImages<D>::Image> cell_images_;
  /// Per image: it carries no mass (mark_massless_images()).
  std::vector<char> image_massless_;
  // Obstacles (docs/theory.md §2.9): wall points (positions, surface normals; the lattice
  // volume w0_), the pairs with them, and the Shepard sums of their states.
  std::vector<Obstacle> obstacles_;
  std::vector<Real> wall_x_, wall_n_;
  std::vector<std::uint32_t> wall_pairs_;
  std::vector<physics::WallSums<D>> wall_sums_;
  Tait eos_;
  Box bounds_;
  std::array<BoundarySpec, 2 * D> bc_{};
  std::array<bool, D> periodic_{};
  std::array<bool, 2 * D> buffered_{};
  // §2.10 open-boundary buffers: faces with one, the buffers' states (buffer_states()),
  // their width, the lattice spacing and volume of new particles, where the buffers begin
  // (particles [nf_, n_)), each buffer particle's face, and the next global id.
  std::array<bool, 2 * D> open_{};
  bool any_open_ = false;
  std::array<std::vector<Real>, 2 * D> buffer_rho_{};  // per lattice column of the face
  std::array<std::vector<Real>, 2 * D> buffer_v_{};    // D per column
  std::array<Index, D> count_{};
  Real buffer_width_ = 0;
  std::array<Real, D> spacing_{};
  Real w0_ = 0;
  std::size_t nf_ = 0;
  std::vector<int> buffer_face_;
  std::uint64_t next_gid_ = 0;
  V gravity_ = V::Zero();
  V v0_prescribed_ = V::Zero();
  std::shared_ptr<const Kernel> kernel_;
  std::shared_ptr<const RiemannSolver> riemann_;
  std::shared_ptr<const Communicator> comm_;
  std::function<bool()> stop_;  // Context::stop_requested

  std::size_t n_ = 0;
  Real h_ = 0, radius_ = 0;
  std::vector<Real> state_;
  mutable std::vector<Real> h_all_;

  // The layer: points (particles [0, n), images, external; position and volume are the
  // effective ones, x_bar and w_bar, when an overlap is set), pairs and pair loops.
  layer::PointSet<D> pts_;
  layer::MirrorImages<D> images_;
  layer::VerletPairs<D> verlet_;
  layer::PairList<D> pairs_;  // within R; dx holds unit normals after build_geometry()
  std::vector<Real> g_;       // -dW/dr per pair
  std::vector<Real> w_;       // W per pair, when wall points or shifting need it
  layer::PairIndex index_;
  Scatter scatter_;
  GradientScatter grad_scatter_;
  MomentScatter moment_scatter_;

  // Per-point derived fields of the physics.
  std::vector<Real> grho_, gvel_, lmat_;
  std::vector<Real> pown_;  // see mark_touched()

  Overlap overlap_;
  std::vector<Real> search_cells_x_;  ///< the cells' positions at the last neighbour search
  std::vector<Real> shift_s_, shift_k_;  ///< shift_particles(): S_i and the kernel sums
  bool overlap_active_ = false;
  bool geometry_overlap_ = false;
  bool geometry_dirty_ = true;
};

}  // namespace pelton::sph
