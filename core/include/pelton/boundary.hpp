#pragma once
// Boundary conditions of the global domain, shared by every solver.
//
// Faces are numbered 2*d (lower side of axis d) and 2*d+1 (upper side). Solvers build
// ghost particles / ghost cells by mirroring interior points and asking ghost_state()
// for the state to give them, so that kernel supports and stencils stay complete.
// docs/theory.md §1.5.
#include <cmath>
#include <string>

#include "pelton/eos.hpp"
#include "pelton/types.hpp"

namespace pelton {

enum class BoundaryType { wall, periodic, transmissive, inlet, outlet };

struct BoundarySpec {
  BoundaryType type = BoundaryType::wall;
  // inlet: imposed normal velocity u(t) = u + U0 sin(2 pi f t) (velocity along +axis)
  Real u = 0.0;
  Real U0 = 0.0;
  Real frequency = 0.0;
  // outlet: imposed static pressure
  Real p = 0.0;

  [[nodiscard]] Real inlet_velocity(Real t) const {
    return u + U0 * std::sin(2.0 * 3.14159265358979323846 * frequency * t);
  }
};

/// State (rho, normal velocity along +axis) for a ghost point mirroring an interior point
/// with state (rho_i, u_i). `face` is 2*d or 2*d+1; un is the velocity component along axis d.
/// - wall: rho mirrored, normal velocity reversed;
/// - transmissive: copied;
/// - inlet: imposed u_b, c_b = c_i + (gamma-1)(u_b - u_i)/2 (outgoing invariant kept);
/// - outlet: imposed p_b, u_b = u_i -+ 2(c_b - c_i)/(gamma-1) (outgoing invariant kept).
/// Periodic faces are handled by the solvers themselves (wrap-around), not here.
inline void ghost_state(const BoundarySpec& b, int face, const Tait& eos, Real t, Real rho_i,
                        Real un_i, Real& rho_g, Real& un_g) {
  const bool upper = (face % 2) == 1;
  const Real gm1 = eos.gamma - 1.0;
  switch (b.type) {
    case BoundaryType::wall:
      rho_g = rho_i;
      un_g = -un_i;
      return;
    case BoundaryType::periodic:
    case BoundaryType::transmissive:
      rho_g = rho_i;
      un_g = un_i;
      return;
    case BoundaryType::inlet: {
      // Outgoing characteristic at a lower face is u - 2c/(g-1), at an upper face u + 2c/(g-1).
      const Real ub = b.inlet_velocity(t);
      const Real ci = eos.sound_speed(rho_i);
      const Real cb = upper ? ci - 0.5 * gm1 * (ub - un_i) : ci + 0.5 * gm1 * (ub - un_i);
      rho_g = eos.density_from_sound_speed(cb);
      un_g = ub;
      return;
    }
    case BoundaryType::outlet: {
      rho_g = eos.density(b.p);
      const Real cb = eos.sound_speed(rho_g);
      const Real ci = eos.sound_speed(rho_i);
      un_g = upper ? un_i - 2.0 * (cb - ci) / gm1 : un_i + 2.0 * (cb - ci) / gm1;
      return;
    }
  }
}

}  // namespace pelton
