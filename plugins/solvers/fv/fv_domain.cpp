#include "fv_domain.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>


namespace pelton::fv {

namespace {

/// Loops shorter than this stay serial: starting the threads would cost more.
constexpr std::size_t parallel_min = 20000;

/// Faces per Riemann call (a batch), and lines side by side in a segment along y and z.
constexpr std::size_t kBatchFaces = 2048;
constexpr std::size_t kPlaneWidth = 128;

/// Face tolerance of "the region face lies on the global boundary".
constexpr Real kBoundaryTolerance = 1e-12;

constexpr const char* kAxisName[3] = {"x", "y", "z"};

/// Limited slope from the backward and forward divided differences. Inlined per limiter
/// through the template parameter so that the face loop has no switch in it.
template <Limiter L>
inline Real phi(Real a, Real b) {
  if constexpr (L == Limiter::minmod) {
    return minmod(a, b);
  } else if constexpr (L == Limiter::van_leer) {
    return van_leer(a, b);
  } else if constexpr (L == Limiter::superbee) {
    return superbee(a, b);
  } else if constexpr (L == Limiter::unlimited) {
    return 0.5 * (a + b);
  } else {
    return 0.0;
  }
}

// One short function per equation of docs/theory.md §3 (inlined into the sweep loops).

/// Divided difference of a primitive between neighbouring cells along the sweep axis
/// (docs/theory.md §3.5, §5.1).
inline Real divided_difference(Real a, Real b, Real inv_spacing) { return (b - a) * inv_spacing; }

/// MUSCL face states (docs/theory.md §3.5): the cell value plus / minus its limited slope
/// (from the backward and forward divided differences) times half the cell width.
template <Limiter L>
inline Real state_at_upper_face(Real value, Real back, Real fwd, Real half_width) {
  return value + phi<L>(back, fwd) * half_width;
}
template <Limiter L>
inline Real state_at_lower_face(Real value, Real back, Real fwd, Real half_width) {
  return value - phi<L>(back, fwd) * half_width;
}

/// The local hydrostatic profile of q at a cell's faces (docs/theory.md eq. 3.7b): the
/// cell value plus / minus its slope mq = (gamma - 1) g_d / c0^2 times half the width.
inline Real hydrostatic_at_upper_face(Real q, Real mq, Real half_width) { return q + mq * half_width; }
inline Real hydrostatic_at_lower_face(Real q, Real mq, Real half_width) { return q - mq * half_width; }

/// Well-balanced gravity source of a cell (docs/theory.md eq. 3.7d): the pressures of its
/// hydrostatic profile at its upper and lower faces, differenced over its width. It cancels
/// the flux difference of those pressures, and equals rho g_d to second order.
inline Real hydrostatic_source(Real p_lower, Real p_upper, Real inv_width) { return (p_upper - p_lower) * inv_width; }

/// Tangential momentum flux of a face (docs/theory.md §3.6): the tangential velocity
/// upwinded with the sign of the mass flux.
inline Real tangential_flux(Real mass_flux, Real v_left, Real v_right) {
  return mass_flux * (mass_flux >= 0 ? v_left : v_right);
}

/// A cell's share of dU/dt from its two faces along one axis (docs/theory.md §3.1).
inline Real flux_difference(Real f_lower, Real f_upper, Real inv_width) { return -(f_upper - f_lower) * inv_width; }

/// The block of the domain: the region (default the global domain) with faces within the
/// tolerance snapped onto the global boundary, and which faces lie on it.
layer::BlockSpec block_spec(const FvConfig& cfg, const Context& ctx, std::array<bool, 6>& on_boundary,
                            std::vector<layer::BlockPiece>& pieces) {
  if (ctx.dim < 1 || ctx.dim > 3) throw std::invalid_argument("fv supports dimensions 1, 2 and 3");
  layer::BlockSpec spec;
  spec.dim = ctx.dim;
  spec.region = cfg.region.value_or(ctx.bounds);
  on_boundary.fill(false);
  for (int d = 0; d < ctx.dim; ++d) {
    const auto a = static_cast<std::size_t>(d);
    const Real glo = ctx.bounds.lower[a], ghi = ctx.bounds.upper[a];
    const Real tol = kBoundaryTolerance * std::max(std::abs(ghi - glo), std::numeric_limits<Real>::min());
    Real& lo = spec.region.lower[a];
    Real& hi = spec.region.upper[a];
    if (!(lo < hi)) throw std::invalid_argument(std::string("fv: the region has zero size along ") + kAxisName[a]);
    if (lo < glo - tol || hi > ghi + tol)
      throw std::invalid_argument(std::string("fv: region lies outside the global domain along ") + kAxisName[a]);
    on_boundary[2 * a] = std::abs(lo - glo) <= tol;
    on_boundary[2 * a + 1] = std::abs(hi - ghi) <= tol;
    if (on_boundary[2 * a]) lo = glo;
    if (on_boundary[2 * a + 1]) hi = ghi;
    const bool periodic = ctx.boundaries[2 * a].type == BoundaryType::periodic ||
                          ctx.boundaries[2 * a + 1].type == BoundaryType::periodic;
    if (periodic && (on_boundary[2 * a] || on_boundary[2 * a + 1])) {
      if (!(on_boundary[2 * a] && on_boundary[2 * a + 1]))
        throw std::invalid_argument("fv: on a periodic axis the region must span the whole axis");
      spec.periodic[a] = true;
    }
    spec.cells[a] = cfg.cells[a];
    spec.stretching[a] = cfg.stretching[a];
  }
  // A distributed run (docs/adr/0012): this rank holds one piece of the block.
  pieces.clear();
  const int ranks = ctx.comm ? ctx.comm->size() : 1;
  if (ranks > 1) {
    try {
      pieces = layer::bisect_cells(spec.cells, ctx.dim, ranks);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("fv: ") + e.what() + " of the block (" + std::to_string(spec.cells[0]) +
                                  (ctx.dim > 1 ? " x " + std::to_string(spec.cells[1]) : std::string()) +
                                  (ctx.dim > 2 ? " x " + std::to_string(spec.cells[2]) : std::string()) +
                                  " cells): every piece of a cut axis needs at least 2 cells; use fewer ranks");
    }
    const auto& mine = pieces[static_cast<std::size_t>(ctx.comm->rank())];
    spec.first = mine.first;
    spec.count = mine.count;
  }
  return spec;
}

}  // namespace

std::array<std::size_t, 3> block_cells(int dim, const Box& region, std::size_t cells_x) {
  std::array<std::size_t, 3> c{cells_x, 1, 1};
  const Real dx = (region.upper[0] - region.lower[0]) / static_cast<Real>(cells_x);
  for (int d = 1; d < dim; ++d) {
    const auto a = static_cast<std::size_t>(d);
    const Real ratio = std::clamp<Real>((region.upper[a] - region.lower[a]) / dx, 1.0, 1e18);
    c[a] = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(ratio)));
  }
  return c;
}

