// The FV solver on 2D and 3D Cartesian blocks, driven directly (FvDomain + pelton::Integrator)
// with the test-local Rusanov flux: block geometry, free stream, conservation, the 1D limit
// bit for bit, symmetry, an oblique shock tube's convergence, thread independence, coupled
// ghosts and diagnostics in D > 1.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <numbers>

#include "fv_support.hpp"

namespace {

using fvtest::Real;
using pelton::BoundaryType;
using pelton::Limiter;
using pelton::RiemannState;
using pelton::TimeScheme;

constexpr RiemannState kLeft{1100.0, 0.0};
constexpr RiemannState kRight{1000.0, 0.0};

/// Scale of momentum for round-off statements: sum V rho (|v| + c).
Real momentum_scale(const pelton::Domain& d) {
  const auto s = d.samples();
  const auto eos = fvtest::water();
  const auto D = static_cast<std::size_t>(s.dim);
  Real m = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    Real speed = 0;
    for (std::size_t k = 0; k < D; ++k) speed += s.v[i * D + k] * s.v[i * D + k];
    m += s.weight[i] * s.rho[i] * (std::sqrt(speed) + eos.sound_speed(s.rho[i]));
  }
  return m;
}

// ---- block geometry ------------------------------------------------------------------------

TEST(FvBlockGeometry, AxesAreGradedFacesAndCellsAreNumberedXFastest) {
  pelton::layer::BlockSpec spec;
  spec.dim = 3;
  spec.region.lower = {0.0, -1.0, 2.0};
  spec.region.upper = {1.0, 1.0, 2.5};
  spec.cells = {5, 4, 3};
  spec.stretching = {1.1, 1.0, 0.9};
  spec.periodic = {false, true, false};
  const pelton::layer::CartesianBlock b(spec);
  ASSERT_EQ(b.size(), 60u);
  EXPECT_EQ(b.stride(0), 1u);
  EXPECT_EQ(b.stride(1), 5u);
  EXPECT_EQ(b.stride(2), 20u);
  EXPECT_EQ(b.face_cells(0), 12u);
  EXPECT_EQ(b.face_cells(1), 15u);
  EXPECT_EQ(b.face_cells(2), 20u);
  for (int d = 0; d < 3; ++d) {
    const auto a = static_cast<std::size_t>(d);
    const auto f = pelton::fv::graded_faces(spec.cells[a], spec.region.lower[a], spec.region.upper[a],
                                            spec.stretching[a]);
    ASSERT_EQ(b.faces(d).size(), f.size());
    for (std::size_t i = 0; i < f.size(); ++i) EXPECT_EQ(b.faces(d)[i], f[i]) << "axis " << d;
  }
  for (std::size_t l = 0; l < b.size(); ++l) {
    const auto i = b.multi_index(l);
    EXPECT_EQ(b.index(i[0], i[1], i[2]), l);
    EXPECT_EQ(b.volumes()[l], b.widths(0)[i[0]] * b.widths(1)[i[1]] * b.widths(2)[i[2]]);
    EXPECT_EQ(b.global_id(l), l);
  }
  EXPECT_EQ(b.owned_begin(), 0u);
  EXPECT_EQ(b.owned_end(), 60u);
  // Transverse order: the other axes, the lowest fastest.
  EXPECT_EQ(b.transverse_base(0, 7), b.index(0, 3, 1));
  EXPECT_EQ(b.transverse_base(1, 7), b.index(2, 0, 1));
  EXPECT_EQ(b.transverse_base(2, 7), b.index(2, 1, 0));
  // Ghost layers: mirrored along x (non-periodic), periodic images along y.
  const auto xe = b.extended_centres(0);
  EXPECT_NEAR(xe[1], 2 * 0.0 - b.centres(0)[0], 1e-15);
  EXPECT_NEAR(xe[0], 2 * 0.0 - b.centres(0)[1], 1e-15);
  EXPECT_NEAR(xe[7], 2 * 1.0 - b.centres(0)[4], 1e-15);
  EXPECT_NEAR(xe[8], 2 * 1.0 - b.centres(0)[3], 1e-15);
  EXPECT_EQ(b.ghost_source(0, 0, 1), 1u);
  EXPECT_EQ(b.ghost_source(0, 1, 0), 4u);
  const auto ye = b.extended_centres(1);
  EXPECT_NEAR(ye[1], b.centres(1)[3] - 2.0, 1e-15);
  EXPECT_NEAR(ye[6], b.centres(1)[0] + 2.0, 1e-15);
  EXPECT_EQ(b.ghost_source(1, 0, 0), 3u);
  EXPECT_EQ(b.ghost_source(1, 1, 1), 1u);
  std::array<Real, 3> x{};
  b.ghost_centre(2, 1, 1, 7, x.data());
  EXPECT_EQ(x[0], b.centres(0)[2]);
  EXPECT_EQ(x[1], b.centres(1)[1]);
  EXPECT_EQ(x[2], b.extended_centres(2)[3 + 3]);
  spec.dim = 4;
  EXPECT_THROW(pelton::layer::CartesianBlock{spec}, std::invalid_argument);
}

