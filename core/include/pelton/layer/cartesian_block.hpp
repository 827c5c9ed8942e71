#pragma once
// A Cartesian mesh block: the cell layer of the core (docs/adr/0008-core-point-and-mesh-layer.md)
// that finite-volume solvers discretise on, and that a distributed run will later cut
// into one block per rank.
//
// A block is a box (inside the global domain) with cells(d) cells along each axis d < dim.
// Each axis is uniform or graded symmetrically about its middle (graded_faces(), per axis:
// docs/theory.md §3.2). Everything is structure of arrays:
//
//   per axis d      faces(d)            cells(d) + 1 face coordinates, ascending
//                   centres(d)          cells(d) face midpoints
//                   widths(d)           cells(d) face differences (and their inverses)
//                   extended_centres(d) cells(d) + 4: two ghost layers below, the cells,
//                   extended_widths(d)  two ghost layers above (extended index e = i + 2)
//   per cell        volumes()           n = prod cells(d), the products of the widths
//
// Cells are numbered linearly with x fastest: l = i_0 + cells(0) (i_1 + cells(1) i_2), so a
// step along axis d is stride(d) = prod_{k<d} cells(k). A serial block owns all its cells,
// [owned_begin(), owned_end()) = [0, n), and a cell's global id is its linear index.
//
// Ghost (halo) layers: ghost_layers = 2 per face, no corner ghosts (a dimension-by-dimension
// stencil never needs them). Face 2d is the lower face of axis d, 2d + 1 the upper one, as
// in pelton/boundary.hpp. A face normal to d has face_cells(d) = n / cells(d) cells, taken
// in transverse order t: the other axes in increasing order, the lowest one fastest;
// transverse_base(d, t) is the cell of t with i_d = 0. Layer k = 0 is adjacent to the face.
// Along d the ghost cells are the mirror images of the first two interior cells across the
// face (positions and widths; a block of one cell mirrors a virtual copy of it for layer 1),
// or, on a periodic axis, the periodic images of the cells at the other end.
// ghost_source() says which interior cell along d a ghost layer takes its values from.
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "pelton/types.hpp"

namespace pelton::layer {

/// Cell faces x_0 = lower < ... < x_cells = upper of an axis graded symmetrically about its
/// middle (docs/theory.md §3.2): cell sizes grow by `stretching` per cell from the middle
/// outwards (1 = uniform, > 1 refines the centre, < 1 both ends); with an even count the two
/// middle cells are equal. Faces are accumulated outwards from the middle, so the mesh is
/// its own mirror image. Throws std::invalid_argument for cells = 0, lower >= upper or
/// stretching <= 0.
[[nodiscard]] std::vector<Real> graded_faces(std::size_t cells, Real lower, Real upper, Real stretching);

/// What a block is made of. Entries beyond `dim` are ignored.
struct BlockSpec {
  int dim = 1;
  Box region;                                 ///< lower < upper on every axis
  std::array<std::size_t, 3> cells{1, 1, 1};  ///< at least 1 per axis
  std::array<Real, 3> stretching{1, 1, 1};    ///< graded_faces() per axis
  std::array<bool, 3> periodic{false, false, false};  ///< ghost images periodic instead of mirrored
  /// The piece of that block this one holds (a distributed run, docs/adr/0012): cells
  /// [first[d], first[d] + count[d]) along axis d; count 0 = the whole axis. The piece
  /// has the block's faces, and its ghost layers at a cut are the neighbouring cells.
  std::array<std::size_t, 3> first{0, 0, 0};
  std::array<std::size_t, 3> count{0, 0, 0};
};

/// One rank's piece of a block's cells: [first[d], first[d] + count[d]) per axis.
struct BlockPiece {
  std::array<std::size_t, 3> first{0, 0, 0};
  std::array<std::size_t, 3> count{1, 1, 1};
  [[nodiscard]] bool contains(const std::array<std::size_t, 3>& i) const {
    for (std::size_t d = 0; d < 3; ++d)
      if (i[d] < first[d] || i[d] >= first[d] + count[d]) return false;
    return true;
  }
  /// The piece's own linear index (x fastest) of the block's cell i, which it contains.
  [[nodiscard]] std::size_t local_index(const std::array<std::size_t, 3>& i) const {
    return (i[0] - first[0]) + count[0] * ((i[1] - first[1]) + count[1] * (i[2] - first[2]));
  }
};

/// The cells of a block (cells[d] along each axis d < dim) cut into `parts` boxes by
/// recursive bisection: the part count is halved (the larger half first), the axis with
/// the most cells is cut in proportion, and so on. Deterministic, the same on every rank.
/// A cut leaves at least 2 cells on each side (a ghost layer's second cell must be on the
/// same rank as its first: boundary images mirror two cells). Throws
/// std::invalid_argument when the block has too few cells for `parts` pieces.
[[nodiscard]] std::vector<BlockPiece> bisect_cells(const std::array<std::size_t, 3>& cells, int dim, int parts);

class CartesianBlock {
 public:
  static constexpr std::size_t ghost_layers = 2;

  /// Throws std::invalid_argument for a dimension outside 1..3, an axis without cells or of
  /// zero length, or a grading that leaves a cell of zero size.
  explicit CartesianBlock(const BlockSpec& spec);

