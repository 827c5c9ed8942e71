#pragma once
// Solver plugins create Domains: one discretisation (particles or cells) of a part of
// the global domain. The core owns time integration (it combines state vectors), the
// run loop, output and coupling; a Domain owns its discretisation and right-hand side.
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "pelton/boundary.hpp"
#include "pelton/communicator.hpp"
#include "pelton/eos.hpp"
#include "pelton/interpolator.hpp"
#include "pelton/kernel.hpp"
#include "pelton/params.hpp"
#include "pelton/riemann.hpp"
#include "pelton/types.hpp"

namespace pelton {

/// Initial primitive state at a point: rho and velocity (dim components).
using InitialState = std::function<void(const Real* x, Real& rho, Real* v)>;

/// Everything a component factory may need besides its own parameters.
struct Context {
  int dim = 1;
  Tait eos;
  std::array<Real, 3> gravity{0, 0, 0};
  Box bounds;                              ///< the global domain
  std::array<BoundarySpec, 6> boundaries;  ///< faces 2d (lower), 2d+1 (upper)
  InitialState initial;                    ///< initial condition of the scene
  std::string domain_name;                 ///< for solvers: the scene's domain name
  /// The ranks this run is spread over: reductions, halo exchange, ownership
  /// (docs/adr/0008-core-point-and-mesh-layer.md). Serial unless a driver sets another.
  std::shared_ptr<Communicator> comm = world_communicator();
  /// True once the run wants the step in progress abandoned (a stop during a long step,
  /// docs/checkpoints.md): long loops over points (the layer's ordered pair loops) ask it
  /// now and then and may return early, leaving their results unfinished; rhs() then
  /// returns a Failure and the run rolls back to the step's start. Empty: never.
  std::function<bool()> stop_requested;
  /// Creates a nested component (kernel, riemann, ...) from its validated Params; the
  /// returned object keeps its plugin library loaded.
  std::function<std::shared_ptr<void>(Category, const Params&)> create;