// ---- free stream -----------------------------------------------------------------------------

TEST(FvBlockFreeStream, UniformFlowStaysUniformToRoundOffIn2DAnd3D) {
  for (int dim : {2, 3}) {
    const Real u[3] = {80.0, 30.0, 20.0};
    auto init = [u](const Real*, Real& rho, Real* v) {
      rho = 1013.0;
      for (int d = 0; d < 3; ++d) v[d] = u[d];
    };
    for (const std::array<Real, 3> stretch : {std::array<Real, 3>{1.0, 1.0, 1.0}, {1.04, 0.97, 1.02}}) {
      for (auto lim : {Limiter::none, Limiter::minmod, Limiter::van_leer, Limiter::superbee}) {
        auto ctx = fvtest::box_context(dim, {0, 0, 0}, {1.0, 0.6, 0.4}, fvtest::all_faces(BoundaryType::periodic), init);
        const std::array<std::size_t, 3> cells = dim == 2 ? std::array<std::size_t, 3>{40, 24, 1}
                                                          : std::array<std::size_t, 3>{16, 12, 8};
        auto d = fvtest::make_block(cells, ctx, lim, stretch);
        pelton::Integrator integ(TimeScheme::ssp_rk3);
        Real t = 0;
        for (int s = 0; s < 200; ++s) {
          const Real dt = d->stable_dt(0.5);
          ASSERT_FALSE(fvtest::step(integ, *d, t, dt));
          t += dt;
        }
        const auto sm = d->samples();
        ASSERT_EQ(sm.dim, dim);
        for (std::size_t i = 0; i < sm.size(); ++i) {
          ASSERT_NEAR(sm.rho[i], 1013.0, 1e-12 * 1013.0) << dim << "D cell " << i;
          for (int k = 0; k < dim; ++k)
            ASSERT_NEAR(sm.v[i * static_cast<std::size_t>(dim) + static_cast<std::size_t>(k)], u[k], 1e-11 * 80.0)
                << dim << "D cell " << i << " component " << k;
        }
      }
    }
  }
}

TEST(FvBlockBoundary, WallsAreFreeSlip) {
  // Flow along walls at both x faces (periodic in y): a free-slip wall leaves it as it is.
  auto ctx = fvtest::box_context(2, {0, 0, 0}, {1.0, 0.5, 0},
                                 {BoundaryType::wall, BoundaryType::wall, BoundaryType::periodic,
                                  BoundaryType::periodic, BoundaryType::wall, BoundaryType::wall},
                                 [](const Real*, Real& rho, Real* v) {
                                   rho = 1000.0;
                                   v[0] = 0.0;
                                   v[1] = 50.0;
                                 });
  auto d = fvtest::make_block({20, 10, 1}, ctx);
  // The cell averages are the quadrature's (1000 and 50 to the last bit or so): compared
  // with themselves, bit for bit.
  const auto s0 = d->samples();
  const auto st = fvtest::run(*d, TimeScheme::ssp_rk2, 0.4, 1e-3);
  ASSERT_FALSE(st.failure);
  ASSERT_GT(st.steps, 100u);
  const auto s = d->samples();
  for (std::size_t i = 0; i < s.size(); ++i) {
    ASSERT_NEAR(s0.v[2 * i + 1], 50.0, 1e-13);
    ASSERT_EQ(s.rho[i], s0.rho[i]) << i;
    ASSERT_EQ(s.v[2 * i], 0.0) << i;
    ASSERT_EQ(s.v[2 * i + 1], s0.v[2 * i + 1]) << i;
  }
}

// ---- conservation ------------------------------------------------------------------------------

/// A non-trivial state: a pulse, a jump and a sheared flow crossing every face.
void rough_state(const Real* x, Real& rho, Real* v) {
  const Real tau = 2.0 * std::numbers::pi;
  const Real r2 = (x[0] - 0.3) * (x[0] - 0.3) + (x[1] - 0.4) * (x[1] - 0.4) + (x[2] - 0.2) * (x[2] - 0.2);
  rho = 1000.0 + 20.0 * std::exp(-60.0 * r2) + (x[0] > 0.7 ? 30.0 : 0.0);
  v[0] = 40.0 * std::sin(tau * x[0]) + 15.0 + 10.0 * std::cos(tau * x[1]);
  v[1] = 25.0 * std::cos(tau * x[1]) - 10.0 + 5.0 * std::sin(tau * x[0]);
  v[2] = 12.0 * std::sin(tau * x[2]) + 8.0 * std::cos(tau * x[0]);
}

