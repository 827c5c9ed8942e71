#include "fv_domain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pelton/parallel.hpp"

namespace pelton::fv {

namespace {

/// Loops shorter than this stay serial: starting the threads would cost more.
constexpr std::size_t parallel_min = 20000;

/// Face tolerance of "the region face lies on the global boundary".
constexpr Real kBoundaryTolerance = 1e-12;

std::size_t wrap(std::ptrdiff_t i, std::size_t n) {
  const auto m = static_cast<std::ptrdiff_t>(n);
  return static_cast<std::size_t>(((i % m) + m) % m);
}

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

}  // namespace

// docs/theory.md §3.2.
std::vector<Real> graded_faces(std::size_t cells, Real lower, Real upper, Real stretching) {
  if (cells == 0) throw std::invalid_argument("fv: cells must be >= 1");
  if (!(upper > lower)) throw std::invalid_argument("fv: region must have lower < upper");
  if (!(stretching > 0)) throw std::invalid_argument("fv: stretching must be > 0");
  // Exponent of cell l: its distance in cells from the middle (0 for the middle cell, or
  // for both middle cells when the count is even).
  std::vector<Real> size(cells);
  const auto n = static_cast<std::ptrdiff_t>(cells);
  const Real log_r = std::log(stretching);
  std::ptrdiff_t kmax = 0;
  for (std::ptrdiff_t l = 0; l < n; ++l) kmax = std::max(kmax, std::abs(2 * l - (n - 1)) / 2);
  // Normalise by the largest exponent before exponentiating so that nothing overflows.
  const std::ptrdiff_t kref = log_r > 0 ? kmax : 0;
  Real total = 0;
  for (std::ptrdiff_t l = 0; l < n; ++l) {
    const std::ptrdiff_t k = std::abs(2 * l - (n - 1)) / 2;
    size[static_cast<std::size_t>(l)] = std::exp(static_cast<Real>(k - kref) * log_r);
    total += size[static_cast<std::size_t>(l)];
  }
  // Accumulate outwards from the centre so that the faces are mirror images of each other
  // about it (up to the rounding of mid +- offset): symmetric data stay symmetric.
  std::vector<Real> faces(cells + 1);
  const Real scale = (upper - lower) / total;
  const Real mid = 0.5 * (lower + upper);
  const std::size_t half = cells / 2;
  Real acc = (cells % 2 == 1) ? 0.5 * size[half] : 0.0;
  const std::size_t first = (cells % 2 == 1) ? half + 1 : half;  // first face above the centre
  for (std::size_t f = first; f <= cells; ++f) {
    faces[f] = mid + acc * scale;
    faces[cells - f] = mid - acc * scale;
    if (f < cells) acc += size[f];
  }
  faces[0] = lower;  // exact ends, whatever the rounding of the sums
  faces[cells] = upper;
  return faces;
}

FvDomain::FvDomain(const FvConfig& cfg, const Context& ctx, std::shared_ptr<const RiemannSolver> riemann)
    : n_(cfg.cells),
      eos_(ctx.eos),
      limiter_(cfg.limiter),
      riemann_(std::move(riemann)),
      lower_(cfg.lower),
      upper_(cfg.upper) {
  if (ctx.dim != 1) throw std::invalid_argument("fv supports dimension 1 only");
  if (!riemann_) throw std::invalid_argument("fv: no Riemann solver");
  const Real glo = ctx.bounds.lower[0], ghi = ctx.bounds.upper[0];
  const Real tol = kBoundaryTolerance * std::max(std::abs(ghi - glo), std::numeric_limits<Real>::min());
  if (lower_ < glo - tol || upper_ > ghi + tol)
    throw std::invalid_argument("fv: region lies outside the global domain");
  const bool lower_on_boundary = std::abs(lower_ - glo) <= tol;
  const bool upper_on_boundary = std::abs(upper_ - ghi) <= tol;
  if (lower_on_boundary) lower_ = glo;
  if (upper_on_boundary) upper_ = ghi;

  // Sides: boundary condition, periodic wrap, or coupling.
  std::size_t coupled = 0;
  const bool on_boundary[2] = {lower_on_boundary, upper_on_boundary};
  for (int side = 0; side < 2; ++side) {
    Side& s = sides_[side];
    s.face = side;
    s.spec = ctx.boundaries[static_cast<std::size_t>(side)];
    if (!on_boundary[side]) {
      s.kind = SideKind::coupled;
      s.coupled_at = coupled;
      coupled += 2;
    } else if (s.spec.type == BoundaryType::periodic) {
      if (!on_boundary[1 - side])
        throw std::invalid_argument("fv: on a periodic axis the region must span the whole axis");
      s.kind = SideKind::periodic;
    } else {
      s.kind = SideKind::boundary;
    }
  }

  // Geometry.
  faces_ = graded_faces(n_, lower_, upper_, cfg.stretching);
  centres_.resize(n_);
  volumes_.resize(n_);
  inv_volumes_.resize(n_);
  dx_min_ = std::numeric_limits<Real>::max();
  for (std::size_t l = 0; l < n_; ++l) {
    centres_[l] = 0.5 * (faces_[l] + faces_[l + 1]);
    volumes_[l] = faces_[l + 1] - faces_[l];
    if (!(volumes_[l] > 0)) throw std::invalid_argument("fv: stretching gives a cell of zero size");
    inv_volumes_[l] = 1.0 / volumes_[l];
    dx_min_ = std::min(dx_min_, volumes_[l]);
  }

  const std::size_t ne = n_ + 4;
  xe_.assign(ne, 0.0);
  half_.assign(ne, 0.0);
  for (std::size_t l = 0; l < n_; ++l) {
    xe_[l + 2] = centres_[l];
    half_[l + 2] = 0.5 * volumes_[l];
  }
  const Real length = upper_ - lower_;
  // Distance from the near region face to the centre of interior cell i counted from that
  // face (i = 0 adjacent), and its width; a virtual copy of the far cell when n = 1.
  auto from_lower = [&](std::size_t i, Real& dist, Real& width) {
    if (i < n_) {
      dist = centres_[i] - lower_;
      width = volumes_[i];
    } else {
      width = volumes_[n_ - 1];
      dist = length + 0.5 * width;
    }
  };
  auto from_upper = [&](std::size_t i, Real& dist, Real& width) {
    if (i < n_) {
      dist = upper_ - centres_[n_ - 1 - i];
      width = volumes_[n_ - 1 - i];
    } else {
      width = volumes_[0];
      dist = length + 0.5 * width;
    }
  };
  for (std::size_t k = 0; k < 2; ++k) {
    const std::size_t jl = 1 - k;   // lower ghost k (0 adjacent): ext index 1, 0
    const std::size_t ju = n_ + 2 + k;  // upper ghost k: ext index n+2, n+3
    if (sides_[0].kind == SideKind::periodic) {
      const auto c = -static_cast<std::ptrdiff_t>(k) - 1;
      const std::size_t m = wrap(c, n_);
      const Real shift = std::floor(static_cast<Real>(c) / static_cast<Real>(n_)) * length;
      xe_[jl] = centres_[m] + shift;
      half_[jl] = 0.5 * volumes_[m];
      const auto cu = static_cast<std::ptrdiff_t>(n_ + k);
      const std::size_t mu = wrap(cu, n_);
      const Real shift_u = std::floor(static_cast<Real>(cu) / static_cast<Real>(n_)) * length;
      xe_[ju] = centres_[mu] + shift_u;
      half_[ju] = 0.5 * volumes_[mu];
    } else {
      Real d = 0, w = 0;
      from_lower(k, d, w);
      xe_[jl] = lower_ - d;
      half_[jl] = 0.5 * w;
      from_upper(k, d, w);
      xe_[ju] = upper_ + d;
      half_[ju] = 0.5 * w;
    }
  }
  // Slopes only for MUSCL (limiter = "none" reconstructs piecewise constant).
  if (limiter_ != Limiter::none) {
    dinv_.resize(ne - 1);
    for (std::size_t j = 0; j + 1 < ne; ++j) dinv_[j] = 1.0 / (xe_[j + 1] - xe_[j]);
    dr_.assign(ne - 1, 0.0);
    du_.assign(ne - 1, 0.0);
  }

  re_.assign(ne, eos_.rho0);
  ue_.assign(ne, 0.0);
  for (auto* v : {&rl_, &ul_, &rr_, &ur_, &s_, &fm_, &fp_}) v->assign(n_ + 1, 0.0);

  coupled_positions_.clear();
  if (sides_[0].kind == SideKind::coupled) {
    coupled_positions_.push_back(xe_[0]);
    coupled_positions_.push_back(xe_[1]);
  }
  if (sides_[1].kind == SideKind::coupled) {
    coupled_positions_.push_back(xe_[n_ + 2]);
    coupled_positions_.push_back(xe_[n_ + 3]);
  }
  coupled_rho_.assign(coupled_positions_.size(), eos_.rho0);
  coupled_u_.assign(coupled_positions_.size(), 0.0);

  // Initial cell averages of rho and rho u by 3-point Gauss-Legendre quadrature.
  state_.assign(2 * n_, 0.0);
  const Real gx[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
  const Real gw[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
  for (std::size_t l = 0; l < n_; ++l) {
    Real mass = 0, mom = 0;
    for (int q = 0; q < 3; ++q) {
      Real x[3] = {centres_[l] + 0.5 * volumes_[l] * gx[q], 0.0, 0.0};
      Real rho = eos_.rho0;
      Real v[3] = {0.0, 0.0, 0.0};
      if (ctx.initial) ctx.initial(x, rho, v);
      mass += gw[q] * rho;
      mom += gw[q] * rho * v[0];
    }
    state_[l] = mass;
    state_[n_ + l] = mom;
  }
  state_changed(0.0);
}

void FvDomain::state_changed(Real /*t*/) {
  const Real* rho = state_.data();
  const Real* mom = state_.data() + n_;
  Real* re = re_.data() + 2;
  Real* ue = ue_.data() + 2;
  const std::size_t n = n_;
#pragma omp parallel for simd schedule(static) if (n > parallel_min)
  for (std::size_t l = 0; l < n; ++l) {
    re[l] = rho[l];
    ue[l] = mom[l] / rho[l];
  }
}

void FvDomain::fill_ghosts(Real t) {
  const std::size_t n = n_;
  for (int side = 0; side < 2; ++side) {
    const Side& s = sides_[side];
    for (std::size_t k = 0; k < 2; ++k) {
      // Ghost k of this side (0 adjacent to the face) and the interior cell it mirrors.
      const std::size_t j = side == 0 ? 1 - k : n + 2 + k;
      const std::size_t mirror = std::min(k, n - 1);
      const std::size_t i = side == 0 ? 2 + mirror : n + 1 - mirror;
      switch (s.kind) {
        case SideKind::periodic: {
          const std::ptrdiff_t c = side == 0 ? -static_cast<std::ptrdiff_t>(k) - 1
                                             : static_cast<std::ptrdiff_t>(n + k);
          const std::size_t m = wrap(c, n) + 2;
          re_[j] = re_[m];
          ue_[j] = ue_[m];
          break;
        }
        case SideKind::boundary:
          ghost_state(s.spec, s.face, eos_, t, re_[i], ue_[i], re_[j], ue_[j]);
          break;
        case SideKind::coupled:
          if (coupled_set_) {
            // Ascending x: lower side (outer, inner), upper side (inner, outer).
            const std::size_t c = s.coupled_at + (side == 0 ? 1 - k : k);
            re_[j] = coupled_rho_[c];
            ue_[j] = coupled_u_[c];
          } else {
            re_[j] = re_[i];
            ue_[j] = ue_[i];
          }
          break;
      }
    }
  }
}

template <Limiter L>
void FvDomain::reconstruct() {
  // MUSCL on the primitive (rho, u): docs/theory.md §5.1.
  const std::size_t nf = n_ + 1;
  const Real* re = re_.data();
  const Real* ue = ue_.data();
  Real* rl = rl_.data();
  Real* ul = ul_.data();
  Real* rr = rr_.data();
  Real* ur = ur_.data();
  if constexpr (L == Limiter::none) {
#pragma omp parallel for simd schedule(static) if (nf > parallel_min)
    for (std::size_t f = 0; f < nf; ++f) {
      rl[f] = re[f + 1];
      ul[f] = ue[f + 1];
      rr[f] = re[f + 2];
      ur[f] = ue[f + 2];
    }
  } else {
    const std::size_t nd = n_ + 3;
    const Real* dinv = dinv_.data();
    const Real* half = half_.data();
    Real* dr = dr_.data();
    Real* du = du_.data();
#pragma omp parallel for simd schedule(static) if (nd > parallel_min)
    for (std::size_t j = 0; j < nd; ++j) {
      dr[j] = (re[j + 1] - re[j]) * dinv[j];
      du[j] = (ue[j + 1] - ue[j]) * dinv[j];
    }
    // Face f lies between extended cells a = f + 1 and b = f + 2. The slope of a is
    // recomputed by face f + 1 rather than stored: cheaper than another pass over memory.
#pragma omp parallel for simd schedule(static) if (nf > parallel_min)
    for (std::size_t f = 0; f < nf; ++f) {
      const Real sra = phi<L>(dr[f], dr[f + 1]);
      const Real srb = phi<L>(dr[f + 1], dr[f + 2]);
      const Real sua = phi<L>(du[f], du[f + 1]);
      const Real sub = phi<L>(du[f + 1], du[f + 2]);
      rl[f] = re[f + 1] + sra * half[f + 1];
      ul[f] = ue[f + 1] + sua * half[f + 1];
      rr[f] = re[f + 2] - srb * half[f + 2];
      ur[f] = ue[f + 2] - sub * half[f + 2];
    }
  }
}

std::optional<Failure> FvDomain::rhs(Real t, std::span<Real> dudt) {
  if (dudt.size() != 2 * n_) throw std::invalid_argument("fv: rhs output has the wrong size");
  const std::size_t n = n_;
  {
    // Cheap guard: the limiter keeps face densities between positive neighbours, so a
    // positive state gives positive Riemann data; anything else is reported, not solved.
    const Real* re = re_.data() + 2;
    bool ok = true;
    const Real* ue = ue_.data() + 2;
    constexpr Real big = std::numeric_limits<Real>::max();
    // Comparisons instead of isfinite, and & instead of &&, so that the loop vectorises
    // (NaN fails every comparison, infinities fail <= max).
#pragma omp parallel for simd schedule(static) reduction(& : ok) if (n > parallel_min)
    for (std::size_t l = 0; l < n; ++l) ok &= (re[l] > 0) & (re[l] <= big) & (std::abs(ue[l]) <= big);
    if (!ok) {
      auto f = check();
      if (f) return f;
    }
  }
  fill_ghosts(t);
  switch (limiter_) {
    case Limiter::none: reconstruct<Limiter::none>(); break;
    case Limiter::minmod: reconstruct<Limiter::minmod>(); break;
    case Limiter::van_leer: reconstruct<Limiter::van_leer>(); break;
    case Limiter::superbee: reconstruct<Limiter::superbee>(); break;
    case Limiter::unlimited: reconstruct<Limiter::unlimited>(); break;
  }
  RiemannBatch batch;
  batch.n = n + 1;
  batch.rho_l = rl_.data();
  batch.u_l = ul_.data();
  batch.rho_r = rr_.data();
  batch.u_r = ur_.data();
  batch.s = s_.data();
  batch.mass_flux = fm_.data();
  batch.momentum_flux = fp_.data();
  const RiemannResult result = solve_in_slices(*riemann_, batch, parallel_min);
  if (!result.ok()) {
    // Reported at the face position, as the cell above the face (the last cell for the
    // upper boundary face), with the smaller of the two reconstructed densities.
    const std::size_t f = std::min(result.failed, n);
    Failure fail;
    fail.what = "vacuum in Riemann problem at face " + std::to_string(f);
    fail.index = std::min(f, n - 1);
    fail.x = {faces_[f], 0.0, 0.0};
    fail.rho = std::min(rl_[f], rr_[f]);
    fail.v = {0.5 * (ul_[f] + ur_[f]), 0.0, 0.0};
    return fail;
  }
  const Real* fm = fm_.data();
  const Real* fp = fp_.data();
  const Real* iv = inv_volumes_.data();
  Real* dm = dudt.data();
  Real* dp = dudt.data() + n;
  // Face-flux differences, paper eq. 7: docs/theory.md §3.1.
#pragma omp parallel for simd schedule(static) if (n > parallel_min)
  for (std::size_t l = 0; l < n; ++l) {
    dm[l] = -(fm[l + 1] - fm[l]) * iv[l];
    dp[l] = -(fp[l + 1] - fp[l]) * iv[l];
  }
  return std::nullopt;
}

Real FvDomain::sound_speed(Real rho) const { return eos_.sound_speed(rho); }

// docs/theory.md §6.2.
Real FvDomain::stable_dt(Real cfl) const {
  const Real* re = re_.data() + 2;
  const Real* ue = ue_.data() + 2;
  const std::size_t n = n_;
  Real smax = 0;
  // c = c0 (rho/rho0)^e with e = (gamma - 1)/2; an integer e (3 for gamma = 7) is done by
  // multiplication, which vectorises, instead of pow.
  const Real e = 0.5 * (eos_.gamma - 1.0);
  const Real inv_rho0 = 1.0 / eos_.rho0;
  const Real c0 = eos_.c0;
  if (e == std::floor(e) && e >= 1 && e <= 8) {
    const int ei = static_cast<int>(e);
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
  return cfl * dx_min_ / smax;
}

Totals FvDomain::totals() const {
  Totals t;
  Real mass = 0, mom = 0;
  for (std::size_t l = 0; l < n_; ++l) {
    mass += volumes_[l] * state_[l];
    mom += volumes_[l] * state_[n_ + l];
  }
  t.mass = mass;
  t.momentum = {mom, 0.0, 0.0};
  return t;
}

Samples FvDomain::samples() const {
  Samples s;
  s.dim = 1;
  s.x = centres_;
  s.weight = volumes_;
  s.rho.assign(re_.begin() + 2, re_.begin() + 2 + static_cast<std::ptrdiff_t>(n_));
  s.v.assign(ue_.begin() + 2, ue_.begin() + 2 + static_cast<std::ptrdiff_t>(n_));
  s.p.resize(n_);
  for (std::size_t l = 0; l < n_; ++l) s.p[l] = eos_.pressure(s.rho[l]);
  return s;
}

std::optional<Failure> FvDomain::check() const {
  for (std::size_t l = 0; l < n_; ++l) {
    const Real rho = state_[l], mom = state_[n_ + l];
    const char* what = nullptr;
    if (!std::isfinite(rho)) {
      what = "non-finite density";
    } else if (!(rho > 0)) {
      what = "non-positive density";
    } else if (rho < eos_.vacuum_density()) {
      what = "vacuum (cavitation): density below 1 % of rho0";
    } else if (!std::isfinite(mom) || !std::isfinite(mom / rho)) {
      what = "non-finite velocity";
    }
    if (what) {
      Failure f;
      f.what = what;
      f.index = l;
      f.x = {centres_[l], 0.0, 0.0};
      f.rho = rho;
      f.v = {mom / rho, 0.0, 0.0};
      return f;
    }
  }
  return std::nullopt;
}

Box FvDomain::region() const {
  Box b;
  b.lower[0] = lower_;
  b.upper[0] = upper_;
  return b;
}

std::span<const Real> FvDomain::lower_faces() const { return {faces_.data(), n_}; }
std::span<const Real> FvDomain::upper_faces() const { return {faces_.data() + 1, n_}; }
std::span<const Real> FvDomain::densities() const { return {re_.data() + 2, n_}; }
std::span<const Real> FvDomain::velocities() const { return {ue_.data() + 2, n_}; }

void FvDomain::set_ghost_values(std::span<const Real> rho, std::span<const Real> v) {
  const std::size_t m = coupled_positions_.size();
  if (rho.size() != m || v.size() != m)
    throw std::invalid_argument("fv: set_ghost_values expects " + std::to_string(m) +
                                " densities and velocities, got " + std::to_string(rho.size()) +
                                " and " + std::to_string(v.size()));
  std::copy(rho.begin(), rho.end(), coupled_rho_.begin());
  std::copy(v.begin(), v.end(), coupled_u_.begin());
  coupled_set_ = true;
}

}  // namespace pelton::fv