  template <class I>
  [[nodiscard]] std::shared_ptr<I> make(const Params& p) const {
    return std::static_pointer_cast<I>(create(I::category, p));
  }
};

struct Totals {
  Real mass = 0;
  std::array<Real, 3> momentum{0, 0, 0};
};

/// This rank's totals summed over all ranks (Communicator::sum: exact, so the order of
/// the ranks does not matter; one rank: unchanged, to the bit).
[[nodiscard]] inline Totals sum_over_ranks(const Communicator& comm, const Totals& t) {
  std::array<Real, 4> v{t.mass, t.momentum[0], t.momentum[1], t.momentum[2]};
  comm.sum(std::span<Real>(v));
  return {v[0], {v[1], v[2], v[3]}};
}

/// Points of a domain for output and error norms.
struct Samples {
  int dim = 1;
  std::vector<Real> x;       ///< n * dim
  std::vector<Real> weight;  ///< volume each point represents in norms (0: not counted)
  std::vector<Real> rho, p;
  std::vector<Real> v;  ///< n * dim
  /// The point's own volume (particles: w; cells: V) where it differs from `weight`
  /// (a coupled particle's norm weight is its uncovered part w_bar); empty: equal to weight.
  std::vector<Real> volume;
  /// A Cartesian block: the cell faces along each axis (faces[d].size() = cells along d + 1),
  /// the points being its cells with x fastest. All empty for a point set (particles).
  std::array<std::vector<Real>, 3> faces;
  [[nodiscard]] std::size_t size() const { return rho.size(); }
  [[nodiscard]] bool is_block() const { return !faces[0].empty(); }
};

/// Points [begin, end) of `s` (the faces are left out: a slice is a list of points).
[[nodiscard]] inline Samples slice(const Samples& s, std::size_t begin, std::size_t end) {
  if (begin > end || end > s.size())
    throw std::out_of_range("slice of samples [" + std::to_string(begin) + ", " + std::to_string(end) + ") of " +
                            std::to_string(s.size()) + " points");
  const auto d = static_cast<std::size_t>(s.dim);
  auto cut = [](const std::vector<Real>& v, std::size_t b, std::size_t e) {
    return v.empty() ? std::vector<Real>{} : std::vector<Real>(v.begin() + static_cast<std::ptrdiff_t>(b), v.begin() + static_cast<std::ptrdiff_t>(e));
  };
  Samples o;
  o.dim = s.dim;
  o.x = cut(s.x, begin * d, end * d);
  o.weight = cut(s.weight, begin, end);
  o.rho = cut(s.rho, begin, end);
  o.p = cut(s.p, begin, end);
  o.v = cut(s.v, begin * d, end * d);
  o.volume = cut(s.volume, begin, end);
  return o;
}

/// One block of memory a domain holds, for `pelton run --explain`.
struct MemoryUse {
  std::string what;   ///< e.g. "pair list (i, j, r, normal)"
  std::size_t bytes = 0;  ///< capacity held now
  std::string why;    ///< the scene setting that asks for it, e.g. "limiter = minmod (MUSCL)"
};

/// Bytes some vectors hold (their capacity), for Domain::memory().
template <class... Vec>
[[nodiscard]] std::size_t capacity_bytes(const Vec&... v) {
  return (std::size_t{0} + ... + (v.capacity() * sizeof(typename Vec::value_type)));
}

/// A failed state check: which point, where, what.
struct Failure {
  std::string what;  ///< e.g. "non-finite density", "negative volume", "vacuum in Riemann problem"
  std::size_t index = 0;
  std::array<Real, 3> x{0, 0, 0};
  Real rho = 0;
  std::array<Real, 3> v{0, 0, 0};
};

// ---- Coupling hooks (see core/include/pelton/coupling.hpp for the manager) -----------

/// Points of another domain that act as neighbours in a particle domain's sums
/// (FV cells in the overlap): positions, volumes, primitive state. The particle domain
/// gives them its own transport rule (Lagrangian: v0 = v at the cell): with v0 = 0 the
/// volume equation of Lagrangian particles would see a false divergence at the mesh.
struct ExternalPoints {
  std::vector<Real> x;       ///< n * dim
  std::vector<Real> volume;  ///< n
  std::vector<Real> rho;     ///< n
  std::vector<Real> v;       ///< n * dim
  [[nodiscard]] std::size_t size() const { return volume.size(); }
};

/// What the coupling manager imposes on a particle domain.
struct Overlap {
  /// Per particle: effective volume w_bar and position x_bar with which the particle acts
  /// on its neighbours (empty = no particle is cut). w_bar = 0: covered, acts on nobody.
  std::vector<Real> w_bar;
  std::vector<Real> x_bar;  ///< n * dim
  ExternalPoints cells;     ///< FV cells acting as neighbours
};

class ParticleCoupling {
 public:
  virtual ~ParticleCoupling() = default;
  [[nodiscard]] virtual std::size_t count() const = 0;
  [[nodiscard]] virtual std::span<const Real> positions() const = 0;  ///< n * dim
  [[nodiscard]] virtual std::span<const Real> volumes() const = 0;    ///< w_i
  [[nodiscard]] virtual std::span<const Real> smoothing_lengths() const = 0;
  [[nodiscard]] virtual std::span<const Real> densities() const = 0;
  [[nodiscard]] virtual std::span<const Real> velocities() const = 0;  ///< n * dim
  [[nodiscard]] virtual const Kernel& kernel() const = 0;
  /// Used until the next call; called before each right-hand-side evaluation.
  virtual void set_overlap(Overlap overlap) = 0;
};

class MeshCoupling {
 public:
  virtual ~MeshCoupling() = default;
  [[nodiscard]] virtual Box region() const = 0;
  /// The whole block's region when this is a rank's piece of it (docs/adr/0012): a point
  /// on the piece's upper face belongs to the next piece unless that face is the block's.
  [[nodiscard]] virtual Box whole_region() const { return region(); }
  [[nodiscard]] virtual std::size_t count() const = 0;
  [[nodiscard]] virtual std::span<const Real> centres() const = 0;  ///< n * dim
  [[nodiscard]] virtual std::span<const Real> volumes() const = 0;
  [[nodiscard]] virtual std::span<const Real> lower_faces() const = 0;  ///< cell extents, n * dim
  [[nodiscard]] virtual std::span<const Real> upper_faces() const = 0;
  [[nodiscard]] virtual std::span<const Real> densities() const = 0;
  [[nodiscard]] virtual std::span<const Real> velocities() const = 0;  ///< n * dim
  /// Ghost cells that take their values from the coupling (faces of the region inside
  /// the global domain); ghosts at global boundaries use the scene's boundary conditions.
  [[nodiscard]] virtual std::span<const Real> coupled_ghost_positions() const = 0;  ///< m * dim
  /// Values for those ghosts (rho: m, v: m * dim), used until the next call.
  virtual void set_ghost_values(std::span<const Real> rho, std::span<const Real> v) = 0;
};

class Domain {
 public:
  static constexpr Category category = Category::solver;
  virtual ~Domain() = default;

  [[nodiscard]] virtual std::string method() const = 0;  ///< "sph" or "fv"
  [[nodiscard]] virtual std::size_t points() const = 0;

