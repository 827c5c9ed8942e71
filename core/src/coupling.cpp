// Coupling manager (docs/theory.md §7, paper section 3): one particle domain covering the whole
// domain, any number of non-overlapping FV meshes on top of it.
//
// Data flow per exchange:
//   particles cut by the cells -> w_bar, x_bar; with the FV cells (centre, V, rho, v)
//     -> ParticleCoupling::set_overlap
//   particles --(interpolator weights)--> FV coupled ghosts --> MeshCoupling::set_ghost_values
// Geometry (the cut and the weights) is recomputed only when the particles' positions,
// volumes or smoothing lengths changed (beyond round-off) since the last update, so
// Eulerian particles pay for it once.
// Particle boxes are not wrapped across periodic faces: a mesh touching a periodic face
// would miss the wrapped part of a cut (the fv solver only allows a periodic axis fully
// meshed, where every particle is covered anyway).
#include "pelton/coupling.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "pelton/overlap.hpp"

namespace pelton {

namespace {

using Clock = std::chrono::steady_clock;

/// Adds the lifetime of the scope to a seconds counter.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& acc) : acc_(acc), t0_(Clock::now()) {}
  ~ScopedTimer() { acc_ += std::chrono::duration<double>(Clock::now() - t0_).count(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& acc_;
  Clock::time_point t0_;
};

/// A failed exchange inside an Integrator callback (which cannot return one), carried
/// out of Integrator::step and turned back into a StepFailure.
struct ExchangeError {
  StepFailure failure;
};

/// Dimension dispatch for the templated overlap geometry.
class Geometry {
 public:
  virtual ~Geometry() = default;
  virtual void add_mesh(std::size_t n, const Real* lower, const Real* upper) = 0;
  /// Where fluid can be: the global box, unbounded along periodic axes (overlap::cut_particles).
  virtual void set_fluid_box(const Box& b, const std::array<bool, 3>& periodic) = 0;
  [[nodiscard]] virtual overlap::CutResult cut(std::size_t n, const Real* x, const Real* w) const = 0;
};

template <int D>
class GeometryD final : public Geometry {
 public:
  void add_mesh(std::size_t n, const Real* lower, const Real* upper) override {
    bins_.emplace_back(n, lower, upper);
  }
  void set_fluid_box(const Box& b, const std::array<bool, 3>& periodic) override {
    constexpr Real inf = std::numeric_limits<Real>::infinity();
    for (int d = 0; d < D; ++d) {
      const auto a = static_cast<std::size_t>(d);
      fluid_.lo[d] = periodic[a] ? -inf : b.lower[a];
      fluid_.hi[d] = periodic[a] ? inf : b.upper[a];
    }
  }
  [[nodiscard]] overlap::CutResult cut(std::size_t n, const Real* x, const Real* w) const override {
    std::vector<const overlap::CellBins<D>*> meshes;
    meshes.reserve(bins_.size());
    for (const auto& b : bins_) meshes.push_back(&b);
    return overlap::cut_particles<D>(n, x, w, meshes, &fluid_);
  }

 private:
  std::vector<overlap::CellBins<D>> bins_;
  overlap::AaBox<D> fluid_{Vec<D>::Constant(-std::numeric_limits<Real>::infinity()),
                           Vec<D>::Constant(std::numeric_limits<Real>::infinity())};
};

std::unique_ptr<Geometry> make_geometry(int dim) {
  switch (dim) {
    case 1: return std::make_unique<GeometryD<1>>();
    case 2: return std::make_unique<GeometryD<2>>();
    case 3: return std::make_unique<GeometryD<3>>();
    default: return nullptr;
  }
}

std::string format_point(const Real* x, int dim) {
  std::string s = "(";
  for (int d = 0; d < dim; ++d) s += fmt::format("{}{:.6g}", d ? ", " : "", x[d]);
  return s + ")";
}

std::string format_box(const Box& b, int dim) {
  std::string s;
  for (int d = 0; d < dim; ++d)
    s += fmt::format("{}[{:.6g}, {:.6g}]", d ? " x " : "", b.lower[d], b.upper[d]);
  return s;
}

/// Positive-measure intersection of two boxes (touching faces do not count).
bool boxes_overlap(const Box& a, const Box& b, int dim) {
  for (int d = 0; d < dim; ++d)
    if (std::min(a.upper[d], b.upper[d]) <= std::max(a.lower[d], b.lower[d])) return false;
  return true;
}

/// Geometry is "unchanged" within round-off relative to a scale per entry: the
/// integrator's convex combinations (0.75 x + 0.25 x) move a fixed particle by an ulp,
/// which must not trigger a re-tag. `key` holds the values of the last update, so the
/// drift cannot accumulate past the tolerance.
bool same_within(std::span<const Real> now, const std::vector<Real>& key, std::span<const Real> scale,
                 std::size_t stride) {
  if (now.size() != key.size()) return false;
  constexpr Real rel = 1e-12;
  for (std::size_t k = 0; k < now.size(); ++k)
    if (std::abs(now[k] - key[k]) > rel * std::abs(scale[k / stride])) return false;
  return true;
}

}  // namespace

struct CouplingManager::Impl {
  struct ParticleSide {
    std::string name;
    Domain* domain = nullptr;
    ParticleCoupling* pc = nullptr;
  };
  struct MeshSide {
    std::string name;
    Domain* domain = nullptr;
    MeshCoupling* mesh = nullptr;
    Box region;
    std::vector<Real> ghost_x;  ///< coupled ghost positions the weights were built for
    SparseWeights weights;
    std::vector<Real> g_rho, g_v;    ///< ghost values from the current particles
    std::vector<Real> g0_rho, g0_v;  ///< sub-cycling: window start
    std::vector<Real> g1_rho, g1_v;  ///< sub-cycling: window end
    std::vector<Real> send_rho, send_v;
  };