std::string limiter_name(Limiter l) {
  switch (l) {
    case Limiter::none: return "None";
    case Limiter::minmod: return "Minmod";
    case Limiter::van_leer: return "VanLeer";
    case Limiter::superbee: return "Superbee";
    case Limiter::unlimited: return "Unlimited";
  }
  return "Unknown";
}

class FvBlockConservation : public ::testing::TestWithParam<std::tuple<int, Limiter>> {};

TEST_P(FvBlockConservation, MassAndMomentumToRoundOffInPeriodicBoxes) {
  const auto [dim, lim] = GetParam();
  auto ctx = fvtest::box_context(dim, {0, 0, 0}, {1.0, 0.8, 0.4}, fvtest::all_faces(BoundaryType::periodic), rough_state);
  const std::array<std::size_t, 3> cells = dim == 2 ? std::array<std::size_t, 3>{50, 40, 1}
                                                    : std::array<std::size_t, 3>{24, 20, 10};
  auto d = fvtest::make_block(cells, ctx, lim, {1.02, 0.98, 1.01});
  const auto p0 = d->totals();
  const Real pscale = momentum_scale(*d);
  const auto st = fvtest::run(*d, TimeScheme::ssp_rk2, 0.4, 1.2e-4);
  ASSERT_FALSE(st.failure) << st.failure->failure.what;
  ASSERT_GT(st.steps, 20u);
  const auto p1 = d->totals();
  EXPECT_LT(std::abs(p1.mass - p0.mass) / p0.mass, 1e-13);
  for (std::size_t k = 0; k < static_cast<std::size_t>(dim); ++k) {
    EXPECT_LT(std::abs(p1.momentum[k] - p0.momentum[k]) / pscale, 1e-13) << "axis " << k;
    EXPECT_GT(std::abs(p0.momentum[k]), 1e-3 * pscale) << "the test needs momentum along every axis";
  }
  std::printf("[ periodic %dD ] limiter %d: %zu steps, mass drift %.1e, momentum drift / scale %.1e %.1e %.1e\n", dim,
              static_cast<int>(lim), st.steps, (p1.mass - p0.mass) / p0.mass,
              (p1.momentum[0] - p0.momentum[0]) / pscale, (p1.momentum[1] - p0.momentum[1]) / pscale,
              (p1.momentum[2] - p0.momentum[2]) / pscale);
}

TEST_P(FvBlockConservation, MassToRoundOffAndMomentumStaysZeroInClosedWallBoxes) {
  const auto [dim, lim] = GetParam();
  // Point-symmetric data about the centre on a mirror-symmetric mesh: the wall forces cancel.
  auto init = [](const Real* x, Real& rho, Real* v) {
    const Real tau = 2.0 * std::numbers::pi;
    const Real y[3] = {x[0] - 0.5, x[1] - 0.3, x[2] - 0.2};
    rho = 1000.0 + 50.0 * std::exp(-100.0 * (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]));
    v[0] = 30.0 * std::sin(tau * y[0]) * std::cos(tau * y[1]);
    v[1] = 20.0 * std::sin(tau * y[1] / 0.6) * std::cos(tau * y[0]);
    v[2] = 10.0 * std::sin(tau * y[2] / 0.4);
  };
  auto ctx = fvtest::box_context(dim, {0, 0, 0}, {1.0, 0.6, 0.4}, fvtest::all_faces(BoundaryType::wall), init);
  const std::array<std::size_t, 3> cells = dim == 2 ? std::array<std::size_t, 3>{50, 30, 1}
                                                    : std::array<std::size_t, 3>{25, 15, 10};
  auto d = fvtest::make_block(cells, ctx, lim, {1.02, 0.97, 1.0});
  const Real m0 = d->totals().mass, pscale = momentum_scale(*d);
  // Long enough for the waves to hit the walls and come back.
  const auto st = fvtest::run(*d, TimeScheme::ssp_rk3, 0.4, 6e-4);
  ASSERT_FALSE(st.failure) << st.failure->failure.what;
  const auto t1 = d->totals();
  EXPECT_LT(std::abs(t1.mass - m0) / m0, 1e-13);
  Real worst = 0;
  for (std::size_t k = 0; k < static_cast<std::size_t>(dim); ++k) worst = std::max(worst, std::abs(t1.momentum[k]) / pscale);
  std::printf("[ walls %dD ] limiter %d: %zu steps, mass drift %.1e, max |momentum| / scale %.1e\n", dim,
              static_cast<int>(lim), st.steps, (t1.mass - m0) / m0, worst);
  EXPECT_LT(worst, lim == Limiter::superbee ? 2e-11 : 2e-13);
}

