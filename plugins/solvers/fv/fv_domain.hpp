#pragma once
// Finite-volume domain on a Cartesian block in 1, 2 or 3 dimensions (docs/theory.md §3,
// paper eq. 7): conserved cell averages (rho, rho v), MUSCL reconstruction of the
// primitives (rho, v_0 .. v_{D-1}) dimension by dimension with two ghost layers per face
// and a slope limiter, batched Riemann calls over the faces of each axis.
//
// Mesh: a pelton::layer::CartesianBlock (core/include/pelton/layer/cartesian_block.hpp):
// `cells[d]` cells along axis d covering [lower_d, upper_d], each axis uniform or graded
// symmetrically about its middle with `stretching[d]` (graded_faces(): sizes grow by the
// factor r per cell from the middle outwards, r > 1 refines the centre, r < 1 both ends).
// Cells are numbered with x fastest.
//
// Ghost cells: two layers per face, no corners (a dimension-by-dimension stencil needs
// none), mirror images of the first two interior cells along the face normal (positions
// and widths), or periodic images. Their values come from
//   - the scene's boundary condition at a face on the global boundary: pelton::ghost_state
//     for the normal velocity component and rho, the tangential components copied (so a
//     wall is a free-slip wall),
//   - the other end of the block on a periodic axis (a block that reaches one face of a
//     periodic axis must span it; a block inside it is coupled on both sides),
//   - the coupling manager (set_ghost_values) at a face inside the global domain; until
//     set_ghost_values is first called those ghosts are transmissive (mirrored copies), so a
//     standalone region inside the domain behaves as an open pipe.
// coupled_ghost_positions() lists the coupled ghosts face by face (faces 2d lower, 2d + 1
// upper of axis d, in increasing face number, only the coupled ones); within a face, layer
// by layer in ascending coordinate along the normal (lower face: outer layer then inner;
// upper face: inner then outer), and within a layer the face's cells in transverse order
// (the other axes, lowest fastest: CartesianBlock::transverse_base). In 1D: ascending x,
// two per coupled face. set_ghost_values(rho (m), v (m * D, interleaved)) uses that order.
//
// State layout (structure of arrays): [rho (n) | rho v_0 (n) | ... | rho v_{D-1} (n)];
// in 1D [rho | rho u].
//
// Gravity (ctx.gravity, docs/theory.md §3.7, ADR 0009): well balanced by hydrostatic
// reconstruction. The density is reconstructed as q = (rho_c/rho0)^(gamma-1) (rho_c the
// centre value of the cell average), limited about each cell's hydrostatic profile of slope
// (gamma-1) g_d / c0^2; the momentum source is that profile's pressure difference across
// the cell; wall and transmissive ghosts extend it. Without gravity nothing changes.
#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/layer/cartesian_block.hpp"
#include "pelton/limiter.hpp"
#include "pelton/riemann.hpp"

namespace pelton::fv {

using layer::graded_faces;

struct FvConfig {
  std::array<std::size_t, 3> cells{100, 1, 1};  ///< per axis (entries beyond the dimension ignored)
  std::optional<Box> region;                    ///< default: the whole global domain
  std::array<Real, 3> stretching{1.0, 1.0, 1.0};
  Limiter limiter = Limiter::minmod;
};

/// Cells per axis of a block over `region` with `cells_x` cells along x: along the other axes
/// round(L_d / dx) (at least 1) with dx = L_x / cells_x, so the spacing is L_d / count (as
/// the SPH lattice, plugins/solvers/sph_ale/sph_ale.hpp make_lattice).
[[nodiscard]] std::array<std::size_t, 3> block_cells(int dim, const Box& region, std::size_t cells_x);

class FvDomain final : public Domain, public MeshCoupling {
 public:
  /// ctx.dim must be 1, 2 or 3; the region must lie inside ctx.bounds and span every
  /// periodic axis whose faces it reaches (validated by the plugin's checker; violated
  /// preconditions throw std::invalid_argument here).
  FvDomain(const FvConfig& cfg, const Context& ctx, std::shared_ptr<const RiemannSolver> riemann);

  // Domain
  [[nodiscard]] std::string method() const override { return "fv"; }
  [[nodiscard]] std::size_t points() const override { return n_; }
  [[nodiscard]] std::span<Real> state() override { return state_; }
  void state_changed(Real t) override;
  [[nodiscard]] std::optional<Failure> rhs(Real t, std::span<Real> dudt) override;
  [[nodiscard]] Real stable_dt(Real cfl) const override;
  [[nodiscard]] Totals totals() const override;
  [[nodiscard]] std::array<ExactSum, 4> exact_totals() const override;
  [[nodiscard]] std::size_t state_blocks() const override { return static_cast<std::size_t>(dim_) + 1; }
  [[nodiscard]] std::vector<std::uint64_t> point_global_ids() const override;
  [[nodiscard]] Samples samples() const override;
  [[nodiscard]] Samples sample_range(std::size_t begin, std::size_t end) const override;
  [[nodiscard]] std::array<std::vector<Real>, 3> block_faces() const override;
  [[nodiscard]] std::optional<Failure> check() const override;
  [[nodiscard]] MeshCoupling* mesh_coupling() override { return this; }
  [[nodiscard]] std::vector<MemoryUse> memory() const override;

