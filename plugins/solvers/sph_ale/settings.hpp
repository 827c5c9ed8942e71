#pragma once
// Parameters of the sph-ale solver: settings, the initial particle lattice and the checks
// a schema cannot express (sph_ale_plugin.cpp and the validator use them).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pelton/boundary.hpp"
#include "pelton/domain.hpp"
#include "pelton/limiter.hpp"
#include "pelton/types.hpp"

namespace pelton::sph {

enum class Transport { lagrangian, eulerian, prescribed };

/// A solid obstacle inside the box (docs/theory.md §2.9): a block, or a cylinder (a disc in
/// 2D; in 3D parallel to one axis, across the whole box). Lattice points inside it are not
/// fluid; those within a kernel support of its surface become wall points.
struct Obstacle {
  enum class Shape { block, cylinder };
  Shape shape = Shape::block;
  Box block;                            ///< block: lower, upper
  std::array<Real, 3> center{0, 0, 0};  ///< cylinder: a point on its axis
  Real radius = 0;                      ///< cylinder
  int axis = 2;                         ///< cylinder in 3D: the axis it is parallel to

  /// x lies inside (or on) the obstacle.
  [[nodiscard]] bool contains(const Real* x, int dim) const { return depth(x, dim) >= 0; }

  /// Distance from x to the surface, positive inside, negative outside (for a block the
  /// outside value is only a lower bound's sign: -(distance along the farthest axis)).
  [[nodiscard]] Real depth(const Real* x, int dim) const {
    if (shape == Shape::cylinder) return radius - std::sqrt(radial2(x, dim));
    Real dmin = std::numeric_limits<Real>::infinity();
    for (int d = 0; d < dim; ++d) dmin = std::min({dmin, x[d] - block.lower[d], block.upper[d] - x[d]});
    return dmin;
  }

  /// The unit normal of the surface point nearest to x (a point inside): for a block the
  /// normal of its nearest face (the first of equally near ones), for a cylinder the radial
  /// direction (any unit vector on the axis itself). Its sign does not matter: it is used
  /// to mirror velocities.
  void normal(const Real* x, int dim, Real* n) const {
    for (int d = 0; d < dim; ++d) n[d] = 0;
    if (shape == Shape::cylinder) {
      const Real r = std::sqrt(radial2(x, dim));
      for (int d = 0; d < dim; ++d)
        if (dim < 3 || d != axis) n[d] = r > 0 ? (x[d] - center[d]) / r : 0;
      if (!(r > 0)) n[0] = 1;
      return;
    }
    Real dmin = std::numeric_limits<Real>::infinity();
    int best = 0;
    for (int d = 0; d < dim; ++d)
      for (Real e : {x[d] - block.lower[d], block.upper[d] - x[d]})
        if (e < dmin) dmin = e, best = d;
    n[best] = 1;
  }

