#pragma once
// One-dimensional finite-volume domain (docs/theory.md §3, paper eq. 7): conserved cell averages
// (rho, rho u), MUSCL reconstruction of the primitive (rho, u) with two ghost layers and a
// slope limiter, batched Riemann calls over the faces (one per right-hand side, one per
// thread's slice of faces above solve_in_slices()'s threshold).
//
// Mesh: `cells` cells covering [lower, upper]. With stretching r != 1 the mesh is graded
// symmetrically about the centre of the region: cell sizes grow by the factor r per cell
// from the middle outwards (r > 1 refines the centre, r < 1 refines both ends), so the
// mesh is its own mirror image. With an even number of cells the two middle cells are equal.
//
// Ghost cells: two per side, mirror images of the first two interior cells (positions and
// widths), or periodic images. Their values come from
//   - the scene's boundary condition (pelton::ghost_state) at a face on the global boundary,
//   - the other end of the region for a periodic axis (the region must span the axis),
//   - the coupling manager (set_ghost_values) at a face inside the global domain; until
//     set_ghost_values is first called those ghosts are transmissive (mirrored copies), so a
//     standalone FV region inside the domain behaves as an open pipe.
// coupled_ghost_positions() lists the coupled ghosts in ascending x: lower side outer then
// inner, upper side inner then outer (2 per coupled face); set_ghost_values uses that order.
//
// State layout (structure of arrays): [rho_0 .. rho_{n-1}, (rho u)_0 .. (rho u)_{n-1}].
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/limiter.hpp"
#include "pelton/riemann.hpp"

namespace pelton::fv {

struct FvConfig {
  std::size_t cells = 100;
  Real lower = 0.0;  ///< region along x
  Real upper = 1.0;
  Real stretching = 1.0;
  Limiter limiter = Limiter::minmod;
};

/// Cell faces x_0 < ... < x_n of the graded mesh described above.
std::vector<Real> graded_faces(std::size_t cells, Real lower, Real upper, Real stretching);

class FvDomain final : public Domain, public MeshCoupling {
 public:
  /// ctx.dim must be 1; the region must lie inside ctx.bounds (validated by the plugin's
  /// checker; violated preconditions throw std::invalid_argument here).
  FvDomain(const FvConfig& cfg, const Context& ctx, std::shared_ptr<const RiemannSolver> riemann);

  // Domain
  [[nodiscard]] std::string method() const override { return "fv"; }
  [[nodiscard]] std::size_t points() const override { return n_; }
  [[nodiscard]] std::span<Real> state() override { return state_; }
  void state_changed(Real t) override;
  [[nodiscard]] std::optional<Failure> rhs(Real t, std::span<Real> dudt) override;
  [[nodiscard]] Real stable_dt(Real cfl) const override;
  [[nodiscard]] Totals totals() const override;
  [[nodiscard]] Samples samples() const override;
  [[nodiscard]] std::optional<Failure> check() const override;
  [[nodiscard]] MeshCoupling* mesh_coupling() override { return this; }
  [[nodiscard]] std::vector<MemoryUse> memory() const override {
    const bool muscl = limiter_ != Limiter::none;
    return {
        {"state (rho, rho u)", capacity_bytes(state_), "always"},
        {"geometry: faces, centres, volumes, spacings", capacity_bytes(faces_, centres_, volumes_, inv_volumes_, xe_, half_, dinv_),
         "always"},
        {"primitives with 2 ghosts per side", capacity_bytes(re_, ue_), "always"},
        {"face states and fluxes", capacity_bytes(rl_, ul_, rr_, ur_, s_, fm_, fp_), "always"},
        {"MUSCL divided differences", capacity_bytes(dr_, du_),
         muscl ? "limiter = " + std::string(limiter_names[static_cast<int>(limiter_)]) + " (MUSCL)"
               : "not allocated: limiter = none"},
        {"coupled ghosts (positions, values)", capacity_bytes(coupled_positions_, coupled_rho_, coupled_u_),
         coupled_positions_.empty() ? "not allocated: no face of the region inside the global domain"
                                    : "faces of the region inside the global domain"},
    };
  }

  // MeshCoupling
  [[nodiscard]] Box region() const override;
  [[nodiscard]] std::size_t count() const override { return n_; }
  [[nodiscard]] std::span<const Real> centres() const override { return centres_; }
  [[nodiscard]] std::span<const Real> volumes() const override { return volumes_; }
  [[nodiscard]] std::span<const Real> lower_faces() const override;
  [[nodiscard]] std::span<const Real> upper_faces() const override;
  [[nodiscard]] std::span<const Real> densities() const override;
  [[nodiscard]] std::span<const Real> velocities() const override;
  [[nodiscard]] std::span<const Real> coupled_ghost_positions() const override {
    return coupled_positions_;
  }
  void set_ghost_values(std::span<const Real> rho, std::span<const Real> v) override;

  [[nodiscard]] Limiter limiter() const { return limiter_; }
  [[nodiscard]] const RiemannSolver& riemann() const { return *riemann_; }

 private:
  enum class SideKind { boundary, periodic, coupled };
  struct Side {
    SideKind kind = SideKind::boundary;
    BoundarySpec spec;           ///< for SideKind::boundary
    int face = 0;                ///< global face number (0 lower, 1 upper)
    std::size_t coupled_at = 0;  ///< first index into the coupled ghost arrays
  };

  void fill_ghosts(Real t);
  template <Limiter L>
  void reconstruct();
  [[nodiscard]] Real sound_speed(Real rho) const;

  std::size_t n_;
  Tait eos_;
  Limiter limiter_;
  std::shared_ptr<const RiemannSolver> riemann_;
  Real lower_, upper_;
  Side sides_[2];

  // Geometry (fixed).
  std::vector<Real> faces_;    ///< n + 1
  std::vector<Real> centres_;  ///< n
  std::vector<Real> volumes_;  ///< n
  std::vector<Real> inv_volumes_;
  Real dx_min_ = 0;
  // Extended arrays over 2 ghosts + n cells + 2 ghosts: ext index j = cell index + 2.
  std::vector<Real> xe_;     ///< centres
  std::vector<Real> half_;   ///< half widths
  std::vector<Real> dinv_;   ///< 1 / (xe[j+1] - xe[j]), n + 3 entries
  std::vector<Real> re_, ue_;  ///< primitive rho, u (interior part = current primitives)
  // Work arrays (no allocation in a step).
  std::vector<Real> dr_, du_;  ///< divided differences, n + 3
  std::vector<Real> rl_, ul_, rr_, ur_, s_, fm_, fp_;  ///< per face, n + 1

  std::vector<Real> state_;  ///< 2 n

  std::vector<Real> coupled_positions_;
  std::vector<Real> coupled_rho_, coupled_u_;
  bool coupled_set_ = false;
};

}  // namespace pelton::fv