FvDomain::FvDomain(const FvConfig& cfg, const Context& ctx, std::shared_ptr<const RiemannSolver> riemann)
    : dim_(ctx.dim),
      n_(0),
      eos_(ctx.eos),
      limiter_(cfg.limiter),
      riemann_(std::move(riemann)),
      block_([&] {
        std::array<bool, 6> on_boundary{};
        const auto spec = block_spec(cfg, ctx, on_boundary, pieces_);
        // Faces: boundary condition, periodic wrap, coupling, or (a piece of a distributed
        // block) another rank's cells.
        for (int f = 0; f < 2 * ctx.dim; ++f) {
          const auto a = static_cast<std::size_t>(f / 2);
          const bool lower = f % 2 == 0;
          const bool cut = spec.count[a] != 0 && spec.count[a] != spec.cells[a];
          const bool at_end = lower ? spec.first[a] == 0 : spec.first[a] + spec.count[a] == spec.cells[a];
          Face& face = faces_[static_cast<std::size_t>(f)];
          face.spec = ctx.boundaries[static_cast<std::size_t>(f)];
          if (cut && (!at_end || spec.periodic[a]))
            face.kind = FaceKind::remote;
          else if (!on_boundary[static_cast<std::size_t>(f)])
            face.kind = FaceKind::coupled;
          else if (spec.periodic[a])
            face.kind = FaceKind::periodic;
          else
            face.kind = FaceKind::boundary;
        }
        return layer::CartesianBlock(spec);
      }()) {
  if (!riemann_) throw std::invalid_argument("fv: no Riemann solver");
  n_ = block_.size();
  const auto D = static_cast<std::size_t>(dim_);

  // Extended geometry per axis: half widths and inverse centre spacings (slopes).
  for (int d = 0; d < dim_; ++d) {
    const auto a = static_cast<std::size_t>(d);
    const auto xe = block_.extended_centres(d);
    const auto we = block_.extended_widths(d);
    half_[a].resize(we.size());
    for (std::size_t e = 0; e < we.size(); ++e) half_[a][e] = 0.5 * we[e];
    dinv_[a].resize(xe.size() - 1);
    for (std::size_t e = 0; e + 1 < xe.size(); ++e) dinv_[a][e] = 1.0 / (xe[e + 1] - xe[e]);
    build_sweep(d);
  }

  // Ghost layers, and the coupled ones' positions (the documented order).
  std::size_t coupled = 0;
  coupled_positions_.clear();
  std::vector<Real> x(D);
  for (int f = 0; f < 2 * dim_; ++f) {
    const int d = f / 2, side = f % 2;
    const std::size_t m = block_.face_cells(d);
    ghosts_[static_cast<std::size_t>(f)].assign((D + 1) * 2 * m, 0.0);
    Face& face = faces_[static_cast<std::size_t>(f)];
    if (face.kind != FaceKind::coupled) continue;
    face.coupled_at = coupled;
    coupled += 2 * m;
    for (std::size_t slot = 0; slot < 2; ++slot) {
      const std::size_t k = side == 0 ? 1 - slot : slot;  // ascending along the normal
      for (std::size_t t = 0; t < m; ++t) {
        block_.ghost_centre(d, side, k, t, x.data());
        coupled_positions_.insert(coupled_positions_.end(), x.begin(), x.end());
      }
    }
  }
  coupled_rho_.assign(coupled, eos_.rho0);
  coupled_v_.assign(coupled * D, 0.0);

  // Gravity (docs/theory.md §3.7): the hydrostatic slope of q along each axis.
  inv_gm1_ = 1.0 / (eos_.gamma - 1.0);
  for (std::size_t a = 0; a < D; ++a) {
    g_[a] = ctx.gravity[a];
    mq_[a] = (eos_.gamma - 1.0) * g_[a] / (eos_.c0 * eos_.c0);
    if (g_[a] != 0.0) gravity_ = true;
  }
  if (gravity_) q_.assign(n_, 0.0);

  state_.assign((D + 1) * n_, 0.0);
  prim_.assign(D * n_, 0.0);
  if (D > 1) vint_.assign(n_ * D, 0.0);
  switch (dim_) {
    case 1: init_state<1>(ctx); break;
    case 2: init_state<2>(ctx); break;
    default: init_state<3>(ctx); break;
  }
  if (!pieces_.empty()) build_halo(ctx, pieces_);
  state_changed(0.0);
}

void FvDomain::build_halo(const Context& ctx, const std::vector<layer::BlockPiece>& pieces) {
  comm_ = ctx.comm;
  const auto D = static_cast<std::size_t>(dim_);
  std::array<std::size_t, 3> gcells{1, 1, 1}, first{0, 0, 0};
  for (int d = 0; d < dim_; ++d) {
    gcells[static_cast<std::size_t>(d)] = block_.global_cells(d);
    first[static_cast<std::size_t>(d)] = block_.first(d);
  }
  std::size_t slot = n_;
  int owner = -1;  // neighbouring ghosts mostly share their owner: it is tried first
  halo_.links.clear();
  for (int f = 0; f < 2 * dim_; ++f) {
    Face& face = faces_[static_cast<std::size_t>(f)];
    if (face.kind != FaceKind::remote) continue;
    remote_ = true;
    const int d = f / 2, side = f % 2;
    const auto a = static_cast<std::size_t>(d);
    const std::size_t m = block_.face_cells(d);
    face.halo_at = slot;
    for (std::size_t k = 0; k < 2; ++k)
      for (std::size_t t = 0; t < m; ++t) {
        // The global cell ghost layer k of this face stands for (the periodic image's cell
        // on a periodic axis).
        const auto i = block_.multi_index(block_.transverse_base(d, t));
        std::array<std::size_t, 3> g{i[0] + first[0], i[1] + first[1], i[2] + first[2]};
        const auto n = static_cast<std::ptrdiff_t>(gcells[a]);
        std::ptrdiff_t c = side == 0 ? static_cast<std::ptrdiff_t>(first[a]) - 1 - static_cast<std::ptrdiff_t>(k)
                                     : static_cast<std::ptrdiff_t>(first[a] + block_.cells(d) + k);
        c = ((c % n) + n) % n;
        g[a] = static_cast<std::size_t>(c);
        if (owner < 0 || !pieces[static_cast<std::size_t>(owner)].contains(g)) {
          owner = -1;
          for (std::size_t r = 0; r < pieces.size() && owner < 0; ++r)
            if (pieces[r].contains(g)) owner = static_cast<int>(r);
          if (owner < 0) throw std::logic_error("fv: a ghost cell that no rank holds");
        }
        const auto source = pieces[static_cast<std::size_t>(owner)].local_index(g);
        halo_.links.push_back({static_cast<std::uint32_t>(slot), owner, static_cast<std::uint32_t>(source)});
        ++slot;
      }
  }
  comm_->prepare(halo_);  // collective: every rank of the block calls it
  halo_field_.assign(slot * (D + 1), 0.0);
  halo_sent_.clear();
  for (const auto& p : halo_.peers) halo_sent_.insert(halo_sent_.end(), p.send.begin(), p.send.end());
  for (const HaloLink& l : halo_.links)
    if (l.rank == comm_->rank()) halo_sent_.push_back(l.source);
  std::sort(halo_sent_.begin(), halo_sent_.end());
  halo_sent_.erase(std::unique(halo_sent_.begin(), halo_sent_.end()), halo_sent_.end());
}

void FvDomain::exchange_halo() {
  const std::size_t C = static_cast<std::size_t>(dim_) + 1;
  for (std::uint32_t l : halo_sent_)
    for (std::size_t v = 0; v < C; ++v) halo_field_[std::size_t{l} * C + v] = rec(static_cast<int>(v))[l];
  comm_->exchange(halo_, halo_field_, C);
}