INSTANTIATE_TEST_SUITE_P(DimensionsAndLimiters, FvBlockConservation,
                         ::testing::Combine(::testing::Values(2, 3),
                                            ::testing::Values(Limiter::none, Limiter::minmod, Limiter::superbee)),
                         [](const auto& p) {
                           return std::to_string(std::get<0>(p.param)) + "D" + limiter_name(std::get<1>(p.param));
                         });

// ---- the 1D limit and symmetry ----------------------------------------------------------------

/// A strip [0, 1] x [0, 0.02] (200 x 4 cells) periodic across, transmissive along, with the
/// shock tube along x; `along_y` swaps the axes.
std::unique_ptr<pelton::fv::FvDomain> strip(bool along_y) {
  const int a = along_y ? 1 : 0;
  auto init = [a](const Real* x, Real& rho, Real* v) {
    rho = x[a] < 0.5 ? kLeft.rho : kRight.rho;
    v[0] = v[1] = 0.0;
  };
  std::array<BoundaryType, 6> faces = fvtest::all_faces(BoundaryType::periodic);
  faces[2 * static_cast<std::size_t>(a)] = faces[2 * static_cast<std::size_t>(a) + 1] = BoundaryType::transmissive;
  std::array<Real, 3> upper{0.02, 0.02, 0};
  upper[static_cast<std::size_t>(a)] = 1.0;
  std::array<std::size_t, 3> cells{4, 4, 1};
  cells[static_cast<std::size_t>(a)] = 200;
  return fvtest::make_block(cells, fvtest::box_context(2, {0, 0, 0}, upper, faces, init));
}

TEST(FvBlockShockTube, StripAlongXGivesThe1DResultRowByRowBitForBit) {
  auto one = fvtest::make_domain(200, fvtest::context(BoundaryType::transmissive, fvtest::riemann_initial(0.5, kLeft, kRight)));
  auto two = strip(false);
  const std::size_t n = 200, rows = 4;
  // The initial cell averages differ in the last bits (9 Gauss points per cell instead of 3):
  // measured, then the 1D averages are copied into every row.
  Real init_diff = 0;
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t i = 0; i < n; ++i) init_diff = std::max(init_diff, std::abs(two->state()[r * n + i] - one->state()[i]));
  std::printf("[ 1D limit ] largest difference of the initial averages: %.3g kg/m^3\n", init_diff);
  EXPECT_LT(init_diff, 1e-12 * kLeft.rho);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t i = 0; i < n; ++i) {
      two->state()[r * n + i] = one->state()[i];
      two->state()[2 * rows * n + r * n + i] = 0.0;
      two->state()[rows * n + r * n + i] = one->state()[n + i];
    }
  two->state_changed(0.0);
  pelton::Integrator i1(TimeScheme::ssp_rk2), i2(TimeScheme::ssp_rk2);
  Real t = 0;
  std::size_t steps = 0;
  while (t < 1e-4) {
    const Real dt = one->stable_dt(0.4);  // the 1D step for both: the 2D bound is smaller
    EXPECT_LT(two->stable_dt(0.4), dt);
    ASSERT_FALSE(fvtest::step(i1, *one, t, dt));
    ASSERT_FALSE(fvtest::step(i2, *two, t, dt));
    t += dt;
    ++steps;
  }
  ASSERT_GT(steps, 50u);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(two->state()[r * n + i], one->state()[i]) << "row " << r << " cell " << i;
      ASSERT_EQ(two->state()[rows * n + r * n + i], one->state()[n + i]) << "row " << r << " cell " << i;
      ASSERT_EQ(two->state()[2 * rows * n + r * n + i], 0.0) << "row " << r << " cell " << i;
    }
}