  // --- time integration: the core combines state vectors (Euler, SSP-RK2/3) ----------
  /// The evolved unknowns (conserved variables, positions, volumes...), live.
  [[nodiscard]] virtual std::span<Real> state() = 0;
  /// Must be called after the integrator wrote state(): recompute primitives, neighbours.
  virtual void state_changed(Real t) = 0;
  /// d state / dt at the current state and time t. Returns a Failure (e.g. vacuum in a
  /// Riemann problem) instead of garbage.
  [[nodiscard]] virtual std::optional<Failure> rhs(Real t, std::span<Real> dudt) = 0;
  /// Largest stable step for this CFL number at the current state.
  [[nodiscard]] virtual Real stable_dt(Real cfl) const = 0;
  /// After each complete step (e.g. re-sort particles, rebuild cell lists).
  virtual void end_step(Real /*t*/) {}

  // --- checkpoint and restart (bit-identical) ----------------------------------------------
  /// What, besides state(), the domain's future depends on and cannot be recomputed from
  /// state() alone (e.g. the positions at which a reused neighbour list was built: a fresh
  /// search would order the pairs differently and change the sums in the last bits).
  [[nodiscard]] virtual std::vector<Real> checkpoint_extra() const { return {}; }
  /// A checkpoint whose state holds `values` numbers, with these extras, for a domain
  /// whose point count changes during a run (particles created and removed at open
  /// boundaries, docs/adr/0011-sph-open-boundaries.md): resize state() to `values` and
  /// return true, or return false (the default) if the domain cannot hold it. Called by
  /// the restore before state() is overwritten, only when the sizes differ.
  virtual bool resize_for_restore(std::size_t /*values*/, std::span<const Real> /*extra*/) { return false; }
  /// A domain spread over ranks (docs/adr/0012-distributed-runs.md): its state() is
  /// state_blocks() blocks of points() values, one value per point in each, and its points
  /// have the global ids point_global_ids(). A distributed checkpoint holds each block in
  /// global-id order (the one-rank layout), so that it restarts on any rank count. 0 (the
  /// default): the state has another layout, and the domain does not run distributed.
  [[nodiscard]] virtual std::size_t state_blocks() const { return 0; }
  [[nodiscard]] virtual std::vector<std::uint64_t> point_global_ids() const { return {}; }
  /// Called at a step boundary after state() was overwritten with a checkpoint's values:
  /// rebuild everything derived exactly as it was when checkpoint_extra() was taken.
  virtual void restore(Real t, std::span<const Real> extra) {
    if (!extra.empty()) throw std::invalid_argument("restore: this domain keeps no checkpoint extras");
    state_changed(t);
  }

  // --- diagnostics -----------------------------------------------------------------------
  [[nodiscard]] virtual Totals totals() const = 0;
  /// The totals as exact sums of the points' contributions (mass, momentum 0..2), for a
  /// domain spread over ranks: the sum over ranks is then the same for any rank count
  /// (docs/adr/0012-distributed-runs.md). The default holds totals(), rounded.
  [[nodiscard]] virtual std::array<ExactSum, 4> exact_totals() const {
    const Totals t = totals();
    return {ExactSum(t.mass), ExactSum(t.momentum[0]), ExactSum(t.momentum[1]), ExactSum(t.momentum[2])};
  }
  [[nodiscard]] virtual Samples samples() const = 0;
  /// Points [begin, end) of samples() (begin <= end <= points()), without `faces`: the
  /// output streams a domain in pieces of this (final.csv, profiles, error norms), so that
  /// writing holds a piece of the domain, not a copy of it (docs/performance.md,
  /// "Memory"). The default slices samples(): right, but without the saving.
  [[nodiscard]] virtual Samples sample_range(std::size_t begin, std::size_t end) const {
    return slice(samples(), begin, end);
  }
  /// A Cartesian block's faces along each axis (samples().faces) without its samples;
  /// empty for a point set. The default takes them from samples().
  [[nodiscard]] virtual std::array<std::vector<Real>, 3> block_faces() const { return samples().faces; }
  /// Finite values, rho > 0, volumes > 0.
  [[nodiscard]] virtual std::optional<Failure> check() const = 0;
  /// What the domain has allocated and why (blocks it does not need are absent, or listed
  /// with 0 bytes and the reason they are not needed). Empty: not reported.
  [[nodiscard]] virtual std::vector<MemoryUse> memory() const { return {}; }

  // --- coupling ----------------------------------------------------------------------------
  [[nodiscard]] virtual ParticleCoupling* particle_coupling() { return nullptr; }
  [[nodiscard]] virtual MeshCoupling* mesh_coupling() { return nullptr; }
};

}  // namespace pelton