void FvDomain::build_sweep(int d) {
  Sweep& sw = sweeps_[static_cast<std::size_t>(d)];
  const std::size_t nd = block_.cells(d), inner = block_.stride(d);
  const std::size_t outer = n_ / (nd * inner);
  const bool line = d == 0;
  // Along x a segment is a piece of one row; along y and z up to kPlaneWidth neighbouring
  // lines, whose cells are contiguous across them.
  const std::size_t q = line ? 1 : std::min(inner, kPlaneWidth);
  const std::size_t cells_per_segment = std::max<std::size_t>(1, std::min(nd, kBatchFaces / q - 1));
  sw.segments.clear();
  for (std::size_t o = 0; o < outer; ++o)
    for (std::size_t q0 = 0; q0 < inner; q0 += q)
      for (std::size_t c0 = 0; c0 < nd; c0 += cells_per_segment) {
        Segment s;
        s.base = o * inner * nd + q0;
        s.t0 = o * inner + q0;
        s.f0 = c0;
        s.faces = std::min(cells_per_segment, nd - c0) + 1;
        s.width = std::min(q, inner - q0);
        sw.segments.push_back(s);
      }
  // Batches: consecutive segments up to kBatchFaces faces.
  sw.batches.assign(1, 0);
  std::size_t in_batch = 0, ext = 0, faces = 0, planes = 0;
  for (std::size_t g = 0; g < sw.segments.size(); ++g) {
    Segment& s = sw.segments[g];
    const std::size_t nf = s.faces * s.width;
    if (in_batch > 0 && in_batch + nf > kBatchFaces) {
      sw.batches.push_back(g);
      in_batch = 0;
    }
    s.offset = in_batch;
    in_batch += nf;
    faces = std::max(faces, in_batch);
    if (line) ext = std::max(ext, s.faces + 3);
    else planes = std::max(planes, s.faces + 3);
  }
  sw.batches.push_back(sw.segments.size());
  // Work arrays large enough for every axis.
  const auto D = static_cast<std::size_t>(dim_);
  const std::size_t threads = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  if (work_.size() < threads) work_.resize(threads);
  for (Work& w : work_) {
    if (ext <= w.ext_stride && faces <= w.face_stride && planes <= w.plane_stride) continue;
    w.ext_stride = std::max(w.ext_stride, ext);
    w.face_stride = std::max(w.face_stride, faces);
    w.plane_stride = std::max(w.plane_stride, planes);
    w.ext.assign((D + 1) * w.ext_stride, 0.0);
    w.planes.assign((D + 1) * w.plane_stride, nullptr);
    // Divided differences: a row along x, or the planes of a segment along y and z.
    w.dd_stride = std::max(w.ext_stride, w.face_stride + 2 * kPlaneWidth);
    if (limiter_ != Limiter::none) w.dd.assign((D + 1) * w.dd_stride, 0.0);
    w.rl.assign(w.face_stride, 0.0);
    w.rr.assign(w.face_stride, 0.0);
    w.vl.assign(D * w.face_stride, 0.0);
    w.vr.assign(D * w.face_stride, 0.0);
    w.s.assign(w.face_stride, 0.0);
    w.fm.assign(w.face_stride, 0.0);
    w.fp.assign(w.face_stride, 0.0);
  }
}