TEST(FvBlockShockTube, StripAlongYIsTheTransposeOfTheStripAlongX) {
  auto x = strip(false), y = strip(true);
  const std::size_t n = 200, m = 4, cells = n * m;
  pelton::Integrator ix(TimeScheme::ssp_rk2), iy(TimeScheme::ssp_rk2);
  Real t = 0;
  while (t < 1e-4) {
    const Real dt = x->stable_dt(0.4);
    ASSERT_EQ(y->stable_dt(0.4), dt);
    ASSERT_FALSE(fvtest::step(ix, *x, t, dt));
    ASSERT_FALSE(fvtest::step(iy, *y, t, dt));
    t += dt;
  }
  // Cell (i, j) of the x strip is cell (j, i) of the y strip; rho u there is rho v here.
  for (std::size_t j = 0; j < m; ++j)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t a = j * n + i, b = i * m + j;
      ASSERT_EQ(x->state()[a], y->state()[b]) << i << " " << j;
      ASSERT_EQ(x->state()[cells + a], y->state()[2 * cells + b]) << i << " " << j;
      ASSERT_EQ(x->state()[2 * cells + a], y->state()[cells + b]) << i << " " << j;
    }
  EXPECT_GT(std::abs(x->state()[cells + n / 2]), 1e3);  // it moved
}

// ---- oblique shock tube ------------------------------------------------------------------------

TEST(FvBlockShockTube, ObliqueTubeAt30DegreesConvergesAgainstTheExact1DSolution) {
  const Real angle = std::numbers::pi / 6.0;
  const Real nx = std::cos(angle), ny = std::sin(angle);
  const Real x0 = 0.5 * (nx + ny);  // the plane through the centre of [0, 1]^2
  const Real t_end = 1e-4;
  const auto exact = pelton::ExactRiemann::solve(fvtest::water(), kLeft, kRight);
  ASSERT_TRUE(exact);
  auto init = [=](const Real* x, Real& rho, Real* v) {
    rho = nx * x[0] + ny * x[1] < x0 ? kLeft.rho : kRight.rho;
    v[0] = v[1] = 0.0;
  };
  std::vector<Real> h, e, e1;
  for (std::size_t n : {50u, 100u, 200u, 400u}) {
    auto ctx = fvtest::box_context(2, {0, 0, 0}, {1, 1, 0}, fvtest::all_faces(BoundaryType::transmissive), init);
    auto d = fvtest::make_block({n, n, 1}, ctx);
    const auto st = fvtest::run(*d, TimeScheme::ssp_rk2, 0.4, t_end);
    ASSERT_FALSE(st.failure);
    // L1 over [0.25, 0.75]^2: what the transmissive faces send in (at most c t = 0.15 m
    // deep) does not reach it.
    const auto s = d->samples();
    Real err = 0, w = 0, vt = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Real px = s.x[2 * i], py = s.x[2 * i + 1];
      if (px < 0.25 || px > 0.75 || py < 0.25 || py > 0.75) continue;
      const Real xi = (nx * px + ny * py - x0) / t_end;
      err += s.weight[i] * std::abs(s.rho[i] - exact->sample(xi).rho);
      w += s.weight[i];
      // The velocity stays along the normal: its tangential part is an error too.
      vt = std::max(vt, std::abs(-ny * s.v[2 * i] + nx * s.v[2 * i + 1]));
    }
    err /= w;
    // The same tube in 1D with the same spacing, over the same stretch of the normal.
    auto one = fvtest::make_domain(n, fvtest::context(BoundaryType::transmissive, fvtest::riemann_initial(0.5, kLeft, kRight)));
    ASSERT_FALSE(fvtest::run(*one, TimeScheme::ssp_rk2, 0.4, t_end).failure);
    const auto s1 = one->samples();
    Real err1 = 0, w1 = 0;
    for (std::size_t i = 0; i < s1.size(); ++i) {
      if (std::abs(s1.x[i] - 0.5) > 0.25) continue;
      err1 += s1.weight[i] * std::abs(s1.rho[i] - exact->sample((s1.x[i] - 0.5) / t_end).rho);
      w1 += s1.weight[i];
    }
    err1 /= w1;
    std::printf("[ oblique 30 deg ] %3zu x %3zu cells  %4zu steps  L1(rho) %.4e  max |v_t| %.3g m/s  (1D, %3zu cells: "
                "%.4e)\n",
                n, n, st.steps, err, vt, n, err1);
    h.push_back(1.0 / static_cast<Real>(n));
    e.push_back(err);
    e1.push_back(err1);
  }
  const Real order = fvtest::observed_order(h, e);
  const Real fine = std::log2(e[2] / e[3]);
  std::printf("[ oblique 30 deg ] observed L1(rho) order: fit %.3f, finest pair %.3f (1D tube: fit %.3f, finest pair "
              "%.3f)\n",
              order, fine, fvtest::observed_order(h, e1), std::log2(e1[2] / e1[3]));
  EXPECT_GE(order, 0.7);
  EXPECT_LT(e[3], 0.5 * e[1]);
}

// ---- threads -------------------------------------------------------------------------------------