  int dim = 1;
  CouplingTimeStepping mode = CouplingTimeStepping::subcycle;
  std::shared_ptr<Interpolator> interpolator;
  std::optional<ParticleSide> particles;
  std::vector<MeshSide> meshes;
  std::vector<Domain*> all_domains, particle_domains, mesh_domains;
  std::vector<std::string> all_names, particle_names, mesh_names;
  std::unique_ptr<Geometry> geometry;

  // Last geometry update: the particle geometry it was made for, and its result.
  bool have_geometry = false;
  std::vector<Real> key_x, key_w, key_h;
  overlap::CutResult cut;
  // For totals()/samples() when the particles changed after the last update (e.g. moved
  // in end_step): recomputed on demand, not counted as a re-tag.
  mutable overlap::CutResult scratch_cut;

  CouplingStats stats;
  std::size_t max_fv_steps = std::numeric_limits<std::size_t>::max();
  std::shared_ptr<Communicator> comm = serial_communicator();  ///< reductions over ranks

  [[nodiscard]] bool geometry_current() const {
    if (!have_geometry || !particles) return false;
    const auto* pc = particles->pc;
    const auto h = pc->smoothing_lengths();
    const auto w = pc->volumes();
    if (h.size() != key_h.size() || w.size() != key_w.size()) return false;
    return same_within(h, key_h, h, 1) && same_within(w, key_w, w, 1) &&
           same_within(pc->positions(), key_x, h, static_cast<std::size_t>(dim));
  }

  /// The cut for the particles as they are now, without touching the cached state.
  [[nodiscard]] const overlap::CutResult& current_cut() const {
    if (geometry_current()) return cut;
    const auto* pc = particles->pc;
    scratch_cut = geometry->cut(pc->count(), pc->positions().data(), pc->volumes().data());
    return scratch_cut;
  }

  /// Re-tags the particles and rebuilds the interpolation weights if the particle
  /// geometry changed since the last update.
  std::optional<StepFailure> update_geometry() {
    if (!particles || meshes.empty() || geometry_current()) return std::nullopt;
    const auto* pc = particles->pc;
    return retag(pc->positions(), pc->volumes(), pc->smoothing_lengths());
  }

