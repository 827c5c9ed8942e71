// Geometry of particles cut by FV cells (docs/theory.md §7.2, paper eqs 8-9), on overlaps checked by hand.
#include "pelton/overlap.hpp"

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <vector>

namespace {

using namespace pelton;
using overlap::CellBins;
using overlap::cut_particles;

struct Mesh1 {
  std::vector<Real> lo, hi;
};
Mesh1 uniform_cells(Real a, Real b, int n) {
  Mesh1 m;
  const Real dx = (b - a) / n;
  for (int l = 0; l < n; ++l) {
    m.lo.push_back(a + l * dx);
    m.hi.push_back(l + 1 == n ? b : a + (l + 1) * dx);
  }
  return m;
}

overlap::CutResult cut1(const std::vector<Real>& x, const std::vector<Real>& w, const Mesh1& m) {
  const CellBins<1> bins(m.lo.size(), m.lo.data(), m.hi.data());
  return cut_particles<1>(x.size(), x.data(), w.data(), {&bins});
}

// Ten particles of width 0.1 tiling [0, 1]; cells on [0.42, 0.58] cut the particles at
// 0.45 (box [0.4, 0.5]) and 0.55 (box [0.5, 0.6]) and cover nothing else of them.
TEST(Overlap, PartialCutsAtBothEndsOfTheRegionLeaveTheOuterRemainder) {
  std::vector<Real> x, w(10, 0.1);
  for (int i = 0; i < 10; ++i) x.push_back(0.05 + 0.1 * i);
  const auto r = cut1(x, w, uniform_cells(0.42, 0.58, 8));
  EXPECT_EQ(r.cut, 2u);
  EXPECT_EQ(r.covered, 0u);
  // Particle 4: remainder [0.40, 0.42]; particle 5: remainder [0.58, 0.60].
  EXPECT_NEAR(r.w_bar[4], 0.02, 1e-15);
  EXPECT_NEAR(r.x_bar[4], 0.41, 1e-14);
  EXPECT_NEAR(r.w_bar[5], 0.02, 1e-15);
  EXPECT_NEAR(r.x_bar[5], 0.59, 1e-14);
  EXPECT_NEAR(r.covered_volume[4], 0.08, 1e-15);
  for (int i : {0, 1, 2, 3, 6, 7, 8, 9}) {
    EXPECT_EQ(r.w_bar[i], 0.1) << i;
    EXPECT_EQ(r.x_bar[i], x[i]) << i;
  }
}

// Cells on [0.3, 0.7] exactly cover the particles at 0.35 ... 0.65; the particles at 0.25
// and 0.75 only touch the region and must stay whole.
TEST(Overlap, FullyCoveredParticlesGetZeroWeightAndTouchingOnesNone) {
  std::vector<Real> x, w(10, 0.1);
  for (int i = 0; i < 10; ++i) x.push_back(0.05 + 0.1 * i);
  const auto r = cut1(x, w, uniform_cells(0.3, 0.7, 20));
  EXPECT_EQ(r.covered, 4u);
  EXPECT_EQ(r.cut, 0u);
  for (int i : {3, 4, 5, 6}) EXPECT_EQ(r.w_bar[i], 0.0) << i;
  for (int i : {2, 7}) {
    EXPECT_EQ(r.w_bar[i], 0.1) << i;
    EXPECT_EQ(r.covered_volume[i], 0.0) << i;
  }
}

// One particle [0.45, 0.55] over ten cells of width 0.013 on [0.47, 0.60]: the cut ends
// inside a cell; covered [0.47, 0.55], remainder [0.45, 0.47].
TEST(Overlap, ParticleWiderThanSeveralCellsKeepsTheUncoveredSlice) {
  const auto r = cut1({0.5}, {0.1}, uniform_cells(0.47, 0.60, 10));
  EXPECT_EQ(r.cut, 1u);
  EXPECT_NEAR(r.covered_volume[0], 0.08, 1e-15);
  EXPECT_NEAR(r.w_bar[0], 0.02, 1e-15);
  EXPECT_NEAR(r.x_bar[0], 0.46, 1e-13);
  // The region inside the particle, symmetric: the remainder's barycentre stays at x.
  const auto s = cut1({0.5}, {0.1}, uniform_cells(0.47, 0.53, 6));
  EXPECT_NEAR(s.w_bar[0], 0.04, 1e-15);
  EXPECT_NEAR(s.x_bar[0], 0.5, 1e-14);
}

// Several meshes cutting the same particle from both sides add up.
TEST(Overlap, TwoMeshesCutOneParticleFromBothSides) {
  const Mesh1 a = uniform_cells(0.3, 0.47, 5), b = uniform_cells(0.52, 0.8, 7);
  const CellBins<1> ba(a.lo.size(), a.lo.data(), a.hi.data());
  const CellBins<1> bb(b.lo.size(), b.lo.data(), b.hi.data());
  const std::vector<Real> x{0.5}, w{0.1};
  const auto r = cut_particles<1>(1, x.data(), w.data(), {&ba, &bb});
  EXPECT_NEAR(r.w_bar[0], 0.05, 1e-15);   // remainder [0.47, 0.52]
  EXPECT_NEAR(r.x_bar[0], 0.495, 1e-14);
}

// 2D: particle of area 0.01 (side 0.1) at (0.5, 0.5), one cell [0.45,0.6] x [0.3,0.52]:
// covered [0.45,0.55] x [0.45,0.52] (area 0.007), remainder [0.45,0.55] x [0.52,0.55].
TEST(Overlap, TwoDimensionalCutUsesTheSquareOfSideSqrtW) {
  const std::vector<Real> lo{0.45, 0.3}, hi{0.6, 0.52}, x{0.5, 0.5}, w{0.01};
  const CellBins<2> bins(1, lo.data(), hi.data());
  const auto r = cut_particles<2>(1, x.data(), w.data(), {&bins});
  EXPECT_NEAR(r.covered_volume[0], 0.007, 1e-15);
  EXPECT_NEAR(r.w_bar[0], 0.003, 1e-15);
  EXPECT_NEAR(r.x_bar[0], 0.5, 1e-14);
  EXPECT_NEAR(r.x_bar[1], 0.535, 1e-13);
}

// 3D: cube of side 0.1 at the origin, cell covering its half z > 0.
TEST(Overlap, ThreeDimensionalHalfCoveredCube) {
  const std::vector<Real> lo{-1, -1, 0}, hi{1, 1, 1}, x{0, 0, 0}, w{1e-3};
  const CellBins<3> bins(1, lo.data(), hi.data());
  const auto r = cut_particles<3>(1, x.data(), w.data(), {&bins});
  EXPECT_NEAR(r.w_bar[0], 5e-4, 1e-17);
  EXPECT_NEAR(r.x_bar[2], -0.025, 1e-15);
  EXPECT_NEAR(r.x_bar[0], 0.0, 1e-15);
}

// Particles on the initial lattice tile the box, so the uncovered parts and the cells of a
// block that ends inside the particles (faces, edges and corners not on the lattice)
// partition it: volumes and first moments add up to the box's to round-off, in 2D and 3D.
template <int D>
void expect_partition(int particles, int cells, const std::array<Real, 3>& lo, const std::array<Real, 3>& hi) {
  const Real dx = 1.0 / particles;
  std::vector<Real> x, w;
  std::array<int, 3> idx{0, 0, 0};
  const int np = D == 2 ? particles * particles : particles * particles * particles;
  for (int p = 0; p < np; ++p) {
    int q = p;
    for (int d = 0; d < D; ++d) idx[d] = q % particles, q /= particles;
    for (int d = 0; d < D; ++d) x.push_back((idx[d] + 0.5) * dx);
    w.push_back(D == 2 ? dx * dx : dx * dx * dx);
  }
  std::vector<Real> clo, chi, centre;
  Real cell_volume = 0;
  std::array<Real, 3> cell_moment{0, 0, 0};
  const int nc = D == 2 ? cells * cells : cells * cells * cells;
  for (int l = 0; l < nc; ++l) {
    int q = l;
    Real v = 1;
    std::array<Real, 3> c{};
    for (int d = 0; d < D; ++d) {
      const int i = q % cells;
      q /= cells;
      const Real h = (hi[d] - lo[d]) / cells;
      clo.push_back(lo[d] + i * h);
      chi.push_back(i + 1 == cells ? hi[d] : lo[d] + (i + 1) * h);
      v *= chi.back() - clo.back();
      c[d] = 0.5 * (clo.back() + chi.back());
    }
    cell_volume += v;
    for (int d = 0; d < D; ++d) cell_moment[d] += v * c[d];
  }
  const CellBins<D> bins(static_cast<std::size_t>(nc), clo.data(), chi.data());
  const auto r = cut_particles<D>(w.size(), x.data(), w.data(), {&bins});
  Real uncovered = 0;
  std::array<Real, 3> moment{0, 0, 0};
  for (std::size_t i = 0; i < w.size(); ++i) {
    const Real wb = r.w_bar.empty() ? w[i] : r.w_bar[i];
    uncovered += wb;
    for (int d = 0; d < D; ++d) moment[d] += wb * (r.x_bar.empty() || wb == 0 ? x[i * D + d] : r.x_bar[i * D + d]);
  }
  EXPECT_NEAR(uncovered + cell_volume, 1.0, 1e-13) << D << "D";
  for (int d = 0; d < D; ++d) EXPECT_NEAR(moment[d] + cell_moment[d], 0.5, 1e-13) << D << "D axis " << d;
}

TEST(Overlap, UncoveredPartsAndABlockEndingInsideTheParticlesPartitionTheBoxIn2DAnd3D) {
  expect_partition<2>(40, 13, {0.231, 0.372, 0}, {0.713, 0.884, 0});
  expect_partition<3>(16, 7, {0.231, 0.372, 0.117}, {0.713, 0.884, 0.659});
}

// The bin index must find exactly the cells a brute-force scan finds, on a strongly
// non-uniform mesh (cell widths varying by 50x) and boxes of every size.
TEST(Overlap, CellBinsFindTheSameIntersectionsAsBruteForce) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<Real> u(0, 1);
  Mesh1 m;
  Real xf = 0.2;
  while (xf < 0.8) {
    const Real dx = 0.001 + 0.05 * u(gen) * u(gen);
    m.lo.push_back(xf);
    m.hi.push_back(xf + dx);
    xf += dx;
  }
  const CellBins<1> bins(m.lo.size(), m.lo.data(), m.hi.data());
  for (int k = 0; k < 2000; ++k) {
    overlap::AaBox<1> q;
    const Real c = u(gen), half = 0.2 * u(gen) * u(gen);
    q.lo[0] = c - half;
    q.hi[0] = c + half;
    Real brute = 0, binned = 0;
    std::size_t nb = 0, nbin = 0;
    for (std::size_t l = 0; l < m.lo.size(); ++l) {
      const overlap::AaBox<1> cell{Vec<1>(m.lo[l]), Vec<1>(m.hi[l])};
      const Real v = overlap::intersection<1>(q, cell);
      if (v > 0) brute += v, ++nb;
    }
    bins.for_each_intersecting(q, [&](std::size_t, Real v, const Vec<1>&) { binned += v, ++nbin; });
    ASSERT_EQ(nb, nbin) << "query " << k;
    ASSERT_NEAR(brute, binned, 1e-15);
  }
}

}  // namespace