TEST(FvBlockThreads, ResultsDoNotDependOnTheThreadCount) {
  for (int dim : {2, 3}) {
    std::vector<std::vector<Real>> results;
    for (int threads : {1, 2, 3}) {
      const int before = omp_get_max_threads();
      omp_set_num_threads(threads);
      auto ctx = fvtest::box_context(dim, {0, 0, 0}, {1.0, 0.8, 0.4},
                                     {BoundaryType::wall, BoundaryType::transmissive, BoundaryType::periodic,
                                      BoundaryType::periodic, BoundaryType::wall, BoundaryType::wall},
                                     rough_state);
      const std::array<std::size_t, 3> cells = dim == 2 ? std::array<std::size_t, 3>{200, 120, 1}
                                                        : std::array<std::size_t, 3>{40, 32, 20};
      auto d = fvtest::make_block(cells, ctx, Limiter::van_leer, {1.01, 1.0, 0.99});
      ASSERT_GT(d->points(), 20000u) << "above the serial threshold";
      pelton::Integrator integ(TimeScheme::ssp_rk3);
      Real t = 0;
      for (int s = 0; s < 10; ++s) {
        const Real dt = d->stable_dt(0.4);
        ASSERT_FALSE(fvtest::step(integ, *d, t, dt));
        t += dt;
      }
      omp_set_num_threads(before);
      results.emplace_back(d->state().begin(), d->state().end());
    }
    for (std::size_t r = 1; r < results.size(); ++r) {
      ASSERT_EQ(results[r].size(), results[0].size());
      std::size_t differ = 0;
      for (std::size_t i = 0; i < results[0].size(); ++i) differ += results[r][i] != results[0][i];
      EXPECT_EQ(differ, 0u) << dim << "D, " << r + 1 << " threads against 1";
    }
  }
}

// ---- coupled ghosts ----------------------------------------------------------------------------

TEST(FvBlockCoupling, GhostPositionsFollowTheDocumentedOrderAndDriveTheFluxes) {
  const Real slope = 40.0;
  auto rho_lin = [slope](Real x) { return 1000.0 + slope * (x - 0.25); };
  auto ctx = fvtest::box_context(2, {0, 0, 0}, {1.0, 0.5, 0},
                                 {BoundaryType::wall, BoundaryType::wall, BoundaryType::periodic,
                                  BoundaryType::periodic, BoundaryType::wall, BoundaryType::wall},
                                 [&](const Real* x, Real& rho, Real* v) {
                                   rho = rho_lin(x[0]);
                                   v[0] = v[1] = 0.0;
                                 });
  pelton::Box region;
  region.lower = {0.25, 0.0, 0};
  region.upper = {0.75, 0.5, 0};
  const std::size_t nx = 10, ny = 4, n = nx * ny;
  auto d = fvtest::make_block({nx, ny, 1}, ctx, Limiter::minmod, {1, 1, 1}, region);
  EXPECT_EQ(d->region().lower[0], 0.25);
  EXPECT_EQ(d->region().upper[1], 0.5);
  const auto g = d->coupled_ghost_positions();
  // Two coupled faces (x lower, x upper; y is periodic), 2 layers x 4 cells each, 2 coordinates.
  ASSERT_EQ(g.size(), 2u * 2u * ny * 2u);
  const Real dx = 0.05, dy = 0.125;
  const Real layer_x[4] = {0.25 - 1.5 * dx, 0.25 - 0.5 * dx, 0.75 + 0.5 * dx, 0.75 + 1.5 * dx};
  for (std::size_t l = 0; l < 4; ++l)
    for (std::size_t t = 0; t < ny; ++t) {
      const std::size_t k = l * ny + t;
      EXPECT_NEAR(g[2 * k], layer_x[l], 1e-14) << k;
      EXPECT_NEAR(g[2 * k + 1], (static_cast<Real>(t) + 0.5) * dy, 1e-14) << k;
    }
  const std::size_t m = g.size() / 2;
  EXPECT_THROW(d->set_ghost_values(std::vector<Real>(m, 1000.0), std::vector<Real>(m, 0.0)), std::invalid_argument);
  // The interleaved geometry the coupling reads.
  ASSERT_EQ(d->centres().size(), 2 * n);
  ASSERT_EQ(d->lower_faces().size(), 2 * n);
  ASSERT_EQ(d->velocities().size(), 2 * n);
  for (std::size_t l = 0; l < n; ++l)
    for (std::size_t k = 0; k < 2; ++k) {
      EXPECT_NEAR(d->centres()[2 * l + k], 0.5 * (d->lower_faces()[2 * l + k] + d->upper_faces()[2 * l + k]), 1e-15);
    }
  EXPECT_NEAR(d->centres()[2 * 13], 0.25 + 3.5 * dx, 1e-14);
  EXPECT_NEAR(d->centres()[2 * 13 + 1], 1.5 * dy, 1e-14);

  // Linear continuation in that order: the MUSCL faces at the block's x faces become exact,
  // so the first and last cells of every row get exactly the linear pressure gradient.
  std::vector<Real> grho(m), gv(2 * m, 0.0);
  for (std::size_t i = 0; i < m; ++i) grho[i] = rho_lin(g[2 * i]);
  d->set_ghost_values(grho, gv);
  std::vector<Real> k(3 * n);
  ASSERT_FALSE(d->rhs(0.0, k));
  const auto eos = fvtest::water();
  const auto lo = d->lower_faces(), hi = d->upper_faces();
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i : {std::size_t{0}, nx - 1}) {
      const std::size_t l = j * nx + i;
      const Real exact = -(eos.pressure(rho_lin(hi[2 * l])) - eos.pressure(rho_lin(lo[2 * l]))) / dx;
      EXPECT_NEAR(k[n + l], exact, 1e-9 * std::abs(exact)) << "cell " << l;
      EXPECT_NEAR(k[l], 0.0, 1e-9 * eos.rho0 * eos.c0 / dx) << "cell " << l;
      EXPECT_EQ(k[2 * n + l], 0.0) << "cell " << l;
    }
  // A tangential inflow on the lower face is carried in with the mass flux (upwind).
  std::fill(gv.begin(), gv.end(), 0.0);
  for (std::size_t i = 0; i < 2 * ny; ++i) {
    gv[2 * i] = 5.0;
    gv[2 * i + 1] = 3.0;
  }
  for (std::size_t i = 0; i < m; ++i) grho[i] = rho_lin(0.25);
  auto flat = fvtest::make_block({nx, ny, 1},
                                 fvtest::box_context(2, {0, 0, 0}, {1.0, 0.5, 0},
                                                     {BoundaryType::wall, BoundaryType::wall, BoundaryType::periodic,
                                                      BoundaryType::periodic, BoundaryType::wall, BoundaryType::wall},
                                                     [](const Real*, Real& rho, Real* v) {
                                                       rho = 1000.0;
                                                       v[0] = v[1] = 0.0;
                                                     }),
                                 Limiter::minmod, {1, 1, 1}, region);
  flat->set_ghost_values(grho, gv);
  ASSERT_FALSE(flat->rhs(0.0, k));
  const auto f0 = fvtest::Rusanov(eos).flux({rho_lin(0.25), 5.0}, {1000.0, 0.0}, 0.0);
  ASSERT_GT(f0.mass, 0.0);
  EXPECT_NEAR(k[2 * n], -(0.0 - f0.mass * 3.0) / dx, 1e-12 * std::abs(f0.mass * 3.0 / dx));
}