  /// Tags and interpolation weights for particles at x with volumes w and smoothing
  /// lengths h (the current ones, or those of a checkpoint's last re-tag).
  std::optional<StepFailure> retag(std::span<const Real> x, std::span<const Real> w, std::span<const Real> h) {
    const auto* pc = particles->pc;
    const std::size_t n = pc->count();
    if (x.size() != n * static_cast<std::size_t>(dim) || w.size() != n || h.size() != n)
      throw std::logic_error(fmt::format(
          "coupling: particle domain '{}' reports {} particles but {} positions, {} volumes, {} "
          "smoothing lengths (dimension {})",
          particles->name, n, x.size(), w.size(), h.size(), dim));
    // w_bar, x_bar: paper eqs 8-9, docs/theory.md §7.2.
    cut = geometry->cut(n, x.data(), w.data());
    stats.cut = cut.cut;
    stats.covered = cut.covered;

    const InterpolationSources src{dim, n, x.data(), w.data(), h.data(), &pc->kernel()};
    for (auto& m : meshes) {
      const auto gx = m.mesh->coupled_ghost_positions();
      m.ghost_x.assign(gx.begin(), gx.end());
      const std::size_t targets = m.ghost_x.size() / static_cast<std::size_t>(dim);
      m.weights = interpolator->build(src, targets, m.ghost_x.data());
      if (m.weights.targets() != targets)
        throw std::logic_error(fmt::format("coupling: interpolator returned {} rows for {} targets",
                                           m.weights.targets(), targets));
      for (std::size_t t = 0; t < targets; ++t) {
        if (m.weights.offset[t + 1] > m.weights.offset[t]) continue;
        have_geometry = false;
        StepFailure f;
        f.domain = m.name;
        f.failure.what = fmt::format(
            "coupling: FV ghost {} of domain '{}' at {} has no particle of domain '{}' within "
            "kernel reach, so its value cannot be interpolated (the particle domain must cover "
            "the FV region with a margin of a kernel support; check the kernel's h_over_dx)",
            t, m.name, format_point(m.ghost_x.data() + t * static_cast<std::size_t>(dim), dim),
            particles->name);
        f.failure.index = t;
        f.has_state = false;
        for (int d = 0; d < dim; ++d) f.failure.x[static_cast<std::size_t>(d)] = m.ghost_x[t * static_cast<std::size_t>(dim) + static_cast<std::size_t>(d)];
        return f;
      }
      m.g_rho.resize(targets);
      m.g_v.resize(targets * static_cast<std::size_t>(dim));
    }
    // Copies first: x, w, h may be key_x, key_w, key_h themselves (restore).
    std::vector<Real> kx(x.begin(), x.end()), kw(w.begin(), w.end()), kh(h.begin(), h.end());
    key_x = std::move(kx);
    key_w = std::move(kw);
    key_h = std::move(kh);
    have_geometry = true;
    ++stats.retags;
    return std::nullopt;
  }

  void update_geometry_or_throw() {
    if (auto f = update_geometry()) throw ExchangeError{*f};
  }

  /// docs/theory.md §7.3 (paper eq. 10).
  /// The FV cells as SPH neighbours, with their current state.
  [[nodiscard]] ExternalPoints cells_now() const {
    ExternalPoints e;
    for (const auto& m : meshes) {
      const auto c = m.mesh->centres();
      const auto v = m.mesh->volumes();
      const auto r = m.mesh->densities();
      const auto u = m.mesh->velocities();
      e.x.insert(e.x.end(), c.begin(), c.end());
      e.volume.insert(e.volume.end(), v.begin(), v.end());
      e.rho.insert(e.rho.end(), r.begin(), r.end());
      e.v.insert(e.v.end(), u.begin(), u.end());
    }
    return e;
  }

  void send_overlap(const ExternalPoints& cells) {
    if (!particles || meshes.empty()) return;
    Overlap o;
    o.w_bar = cut.w_bar;
    o.x_bar = cut.x_bar;
    o.cells = cells;
    particles->pc->set_overlap(std::move(o));
  }