 private:
  [[nodiscard]] Real radial2(const Real* x, int dim) const {
    Real r2 = 0;
    for (int d = 0; d < dim; ++d) {
      if (dim == 3 && d == axis) continue;
      const Real e = x[d] - center[d];
      r2 += e * e;
    }
    return r2;
  }
};
/// What Lagrangian particles do at inlet, outlet and transmissive faces (docs/theory.md
/// §2.4 and §2.10, docs/adr/0011-sph-open-boundaries.md): `ramp`, v0 blended to 0 near the
/// face (particles never cross it, mirror images beyond it); `buffer`, particles cross the
/// face, a buffer of particles beyond it carries the boundary state and particles are
/// created and removed there.
enum class OpenBoundaries { ramp, buffer };

struct Settings {
  Index particles = 100;  ///< along x; other axes get the same spacing (rounded to fit)
  Transport transport = Transport::lagrangian;
  std::array<Real, 3> transport_velocity{0, 0, 0};  ///< prescribed: constant v0
  Real h_over_dx = 2.0;
  Limiter limiter = Limiter::minmod;
  bool renormalise = false;
  /// Particle shifting coefficient C (docs/theory.md §2.4, eq. 2.4b): Lagrangian v0 gets
  /// -C h c0 sum_j vol_j gradW_ij where the support is full. 0: off.
  Real shifting = 0;
  /// Verlet skin of the neighbour list, in units of the support radius (0: new cell
  /// search at every stage). Results do not depend on it.
  Real skin = 0.15;
  /// Where the fluid is at the start (`fluid` regions, their union): the lattice points
  /// inside one of them get a particle, the rest of the box is empty. Empty: the whole box.
  std::vector<Box> fluid;
  /// Solid obstacles (docs/theory.md §2.9): not fluid, walls for the particles around.
  std::vector<Obstacle> obstacles;
  OpenBoundaries open_boundaries = OpenBoundaries::ramp;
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
  /// The centre of lattice cell k (one index per axis) of the box b.
  [[nodiscard]] std::array<Real, 3> centre(const Box& b, const std::array<std::size_t, 3>& k, int dim) const {
    std::array<Real, 3> x{0, 0, 0};
    for (int d = 0; d < dim; ++d) {
      const auto a = static_cast<std::size_t>(d);
      x[a] = b.lower[a] + (static_cast<Real>(k[a]) + 0.5) * spacing[a];
    }
    return x;
  }
  /// The centre of lattice point `index` in x-fastest order.
  [[nodiscard]] std::array<Real, 3> point(const Box& b, std::size_t index, int dim) const {
    std::array<std::size_t, 3> k{0, 0, 0};
    for (int d = 0; d < dim; ++d) {
      const auto c = static_cast<std::size_t>(count[static_cast<std::size_t>(d)]);
      k[static_cast<std::size_t>(d)] = index % c;
      index /= c;
    }
    return centre(b, k, dim);
  }
};

/// A lattice point x is fluid: inside one of the regions (closed boxes), or no regions.
inline bool in_fluid(const std::vector<Box>& fluid, const Real* x, int dim) {
  if (fluid.empty()) return true;
  for (const Box& r : fluid)
    if (r.contains(x, dim)) return true;
  return false;
}

/// The obstacle holding x (its index), or -1.
inline int obstacle_at(const std::vector<Obstacle>& obstacles, const Real* x, int dim) {
  for (std::size_t k = 0; k < obstacles.size(); ++k)
    if (obstacles[k].contains(x, dim)) return static_cast<int>(k);
  return -1;
}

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

/// The lattice indices whose cell centres (lower + (k + 1/2) spacing) lie in the closed box r,
/// per axis: the first index and the count (0: none along that axis).
struct LatticeRange {
  std::array<std::size_t, 3> first{0, 0, 0}, count{1, 1, 1};
};
inline LatticeRange lattice_range(int dim, const Box& b, const Lattice& l, const Box& r) {
  LatticeRange out;
  for (int d = 0; d < dim; ++d) {
    const auto a = static_cast<std::size_t>(d);
    const Real s = l.spacing[a];
    const Real lo = std::ceil((r.lower[a] - b.lower[a]) / s - 0.5);
    const Real hi = std::floor((r.upper[a] - b.lower[a]) / s - 0.5);
    const Real k0 = std::max<Real>(lo, 0.0), k1 = std::min<Real>(hi, static_cast<Real>(l.count[a] - 1));
    out.first[a] = k1 >= k0 ? static_cast<std::size_t>(k0) : 0;
    out.count[a] = k1 >= k0 ? static_cast<std::size_t>(k1 - k0) + 1 : 0;  // NaN: none
  }
  return out;
}

/// The number of lattice points inside the closed box r (saturating at the largest Index).
inline Index lattice_points_in(int dim, const Box& b, const Lattice& l, const Box& r) {
  const LatticeRange range = lattice_range(dim, b, l, r);
  Index t = 1;
  for (int d = 0; d < dim; ++d)
    if (__builtin_mul_overflow(t, static_cast<Index>(range.count[static_cast<std::size_t>(d)]), &t))
      return std::numeric_limits<Index>::max();
  return t;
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
  if (s.open_boundaries == OpenBoundaries::buffer && s.transport != Transport::lagrangian)
    return std::pair{std::string("open_boundaries"),
                     std::string("open_boundaries = \"buffer\" moves particles through open faces and needs "
                                 "transport = \"lagrangian\"; valid: \"ramp\" (any transport) or transport = "
                                 "\"lagrangian\"")};
  if (s.shifting > 0 && s.transport != Transport::lagrangian)
    return std::pair{std::string("shifting"),
                     std::string("shifting moves Lagrangian particles: it needs transport = \"lagrangian\"")};
  // Measured (docs/theory.md §2.4): shifted particles below a free surface leave the tank
  // at rest 3 times as fast (|v| 8.6e-3 against 2.6e-3 m/s in 1 s) and the dam break
  // blows up after the impact; surfaces need a shift without its normal part (not done).
  if (s.shifting > 0 && !s.fluid.empty())
    return std::pair{std::string("shifting"),
                     std::string("shifting is for fluid that fills the box: with fluid blocks (a free surface) "
                                 "it pushes the particles under the surface (not supported yet); remove one of them")};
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

}  // namespace pelton::sph