// ---- diagnostics -----------------------------------------------------------------------------------

TEST(FvBlockDiagnostics, StableDtTotalsSamplesAndCheckIn2DAnd3D) {
  for (int dim : {2, 3}) {
    auto ctx = fvtest::box_context(dim, {0, 0, 0}, {1.0, 0.5, 0.25}, fvtest::all_faces(BoundaryType::transmissive),
                                   rough_state);
    const std::array<std::size_t, 3> cells = dim == 2 ? std::array<std::size_t, 3>{30, 20, 1}
                                                      : std::array<std::size_t, 3>{12, 10, 6};
    auto d = fvtest::make_block(cells, ctx, Limiter::minmod, {1.02, 0.98, 1.05});
    const auto eos = fvtest::water();
    const auto s = d->samples();
    const auto D = static_cast<std::size_t>(dim);
    ASSERT_EQ(s.size(), d->points());
    ASSERT_EQ(s.x.size(), D * s.size());
    ASSERT_EQ(s.v.size(), D * s.size());
    ASSERT_TRUE(s.is_block());
    for (std::size_t k = 0; k < D; ++k) EXPECT_EQ(s.faces[k].size(), cells[k] + 1);
    EXPECT_TRUE(s.faces[D < 3 ? 2 : 0].empty() == (D < 3));
    Real smax = 0, mass = 0;
    std::array<Real, 3> mom{};
    for (std::size_t i = 0; i < s.size(); ++i) {
      const auto idx = d->block().multi_index(i);
      Real sum = 0;
      for (std::size_t k = 0; k < D; ++k) {
        const Real dx = s.faces[k][idx[k] + 1] - s.faces[k][idx[k]];
        EXPECT_NEAR(s.x[i * D + k], 0.5 * (s.faces[k][idx[k] + 1] + s.faces[k][idx[k]]), 1e-15);
        sum += (std::abs(s.v[i * D + k]) + eos.sound_speed(s.rho[i])) / dx;
        mom[k] += s.weight[i] * s.rho[i] * s.v[i * D + k];
      }
      smax = std::max(smax, sum);
      mass += s.weight[i] * s.rho[i];
      EXPECT_DOUBLE_EQ(s.p[i], eos.pressure(s.rho[i]));
    }
    EXPECT_NEAR(d->stable_dt(0.4), 0.4 / smax, 1e-13 * 0.4 / smax);
    EXPECT_NEAR(d->totals().mass, mass, 1e-12 * mass);
    for (std::size_t k = 0; k < D; ++k) EXPECT_NEAR(d->totals().momentum[k], mom[k], 1e-9 * std::abs(mom[k]) + 1e-9);
    EXPECT_FALSE(d->check());

    const std::size_t bad = 37;
    d->state()[bad] = -1.0;
    d->state_changed(0.0);
    auto f = d->check();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->index, bad);
    for (std::size_t k = 0; k < D; ++k) EXPECT_EQ(f->x[k], s.x[bad * D + k]);
    EXPECT_NE(f->what.find("density"), std::string::npos);
    std::vector<Real> k(d->state().size());
    EXPECT_TRUE(d->rhs(0.0, k));
    d->state()[bad] = 1000.0;
    d->state()[d->points() * D + bad] = std::nan("");
    d->state_changed(0.0);
    f = d->check();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->what, "non-finite velocity");
    EXPECT_EQ(f->index, bad);
  }
}