  /// docs/theory.md §7.5 (Shepard / MLS weights).
  /// Ghost values of every mesh from the current particle state.
  void interpolate_ghosts() {
    const auto* pc = particles->pc;
    const auto rho = pc->densities();
    const auto vel = pc->velocities();
    const auto sd = static_cast<std::size_t>(dim);
    for (auto& m : meshes) {
      m.weights.apply(rho.data(), m.g_rho.data());
      const std::size_t targets = m.weights.targets();
      for (std::size_t t = 0; t < targets; ++t)
        for (std::size_t c = 0; c < sd; ++c) {
          Real acc = 0;
          for (std::size_t k = m.weights.offset[t]; k < m.weights.offset[t + 1]; ++k)
            acc += m.weights.weight[k] * vel[m.weights.source[k] * sd + c];
          m.g_v[t * sd + c] = acc;
        }
    }
  }

  static void send_ghosts(MeshSide& m, const std::vector<Real>& rho, const std::vector<Real>& v) {
    m.mesh->set_ghost_values(rho, v);
  }

  /// Sends (1 - a) g0 + a g1 to every mesh.
  void send_blended_ghosts(Real a) {
    for (auto& m : meshes) {
      m.send_rho.resize(m.g0_rho.size());
      m.send_v.resize(m.g0_v.size());
      for (std::size_t k = 0; k < m.g0_rho.size(); ++k)
        m.send_rho[k] = (1 - a) * m.g0_rho[k] + a * m.g1_rho[k];
      for (std::size_t k = 0; k < m.g0_v.size(); ++k)
        m.send_v[k] = (1 - a) * m.g0_v[k] + a * m.g1_v[k];
      send_ghosts(m, m.send_rho, m.send_v);
    }
  }

  /// Full exchange with the current states of both sides.
  void exchange_now() {
    update_geometry_or_throw();
    if (!particles || meshes.empty()) return;
    send_overlap(cells_now());
    interpolate_ghosts();
    for (auto& m : meshes) send_ghosts(m, m.g_rho, m.g_v);
  }

  std::optional<StepFailure> advance_global(Integrator& integrator, Real t, Real dt) {
    const auto hook = [this](Real) {
      ScopedTimer timer(stats.seconds);
      exchange_now();
    };
    try {
      if (auto f = integrator.step(all_domains, all_names, t, dt, hook)) return f;
      ScopedTimer timer(stats.seconds);
      exchange_now();  // so that totals, samples and the next stable_dt see the new state
    } catch (const ExchangeError& e) {
      return e.failure;
    }
    if (!meshes.empty()) ++stats.substeps;
    return std::nullopt;
  }