// docs/theory.md §3.4: initial cell averages by 3-point Gauss-Legendre quadrature per axis.
template <int D>
void FvDomain::init_state(const Context& ctx) {
  const Real gx[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
  const Real gw[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
  constexpr int points = D == 1 ? 3 : D == 2 ? 9 : 27;
  for (std::size_t l = 0; l < n_; ++l) {
    const auto idx = block_.multi_index(l);
    Real mass = 0;
    Real mom[3] = {0.0, 0.0, 0.0};
    for (int g = 0; g < points; ++g) {
      const int q[3] = {g % 3, (g / 3) % 3, g / 9};
      Real x[3] = {0.0, 0.0, 0.0};
      Real w = gw[q[0]];
      for (int d = 0; d < D; ++d) {
        const auto a = static_cast<std::size_t>(d);
        x[d] = block_.centres(d)[idx[a]] + 0.5 * block_.widths(d)[idx[a]] * gx[q[d]];
        if (d > 0) w *= gw[q[d]];
      }
      Real rho = eos_.rho0;
      Real v[3] = {0.0, 0.0, 0.0};
      if (ctx.initial) ctx.initial(x, rho, v);
      mass += w * rho;
      for (int d = 0; d < D; ++d) mom[d] += w * rho * v[d];
    }
    state_[l] = mass;
    for (int d = 0; d < D; ++d) state_[static_cast<std::size_t>(d + 1) * n_ + l] = mom[d];
  }
}

template <int D>
void FvDomain::update_primitives() {
  // The primitive density is the conserved one (state_), read in place; the velocities are
  // kept structure of arrays (the sweeps) and, in 2D/3D, interleaved (the coupling).
  const Real* rho = state_.data();
  const std::size_t n = n_;
  if constexpr (D == 1) {
    const Real* mom = rho + n;
    Real* ve = prim_.data();
#pragma omp parallel for simd schedule(static) if (n > parallel_min)
    for (std::size_t l = 0; l < n; ++l) ve[l] = mom[l] / rho[l];
  } else {
    Real* ve = prim_.data();
    Real* vi = vint_.data();
#pragma omp parallel for schedule(static) if (n > parallel_min)
    for (std::size_t l = 0; l < n; ++l) {
      for (std::size_t d = 0; d < static_cast<std::size_t>(D); ++d) {
        const Real v = rho[(d + 1) * n + l] / rho[l];
        ve[d * n + l] = v;
        vi[l * D + d] = v;
      }
    }
  }
}

void FvDomain::state_changed(Real /*t*/) {
  switch (dim_) {
    case 1: update_primitives<1>(); break;
    case 2: update_primitives<2>(); break;
    default: update_primitives<3>(); break;
  }
}

// docs/theory.md §3.7, eq. 3.7c: q of the centre value of each cell's average. Over the
// cell, q = q_c + sum_d mq_d s_d; the average of rho0 q^n (n = 1/(gamma-1)) is
// rho0 q_c^n G, G = 1 + a2 M2 / q_c^2 + a4 M4 / q_c^4 (the moments of mq . s to fourth
// order), solved for q_c by two fixed-point steps.
void FvDomain::update_q() {
  const Real n = inv_gm1_;
  const Real a2 = n * (n - 1.0) / 2.0, a4 = n * (n - 1.0) * (n - 2.0) * (n - 3.0) / 24.0;
  const Real* rho = state_.data();
  const std::size_t nx = block_.cells(0), ny = block_.cells(1), nz = block_.cells(2);
  // E[(mq_d s_d)^2] = mq_d^2 w_d^2 / 12 and E[(mq_d s_d)^4] = mq_d^4 w_d^4 / 80, s_d uniform
  // over the width w_d.
  const auto e2 = [this](int d, std::size_t i) {
    if (d >= dim_) return 0.0;
    const Real mw = mq_[static_cast<std::size_t>(d)] * block_.widths(d)[i];
    return mw * mw / 12.0;
  };
  for (std::size_t iz = 0; iz < nz; ++iz) {
    const Real ez = e2(2, iz);
    for (std::size_t iy = 0; iy < ny; ++iy) {
      const Real ey = e2(1, iy);
      const std::size_t l0 = (iz * ny + iy) * nx;
      for (std::size_t ix = 0; ix < nx; ++ix) {
        const Real ex = e2(0, ix);
        const Real M2 = ex + ey + ez;
        // sum_d E4_d + 6 sum_{d<e} E2_d E2_e, with E4_d = (9/5) E2_d^2.
        const Real M4 = 1.8 * (ex * ex + ey * ey + ez * ez) + 6.0 * (ex * ey + ex * ez + ey * ez);
        const Real r = rho[l0 + ix];
        Real q = q_of(r);
        for (int it = 0; it < 2; ++it) {
          const Real iq2 = 1.0 / (q * q);
          q = q_of(r / (1.0 + a2 * M2 * iq2 + a4 * M4 * iq2 * iq2));
        }
        q_[l0 + ix] = q;
      }
    }
  }
}

// docs/theory.md §3.3.
void FvDomain::fill_ghosts(Real t) {
  const auto D = static_cast<std::size_t>(dim_);
  if (remote_) exchange_halo();
  for (int f = 0; f < 2 * dim_; ++f) {
    const int d = f / 2, side = f % 2;
    const Face& face = faces_[static_cast<std::size_t>(f)];
    const std::size_t m = block_.face_cells(d), inner = block_.stride(d);
    const std::size_t normal = static_cast<std::size_t>(d) + 1;
    if (face.kind == FaceKind::remote) {
      // Another rank's cells, as they are there (docs/adr/0012).
      for (std::size_t k = 0; k < 2; ++k)
        for (std::size_t v = 0; v <= D; ++v) {
          Real* g = ghost(f, static_cast<int>(v), k);
          for (std::size_t i = 0; i < m; ++i) g[i] = halo_field_[(face.halo_at + k * m + i) * (D + 1) + v];
        }
      continue;
    }
    for (std::size_t k = 0; k < 2; ++k) {
      // Ghost layer k of this face (0 adjacent) and the interior cells it takes values from.
      const std::size_t offset = block_.ghost_source(d, side, k) * inner;
      if (face.kind == FaceKind::coupled && coupled_set_) {
        // Ascending along the normal: lower face (outer, inner), upper face (inner, outer).
        const std::size_t c0 = face.coupled_at + (side == 0 ? 1 - k : k) * m;
        Real* g = ghost(f, 0, k);
        for (std::size_t i = 0; i < m; ++i) g[i] = gravity_ ? q_of(coupled_rho_[c0 + i]) : coupled_rho_[c0 + i];
        for (std::size_t e = 0; e < D; ++e) {
          Real* gv = ghost(f, static_cast<int>(e) + 1, k);
          for (std::size_t i = 0; i < m; ++i) gv[i] = coupled_v_[(c0 + i) * D + e];
        }
        continue;
      }
      if (gravity_ && face.kind == FaceKind::boundary) {
        // docs/theory.md §3.7: a wall (or transmissive) ghost carries the hydrostatic
        // profile of its source cell, q_g = q_i + mq_d (x_g - x_i); the other conditions
        // give a density, converted to q.
        const auto xe = block_.extended_centres(d);
        const std::size_t eg = side == 0 ? 1 - k : block_.cells(d) + 2 + k;
        const Real disp = xe[eg] - xe[block_.ghost_source(d, side, k) + 2];
        const bool hydrostatic = face.spec.type == BoundaryType::wall || face.spec.type == BoundaryType::transmissive;
        for (std::size_t i = 0; i < m; ++i) {
          const std::size_t cell = block_.transverse_base(d, i) + offset;
          for (std::size_t v = 1; v <= D; ++v) ghost(f, static_cast<int>(v), k)[i] = prim(static_cast<int>(v))[cell];
          Real rho_g = 0;
          ghost_state(face.spec, f, eos_, t, rho_of_q(q_[cell]), prim(static_cast<int>(normal))[cell], rho_g,
                      ghost(f, static_cast<int>(normal), k)[i]);
          ghost(f, 0, k)[i] = hydrostatic ? q_[cell] + mq_[static_cast<std::size_t>(d)] * disp : q_of(rho_g);
        }
        continue;
      }
      for (std::size_t i = 0; i < m; ++i) {
        const std::size_t cell = block_.transverse_base(d, i) + offset;
        for (std::size_t v = 0; v <= D; ++v) ghost(f, static_cast<int>(v), k)[i] = rec(static_cast<int>(v))[cell];
        if (face.kind == FaceKind::boundary)
          ghost_state(face.spec, f, eos_, t, prim(0)[cell], prim(static_cast<int>(normal))[cell], ghost(f, 0, k)[i],
                      ghost(f, static_cast<int>(normal), k)[i]);
      }
    }
  }
}

template <int D>
void FvDomain::gather(int axis, const Segment& sg, Work& w) const {
  // Along x: cells j = f0 - 2 .. f0 + faces of one row, ghosts included, contiguous.
  const std::size_t nd = block_.cells(axis);
  const auto first = static_cast<std::ptrdiff_t>(sg.f0) - 2;
  const auto last = static_cast<std::ptrdiff_t>(sg.f0 + sg.faces) + 1;  // exclusive
  const auto ndi = static_cast<std::ptrdiff_t>(nd);
  const std::ptrdiff_t ja = std::max<std::ptrdiff_t>(first, 0), jb = std::min(last, ndi);
  for (int v = 0; v <= D; ++v) {
    Real* E = w.ext.data() + static_cast<std::size_t>(v) * w.ext_stride - first;
    const Real* P = rec(v) + sg.base;
    for (std::ptrdiff_t j = first; j < ja; ++j) E[j] = ghost(2 * axis, v, static_cast<std::size_t>(-j - 1))[sg.t0];
    std::copy(P + ja, P + jb, E + ja);
    for (std::ptrdiff_t j = jb; j < last; ++j) E[j] = ghost(2 * axis + 1, v, static_cast<std::size_t>(j - ndi))[sg.t0];
  }
}

template <int D>
void FvDomain::plane_pointers(int axis, const Segment& sg, Work& w) const {
  // Along y and z: planes j = f0 - 2 .. f0 + faces, each `width` contiguous values, in the
  // primitives or in the ghost layers.
  const std::size_t nd = block_.cells(axis), inner = block_.stride(axis);
  const auto first = static_cast<std::ptrdiff_t>(sg.f0) - 2;
  const auto ndi = static_cast<std::ptrdiff_t>(nd);
  const std::size_t planes = sg.faces + 3;
  for (int v = 0; v <= D; ++v) {
    const Real** pl = w.planes.data() + static_cast<std::size_t>(v) * w.plane_stride;
    const Real* P = rec(v) + sg.base;
    for (std::size_t jj = 0; jj < planes; ++jj) {
      const std::ptrdiff_t j = first + static_cast<std::ptrdiff_t>(jj);
      if (j < 0)
        pl[jj] = ghost(2 * axis, v, static_cast<std::size_t>(-j - 1)) + sg.t0;
      else if (j >= ndi)
        pl[jj] = ghost(2 * axis + 1, v, static_cast<std::size_t>(j - ndi)) + sg.t0;
      else
        pl[jj] = P + static_cast<std::size_t>(j) * inner;
    }
  }
}

// One batch of an axis sweep, docs/theory.md §3.5: face states, one Riemann call,
// tangential fluxes, flux differences.
template <int D, Limiter L, bool Line>
void FvDomain::sweep_batch(int axis, std::size_t b, Work& w, Real* dudt) const {
  const Sweep& sw = sweeps_[static_cast<std::size_t>(axis)];
  const std::size_t g0 = sw.batches[b], g1 = sw.batches[b + 1];
  const std::size_t es = w.ext_stride, fs = w.face_stride;
  const Real* dinv = dinv_[static_cast<std::size_t>(axis)].data();
  const Real* half = half_[static_cast<std::size_t>(axis)].data();
  std::size_t nfaces = 0;
  // With gravity the density is reconstructed as q about the local hydrostatic profile of
  // slope mq along the axis (docs/theory.md §3.7); without, tilt = 0 changes no bit.
  const Real mq = mq_[static_cast<std::size_t>(axis)];

  // 1. Face states: MUSCL on each primitive along the axis (docs/theory.md §3.5, §5.1).
  for (std::size_t g = g0; g < g1; ++g) {
    const Segment& sg = sw.segments[g];
    const std::size_t nf = sg.faces;
    const std::size_t q = Line ? 1 : sg.width;
    nfaces = sg.offset + nf * q;
    const Real* di = dinv + sg.f0;
    const Real* hf = half + sg.f0;
    if constexpr (Line)
      gather<D>(axis, sg, w);  // along x: the row and its ghosts, contiguous
    else
      plane_pointers<D>(axis, sg, w);  // along y, z: the planes where they are
    for (int v = 0; v <= D; ++v) {
      Real* left = (v == 0 ? w.rl.data() : w.vl.data() + static_cast<std::size_t>(v - 1) * fs) + sg.offset;
      Real* right = (v == 0 ? w.rr.data() : w.vr.data() + static_cast<std::size_t>(v - 1) * fs) + sg.offset;
      Real* dd = L == Limiter::none ? nullptr : w.dd.data() + static_cast<std::size_t>(v) * w.dd_stride;
      const Real tilt = v == 0 ? mq : 0.0;
      if constexpr (Line) {
        // Face f lies between extended cells f + 1 and f + 2 (relative to f0).
        const Real* E = w.ext.data() + static_cast<std::size_t>(v) * es;
        if constexpr (L == Limiter::none) {
          if (tilt == 0.0) {
            std::copy(E + 1, E + 1 + nf, left);
            std::copy(E + 2, E + 2 + nf, right);
          } else {
            for (std::size_t f = 0; f < nf; ++f) {
              left[f] = hydrostatic_at_upper_face(E[f + 1], tilt, hf[f + 1]);
              right[f] = hydrostatic_at_lower_face(E[f + 2], tilt, hf[f + 2]);
            }
          }
        } else if (tilt == 0.0) {
#pragma omp simd
          for (std::size_t j = 0; j < nf + 2; ++j) dd[j] = divided_difference(E[j], E[j + 1], di[j]);
          // The slope of a cell is recomputed by the next face rather than stored: cheaper
          // than another pass over memory.
#pragma omp simd
          for (std::size_t f = 0; f < nf; ++f) {
            left[f] = state_at_upper_face<L>(E[f + 1], dd[f], dd[f + 1], hf[f + 1]);
            right[f] = state_at_lower_face<L>(E[f + 2], dd[f + 1], dd[f + 2], hf[f + 2]);
          }
        } else {
          // The deviation from the hydrostatic profile is limited (docs/theory.md eq. 3.7b).
#pragma omp simd
          for (std::size_t j = 0; j < nf + 2; ++j) dd[j] = divided_difference(E[j], E[j + 1], di[j]) - tilt;
#pragma omp simd
          for (std::size_t f = 0; f < nf; ++f) {
            left[f] = state_at_upper_face<L>(hydrostatic_at_upper_face(E[f + 1], tilt, hf[f + 1]), dd[f], dd[f + 1],
                                             hf[f + 1]);
            right[f] = state_at_lower_face<L>(hydrostatic_at_lower_face(E[f + 2], tilt, hf[f + 2]), dd[f + 1],
                                              dd[f + 2], hf[f + 2]);
          }
        }
      } else {
        // Plane j of the segment (q values side by side) is at pl[j].
        const Real* const* pl = w.planes.data() + static_cast<std::size_t>(v) * w.plane_stride;
        if constexpr (L == Limiter::none) {
          for (std::size_t f = 0; f < nf; ++f) {
            std::copy(pl[f + 1], pl[f + 1] + q, left + f * q);
            std::copy(pl[f + 2], pl[f + 2] + q, right + f * q);
            if (tilt != 0.0) {
              const Real ha = hf[f + 1], hb = hf[f + 2];
              for (std::size_t i = 0; i < q; ++i) {
                left[f * q + i] = hydrostatic_at_upper_face(left[f * q + i], tilt, ha);
                right[f * q + i] = hydrostatic_at_lower_face(right[f * q + i], tilt, hb);
              }
            }
          }
        } else {
          for (std::size_t j = 0; j < nf + 2; ++j) {
            const Real dj = di[j];
            const Real* e0 = pl[j];
            const Real* e1 = pl[j + 1];
            Real* o = dd + j * q;
            if (tilt == 0.0) {
#pragma omp simd
              for (std::size_t i = 0; i < q; ++i) o[i] = divided_difference(e0[i], e1[i], dj);
            } else {
#pragma omp simd
              for (std::size_t i = 0; i < q; ++i) o[i] = divided_difference(e0[i], e1[i], dj) - tilt;
            }
          }
          for (std::size_t f = 0; f < nf; ++f) {
            const Real ha = hf[f + 1], hb = hf[f + 2];
            const Real* d0 = dd + f * q;
            const Real* d1 = d0 + q;
            const Real* d2 = d1 + q;
            const Real* ea = pl[f + 1];
            const Real* eb = pl[f + 2];
            Real* lo = left + f * q;
            Real* ro = right + f * q;
            if (tilt == 0.0) {
#pragma omp simd
              for (std::size_t i = 0; i < q; ++i) {
                lo[i] = state_at_upper_face<L>(ea[i], d0[i], d1[i], ha);
                ro[i] = state_at_lower_face<L>(eb[i], d1[i], d2[i], hb);
              }
            } else {
#pragma omp simd
              for (std::size_t i = 0; i < q; ++i) {
                lo[i] = state_at_upper_face<L>(hydrostatic_at_upper_face(ea[i], tilt, ha), d0[i], d1[i], ha);
                ro[i] = state_at_lower_face<L>(hydrostatic_at_lower_face(eb[i], tilt, hb), d1[i], d2[i], hb);
              }
            }
          }
        }
      }
    }
    if (gravity_) {
      // Face values of q back to densities (docs/theory.md eq. 3.7a).
      Real* rl = w.rl.data() + sg.offset;
      Real* rr = w.rr.data() + sg.offset;
      for (std::size_t f = 0; f < nf * q; ++f) {
        rl[f] = rho_of_q(rl[f]);
        rr[f] = rho_of_q(rr[f]);
      }
    }
  }

  // 2. One Riemann call for the batch: normal velocity, fixed faces (s = 0).
  const auto a = static_cast<std::size_t>(axis);
  RiemannBatch batch;
  batch.n = nfaces;
  batch.rho_l = w.rl.data();
  batch.u_l = w.vl.data() + a * fs;
  batch.rho_r = w.rr.data();
  batch.u_r = w.vr.data() + a * fs;
  batch.s = w.s.data();
  batch.mass_flux = w.fm.data();
  batch.momentum_flux = w.fp.data();
  const RiemannResult r = riemann_->solve(batch);
  if (!r.ok()) {
    record_failure<D>(axis, b, r.failed, w);
    return;
  }

  // 3. Tangential momentum fluxes (docs/theory.md §3.6), stored over the left states.
  const Real* fm = w.fm.data();
  for (int k = 0; k < D; ++k) {
    if (k == axis) continue;
    Real* vl = w.vl.data() + static_cast<std::size_t>(k) * fs;
    const Real* vr = w.vr.data() + static_cast<std::size_t>(k) * fs;
#pragma omp simd
    for (std::size_t f = 0; f < nfaces; ++f) vl[f] = tangential_flux(fm[f], vl[f], vr[f]);
  }

  // 4. Flux differences into the cells between the faces (docs/theory.md §3.1): the first
  // axis writes dU/dt, the others add to it (a fixed order for every cell).
  const std::size_t inner = block_.stride(axis);
  const Real* iw = block_.inverse_widths(axis).data();
  for (std::size_t g = g0; g < g1; ++g) {
    const Segment& sg = sw.segments[g];
    const std::size_t q = Line ? 1 : sg.width;
    const std::size_t cells = sg.faces - 1;
    for (int v = 0; v <= D; ++v) {
      const Real* F = (v == 0 ? fm : v - 1 == axis ? w.fp.data() : w.vl.data() + static_cast<std::size_t>(v - 1) * fs) +
                      sg.offset;
      Real* out = dudt + static_cast<std::size_t>(v) * n_ + sg.base + sg.f0 * inner;
      const Real* iv = iw + sg.f0;
      if constexpr (Line) {
        // Axis 0, the first: it writes dU/dt.
#pragma omp simd
        for (std::size_t c = 0; c < cells; ++c) out[c] = flux_difference(F[c], F[c + 1], iv[c]);
      } else {
        for (std::size_t c = 0; c < cells; ++c) {
          const Real ivc = iv[c];
          const Real* f0 = F + c * q;
          const Real* f1 = f0 + q;
          Real* o = out + c * inner;
#pragma omp simd
          for (std::size_t i = 0; i < q; ++i) o[i] += flux_difference(f0[i], f1[i], ivc);
        }
      }
    }
    if (mq != 0.0) {
      // Gravity along the axis, well balanced (docs/theory.md eq. 3.7d): the pressure
      // difference of the cell's own hydrostatic profile across it, about rho g_d.
      Real* out = dudt + static_cast<std::size_t>(axis + 1) * n_ + sg.base + sg.f0 * inner;
      const Real* qc = q_.data() + sg.base + sg.f0 * inner;
      const Real* iv = iw + sg.f0;
      for (std::size_t c = 0; c < cells; ++c) {
        const Real h = half[sg.f0 + c + 2];
        for (std::size_t i = 0; i < q; ++i) {
          const Real qq = qc[c * inner + i];
          const Real p_up = eos_.pressure(rho_of_q(hydrostatic_at_upper_face(qq, mq, h)));
          const Real p_lo = eos_.pressure(rho_of_q(hydrostatic_at_lower_face(qq, mq, h)));
          out[c * inner + i] += hydrostatic_source(p_lo, p_up, iv[c]);
        }
      }
    }
  }
}

template <int D>
void FvDomain::record_failure(int axis, std::size_t b, std::size_t local, Work& w) const {
  const Sweep& sw = sweeps_[static_cast<std::size_t>(axis)];
  if (w.failed_batch != RiemannResult::none && w.failed_batch <= b) return;
  std::size_t g = sw.batches[b];
  while (g + 1 < sw.batches[b + 1] && sw.segments[g + 1].offset <= local) ++g;
  const Segment& sg = sw.segments[g];
  const std::size_t q = axis == 0 ? 1 : sg.width;
  const std::size_t f = sg.f0 + (local - sg.offset) / q;
  const std::size_t t = sg.t0 + (local - sg.offset) % q;
  const std::size_t nd = block_.cells(axis);
  const std::size_t fs = w.face_stride;
  Failure fail;
  // Reported at the face position, as the cell above the face (the last cell for the upper
  // boundary face), with the smaller of the two reconstructed densities.
  fail.what = "vacuum in Riemann problem at face " + std::to_string(f);
  if (D > 1) fail.what += std::string(" normal to ") + kAxisName[axis] + " (line " + std::to_string(t) + ")";
  fail.index = block_.transverse_base(axis, t) + std::min(f, nd - 1) * block_.stride(axis);
  const auto idx = block_.multi_index(fail.index);
  for (int d = 0; d < D; ++d) fail.x[static_cast<std::size_t>(d)] = block_.centres(d)[idx[static_cast<std::size_t>(d)]];
  fail.x[static_cast<std::size_t>(axis)] = block_.faces(axis)[f];
  fail.rho = std::min(w.rl[local], w.rr[local]);
  for (int d = 0; d < D; ++d) {
    const std::size_t o = static_cast<std::size_t>(d) * fs + local;
    fail.v[static_cast<std::size_t>(d)] = 0.5 * (w.vl[o] + w.vr[o]);
  }
  w.failed_batch = b;
  w.failure = std::move(fail);
}

template <int D, Limiter L>
std::optional<Failure> FvDomain::sweep(int axis, Real* dudt) {
  const Sweep& sw = sweeps_[static_cast<std::size_t>(axis)];
  const std::size_t batches = sw.batches.size() - 1;
  const bool par = n_ > parallel_min && omp_get_max_threads() > 1;
  if (par && work_.size() < static_cast<std::size_t>(omp_get_max_threads())) {
    // More threads than at construction: give the new ones work arrays like the first.
    const Work proto = work_.front();
    work_.resize(static_cast<std::size_t>(omp_get_max_threads()), proto);
  }
  for (Work& w : work_) w.failed_batch = RiemannResult::none;
  // Static schedule: each thread takes a contiguous range of batches in increasing order,
  // so its first failure is its lowest failing batch. Every face is computed from its own
  // data only, so the fluxes do not depend on the batch a face falls into.
#pragma omp parallel if (par)
  {
    Work& w = work_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::size_t b = 0; b < batches; ++b) {
      if (w.failed_batch != RiemannResult::none) continue;
      if (axis == 0)
        sweep_batch<D, L, true>(axis, b, w, dudt);
      else
        sweep_batch<D, L, false>(axis, b, w, dudt);
    }
  }
  // The failure of the lowest failing batch: the same for any number of threads.
  const Work* first = nullptr;
  for (const Work& w : work_)
    if (w.failed_batch != RiemannResult::none && (!first || w.failed_batch < first->failed_batch)) first = &w;
  if (first) return first->failure;
  return std::nullopt;
}

template <int D>
std::optional<Failure> FvDomain::rhs_d(Real t, std::span<Real> dudt) {
  const std::size_t n = n_;
  {
    // Cheap guard: the limiter keeps face densities between positive neighbours, so a
    // positive state gives positive Riemann data; anything else is reported, not solved.
    const Real* re = prim(0);
    bool ok = true;
    constexpr Real big = std::numeric_limits<Real>::max();
    // Comparisons instead of isfinite, and & instead of &&, so that the loop vectorises
    // (NaN fails every comparison, infinities fail <= max).
    const Real* v0 = prim(1);
    const Real* v1 = D > 1 ? prim(2) : v0;
    const Real* v2 = D > 2 ? prim(3) : v0;
#pragma omp parallel for simd schedule(static) reduction(& : ok) if (n > parallel_min)
    for (std::size_t l = 0; l < n; ++l) {
      bool c = (re[l] > 0) & (re[l] <= big) & (std::abs(v0[l]) <= big);
      if constexpr (D > 1) c &= std::abs(v1[l]) <= big;
      if constexpr (D > 2) c &= std::abs(v2[l]) <= big;
      ok &= c;
    }
    if (!ok) {
      auto f = check();
      if (f) return f;
    }
  }
  if (gravity_) update_q();
  fill_ghosts(t);
  for (int axis = 0; axis < D; ++axis) {
    std::optional<Failure> f;
    switch (limiter_) {
      case Limiter::none: f = sweep<D, Limiter::none>(axis, dudt.data()); break;
      case Limiter::minmod: f = sweep<D, Limiter::minmod>(axis, dudt.data()); break;
      case Limiter::van_leer: f = sweep<D, Limiter::van_leer>(axis, dudt.data()); break;
      case Limiter::superbee: f = sweep<D, Limiter::superbee>(axis, dudt.data()); break;
      case Limiter::unlimited: f = sweep<D, Limiter::unlimited>(axis, dudt.data()); break;
    }
    if (f) return f;
  }
  return std::nullopt;
}

std::optional<Failure> FvDomain::rhs(Real t, std::span<Real> dudt) {
  if (dudt.size() != state_.size()) throw std::invalid_argument("fv: rhs output has the wrong size");
  switch (dim_) {
    case 1: return rhs_d<1>(t, dudt);
    case 2: return rhs_d<2>(t, dudt);
    default: return rhs_d<3>(t, dudt);
  }
}

Real FvDomain::sound_speed(Real rho) const { return eos_.sound_speed(rho); }

// docs/theory.md §6.2.
template <int D>
Real FvDomain::stable_dt_d(Real cfl) const {
  const Real* re = prim(0);
  const std::size_t n = n_;
  // c = c0 (rho/rho0)^e with e = (gamma - 1)/2; an integer e (3 for gamma = 7) is done by
  // multiplication, which vectorises, instead of pow.
  const Real e = 0.5 * (eos_.gamma - 1.0);
  const Real inv_rho0 = 1.0 / eos_.rho0;
  const Real c0 = eos_.c0;
  const bool integer_e = e == std::floor(e) && e >= 1 && e <= 8;
  const int ei = integer_e ? static_cast<int>(e) : 0;
  if constexpr (D == 1) {
    // cfl dx_min / max (|u| + c): the global smallest cell with the global largest speed.
    const Real* ue = prim(1);
    Real smax = 0;
    if (integer_e) {
#pragma omp parallel for simd schedule(static) reduction(max : smax) if (n > parallel_min)
      for (std::size_t l = 0; l < n; ++l) {
        const Real r = re[l] * inv_rho0;
        Real c = c0;
        for (int k = 0; k < ei; ++k) c *= r;
        smax = std::max(smax, std::abs(ue[l]) + c);
      }
    } else {
      for (std::size_t l = 0; l < n; ++l) smax = std::max(smax, std::abs(ue[l]) + sound_speed(re[l]));
    }
    // The whole block's smallest cell (a piece's own would make the step depend on the
    // partition): min over ranks of cfl dx_min / smax_r is then cfl dx_min / max smax_r.
    return cfl * block_.global_min_width(0) / smax;
  } else {
    // cfl / max over cells of sum_d (|v_d| + c) / dx_d.
    const std::size_t nx = block_.cells(0), rows = n / nx;
    const Real* iw0 = block_.inverse_widths(0).data();
    const Real* iw1 = block_.inverse_widths(1).data();
    [[maybe_unused]] const Real* iw2 = D > 2 ? block_.inverse_widths(2).data() : nullptr;
    const std::size_t ny = block_.cells(1);
    const Real* v0 = prim(1);
    const Real* v1 = prim(2);
    [[maybe_unused]] const Real* v2 = D > 2 ? prim(3) : nullptr;
    Real smax = 0;
#pragma omp parallel for schedule(static) reduction(max : smax) if (n > parallel_min)
    for (std::size_t row = 0; row < rows; ++row) {
      const Real a1 = iw1[row % ny];
      [[maybe_unused]] const Real a2 = D > 2 ? iw2[row / ny] : 0.0;
      const std::size_t l0 = row * nx;
      Real m = 0;
      if (integer_e) {
#pragma omp simd reduction(max : m)
        for (std::size_t i = 0; i < nx; ++i) {
          const std::size_t l = l0 + i;
          const Real r = re[l] * inv_rho0;
          Real c = c0;
          for (int k = 0; k < ei; ++k) c *= r;
          Real s = (std::abs(v0[l]) + c) * iw0[i] + (std::abs(v1[l]) + c) * a1;
          if constexpr (D > 2) s += (std::abs(v2[l]) + c) * a2;
          m = std::max(m, s);
        }
      } else {
        for (std::size_t i = 0; i < nx; ++i) {
          const std::size_t l = l0 + i;
          const Real c = sound_speed(re[l]);
          Real s = (std::abs(v0[l]) + c) * iw0[i] + (std::abs(v1[l]) + c) * a1;
          if constexpr (D > 2) s += (std::abs(v2[l]) + c) * a2;
          m = std::max(m, s);
        }
      }
      smax = std::max(smax, m);
    }
    return cfl / smax;
  }
}

Real FvDomain::stable_dt(Real cfl) const {
  switch (dim_) {
    case 1: return stable_dt_d<1>(cfl);
    case 2: return stable_dt_d<2>(cfl);
    default: return stable_dt_d<3>(cfl);
  }
}

std::array<ExactSum, 4> FvDomain::exact_totals() const {
  // Exact sums of the cells' V rho and V rho v: the same bits for any cut of the block
  // over ranks (docs/adr/0012).
  std::array<ExactSum, 4> t;
  const auto vol = block_.volumes();
  for (std::size_t l = 0; l < n_; ++l) t[0] += vol[l] * state_[l];
  for (int d = 0; d < dim_; ++d) {
    const Real* mom = state_.data() + static_cast<std::size_t>(d + 1) * n_;
    for (std::size_t l = 0; l < n_; ++l) t[static_cast<std::size_t>(d) + 1] += vol[l] * mom[l];
  }
  return t;
}

std::vector<std::uint64_t> FvDomain::point_global_ids() const {
  std::vector<std::uint64_t> ids(n_);
  for (std::size_t l = 0; l < n_; ++l) ids[l] = block_.global_id(l);
  return ids;
}

Totals FvDomain::totals() const {
  const auto e = exact_totals();
  return {e[0].value(), {e[1].value(), e[2].value(), e[3].value()}};
}

Samples FvDomain::samples() const {
  Samples s = sample_range(0, n_);
  s.faces = block_faces();
  return s;
}

std::array<std::vector<Real>, 3> FvDomain::block_faces() const {
  std::array<std::vector<Real>, 3> faces;
  for (int d = 0; d < dim_; ++d) {
    const auto f = block_.faces(d);
    faces[static_cast<std::size_t>(d)].assign(f.begin(), f.end());
  }
  return faces;
}

Samples FvDomain::sample_range(std::size_t begin, std::size_t end) const {
  if (begin > end || end > n_) throw std::out_of_range("fv: sample_range beyond the cells");
  const auto D = static_cast<std::size_t>(dim_);
  const std::size_t m = end - begin;
  const auto at = [begin](const Real* p) { return p + begin; };
  Samples s;
  s.dim = dim_;
  const auto vol = block_.volumes();
  s.weight.assign(at(vol.data()), at(vol.data()) + m);
  s.rho.assign(at(prim(0)), at(prim(0)) + m);
  s.x.resize(m * D);
  for (std::size_t k = 0; k < m; ++k) {
    const auto i = block_.multi_index(begin + k);
    for (std::size_t d = 0; d < D; ++d) s.x[k * D + d] = block_.centres(static_cast<int>(d))[i[d]];
  }
  if (dim_ == 1) s.v.assign(at(prim(1)), at(prim(1)) + m);
  else s.v.assign(vint_.begin() + static_cast<std::ptrdiff_t>(begin * D), vint_.begin() + static_cast<std::ptrdiff_t>(end * D));
  s.p.resize(m);
  for (std::size_t k = 0; k < m; ++k) s.p[k] = eos_.pressure(s.rho[k]);
  return s;
}

template <int D>
bool FvDomain::state_ok() const {
  // Comparisons and & (as in rhs), vectorised: NaN fails every comparison, infinities fail
  // <= max.
  const Real* rho = state_.data();
  const Real vac = eos_.vacuum_density();
  constexpr Real big = std::numeric_limits<Real>::max();
  const std::size_t n = n_;
  const Real* m0 = rho + n;
  const Real* m1 = D > 1 ? rho + 2 * n : m0;
  const Real* m2 = D > 2 ? rho + 3 * n : m0;
  bool ok = true;
#pragma omp parallel for simd schedule(static) reduction(& : ok) if (n > parallel_min)
  for (std::size_t l = 0; l < n; ++l) {
    bool c = (rho[l] >= vac) & (rho[l] <= big) & (std::abs(m0[l]) <= big) & (std::abs(m0[l] / rho[l]) <= big);
    if constexpr (D > 1) c &= (std::abs(m1[l]) <= big) & (std::abs(m1[l] / rho[l]) <= big);
    if constexpr (D > 2) c &= (std::abs(m2[l]) <= big) & (std::abs(m2[l] / rho[l]) <= big);
    ok &= c;
  }
  return ok;
}

std::optional<Failure> FvDomain::check() const {
  const auto D = static_cast<std::size_t>(dim_);
  // Only a state that fails the fast pass is searched for its first bad cell.
  const bool ok = dim_ == 1 ? state_ok<1>() : dim_ == 2 ? state_ok<2>() : state_ok<3>();
  if (ok) return std::nullopt;
  for (std::size_t l = 0; l < n_; ++l) {
    const Real rho = state_[l];
    const char* what = nullptr;
    if (!std::isfinite(rho)) {
      what = "non-finite density";
    } else if (!(rho > 0)) {
      what = "non-positive density";
    } else if (rho < eos_.vacuum_density()) {
      what = "vacuum (cavitation): density below 1 % of rho0";
    } else {
      for (std::size_t d = 0; d < D; ++d) {
        const Real mom = state_[(d + 1) * n_ + l];
        if (!std::isfinite(mom) || !std::isfinite(mom / rho)) what = "non-finite velocity";
      }
    }
    if (what) {
      Failure f;
      f.what = what;
      f.index = block_.global_id(l);
      const auto idx = block_.multi_index(l);
      for (std::size_t d = 0; d < D; ++d) {
        f.x[d] = block_.centres(static_cast<int>(d))[idx[d]];
        f.v[d] = state_[(d + 1) * n_ + l] / rho;
      }
      f.rho = rho;
      return f;
    }
  }
  return std::nullopt;
}

void FvDomain::build_interleaved() const {
  std::call_once(interleaved_once_, [this] {
    centres_i_ = block_.interleaved_centres();
    block_.interleaved_extents(lower_i_, upper_i_);
  });
}

std::span<const Real> FvDomain::centres() const {
  if (dim_ == 1) return block_.centres(0);
  build_interleaved();
  return centres_i_;
}
std::span<const Real> FvDomain::lower_faces() const {
  if (dim_ == 1) return {block_.faces(0).data(), n_};
  build_interleaved();
  return lower_i_;
}
std::span<const Real> FvDomain::upper_faces() const {
  if (dim_ == 1) return {block_.faces(0).data() + 1, n_};
  build_interleaved();
  return upper_i_;
}
std::span<const Real> FvDomain::velocities() const {
  if (dim_ == 1) return {prim(1), n_};
  return vint_;
}

void FvDomain::set_ghost_values(std::span<const Real> rho, std::span<const Real> v) {
  const std::size_t m = coupled_rho_.size();
  const auto D = static_cast<std::size_t>(dim_);
  if (rho.size() != m || v.size() != m * D)
    throw std::invalid_argument("fv: set_ghost_values expects " + std::to_string(m) + " densities and " +
                                std::to_string(m * D) + " velocity components, got " + std::to_string(rho.size()) +
                                " and " + std::to_string(v.size()));
  std::copy(rho.begin(), rho.end(), coupled_rho_.begin());
  std::copy(v.begin(), v.end(), coupled_v_.begin());
  coupled_set_ = true;
}

std::vector<MemoryUse> FvDomain::memory() const {
  const bool muscl = limiter_ != Limiter::none;
  std::size_t work = 0, geometry = block_.bytes(), ghosts = 0;
  for (const Work& w : work_) work += capacity_bytes(w.ext, w.dd, w.rl, w.rr, w.vl, w.vr, w.s, w.fm, w.fp);
  for (std::size_t a = 0; a < 3; ++a) {
    geometry += capacity_bytes(half_[a], dinv_[a]);
    geometry += (sweeps_[a].segments.capacity() * sizeof(Segment)) + capacity_bytes(sweeps_[a].batches);
  }
  for (const auto& g : ghosts_) ghosts += capacity_bytes(g);
  return {
      {"state (rho, rho v)", capacity_bytes(state_), "always"},
      {"geometry: block faces, centres, widths, volumes; sweep segments", geometry, "always"},
      {"primitive velocities (SoA and interleaved) and ghost layers (2 per face)", capacity_bytes(prim_, vint_) + ghosts,
       "always"},
      {"face states, fluxes and MUSCL differences per thread batch", work,
       muscl ? "limiter = " + std::string(limiter_names[static_cast<int>(limiter_)]) + " (MUSCL)"
             : "limiter = none (no divided differences)"},
      {"coupled ghosts (positions, values)", capacity_bytes(coupled_positions_, coupled_rho_, coupled_v_),
       coupled_positions_.empty() ? "not allocated: no face of the region inside the global domain"
                                  : "faces of the region inside the global domain"},
      {"interleaved cell geometry for the coupling", capacity_bytes(centres_i_, lower_i_, upper_i_),
       dim_ == 1 ? "not needed in 1D" : "built when the coupling asks for it"},
      {"halo of a distributed block (field, plan)", capacity_bytes(halo_field_, halo_sent_, halo_.links),
       remote_ ? "the block is cut over ranks" : "not allocated: one rank holds the whole block"},
  };
}

}  // namespace pelton::fv