/// Fails on strong jumps, to see rhs report a Riemann failure.
class FailingRiemann final : public pelton::PointwiseRiemann<FailingRiemann> {
 public:
  using PointwiseRiemann::PointwiseRiemann;
  [[nodiscard]] pelton::RiemannFlux flux(pelton::RiemannState L, pelton::RiemannState R, Real s) const {
    auto f = pelton::physical_flux(eos_, L, s);
    f.ok = std::abs(L.rho - R.rho) < 50.0;
    return f;
  }
};

TEST(FvBlockDiagnostics, RiemannFailureIsReportedAtTheFaceIn2D) {
  // The jump is across y = 0.5: the first failing face is a y face, reported at its centre
  // as the cell above it.
  auto ctx = fvtest::box_context(2, {0, 0, 0}, {0.2, 1.0, 0}, fvtest::all_faces(BoundaryType::transmissive),
                                 [](const Real* x, Real& rho, Real* v) {
                                   rho = x[1] < 0.5 ? kLeft.rho : kRight.rho;
                                   v[0] = v[1] = 0.0;
                                 });
  auto d = fvtest::make_block({4, 20, 1}, ctx, Limiter::minmod, {1, 1, 1}, {},
                              std::make_shared<FailingRiemann>(fvtest::water()));
  std::vector<Real> k(3 * 80);
  const auto f = d->rhs(0.0, k);
  ASSERT_TRUE(f);
  EXPECT_NE(f->what.find("Riemann"), std::string::npos) << f->what;
  EXPECT_NE(f->what.find("normal to y"), std::string::npos) << f->what;
  EXPECT_EQ(f->index, 40u);
  EXPECT_NEAR(f->x[0], 0.025, 1e-14);
  EXPECT_NEAR(f->x[1], 0.5, 1e-14);
}

// ---- throughput ------------------------------------------------------------------------------------

TEST(FvBlockPerformance, MusclSspRk2ThroughputIn2DAnd3D) {
  for (int dim : {2, 3}) {
    auto ctx = fvtest::box_context(dim, {0, 0, 0}, {1, 1, 1}, fvtest::all_faces(BoundaryType::periodic), rough_state);
    const std::array<std::size_t, 3> cells = dim == 2 ? std::array<std::size_t, 3>{200, 200, 1}
                                                      : std::array<std::size_t, 3>{36, 36, 36};
    auto d = fvtest::make_block(cells, ctx, Limiter::minmod);
    pelton::Integrator integ(TimeScheme::ssp_rk2);
    const int steps = dim == 2 ? 60 : 30;
    Real t = 0;
    const std::clock_t c0 = std::clock();
    for (int s = 0; s < steps; ++s) {
      const Real dt = d->stable_dt(0.4);
      ASSERT_FALSE(fvtest::step(integ, *d, t, dt));
      t += dt;
    }
    const double sec = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const double rate = static_cast<double>(d->points()) * steps / sec;
    std::printf("[ performance ] %dD MUSCL minmod + SSP-RK2 + stable_dt, test-local Rusanov: %.3g cell-steps/s (CPU)\n",
                dim, rate);
    EXPECT_GT(rate, 5e5);  // loose on purpose (sanitizer and debug builds); the number is reported
  }
}

}  // namespace