  [[nodiscard]] int dim() const { return dim_; }
  [[nodiscard]] std::size_t size() const { return n_; }  ///< cells in the block
  [[nodiscard]] const Box& region() const { return region_; }
  /// The whole block's region (a piece's region() is its own part of it).
  [[nodiscard]] const Box& whole_region() const { return whole_region_; }
  [[nodiscard]] std::size_t cells(int d) const { return cells_[ax(d)]; }
  [[nodiscard]] std::size_t stride(int d) const { return stride_[ax(d)]; }
  [[nodiscard]] bool periodic(int d) const { return periodic_[ax(d)]; }
  /// Cells of a face normal to axis d (n / cells(d)).
  [[nodiscard]] std::size_t face_cells(int d) const { return n_ / cells_[ax(d)]; }

  // Ownership and global numbering: every cell of the block (or piece) is owned; a cell's
  // global id is its linear index in the whole block (the piece's: its own index).
  [[nodiscard]] std::size_t owned_begin() const { return 0; }
  [[nodiscard]] std::size_t owned_end() const { return n_; }
  [[nodiscard]] std::size_t global_id(std::size_t l) const {
    if (!piece_) return l;
    const auto i = multi_index(l);
    return (i[0] + first_[0]) + global_cells_[0] * ((i[1] + first_[1]) + global_cells_[1] * (i[2] + first_[2]));
  }
  /// A piece of a larger block (BlockSpec::count): the whole block's cells along d, and the
  /// first of them this piece holds.
  [[nodiscard]] bool is_piece() const { return piece_; }
  [[nodiscard]] std::size_t global_cells(int d) const { return global_cells_[ax(d)]; }
  [[nodiscard]] std::size_t first(int d) const { return first_[ax(d)]; }
  /// Smallest cell width along d of the whole block (a piece's own: min_width(d)).
  [[nodiscard]] Real global_min_width(int d) const { return axis_[ax(d)].global_min_width; }

  // Per axis.
  [[nodiscard]] std::span<const Real> faces(int d) const { return axis_[ax(d)].faces; }
  [[nodiscard]] std::span<const Real> centres(int d) const { return axis_[ax(d)].centres; }
  [[nodiscard]] std::span<const Real> widths(int d) const { return axis_[ax(d)].widths; }
  [[nodiscard]] std::span<const Real> inverse_widths(int d) const { return axis_[ax(d)].inverse_widths; }
  [[nodiscard]] Real min_width(int d) const { return axis_[ax(d)].min_width; }
  /// Centres and widths of ghost layers 1, 0, the cells, ghost layers 0, 1 (cells(d) + 4).
  [[nodiscard]] std::span<const Real> extended_centres(int d) const { return axis_[ax(d)].ext_centres; }
  [[nodiscard]] std::span<const Real> extended_widths(int d) const { return axis_[ax(d)].ext_widths; }
  /// Smallest cell width over all axes.
  [[nodiscard]] Real min_width() const;

  // Per cell.
  [[nodiscard]] std::span<const Real> volumes() const { return volumes_; }

  // Indexing.
  [[nodiscard]] std::size_t index(std::size_t i0, std::size_t i1 = 0, std::size_t i2 = 0) const {
    return i0 + cells_[0] * (i1 + cells_[1] * i2);
  }
  [[nodiscard]] std::array<std::size_t, 3> multi_index(std::size_t l) const {
    return {l % cells_[0], (l / cells_[0]) % cells_[1], l / (cells_[0] * cells_[1])};
  }
  /// The cell with i_d = 0 of transverse index t of a face normal to d.
  [[nodiscard]] std::size_t transverse_base(int d, std::size_t t) const {
    const std::size_t inner = stride_[ax(d)];
    return (t / inner) * inner * cells_[ax(d)] + t % inner;
  }
  /// Index along axis d of the interior cell whose values ghost layer k of side (0 lower,
  /// 1 upper) takes: the periodic image's cell, or the mirrored cell (the last one for
  /// layer 1 of a one-cell block).
  [[nodiscard]] std::size_t ghost_source(int d, int side, std::size_t k) const;

  // Interleaved per cell (dim entries each), for interfaces that want points.
  [[nodiscard]] std::vector<Real> interleaved_centres() const;
  /// Lower and upper corners of every cell.
  void interleaved_extents(std::vector<Real>& lower, std::vector<Real>& upper) const;
  /// Centre of ghost layer k of face (d, side) at transverse index t (dim entries).
  void ghost_centre(int d, int side, std::size_t k, std::size_t t, Real* x) const;

  /// Bytes held (capacities).
  [[nodiscard]] std::size_t bytes() const;

 private:
  struct Axis {
    std::vector<Real> faces, centres, widths, inverse_widths, ext_centres, ext_widths;
    Real min_width = 0;
    Real global_min_width = 0;
  };
  static std::size_t ax(int d) { return static_cast<std::size_t>(d); }

  int dim_ = 1;
  std::size_t n_ = 0;
  Box region_;
  Box whole_region_;
  std::array<std::size_t, 3> cells_{1, 1, 1};
  std::array<std::size_t, 3> stride_{1, 1, 1};
  std::array<bool, 3> periodic_{false, false, false};
  bool piece_ = false;
  std::array<std::size_t, 3> global_cells_{1, 1, 1};
  std::array<std::size_t, 3> first_{0, 0, 0};
  std::array<Axis, 3> axis_;
  std::vector<Real> volumes_;
};

}  // namespace pelton::layer