  // MeshCoupling
  [[nodiscard]] Box region() const override { return block_.region(); }
  [[nodiscard]] Box whole_region() const override { return block_.whole_region(); }
  [[nodiscard]] std::size_t count() const override { return n_; }
  [[nodiscard]] std::span<const Real> centres() const override;
  [[nodiscard]] std::span<const Real> volumes() const override { return block_.volumes(); }
  [[nodiscard]] std::span<const Real> lower_faces() const override;
  [[nodiscard]] std::span<const Real> upper_faces() const override;
  [[nodiscard]] std::span<const Real> densities() const override { return {state_.data(), n_}; }
  [[nodiscard]] std::span<const Real> velocities() const override;
  [[nodiscard]] std::span<const Real> coupled_ghost_positions() const override { return coupled_positions_; }
  void set_ghost_values(std::span<const Real> rho, std::span<const Real> v) override;

  [[nodiscard]] int dim() const { return dim_; }
  [[nodiscard]] const layer::CartesianBlock& block() const { return block_; }
  [[nodiscard]] Limiter limiter() const { return limiter_; }
  [[nodiscard]] const RiemannSolver& riemann() const { return *riemann_; }

 private:
  /// remote: a face of this rank's piece of a distributed block (a cut, or the end of a
  /// periodic axis the block is cut along); its ghosts are the cells of other ranks.
  enum class FaceKind { boundary, periodic, coupled, remote };
  struct Face {
    FaceKind kind = FaceKind::boundary;
    BoundarySpec spec;           ///< for FaceKind::boundary
    std::size_t coupled_at = 0;  ///< first index into the coupled ghost arrays
    std::size_t halo_at = 0;     ///< FaceKind::remote: first halo slot (layer 0, then layer 1)
  };
  /// A piece of an axis sweep: `width` neighbouring lines along the axis (1 along x, where a
  /// line is contiguous; up to 128 side by side along y and z, where the lines are), faces
  /// f0 .. f0 + faces - 1 of each, which update the cells f0 .. f0 + faces - 2 between them.
  struct Segment {
    std::size_t base = 0;    ///< cell of the first line with index 0 along the axis
    std::size_t t0 = 0;      ///< transverse index of the first line (for the ghost layers)
    std::size_t f0 = 0;      ///< first face along the axis
    std::size_t faces = 0;   ///< at least 2
    std::size_t width = 1;   ///< lines side by side
    std::size_t offset = 0;  ///< first face of the segment in its batch
  };
  /// The segments of one axis, grouped into batches (one Riemann call each). Fixed by the
  /// geometry: the same for any number of threads.
  struct Sweep {
    std::vector<Segment> segments;
    std::vector<std::size_t> batches;  ///< batch b: segments [batches[b], batches[b + 1])
  };
  /// Per-thread work arrays of a batch (no allocation in a step).
  struct Work {
    std::size_t ext_stride = 0, face_stride = 0, plane_stride = 0, dd_stride = 0;
    std::vector<Real> ext;            ///< (1 + D) rows of extended primitives (along x)
    std::vector<const Real*> planes;  ///< (1 + D) lists of planes (along y, z)
    std::vector<Real> dd;             ///< (1 + D) blocks of divided differences
    std::vector<Real> rl, rr;   ///< face densities
    std::vector<Real> vl, vr;   ///< D blocks of face velocities (component k at k * face_stride)
    std::vector<Real> s, fm, fp;
    std::size_t failed_batch = RiemannResult::none;
    Failure failure;
  };

