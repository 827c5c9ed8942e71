// Gravity in the FV solver (docs/theory.md §3.7): a closed box at hydrostatic rest stays
// at rest (the well-balanced reconstruction and source), a periodic box along g falls
// freely (u = g t), mass is conserved; 1D, 2D (uniform, graded, oblique g) and 3D. And
// initial.type = "hydrostatic" (docs/scenes.md): its state, its positioned errors, and the
// shipped tank share/scenes/hydrostatic_tank_fv_2d.toml run through the Simulation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fv_support.hpp"
#include "solver_test_support.hpp"
#include "pelton/params.hpp"
#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"

namespace {

using fvtest::Real;
using pelton::BoundaryType;
using pelton::Limiter;
using pelton::TimeScheme;

/// A soft liquid (c0 = 20 m/s, about 6 sqrt(g H) for H = 1 m): the hydrostatic density
/// varies by 2.5 % over the tank, so a scheme that is not well balanced shows it at once,
/// and an acoustic crossing H / c0 = 0.05 s is cheap to repeat many times.
pelton::Tait soft() { return pelton::Tait{1000.0, 20.0, 7.0}; }

/// Exact Tait hydrostatics (docs/theory.md §9.8): q = (rho/rho0)^(gamma-1) grows
/// linearly with the depth below the surface, p = 0 on the plane g . x = g . x_s.
struct Hydrostatic {
  pelton::Tait eos;
  std::array<Real, 3> g{0, 0, 0};
  std::array<Real, 3> xs{0, 0, 0};  ///< a point of the surface
  [[nodiscard]] Real rho(const Real* x, int dim) const {
    Real gx = 0;
    for (int d = 0; d < dim; ++d) gx += g[static_cast<std::size_t>(d)] * (x[d] - xs[static_cast<std::size_t>(d)]);
    const Real q = 1.0 + (eos.gamma - 1.0) * gx / (eos.c0 * eos.c0);
    return eos.rho0 * std::pow(q, 1.0 / (eos.gamma - 1.0));
  }
  [[nodiscard]] pelton::InitialState initial(int dim) const {
    return [h = *this, dim](const Real* x, Real& r, Real* v) {
      r = h.rho(x, dim);
      for (int d = 0; d < dim; ++d) v[d] = 0.0;
    };
  }
};

/// The exact column's density averaged over every cell of `d` (4-point Gauss-Legendre per
/// axis, exact to degree 7: independent of the solver's 3-point averages and eq. 3.7c).
std::vector<Real> exact_averages(const pelton::fv::FvDomain& d, const Hydrostatic& h) {
  const Real xg[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
  const Real wg[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
  const int dim = d.dim();
  const auto& b = d.block();
  std::vector<Real> out(b.size());
  const int pts = dim == 1 ? 4 : dim == 2 ? 16 : 64;
  for (std::size_t l = 0; l < b.size(); ++l) {
    const auto idx = b.multi_index(l);
    Real sum = 0;
    for (int q = 0; q < pts; ++q) {
      const int k[3] = {q % 4, (q / 4) % 4, q / 16};
      Real x[3] = {0, 0, 0}, w = 1;
      for (int a = 0; a < dim; ++a) {
        const auto u = static_cast<std::size_t>(a);
        x[a] = b.centres(a)[idx[u]] + 0.5 * b.widths(a)[idx[u]] * xg[k[a]];
        w *= 0.5 * wg[k[a]];
      }
      sum += w * h.rho(x, dim);
    }
    out[l] = sum;
  }
  return out;
}

struct RestResult {
  Real vmax = 0;          ///< largest |v| over the run (m/s)
  Real p_err = 0;         ///< max |p_cell - p(exact cell average)| at the end (Pa)
  Real p_drift = 0;       ///< max |p_cell(t_end) - p_cell(0)| (Pa)
  Real mass_drift = 0;    ///< |M(t) - M(0)| / M(0), largest over the run
  std::size_t steps = 0;
};

RestResult run_at_rest(int dim, std::array<std::size_t, 3> cells, std::array<Real, 3> upper, std::array<Real, 3> g,
                       std::array<Real, 3> xs, Real t_end, std::array<Real, 3> stretching = {1, 1, 1},
                       Limiter lim = Limiter::minmod) {
  const Hydrostatic h{soft(), g, xs};
  auto ctx = fvtest::box_context(dim, {0, 0, 0}, upper, fvtest::all_faces(BoundaryType::wall), h.initial(dim));
  ctx.eos = soft();
  ctx.gravity = g;
  auto d = fvtest::make_block(cells, ctx, lim, stretching, {}, std::make_shared<fvtest::Rusanov>(soft()));
  const Real m0 = d->totals().mass;
  const auto p0 = d->samples().p;
  const auto exact = exact_averages(*d, h);
  RestResult r;
  const auto vmax_now = [&] {
    const auto s = d->samples();
    for (Real v : s.v) r.vmax = std::max(r.vmax, std::abs(v));
    r.mass_drift = std::max(r.mass_drift, std::abs(d->totals().mass - m0) / m0);
  };
  const auto st = fvtest::run(*d, TimeScheme::ssp_rk2, 0.5, t_end, [&](Real) { vmax_now(); });
  EXPECT_FALSE(st.failure) << (st.failure ? st.failure->failure.what : "");
  r.steps = st.steps;
  const auto s = d->samples();
  for (std::size_t i = 0; i < s.size(); ++i) {
    r.p_err = std::max(r.p_err, std::abs(s.p[i] - soft().pressure(exact[i])));
    r.p_drift = std::max(r.p_drift, std::abs(s.p[i] - p0[i]));
  }
  return r;
}

// Bounds (measured with this file's parameters; docs/theory.md §3.7): the Gauss averages of
// the exact column are the scheme's discrete equilibrium to round-off, so over the runs
// max |v| stays at 2e-14 to 2e-13 m/s (1e-14 to 6e-14 of sqrt(g H) = 3.1 m/s) and the cell
// pressures move by 2e-10 to 2e-9 Pa. With the centre-value correction (eq. 3.7c) cut to its
// second-order term, the 8^3 box reached 1e-10 m/s (an O(dx^4) start-up transient).
constexpr Real kRestVelocity = 1e-12;                        // m/s
constexpr Real kRestPressure = 1e-11 * 1000.0 * 9.81 * 1.0;  // Pa: 1e-11 of rho0 g H

TEST(FvGravity, ClosedBox2DAtHydrostaticRestStaysAtRestFor20AcousticCrossings) {
  // A 1 m x 1 m tank of the soft liquid, walls on every face, g = (0, -9.81), surface y = 1.
  const auto r = run_at_rest(2, {20, 20, 1}, {1, 1, 0}, {0, -9.81, 0}, {0, 1, 0}, 1.0);
  std::printf("2D rest: %zu steps, max |v| = %.3e m/s, max |p - p_exact| = %.3e Pa, |p - p(0)| = %.3e Pa, mass drift %.3e\n",
              r.steps, r.vmax, r.p_err, r.p_drift, r.mass_drift);
  EXPECT_LT(r.vmax, kRestVelocity);
  EXPECT_LT(r.p_err, kRestPressure);
  EXPECT_LT(r.mass_drift, 1e-14);
}

TEST(FvGravity, ClosedBoxPressureIsTheLinearHydrostaticOneToTheCompressibilityCorrection) {
  // Against rho0 g (H - y): the Tait column is denser at the bottom, p exceeds it by
  // about (rho0 g (H - y))^2 / (2 rho0 c0^2) (docs/theory.md §9.8). A stiff liquid
  // (c0 = 1450 m/s, water) makes that 2.3e-6 relative at the bottom; the soft one 1.2 %.
  const pelton::Tait water = fvtest::water();
  const Hydrostatic h{water, {0, -9.81, 0}, {0, 1, 0}};
  auto ctx = fvtest::box_context(2, {0, 0, 0}, {1, 1, 0}, fvtest::all_faces(BoundaryType::wall), h.initial(2));
  ctx.gravity = h.g;
  auto d = fvtest::make_block({10, 10, 1}, ctx);
  const auto exact = exact_averages(*d, h);
  const auto st = fvtest::run(*d, TimeScheme::ssp_rk2, 0.5, 2e-3);  // 3 crossings
  ASSERT_FALSE(st.failure);
  const auto s = d->samples();
  const Real scale = 1000.0 * 9.81 * 1.0;  // rho0 g H
  Real lin = 0, corr = 0, avg = 0, vmax = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Real linear = 1000.0 * 9.81 * (1.0 - s.x[2 * i + 1]);
    const Real corrected = linear + linear * linear / (2.0 * water.rho0 * water.c0 * water.c0);
    lin = std::max(lin, std::abs(s.p[i] - linear) / scale);
    corr = std::max(corr, std::abs(s.p[i] - corrected) / scale);
    avg = std::max(avg, std::abs(s.p[i] - water.pressure(exact[i])) / scale);
    vmax = std::max({vmax, std::abs(s.v[2 * i]), std::abs(s.v[2 * i + 1])});
  }
  std::printf("water 2D, / (rho0 g H): max |p - linear| = %.3e, |p - linear - compressibility| = %.3e, "
              "|p - p(exact average)| = %.3e; max |v| = %.3e m/s\n",
              lin, corr, avg, vmax);
  // The cells hold averages: p(average) is below the centre pressure by c^2 dx^2 / 24 |rho''|,
  // 1e-8 of rho0 g H here (docs/theory.md §3.7, eq. 3.7c), hence 2e-8 against point values.
  EXPECT_LT(lin, 2.5e-6);
  EXPECT_LT(corr, 2e-8);
  EXPECT_LT(avg, 1e-9);
  EXPECT_LT(vmax, kRestVelocity);
}

TEST(FvGravity, ClosedBox1DAlongXAtHydrostaticRestStaysAtRest) {
  const auto r = run_at_rest(1, {100, 1, 1}, {1, 0, 0}, {-9.81, 0, 0}, {1, 0, 0}, 1.0);
  std::printf("1D rest: %zu steps, max |v| = %.3e m/s, max |p - p_exact| = %.3e Pa, |p - p(0)| = %.3e Pa, mass drift %.3e\n",
              r.steps, r.vmax, r.p_err, r.p_drift, r.mass_drift);
  EXPECT_LT(r.vmax, kRestVelocity);
  EXPECT_LT(r.p_err, kRestPressure);
  EXPECT_LT(r.mass_drift, 1e-14);
}

TEST(FvGravity, ClosedBox1DFirstOrderAndUnlimitedStayAtRest) {
  for (const Limiter lim : {Limiter::none, Limiter::unlimited, Limiter::superbee}) {
    const auto r = run_at_rest(1, {50, 1, 1}, {1, 0, 0}, {-9.81, 0, 0}, {1, 0, 0}, 0.3, {1, 1, 1}, lim);
    EXPECT_LT(r.vmax, kRestVelocity) << pelton::limiter_names[static_cast<int>(lim)];
    EXPECT_LT(r.p_err, kRestPressure) << pelton::limiter_names[static_cast<int>(lim)];
  }
}

TEST(FvGravity, GradedMeshAndObliqueGravityStayAtRest) {
  // Cells graded along both axes (the centre-value correction uses each cell's widths),
  // and g with components along both axes (both sweeps tilt q, both walls extrapolate).
  const auto r = run_at_rest(2, {16, 24, 1}, {1, 1.5, 0}, {3.0, -9.0, 0}, {0.5, 1.5, 0}, 0.5, {1.08, 0.93, 1});
  std::printf("2D graded oblique: max |v| = %.3e m/s, max |p - p_exact| = %.3e Pa, |p - p(0)| = %.3e Pa\n", r.vmax,
              r.p_err, r.p_drift);
  EXPECT_LT(r.vmax, kRestVelocity);
  EXPECT_LT(r.p_err, kRestPressure);
  EXPECT_LT(r.mass_drift, 1e-14);
}

TEST(FvGravity, ClosedBox3DAtHydrostaticRestStaysAtRest) {
  const auto r = run_at_rest(3, {8, 8, 8}, {1, 1, 1}, {0, 0, -9.81}, {0, 0, 1}, 0.3);
  std::printf("3D rest: max |v| = %.3e m/s, max |p - p_exact| = %.3e Pa, |p - p(0)| = %.3e Pa\n", r.vmax, r.p_err,
              r.p_drift);
  EXPECT_LT(r.vmax, kRestVelocity);
  EXPECT_LT(r.p_err, kRestPressure);
}

TEST(FvGravity, UniformDensityInAClosedBoxIsSetInMotionByGravity) {
  // The source is there: a tank filled at uniform density under g is not at rest; the
  // pressure builds from the bottom, the fluid falls at first with a ~ g.
  auto ctx = fvtest::box_context(2, {0, 0, 0}, {1, 1, 0}, fvtest::all_faces(BoundaryType::wall),
                                 [](const Real*, Real& r, Real* v) {
                                   r = 1000.0;
                                   v[0] = v[1] = 0.0;
                                 });
  ctx.eos = soft();
  ctx.gravity = {0, -9.81, 0};
  auto d = fvtest::make_block({20, 20, 1}, ctx, Limiter::minmod, {1, 1, 1}, {}, std::make_shared<fvtest::Rusanov>(soft()));
  const Real t = 0.01;  // a fifth of a crossing: the middle of the tank has not felt the walls
  ASSERT_FALSE(fvtest::run(*d, TimeScheme::ssp_rk2, 0.5, t).failure);
  const auto s = d->samples();
  const std::size_t mid = 10 * 20 + 10;  // cell (10, 10)
  EXPECT_NEAR(s.v[2 * mid + 1], -9.81 * t, 1e-3 * 9.81 * t);
  EXPECT_EQ(s.v[2 * mid], 0.0);
}

/// Free fall: uniform fluid in a box periodic along the axis of g accelerates as a whole.
void expect_free_fall(int dim, std::array<std::size_t, 3> cells, int axis, TimeScheme scheme) {
  std::array<BoundaryType, 6> faces = fvtest::all_faces(BoundaryType::wall);
  faces[static_cast<std::size_t>(2 * axis)] = faces[static_cast<std::size_t>(2 * axis + 1)] = BoundaryType::periodic;
  auto ctx = fvtest::box_context(dim, {0, 0, 0}, {1, dim > 1 ? 0.5 : 0.0, dim > 2 ? 0.5 : 0.0}, faces,
                                 [dim](const Real*, Real& r, Real* v) {
                                   r = 1010.0;
                                   for (int d = 0; d < dim; ++d) v[d] = 0.0;
                                 });
  ctx.eos = soft();
  const Real g = -9.81;
  ctx.gravity[static_cast<std::size_t>(axis)] = g;
  auto d = fvtest::make_block(cells, ctx, Limiter::minmod, {1, 1, 1}, {}, std::make_shared<fvtest::Rusanov>(soft()));
  const Real m0 = d->totals().mass;
  const Real t_end = 0.2;
  const auto st = fvtest::run(*d, scheme, 0.5, t_end);
  ASSERT_FALSE(st.failure);
  const auto s = d->samples();
  Real worst = 0, rho_dev = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    for (int k = 0; k < dim; ++k) {
      const Real v = s.v[i * static_cast<std::size_t>(dim) + static_cast<std::size_t>(k)];
      worst = std::max(worst, std::abs(v - (k == axis ? g * t_end : 0.0)));
    }
    rho_dev = std::max(rho_dev, std::abs(s.rho[i] - 1010.0));
  }
  std::printf("free fall %dD along %d: %zu steps, max |u - g t| = %.3e m/s (g t = %.3f), max |rho - rho_0| = %.3e\n",
              dim, axis, st.steps, worst, g * t_end, rho_dev);
  // Round-off: the source is the pressure difference across the cell of a q profile
  // whose ends differ by ~ 2e-3 of q; 1e-12 of |g t| leaves 3 orders for its rounding.
  EXPECT_LT(worst, 1e-12 * std::abs(g * t_end));
  EXPECT_LT(rho_dev, 1e-12 * 1010.0);
  EXPECT_LT(std::abs(d->totals().mass - m0), 1e-14 * m0);
}

TEST(FvGravity, PeriodicBoxFallsFreelyWithUEqualGTimesT) {
  expect_free_fall(1, {64, 1, 1}, 0, TimeScheme::ssp_rk2);
  expect_free_fall(1, {64, 1, 1}, 0, TimeScheme::euler);
  expect_free_fall(2, {16, 8, 1}, 0, TimeScheme::ssp_rk3);
}

TEST(FvGravity, PeriodicBoxFallsFreelyAlongYAndZ) {
  // Along y in 2D (x walls), along z in 3D: the plane sweeps carry the source.
  {
    std::array<BoundaryType, 6> faces = fvtest::all_faces(BoundaryType::wall);
    faces[2] = faces[3] = BoundaryType::periodic;
    auto ctx = fvtest::box_context(2, {0, 0, 0}, {0.5, 1, 0}, faces, [](const Real*, Real& r, Real* v) {
      r = 1000.0;
      v[0] = v[1] = 0.0;
    });
    ctx.eos = soft();
    ctx.gravity = {0, 4.0, 0};
    auto d = fvtest::make_block({8, 16, 1}, ctx, Limiter::van_leer, {1, 1, 1}, {}, std::make_shared<fvtest::Rusanov>(soft()));
    ASSERT_FALSE(fvtest::run(*d, TimeScheme::ssp_rk2, 0.5, 0.25).failure);
    const auto s = d->samples();
    for (std::size_t i = 0; i < s.size(); ++i) {
      EXPECT_NEAR(s.v[2 * i + 1], 1.0, 1e-12) << i;
      EXPECT_EQ(s.v[2 * i], 0.0) << i;
    }
  }
  expect_free_fall(3, {4, 4, 8}, 2, TimeScheme::ssp_rk2);
}

// ---- initial.type = "hydrostatic" ------------------------------------------------------------

pelton::Registry& registry() {
  static pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

/// A soft-liquid 2D FV tank on [0, 1]^2 with the given gravity and [initial] body.
std::string tank(const std::string& gravity, const std::string& initial) {
  return "[run]\ndimension = 2\nend_time = 0.01\n\n[fluid]\nc0 = 20.0\ngravity = " + gravity +
         "\n\n[geometry]\nlower = [0.0, 0.0]\nupper = [1.0, 1.0]\n\n[initial]\n" + initial +
         "\n\n[domains.tank]\nsolver = \"fv\"\ncells = 10\n";
}

std::vector<std::string> scene_errors(const std::string& text) {
  auto errors = pelton::test::diagnostics(text, registry(), "scene.toml");
  if (errors.empty()) ADD_FAILURE() << "scene was accepted:\n" << text;
  return errors;
}

bool has(const std::vector<std::string>& errs, const std::string& needle) {
  for (const auto& e : errs)
    if (e.find(needle) != std::string::npos) return true;
  return false;
}

std::string joined(const std::vector<std::string>& errs) {
  std::string s;
  for (const auto& e : errs) s += e + "\n";
  return s;
}

TEST(HydrostaticScene, InitialStateIsTheExactTaitColumnAndItsOwnReference) {
  const auto scene = pelton::Scene::parse(tank("[0.0, -9.81]", "type = \"hydrostatic\"\nsurface = 0.8\np_surface = 500.0"),
                                          "scene.toml", {}, registry());
  EXPECT_EQ(scene.reference_name(), "hydrostatic");
  const pelton::Tait eos{1000.0, 20.0, 7.0};
  for (const Real y : {0.0, 0.3, 0.8, 1.0}) {
    const Real x[2] = {0.37, y};
    Real rho = 0, v[2] = {1, 1};
    scene.context().initial(x, rho, v);
    // p(y) from dp/dy = -rho(p) g integrated by RK4 in small steps from p(0.8) = 500 Pa.
    Real p = 500.0, yy = 0.8;
    const int steps = 2000;
    const Real h = (y - 0.8) / steps;
    const auto f = [&](Real pp) { return -eos.density(pp) * 9.81; };
    for (int k = 0; k < steps; ++k, yy += h) {
      const Real k1 = f(p), k2 = f(p + 0.5 * h * k1), k3 = f(p + 0.5 * h * k2), k4 = f(p + h * k3);
      p += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6;
    }
    EXPECT_NEAR(eos.pressure(rho), p, 1e-9 * 9810.0) << "y = " << y;
    EXPECT_EQ(v[0], 0.0);
    EXPECT_EQ(v[1], 0.0);
    Real rr = 0, vr[2] = {1, 1};
    scene.reference()(x, 0.5, rr, vr);
    EXPECT_EQ(rr, rho);
    EXPECT_EQ(vr[1], 0.0);
  }
}

TEST(HydrostaticScene, BadInputIsRefusedAtTheKey) {
  {
    const auto e = scene_errors(tank("[0.0, 0.0]", "type = \"hydrostatic\"\nsurface = 1.0"));
    EXPECT_TRUE(has(e, "scene.toml:13:1: error: initial: hydrostatic needs gravity, but fluid.gravity is zero"))
        << joined(e);
  }
  {
    const auto e = scene_errors(tank("[0.0, -9.81]", "type = \"hydrostatic\"\nsurface = 1.5"));
    EXPECT_TRUE(has(e, "scene.toml:15:11: error: initial.surface = 1.5 m is outside the box: heights -g/|g| . x in "
                       "the box range over [0, 1] m"))
        << joined(e);
  }
  {
    // Oblique g = (3, -4)/5 * 9.81: heights (-0.6 x + 0.8 y) range over [-0.6, 0.8].
    const auto e = scene_errors(tank("[5.886, -7.848]", "type = \"hydrostatic\"\nsurface = -0.7"));
    EXPECT_TRUE(has(e, "initial.surface = -0.7 m is outside the box: heights -g/|g| . x in the box range over "
                       "[-0.6, 0.8] m"))
        << joined(e);
  }
  {
    // B = 57143 Pa: p_surface = -55000 Pa at the bottom leaves q < 0 at the top.
    const auto e = scene_errors(tank("[0.0, -9.81]", "type = \"hydrostatic\"\nsurface = 0.0\np_surface = -55000.0"));
    EXPECT_TRUE(has(e, "scene.toml:15:11: error: initial: the hydrostatic column cavitates: at the top of the box "
                       "(height 1 m) the pressure would be below the tension limit -B = -57142.9 Pa"))
        << joined(e);
  }
  {
    const auto e = scene_errors(tank("[0.0, -9.81]", "type = \"hydrostatic\"\nsurface = 0.5\np_surface = -60000.0"));
    EXPECT_TRUE(has(e, "scene.toml:16:13: error: initial.p_surface = -60000.0 Pa is at or below the tension limit"))
        << joined(e);
  }
  {
    const auto e = scene_errors(tank("[0.0, -9.81]", "type = \"hydrostatic\""));
    EXPECT_TRUE(has(e, "missing required key initial.surface")) << joined(e);
  }
}

TEST(HydrostaticScene, ShippedFvTankStaysAtRestForOneSecond) {
  std::ifstream in(PELTON_SOURCE_DIR "/share/scenes/hydrostatic_tank_fv_2d.toml");
  ASSERT_TRUE(in) << "share/scenes/hydrostatic_tank_fv_2d.toml";
  std::stringstream text;
  text << in.rdbuf();
  const auto scene = pelton::Scene::parse(text.str(), "hydrostatic_tank_fv_2d.toml", {}, registry());
  EXPECT_EQ(scene.reference_name(), "hydrostatic");
  pelton::Simulation sim(scene, registry());
  const auto r = sim.run({.output_dir = {}, .progress = false, .write_files = false});
  ASSERT_EQ(r.exit_code, 0);
  ASSERT_TRUE(r.err_p && r.err_velocity && r.err_rho);
  std::printf("tank scene: %zu steps, %.3f s wall; errors: p Linf %.3e Pa, L1 %.3e Pa; |v| Linf %.3e m/s; rho "
              "Linf %.3e; mass drift %.3e\n",
              r.steps, r.wall_time_s, r.err_p->Linf, r.err_p->L1, r.err_velocity->Linf, r.err_rho->Linf,
              r.mass_drift);
  EXPECT_DOUBLE_EQ(r.end_time, 1.0);
  // Against the column at the cell centres: the cell averages' density lies below it by
  // dx^2 / 24 |rho''| = (gamma - 2) rho g^2 dx^2 / (24 c^4) (docs/theory.md §3.7, eq. 3.7c),
  // largest in the top cell (smallest c): 3.1e-4 kg/m^3, 0.125 Pa. That is the offset of
  // t = 0, not motion, which is round-off (|v| below 1e-12 m/s).
  const Real q_top = 1.0 + 6.0 * 9.81 * 0.025 / 400.0;  // centre of the top cell, 0.025 m deep
  const Real c2 = 400.0 * q_top, rho_top = 1000.0 * std::pow(q_top, 1.0 / 6.0);
  const Real offset = 5.0 * rho_top * 9.81 * 9.81 / (c2 * c2) * 0.05 * 0.05 / 24.0;
  EXPECT_NEAR(r.err_rho->Linf, offset, 1e-3 * offset);
  EXPECT_NEAR(r.err_p->Linf, c2 * offset, 1e-3 * c2 * offset);
  EXPECT_LT(r.err_velocity->Linf, 1e-12);
  EXPECT_LT(std::abs(r.mass_drift), 1e-14);
}

}  // namespace
