// Pieces of a Cartesian block (a distributed run's share, docs/adr/0012-distributed-runs.md):
// the bisection covers every cell once with boxes at least 2 cells thick along cut axes,
// and a piece's geometry is the whole block's, sliced: the same faces, and at a cut the
// neighbouring cells as ghost layers, to the bit.
#include <gtest/gtest.h>

#include <set>

#include "pelton/layer/cartesian_block.hpp"

namespace {

using pelton::Real;
using pelton::layer::BlockPiece;
using pelton::layer::BlockSpec;
using pelton::layer::CartesianBlock;

TEST(BlockBisection, PiecesCoverEveryCellOnceAndKeepTwoCellsAlongCutAxes) {
  const std::array<std::size_t, 3> cells{13, 7, 5};
  for (int parts = 1; parts <= 9; ++parts) {
    const auto pieces = pelton::layer::bisect_cells(cells, 3, parts);
    ASSERT_EQ(pieces.size(), static_cast<std::size_t>(parts));
    std::vector<int> owner(13 * 7 * 5, -1);
    for (std::size_t r = 0; r < pieces.size(); ++r) {
      const BlockPiece& p = pieces[r];
      for (std::size_t d = 0; d < 3; ++d) {
        EXPECT_LE(p.first[d] + p.count[d], cells[d]);
        if (p.count[d] != cells[d]) {
          EXPECT_GE(p.count[d], 2u) << parts << " parts, axis " << d;
        }
      }
      for (std::size_t k = p.first[2]; k < p.first[2] + p.count[2]; ++k)
        for (std::size_t j = p.first[1]; j < p.first[1] + p.count[1]; ++j)
          for (std::size_t i = p.first[0]; i < p.first[0] + p.count[0]; ++i) {
            int& o = owner[i + 13 * (j + 7 * k)];
            EXPECT_EQ(o, -1) << "cell held twice";
            o = static_cast<int>(r);
          }
    }
    for (int o : owner) EXPECT_GE(o, 0) << "a cell no piece holds, " << parts << " parts";
  }
  // The same pieces on every call: every rank computes them alike.
  const auto a = pelton::layer::bisect_cells(cells, 3, 6), b = pelton::layer::bisect_cells(cells, 3, 6);
  for (std::size_t r = 0; r < a.size(); ++r) {
    EXPECT_EQ(a[r].first, b[r].first);
    EXPECT_EQ(a[r].count, b[r].count);
  }
}

TEST(BlockBisection, TooFewCellsForThePartsIsRefused) {
  EXPECT_THROW((void)pelton::layer::bisect_cells({7, 1, 1}, 1, 4), std::invalid_argument);  // 4 | 3 -> 3 cannot split
  EXPECT_NO_THROW((void)pelton::layer::bisect_cells({8, 1, 1}, 1, 4));
  EXPECT_THROW((void)pelton::layer::bisect_cells({3, 3, 1}, 2, 2), std::invalid_argument);
}

TEST(BlockPieceGeometry, IsTheWholeBlocksGeometrySlicedWithNeighboursAsGhostsAtCuts) {
  BlockSpec whole;
  whole.dim = 2;
  whole.region.lower = {0.0, -1.0, 0.0};
  whole.region.upper = {3.0, 1.0, 0.0};
  whole.cells = {12, 9, 1};
  whole.stretching = {0.93, 1.07, 1.0};  // x: the smallest cells at both ends, outside the piece
  whole.periodic = {false, true, false};
  const CartesianBlock g(whole);
  BlockSpec spec = whole;
  spec.first = {4, 0, 0};
  spec.count = {5, 3, 0};  // x: cells 4..8 (cuts on both sides); y: 0..2 of the periodic axis
  const CartesianBlock p(spec);
  EXPECT_TRUE(p.is_piece());
  EXPECT_EQ(p.size(), 15u);
  EXPECT_EQ(p.cells(0), 5u);
  EXPECT_EQ(p.global_cells(1), 9u);
  for (int d = 0; d < 2; ++d) {
    const std::size_t f0 = spec.first[static_cast<std::size_t>(d)];
    for (std::size_t i = 0; i <= p.cells(d); ++i) EXPECT_EQ(p.faces(d)[i], g.faces(d)[f0 + i]);
    // Extended index e of the piece is f0 + e of the block: the neighbours at a cut, the
    // block's own ghost images at its ends.
    for (std::size_t e = 0; e < p.cells(d) + 4; ++e) {
      EXPECT_EQ(p.extended_centres(d)[e], g.extended_centres(d)[f0 + e]) << "axis " << d << ", e " << e;
      EXPECT_EQ(p.extended_widths(d)[e], g.extended_widths(d)[f0 + e]);
    }
  }
  EXPECT_EQ(p.region().lower[0], g.faces(0)[4]);
  EXPECT_EQ(p.region().upper[0], g.faces(0)[9]);
  EXPECT_EQ(p.global_min_width(0), g.min_width(0));
  EXPECT_GT(p.min_width(0), g.min_width(0));  // the piece's own cells are larger than the block's smallest
  // Global ids: the whole block's linear index.
  for (std::size_t l = 0; l < p.size(); ++l) {
    const auto i = p.multi_index(l);
    EXPECT_EQ(p.global_id(l), g.index(i[0] + 4, i[1]));
    EXPECT_EQ(p.volumes()[l], g.volumes()[g.index(i[0] + 4, i[1])]);
  }
  // A piece beyond the block is refused.
  spec.first = {10, 0, 0};
  EXPECT_THROW(CartesianBlock{spec}, std::invalid_argument);
}

}  // namespace