  template <int D>
  void init_state(const Context& ctx);
  template <int D>
  void update_primitives();
  void fill_ghosts(Real t);
  template <int D>
  [[nodiscard]] std::optional<Failure> rhs_d(Real t, std::span<Real> dudt);
  template <int D, Limiter L>
  [[nodiscard]] std::optional<Failure> sweep(int axis, Real* dudt);
  template <int D, Limiter L, bool Line>
  void sweep_batch(int axis, std::size_t b, Work& w, Real* dudt) const;
  template <int D>
  void gather(int axis, const Segment& sg, Work& w) const;
  template <int D>
  void plane_pointers(int axis, const Segment& sg, Work& w) const;
  template <int D>
  void record_failure(int axis, std::size_t b, std::size_t local, Work& w) const;
  template <int D>
  [[nodiscard]] Real stable_dt_d(Real cfl) const;
  [[nodiscard]] Real sound_speed(Real rho) const;
  template <int D>
  [[nodiscard]] bool state_ok() const;
  void build_sweep(int axis);
  /// The halo plan of the remote faces (a distributed block, docs/adr/0012): slot n + s of
  /// halo_field_ takes the reconstructed variables of another rank's cell.
  void build_halo(const Context& ctx, const std::vector<layer::BlockPiece>& pieces);
  void exchange_halo();
  void build_interleaved() const;
  [[nodiscard]] Real* ghost(int face, int var, std::size_t layer) {
    return ghosts_[static_cast<std::size_t>(face)].data() + (static_cast<std::size_t>(var) * 2 + layer) * ghost_m(face);
  }
  [[nodiscard]] const Real* ghost(int face, int var, std::size_t layer) const {
    return ghosts_[static_cast<std::size_t>(face)].data() + (static_cast<std::size_t>(var) * 2 + layer) * ghost_m(face);
  }
  [[nodiscard]] std::size_t ghost_m(int face) const { return block_.face_cells(face / 2); }
  /// Primitive v: 0 = rho (the conserved density itself), 1 + k = v_k.
  [[nodiscard]] const Real* prim(int v) const {
    return v == 0 ? state_.data() : prim_.data() + static_cast<std::size_t>(v - 1) * n_;
  }
  /// Reconstructed variable v (docs/theory.md §3.7): the primitives, except that with
  /// gravity the density is reconstructed as q = (rho_c / rho0)^(gamma - 1), linear in the
  /// hydrostatic profile (rho_c: the centre value of the cell's average).
  [[nodiscard]] const Real* rec(int v) const { return v == 0 && gravity_ ? q_.data() : prim(v); }
  /// q_ from the cell averages (docs/theory.md §3.7, eq. 3.7c).
  void update_q();
  [[nodiscard]] Real q_of(Real rho) const { return Tait::power(rho / eos_.rho0, eos_.gamma - 1.0); }
  /// rho0 q^(1/(gamma-1)); 0 for q <= 0 (beyond the tension limit: the Riemann solver reports vacuum).
  [[nodiscard]] Real rho_of_q(Real q) const { return q > 0 ? eos_.rho0 * std::pow(q, inv_gm1_) : 0.0; }

  int dim_;
  std::size_t n_;
  Tait eos_;
  Limiter limiter_;
  std::shared_ptr<const RiemannSolver> riemann_;
  std::array<Face, 6> faces_{};
  // Gravity (docs/theory.md §3.7): g per axis, the hydrostatic slope of q per axis
  // mq_d = (gamma - 1) g_d / c0^2, and q per cell (rebuilt by every rhs; empty without gravity).
  std::array<Real, 3> g_{0, 0, 0};
  std::array<Real, 3> mq_{0, 0, 0};
  bool gravity_ = false;
  Real inv_gm1_ = 1.0;
  std::vector<Real> q_;
  std::vector<layer::BlockPiece> pieces_;  ///< every rank's piece (empty: one rank); before block_, which sets it
  layer::CartesianBlock block_;

  // Per axis, over the extended index (2 ghosts, the cells, 2 ghosts).
  std::array<std::vector<Real>, 3> half_;  ///< half widths, cells + 4
  std::array<std::vector<Real>, 3> dinv_;  ///< 1 / (x_{e+1} - x_e), cells + 3
  std::array<Sweep, 3> sweeps_;
  std::vector<Work> work_;  ///< one per thread

  std::vector<Real> state_;  ///< (1 + D) n conserved
  std::vector<Real> prim_;   ///< D n primitive velocities v_0, .., v_{D-1} (rho: the first block of state_)
  std::vector<Real> vint_;   ///< n * D interleaved velocities (D > 1; in 1D the v_0 block)
  /// Per face 2d + side: (1 + D) variables x 2 layers x face_cells(d), variable-major.
  std::array<std::vector<Real>, 6> ghosts_;

  // Distributed block (docs/adr/0012): the communicator, the halo plan of the remote faces,
  // the field it moves ((n + slots) x (1 + D) values, interleaved per cell) and the cells
  // other ranks ask for (packed before each exchange).
  std::shared_ptr<Communicator> comm_;
  HaloPlan halo_;
  std::vector<Real> halo_field_;
  std::vector<std::uint32_t> halo_sent_;
  bool remote_ = false;

  std::vector<Real> coupled_positions_;  ///< m * D
  std::vector<Real> coupled_rho_;        ///< m
  std::vector<Real> coupled_v_;          ///< m * D
  bool coupled_set_ = false;

  // Interleaved cell geometry for the coupling (D > 1), built on first use (the coupling
  // manager asks for it; a standalone run never does).
  mutable std::once_flag interleaved_once_;
  mutable std::vector<Real> centres_i_, lower_i_, upper_i_;
};

}  // namespace pelton::fv