  // docs/theory.md §6.3 (sub-cycling).
  std::optional<StepFailure> advance_subcycle(Integrator& integrator, Real t, Real dt, Real cfl) {
    ExternalPoints cells_n;
    try {
      {
        ScopedTimer timer(stats.seconds);
        update_geometry_or_throw();
        cells_n = cells_now();
        interpolate_ghosts();
        for (auto& m : meshes) {
          m.g0_rho = m.g_rho;
          m.g0_v = m.g_v;
        }
      }
      // 1. Particles over the whole window, the FV cells frozen at t^n as neighbours (the
      //    particles move, so the cut is redone at every stage).
      const auto sph_hook = [&](Real) {
        ScopedTimer timer(stats.seconds);
        update_geometry_or_throw();
        send_overlap(cells_n);
      };
      if (auto f = integrator.step(particle_domains, particle_names, t, dt, sph_hook)) return f;
      {
        ScopedTimer timer(stats.seconds);
        update_geometry_or_throw();
        interpolate_ghosts();
        for (auto& m : meshes) {
          m.g1_rho = m.g_rho;
          m.g1_v = m.g_v;
        }
      }
    } catch (const ExchangeError& e) {
      return e.failure;
    }

    // 2. FV sub-cycles with its own stable step; ghosts linear in time between g^n, g^{n+1}.
    if (!meshes.empty()) {
      Real dt_fv = std::numeric_limits<Real>::infinity();
      for (auto* d : mesh_domains) dt_fv = std::min(dt_fv, d->stable_dt(cfl));
      dt_fv = comm->min(dt_fv);
      if (!(dt_fv > 0) || !std::isfinite(dt_fv)) {
        StepFailure f;
        f.domain = mesh_names.front();
        f.failure.what = fmt::format("coupling: FV stable time step is {} (state not finite?)", dt_fv);
        f.has_point = f.has_state = false;
        return f;
      }
      // A ratio a hair above an integer is round-off, not a reason for one more substep.
      const Real ratio = dt / dt_fv;
      const auto nsub = static_cast<std::size_t>(std::max<Real>(1, std::ceil(ratio * (1 - 1e-12))));
      if (nsub > max_fv_steps || stats.substeps > max_fv_steps - nsub) {
        StepFailure f;
        f.domain = mesh_names.front();
        f.failure.what = fmt::format(
            "run.max_steps = {} reached in FV sub-cycles: this step of {:.3g} s needs {} FV steps of "
            "{:.3g} s after {} already taken (the FV cells are much finer than the particles; "
            "coarsen the FV region, or raise run.max_steps)",
            max_fv_steps, dt, nsub, dt_fv, stats.substeps);
        f.has_point = f.has_state = false;
        return f;
      }
      const Real hs = dt / static_cast<Real>(nsub);
      const auto fv_hook = [&](Real ts) {
        ScopedTimer timer(stats.seconds);
        send_blended_ghosts(std::clamp((ts - t) / dt, Real(0), Real(1)));
      };
      for (std::size_t k = 0; k < nsub; ++k) {
        const Real tk = t + static_cast<Real>(k) * hs;
        if (auto f = integrator.step(mesh_domains, mesh_names, tk, hs, fv_hook)) return f;
        ++stats.substeps;
        // The run loop ends the whole step; the inner FV steps are ended here.
        if (k + 1 < nsub)
          for (auto* d : mesh_domains) d->end_step(tk + hs);
      }
    }

    // 3. Both sides at t^{n+1}: the particles see the new FV state, the FV ghosts the new
    //    particles (the cut was redone after the particle step).
    try {
      ScopedTimer timer(stats.seconds);
      exchange_now();
    } catch (const ExchangeError& e) {
      return e.failure;
    }
    return std::nullopt;
  }
};

CouplingManager::CouplingManager(const Params& coupling,
                                 std::vector<std::pair<std::string, Domain*>> domains,
                                 std::shared_ptr<Interpolator> interpolator, const Context& ctx)
    : impl_(std::make_unique<Impl>()) {
  auto& I = *impl_;
  std::vector<Diagnostic> diags;
  I.dim = ctx.dim;
  if (ctx.comm) I.comm = ctx.comm;
  I.geometry = make_geometry(ctx.dim);
  if (!I.geometry) coupling.fail({}, fmt::format("coupling: dimension {} is not supported (1, 2 or 3)", ctx.dim));
  {
    std::array<bool, 3> periodic{};
    for (std::size_t d = 0; d < 3; ++d) periodic[d] = ctx.boundaries[2 * d].type == BoundaryType::periodic;
    I.geometry->set_fluid_box(ctx.bounds, periodic);
  }

  const std::string ts = coupling.has("time_stepping") ? coupling.string("time_stepping") : "subcycle";
  if (ts == "global") {
    I.mode = CouplingTimeStepping::global;
  } else if (ts == "subcycle") {
    I.mode = CouplingTimeStepping::subcycle;
  } else {
    diags.push_back(coupling.diag("time_stepping",
                                  fmt::format("unknown time_stepping '{}' (valid: global, subcycle)", ts)));
  }
  I.interpolator = std::move(interpolator);
  if (!I.interpolator) diags.push_back(coupling.diag("interpolator", "coupling: no interpolator given"));

  std::vector<std::string> particle_domain_names;
  for (auto& [name, d] : domains) {
    if (d == nullptr) throw std::invalid_argument("CouplingManager: domain '" + name + "' is null");
    I.all_domains.push_back(d);
    I.all_names.push_back(name);
    if (auto* pc = d->particle_coupling()) {
      particle_domain_names.push_back(name);
      if (!I.particles) I.particles = Impl::ParticleSide{name, d, pc};
      I.particle_domains.push_back(d);
      I.particle_names.push_back(name);
    } else if (auto* mc = d->mesh_coupling()) {
      Impl::MeshSide m;
      m.name = name;
      m.domain = d;
      m.mesh = mc;
      m.region = mc->region();
      I.meshes.push_back(std::move(m));
      I.mesh_domains.push_back(d);
      I.mesh_names.push_back(name);
    } else {
      diags.push_back(coupling.diag(
          {}, fmt::format("domain '{}' (method '{}') offers neither a particle nor a mesh coupling "
                          "interface and cannot take part in a coupled scene",
                          name, d->method())));
    }
  }
  if (particle_domain_names.size() > 1)
    diags.push_back(coupling.diag(
        {}, fmt::format("coupling supports one particle domain covering the whole domain; the scene "
                        "has {} ('{}')",
                        particle_domain_names.size(), fmt::join(particle_domain_names, "', '"))));
  if (!I.particles && !I.meshes.empty())
    diags.push_back(coupling.diag(
        {}, "coupling needs a particle domain covering the whole domain (its particles provide the "
            "FV boundary values); the scene has only mesh domains"));

  const Real tol = 1e-12;
  for (std::size_t a = 0; a < I.meshes.size(); ++a) {
    const auto& ma = I.meshes[a];
    for (int d = 0; d < I.dim; ++d) {
      const auto k = static_cast<std::size_t>(d);
      const Real len = ctx.bounds.upper[k] - ctx.bounds.lower[k];
      if (ma.region.lower[k] < ctx.bounds.lower[k] - tol * len ||
          ma.region.upper[k] > ctx.bounds.upper[k] + tol * len) {
        diags.push_back(coupling.diag(
            {}, fmt::format("FV domain '{}' region {} extends beyond the global domain {}", ma.name,
                            format_box(ma.region, I.dim), format_box(ctx.bounds, I.dim))));
        break;
      }
    }
    for (std::size_t b = a + 1; b < I.meshes.size(); ++b) {
      const auto& mb = I.meshes[b];
      if (boxes_overlap(ma.region, mb.region, I.dim))
        diags.push_back(coupling.diag(
            {}, fmt::format("FV domains '{}' {} and '{}' {} overlap each other; overlapping meshes "
                            "are not supported (make the regions disjoint or merge them into one "
                            "FV domain)",
                            ma.name, format_box(ma.region, I.dim), mb.name, format_box(mb.region, I.dim))));
    }
  }
  if (!diags.empty()) throw SceneError(std::move(diags));

  for (auto& m : I.meshes) {
    const std::size_t n = m.mesh->count();
    const auto lo = m.mesh->lower_faces();
    const auto hi = m.mesh->upper_faces();
    if (lo.size() != n * static_cast<std::size_t>(I.dim) || hi.size() != lo.size())
      throw std::logic_error(fmt::format("coupling: FV domain '{}' reports {} cells but {} / {} face "
                                         "coordinates (dimension {})",
                                         m.name, n, lo.size(), hi.size(), I.dim));
    I.geometry->add_mesh(n, lo.data(), hi.data());
  }

  // First exchange now, so that a layout the interpolator cannot serve fails before the run.
  try {
    ScopedTimer timer(I.stats.seconds);
    I.exchange_now();
  } catch (const ExchangeError& e) {
    coupling.fail(coupling.has("interpolator") ? "interpolator" : "", e.failure.failure.what);
  }
}

CouplingManager::~CouplingManager() = default;

CouplingTimeStepping CouplingManager::time_stepping() const { return impl_->mode; }

Real CouplingManager::stable_dt(Real cfl) const {
  const auto& I = *impl_;
  Real dt = std::numeric_limits<Real>::infinity();
  const auto& list = (I.mode == CouplingTimeStepping::global || I.particle_domains.empty())
                         ? I.all_domains
                         : I.particle_domains;
  for (auto* d : list) dt = std::min(dt, d->stable_dt(cfl));
  return I.comm->min(dt);  // over ranks: exact
}

std::optional<StepFailure> CouplingManager::advance(Integrator& integrator, Real t, Real dt, Real cfl) {
  auto& I = *impl_;
  if (I.mode == CouplingTimeStepping::global || I.meshes.empty() || !I.particles)
    return I.advance_global(integrator, t, dt);
  return I.advance_subcycle(integrator, t, dt, cfl);
}

Totals CouplingManager::totals() const {
  const auto& I = *impl_;
  Totals tot;
  const auto sd = static_cast<std::size_t>(I.dim);
  if (I.particles) {
    const auto* pc = I.particles->pc;
    const auto rho = pc->densities();
    const auto vel = pc->velocities();
    const auto w = pc->volumes();
    const bool cut = !I.meshes.empty();
    const overlap::CutResult* c = cut ? &I.current_cut() : nullptr;
    for (std::size_t i = 0; i < pc->count(); ++i) {
      const Real m = rho[i] * (c ? c->w_bar[i] : w[i]);
      tot.mass += m;
      for (std::size_t d = 0; d < sd; ++d) tot.momentum[d] += m * vel[i * sd + d];
    }
  }
  for (const auto& m : I.meshes) {
    const Totals t = m.domain->totals();
    tot.mass += t.mass;
    for (std::size_t d = 0; d < 3; ++d) tot.momentum[d] += t.momentum[d];
  }
  return sum_over_ranks(*I.comm, tot);
}

namespace {
/// Points [begin, end) of a domain's samples (whole: the faces too), from the domain.
Samples domain_samples(const Domain& d, std::optional<std::pair<std::size_t, std::size_t>> range) {
  return range ? d.sample_range(range->first, range->second) : d.samples();
}
}  // namespace

Samples CouplingManager::samples(const std::string& domain) const { return samples_of(domain, std::nullopt); }

Samples CouplingManager::sample_range(const std::string& domain, std::size_t begin, std::size_t end) const {
  return samples_of(domain, std::pair{begin, end});
}

Samples CouplingManager::samples_of(const std::string& domain,
                                    std::optional<std::pair<std::size_t, std::size_t>> range) const {
  const auto& I = *impl_;
  const std::size_t begin = range ? range->first : 0;
  if (I.particles && I.particles->name == domain) {
    Samples s = domain_samples(*I.particles->domain, range);
    if (I.meshes.empty()) return s;
    const auto& c = I.current_cut();
    if (begin + s.size() > c.w_bar.size() || s.weight.size() != s.size() || (!range && s.size() != c.w_bar.size()))
      throw std::logic_error(fmt::format(
          "coupling: samples of particle domain '{}' have {} points ({} weights) from {} but it has {} "
          "particles",
          domain, s.size(), s.weight.size(), begin, c.w_bar.size()));
    s.volume = std::move(s.weight);  // the particles' own volumes, for output
    const auto at = c.w_bar.begin() + static_cast<std::ptrdiff_t>(begin);
    s.weight.assign(at, at + static_cast<std::ptrdiff_t>(s.size()));
    return s;
  }
  for (const auto& m : I.meshes)
    if (m.name == domain) {
      Samples s = domain_samples(*m.domain, range);
      const auto v = m.mesh->volumes();
      if (begin + s.size() <= v.size()) {
        const auto at = v.begin() + static_cast<std::ptrdiff_t>(begin);
        s.weight.assign(at, at + static_cast<std::ptrdiff_t>(s.size()));
      }
      return s;
    }
  for (std::size_t k = 0; k < I.all_names.size(); ++k)
    if (I.all_names[k] == domain) return domain_samples(*I.all_domains[k], range);
  throw std::invalid_argument("CouplingManager::samples: no domain named '" + domain + "'");
}

const CouplingStats& CouplingManager::stats() const { return impl_->stats; }

void CouplingManager::limit_fv_steps(std::size_t max_steps) { impl_->max_fv_steps = max_steps; }

std::vector<MemoryUse> CouplingManager::memory() const {
  const auto& I = *impl_;
  std::vector<MemoryUse> out;
  out.push_back({"particle geometry key of the last re-tag (x, w, h)", capacity_bytes(I.key_x, I.key_w, I.key_h),
                 "particles are re-tagged only when they moved"});
  out.push_back({"cut particles (w_bar, x_bar, covered volume)",
                 capacity_bytes(I.cut.w_bar, I.cut.x_bar, I.cut.covered_volume) +
                     capacity_bytes(I.scratch_cut.w_bar, I.scratch_cut.x_bar, I.scratch_cut.covered_volume),
                 "FV cells overlap the particles"});
  for (const auto& m : I.meshes) {
    out.push_back({fmt::format("interpolation weights particles -> {} ghosts ({} ghosts, {} weights)", m.name,
                               m.weights.targets(), m.weights.weight.size()),
                   capacity_bytes(m.weights.offset, m.weights.source, m.weights.weight, m.ghost_x),
                   "the FV region's ghosts take their values from the particles"});
    out.push_back({fmt::format("ghost values of {} (current, window start and end, sent)", m.name),
                   capacity_bytes(m.g_rho, m.g_v, m.g0_rho, m.g0_v, m.g1_rho, m.g1_v, m.send_rho, m.send_v),
                   I.mode == CouplingTimeStepping::subcycle ? "coupling.time_stepping = subcycle (time interpolation)"
                                                            : "coupling.time_stepping = global"});
  }
  return out;
}

// Layout: version, have_geometry, retags, substeps, then key_x, key_w, key_h each as
// (size, values). The geometry is a function of the key (not of the current particles,
// which may have moved by less than the re-tag tolerance since), so it is rebuilt from it.
std::vector<Real> CouplingManager::checkpoint() const {
  const auto& I = *impl_;
  std::vector<Real> out{1.0, I.have_geometry ? 1.0 : 0.0, static_cast<Real>(I.stats.retags),
                        static_cast<Real>(I.stats.substeps)};
  for (const auto* v : {&I.key_x, &I.key_w, &I.key_h}) {
    out.push_back(static_cast<Real>(v->size()));
    out.insert(out.end(), v->begin(), v->end());
  }
  return out;
}

void CouplingManager::restore(std::span<const Real> data) {
  auto& I = *impl_;
  auto bad = [](const std::string& what) { return std::invalid_argument("coupling checkpoint: " + what); };
  if (data.size() < 7 || data[0] != 1.0) throw bad("unknown layout");
  std::size_t pos = 4;
  std::vector<Real> kx, kw, kh;
  for (auto* v : {&kx, &kw, &kh}) {
    if (pos >= data.size()) throw bad("truncated");
    const auto n = static_cast<std::size_t>(data[pos++]);
    if (n > data.size() - pos) throw bad("truncated");
    v->assign(data.begin() + static_cast<std::ptrdiff_t>(pos), data.begin() + static_cast<std::ptrdiff_t>(pos + n));
    pos += n;
  }
  if (pos != data.size()) throw bad("trailing data");
  const bool had = data[1] != 0.0;
  if (had && I.particles && !I.meshes.empty()) {
    const auto* pc = I.particles->pc;
    if (kx.size() != pc->count() * static_cast<std::size_t>(I.dim) || kw.size() != pc->count() || kh.size() != pc->count())
      throw bad("particle count differs from the domain's");
    if (auto f = I.retag(kx, kw, kh)) throw bad(f->failure.what);
  } else {
    I.have_geometry = false;
  }
  I.stats.retags = static_cast<std::size_t>(data[2]);
  I.stats.substeps = static_cast<std::size_t>(data[3]);
  // The exchange that ended the checkpointed step, against the restored states.
  ScopedTimer timer(I.stats.seconds);
  try {
    I.exchange_now();
  } catch (const ExchangeError& e) {
    throw bad(e.failure.failure.what);
  }
}

}  // namespace pelton
