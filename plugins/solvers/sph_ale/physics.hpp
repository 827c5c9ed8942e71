#pragma once
// The SPH-ALE equations, one short function each, as docs/theory.md states them (§2, §5.1,
// §6.2, §7.3-7.4; paper eqs 5 and 10). sph_ale.hpp calls them from the loops of the core's
// point layer (pelton/layer/): which pairs, in which order, on which thread, and how the
// terms reach both particles is the layer's business; what a pair computes is here.
//
// Notation as in theory.md: pair (i, j), unit normal n = (x_j - x_i)/r, kernel gradient
// gradW_ij = g n with g = -dW/dr >= 0, vol_j the neighbour volume (w_j, w_bar_j or V_l).
// The functions take Eigen expressions as they come (maps of the point arrays), so the
// arithmetic, and every bit of it, is the one written here. The ones called per pair are
// forced inline: they are read as functions but compiled as one loop body.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "pelton/boundary.hpp"
#include "pelton/layer/pair_loop.hpp"  // PELTON_ALWAYS_INLINE
#include "pelton/limiter.hpp"
#include "pelton/types.hpp"

namespace pelton::sph::physics {

template <int D>
using V = Vec<D>;
template <int D>
using M = Eigen::Matrix<Real, D, D>;
/// A point's vector / matrix in its field array.
template <int D>
inline Eigen::Map<V<D>> vec(Real* p) {
  return Eigen::Map<V<D>>(p);
}
template <int D>
inline Eigen::Map<M<D>> mat(Real* p) {
  return Eigen::Map<M<D>>(p);
}

// ---- §2.4 transport field -----------------------------------------------------------------

/// docs/theory.md §2.4: weight of the flow (or prescribed) velocity in v0 at distance d
/// from the nearest buffered face, R the kernel support radius:
///     a(x) = clamp(d/R - 1, 0, 1)
/// v0 = 0 within one support of the face, full from two supports on.
inline Real transport_ramp(Real d, Real radius) { return std::clamp(d / radius - 1.0, 0.0, 1.0); }

/// docs/theory.md §2.4 (eq. 2.4b): the shifting velocity of a particle whose support is
/// full, from S = sum_j vol_j gradW_ij (zero on a regular lattice, pointing towards where
/// the particles crowd): -C h c0 S, at most 0.1 c0 long.
template <int D>
inline V<D> shifting_velocity(Real coefficient, Real h, Real c0, const V<D>& s) {
  V<D> dv = -coefficient * h * c0 * s;
  const Real len = dv.norm(), cap = 0.1 * c0;
  if (len > cap) dv *= cap / len;
  return dv;
}

/// docs/theory.md §2.4: the kernel sum below which a particle's support counts as
/// truncated (a free surface), where it is not shifted.
inline constexpr Real kFullSupport = 0.98;

// ---- §2.10 open-boundary buffers ------------------------------------------------------------

/// docs/theory.md §2.10: how far x lies beyond the plane of face `face` (2d: lower face of
/// axis d at `plane`, 2d + 1: upper face), > 0 outside the box, <= 0 inside or on it.
inline Real beyond_face(int face, Real x, Real plane) { return (face % 2) ? x - plane : plane - x; }

/// docs/theory.md §2.10: a buffer particle at `beyond` past its face is kept while it may
/// still be a neighbour of a fluid particle whose support is complete: beyond <= width
/// (width = 2 R, so that the buffer particles within R of the face have full supports).
inline bool buffer_keeps(Real beyond, Real width) { return beyond <= width; }

/// docs/theory.md §2.10: the next particle of the buffer lattice, one spacing further out
/// than `anchor` (the outermost buffer particle, or the fluid particle nearest the face),
/// along the outward normal of `face`.
inline Real next_buffer_position(int face, Real anchor, Real spacing) {
  return (face % 2) ? anchor + spacing : anchor - spacing;
}


// ---- §5.1 MUSCL reconstruction to the pair midpoint (§2.5 step 2) -----------------------------

template <Limiter L>
PELTON_ALWAYS_INLINE inline Real lim(Real a, Real b) {
  if constexpr (L == Limiter::minmod) return minmod(a, b);
  if constexpr (L == Limiter::van_leer) return van_leer(a, b);
  if constexpr (L == Limiter::superbee) return superbee(a, b);
  if constexpr (L == Limiter::unlimited) return a;
  return 0.0;
}

/// docs/theory.md §5.1, §2.5: the MUSCL states of a pair at its midpoint
/// x_ij = (x_i + x_j)/2, for a field q (rho, or a velocity component) with slopes
/// s = (grad q) . dx along dx = x_j - x_i and the difference dq = q_j - q_i:
///     q_L = q_i + 1/2 lim(s_i, dq)      (left, from i)
///     q_R = q_j - 1/2 lim(s_j, dq)      (right, from j)
template <Limiter L>
PELTON_ALWAYS_INLINE inline Real muscl_left(Real q_i, Real slope_i, Real dq) {
  return q_i + 0.5 * lim<L>(slope_i, dq);
}
template <Limiter L>
PELTON_ALWAYS_INLINE inline Real muscl_right(Real q_j, Real slope_j, Real dq) {
  return q_j - 0.5 * lim<L>(slope_j, dq);
}

/// docs/theory.md §2.5 step 3: the normal velocity of the moving interface,
/// s = v0_ij . n with v0_ij = (v0_i + v0_j)/2; the Riemann problem is sampled on x/t = s.
template <class A, class B, class N>
PELTON_ALWAYS_INLINE inline Real interface_speed(const A& v0_i, const B& v0_j, const N& n) {
  return 0.5 * (v0_i + v0_j).dot(n);
}

// ---- §2.2 pair terms of eq. 5 (and §2.7, §7.3, §7.4) ------------------------------------------

/// docs/theory.md §2.7: the antisymmetric renormalised gradient (L_i + L_j)/2 gradW_ij
/// (lsum = L_i + L_j; a cell neighbour has no L: lsum = 2 L_i) and its normal component,
/// the only one the fluxes see.
template <int D, class N>
PELTON_ALWAYS_INLINE inline void renormalised_gradient(const M<D>& lsum, const N& n, V<D>& gw, Real& gn) {
  gw = 0.5 * (lsum * gw);
  gn = n.dot(gw);
}

/// docs/theory.md §2.2: the pair's Riemann flux as it enters eq. 5, from the solver's
/// mass flux F_m = rho_E (u_E - s) and normal momentum flux F_p = rho_E u_E (u_E - s) + p_E
/// (ADR 0003), with g_n = n . gradW:
///     mass        2 g_n F_m
///     momentum    2 g_n (F_p n + F_m v_t)
/// v_t: the tangential part of the reconstructed velocity on the upwind side (the sign
/// of F_m), so tangential momentum is upwinded. The factor 2: §2.3.
template <int D>
struct PairFlux {
  Real mass = 0;
  V<D> momentum = V<D>::Zero();
};

template <int D, class N>
PELTON_ALWAYS_INLINE inline PairFlux<D> pair_flux(Real gn, Real mf, Real pf, const N& n, const Real* v_l, const Real* v_r) {
  PairFlux<D> f;
  f.momentum = (2.0 * gn * pf) * n;
  if constexpr (D > 1) {
    const V<D> up = mf >= 0 ? V<D>(Eigen::Map<const V<D>>(v_l)) : V<D>(Eigen::Map<const V<D>>(v_r));
    const V<D> vt = up - up.dot(n) * n;
    f.momentum += (2.0 * gn * mf) * vt;
  }
  f.mass = 2.0 * gn * mf;
  return f;
}

/// docs/theory.md §2.2: the ALE volume term of the pair, (v0_j - v0_i) . gradW_ij.
template <class A, class B, class G>
PELTON_ALWAYS_INLINE inline Real volume_rate(const A& v0_i, const B& v0_j, const G& gw) {
  return (v0_j - v0_i).dot(gw);
}

/// docs/theory.md §7.4 (ADR 0005): the momentum flux as a touched particle q sees it,
/// with p_E - p_q instead of p_E: F - 2 g_n p_q n (p_q = 0 for untouched particles).
template <int D, class N>
PELTON_ALWAYS_INLINE inline V<D> with_own_pressure(const V<D>& momentum, Real gn, Real p_own, const N& n) {
  return momentum - ((2.0 * gn) * p_own) * n;
}

/// What a pair adds to one particle's right-hand side: d(m)/dt, d(w)/dt, d(m v)/dt.
template <int D>
struct Rates {
  Real m = 0, w = 0;
  V<D> mv = V<D>::Zero();
  PELTON_ALWAYS_INLINE Rates& operator+=(const Rates& o) {
    m += o.m;
    w += o.w;
    mv += o.mv;
    return *this;
  }
};

/// docs/theory.md §2.2-2.3 (paper eq. 5; eq. 10 with vol = w_bar or V_l, §7.3):
///     d(w_i rho_i)/dt   -= w_i vol_j 2 g_n F_m
///     d(w_i rho_i v_i)/dt -= w_i vol_j 2 g_n (F_p n + F_m v_t)
///     dw_i/dt           += w_i vol_j (v0_j - v0_i) . gradW_ij
/// i subtracts the flux (a = w_i vol_j) and j adds it (a = w_j vol_i): antisymmetric,
/// so mass and momentum are conserved; the volume term enters both with +. The
/// subtraction is returned as the negated term (adding it is the same operation).
template <int D>
PELTON_ALWAYS_INLINE inline Rates<D> rates_of_i(Real a, const PairFlux<D>& f, Real tv, const V<D>& momentum) {
  return {-(a * f.mass), a * tv, V<D>(-(a * momentum))};
}
template <int D>
PELTON_ALWAYS_INLINE inline Rates<D> rates_of_j(Real a, const PairFlux<D>& f, Real tv, const V<D>& momentum) {
  return {a * f.mass, a * tv, V<D>(a * momentum)};
}

/// docs/theory.md §2.2: dx_i/dt = v0_i and the source w_i rho_i g = m_i g, after the pair
/// sums.
template <int D>
inline void position_rate_and_gravity(const Real* v0, Real m, const V<D>& g, Real* dx, Real* dp) {
  for (int d = 0; d < D; ++d) dx[d] = v0[d];
  Eigen::Map<V<D>> sp(dp);
  sp += m * g;
}

// ---- §5.1 gradients and §2.7 renormalisation, pair by pair ----------------------------------

/// docs/theory.md §5.1 (paper eq. 2 in difference form): a pair's contribution to the
/// MUSCL gradients of point p, vol_other (f_j - f_i) gradW_ij (the same for i and j: both
/// the difference and gradW flip sign). The pair part (gradient_pair()) is computed once
/// per pair; each of its two points then takes its term with its vol_other
/// (gradient_terms()), the same bits as computing all of it per point.
template <int D>
struct GradientPair {
  V<D> gw;
  Real drho;
  M<D> dg;  // (v_j - v_i) gradW_ij^T
};
template <int D, class N>
PELTON_ALWAYS_INLINE inline GradientPair<D> gradient_pair(Real g, const N& n, Real rho_i, Real rho_j, const Real* v_i,
                                                          const Real* v_j) {
  GradientPair<D> p;
  p.gw = g * n;
  p.drho = rho_j - rho_i;
  const V<D> dv = Eigen::Map<const V<D>>(v_j) - Eigen::Map<const V<D>>(v_i);
  p.dg = dv * p.gw.transpose();
  return p;
}

/// What a pair adds to one point's gradient sums: grad rho and grad v.
template <int D>
struct GradientTerms {
  V<D> gr = V<D>::Zero();
  M<D> gv = M<D>::Zero();
  PELTON_ALWAYS_INLINE GradientTerms& operator+=(const GradientTerms& o) {
    gr += o.gr;
    gv += o.gv;
    return *this;
  }
};
template <int D>
PELTON_ALWAYS_INLINE inline GradientTerms<D> gradient_terms(Real vol_other, const GradientPair<D>& p) {
  return {V<D>((vol_other * p.drho) * p.gw), M<D>(vol_other * p.dg)};
}

/// docs/theory.md §2.7: a pair's term of the moment matrix
///     A_i = sum_j vol_j gradW_ij (x) (x_j - x_i) = sum_j vol_j g r n n^T.
template <int D, class N>
PELTON_ALWAYS_INLINE inline M<D> moment_term(Real g, Real r, const N& n) {
  return M<D>((g * r) * (n * n.transpose()));
}
/// The term of one point: vol_other times the pair's moment_term().
template <int D>
PELTON_ALWAYS_INLINE inline M<D> moment_term_of(Real vol_other, const M<D>& moment) {
  return M<D>(vol_other * moment);
}

/// docs/theory.md §2.7: L_i = A_i^-1, symmetrised; the plain gradient (L = I) where A_i is
/// nearly singular (|det| <= 1e-6 max_d |A_dd|^D: too few neighbours).
template <int D>
inline M<D> renormalisation_matrix(M<D> a) {
  const Real det = a.determinant();
  Real scale = 0;
  for (int d = 0; d < D; ++d) scale = std::max(scale, std::abs(a(d, d)));
  if (!(std::abs(det) > 1e-6 * std::pow(scale, D))) {
    a.setIdentity();
  } else {
    const M<D> inv = a.inverse();
    a = 0.5 * (inv + inv.transpose());  // exactly symmetric
  }
  return a;
}

/// docs/theory.md §5.1 with §2.7: the renormalised gradients L grad rho and (grad v) L^T.
template <int D>
inline void renormalise_gradients(const Real* l, const V<D>& gr, const M<D>& gv, Real* grho, Real* gvel) {
  const Eigen::Map<const M<D>> lm(l);
  const V<D> gr_new = lm * gr;
  const M<D> gv_new = gv * lm.transpose();
  vec<D>(grho) = gr_new;
  mat<D>(gvel) = gv_new;
}

// ---- §2.8 boundary images (ghost particles) --------------------------------------------------

/// docs/theory.md §2.8 (eq. 2.8a): the density of a wall image under gravity, the parent's
/// Tait column continued to the image's height,
///     q_g = q_p + (gamma - 1) g . (x_g - x_p) / c0^2,   q = (rho / rho0)^(gamma - 1),
/// so that a fluid at rest sees the pressure its column has beyond the wall, not its own
/// (the plain mirror, rho_g = rho_p, makes dp/dn = 0 at the wall: the bottom layer sinks).
/// g_dx = g . (x_g - x_p). Without gravity (g_dx = 0) the plain mirror.
inline Real hydrostatic_image_density(const Tait& eos, Real rho_p, Real g_dx) {
  if (g_dx == 0) return rho_p;
  const Real e = eos.gamma - 1.0;
  const Real q = Tait::power(rho_p / eos.rho0, e) + e * g_dx / (eos.c0 * eos.c0);
  return q > 0 ? eos.rho0 * std::pow(q, 1.0 / e) : 0.0;
}

/// docs/theory.md §2.8 (eq. 2.8b): the normal density slope that the hydrostatic column adds
/// to a wall image's mirrored gradient, 2 rho_p g_d / c_p^2: the mirror of a hydrostatic
/// gradient rho g / c^2 flips its normal part, this restores it.
inline Real hydrostatic_image_slope(const Tait& eos, Real rho_p, Real g_d) {
  if (g_d == 0) return 0.0;
  const Real c = eos.sound_speed(rho_p);
  return 2.0 * rho_p * g_d / (c * c);
}

/// docs/theory.md §7.3: the density gradient of a fluid at hydrostatic rest, rho g / c^2
/// (dp = rho g . dx, drho = dp / c^2): the MUSCL gradient of an FV cell seen as an SPH
/// neighbour under gravity.
template <int D>
inline V<D> hydrostatic_gradient(const Tait& eos, Real rho, const V<D>& g) {
  const Real c = eos.sound_speed(rho);
  return (rho / (c * c)) * g;
}

/// docs/theory.md §2.8: a ghost's gradients are the mirror images of its parent's across
/// axis d: rho_g(x) = rho_p(Mx), v_g(x) = S v_p(Mx) with S flipping v_d at walls only;
/// zero at inlets and outlets, whose state is imposed. `wall_slope`: the hydrostatic
/// normal density slope of a wall image under gravity (hydrostatic_image_slope()).
template <int D>
inline void mirror_gradients(BoundaryType type, int d, const Real* grho_p, const Real* gvel_p, Real* grho_g,
                             Real* gvel_g, Real wall_slope = 0.0) {
  Eigen::Map<V<D>> gr(grho_g);
  Eigen::Map<M<D>> gv(gvel_g);
  if (type == BoundaryType::inlet || type == BoundaryType::outlet) {
    gr.setZero();
    gv.setZero();
    return;
  }
  gr = Eigen::Map<const V<D>>(grho_p);
  gr[d] = -gr[d];
  gv = Eigen::Map<const M<D>>(gvel_p);
  gv.col(d) *= -1.0;
  if (type == BoundaryType::wall) {
    gv.row(d) *= -1.0;
    gr[d] += wall_slope;
  }
}

/// docs/theory.md §2.7: a ghost's L is its parent's with the normal row and column negated.
template <int D>
inline void mirror_renormalisation(int d, const Real* l_p, Real* l_g) {
  M<D> l = Eigen::Map<const M<D>>(l_p);
  l.row(d) *= -1.0;
  l.col(d) *= -1.0;
  mat<D>(l_g) = l;
}

// ---- §2.9 wall points of obstacles -----------------------------------------------------------

/// docs/theory.md §2.9 (eqs 2.9a-b): what fluid particle i, at kernel weight W from wall
/// point s, adds to the wall point's Shepard sums: W, W times i's Tait column continued to s
/// (eq. 2.8a with the separation g . (x_s - x_i)), and W times its v and v0.
template <int D>
struct WallSums {
  Real w = 0, rho = 0;
  V<D> v = V<D>::Zero(), v0 = V<D>::Zero();
};
template <int D, class A, class B>
inline void add_to_wall_sums(WallSums<D>& s, Real w, const Tait& eos, Real rho_i, Real g_dx, const A& v_i,
                             const B& v0_i) {
  s.w += w;
  s.rho += w * hydrostatic_image_density(eos, rho_i, g_dx);
  s.v += w * v_i;
  s.v0 += w * v0_i;
}

/// docs/theory.md §2.9 (eq. 2.9b): the wall point's velocity (or v0) from the Shepard mean
/// vbar of the fluid around it, mirrored across the surface of normal n: free slip, no
/// normal flow through the wall.
template <int D>
inline V<D> mirrored_velocity(const V<D>& vbar, const V<D>& n) {
  return vbar - 2.0 * vbar.dot(n) * n;
}

// ---- §6.2 time step ------------------------------------------------------------------------------

/// docs/theory.md §6.2: the signal speed of a particle relative to its own motion,
/// c + |v - v0| (the Riemann problems are solved in frames moving with v0).
inline Real signal_speed(Real c, Real relative_speed2) { return c + std::sqrt(relative_speed2); }

// ---- §7.4 pressure difference form near the overlap -------------------------------------------

/// docs/theory.md §7.4 (ADR 0005): a touched particle uses p_E - p_i where the pressure
/// is smooth, i.e. it jumps to no neighbour by more than 0.3 % of the absolute pressure
/// p + B (a shock keeps the conservative form; a resolved acoustic wave jumps by ~1e-4).
/// Measured on the seed shock tube at 2e-4 s / the 1.5 GPa shock leaving the mesh:
/// L1(rho) 0.345 / 2.13 without the switch, 0.327 / 1.74 at 0.3 %, 0.354 / 1.85 at 1 %,
/// 0.452 / 1.72 at 0.1 % (SPH alone: 0.335 / 1.84).
inline bool difference_form(Real largest_jump, Real p, Real B) { return largest_jump <= 3e-3 * (p + B); }

}  // namespace pelton::sph::physics
