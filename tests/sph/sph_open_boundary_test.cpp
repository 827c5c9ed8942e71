// SPH-ALE open-boundary buffers (docs/theory.md §2.10, docs/adr/0011-sph-open-boundaries.md):
// Lagrangian particles cross inlet, outlet and transmissive faces; particles are created
// and removed in buffers beyond the faces. What must hold: a uniform flow stays uniform,
// the particle count stays bounded, a Galilean-shifted shock tube has the error of the
// base case, new ids are never reused, a restart from the checkpoint data continues bit
// for bit, and the result does not depend on the thread count.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <vector>

#include "sph_support.hpp"

namespace {

using pelton::BoundaryType;
using pelton::Real;
using pelton::sph::OpenBoundaries;
using pelton::sph::Settings;
using pelton::sph::Transport;
using namespace sphtest;

pelton::Context open_context(BoundaryType lower, BoundaryType upper, pelton::InitialState initial) {
  Problem su;
  su.faces = all(BoundaryType::wall);
  su.faces[0] = lower;
  su.faces[1] = upper;
  su.initial = std::move(initial);
  pelton::Context ctx = make_context(su);
  return ctx;
}

pelton::InitialState uniform(Real rho, Real u) {
  return [rho, u](const Real*, Real& r, Real* v) {
    r = rho;
    v[0] = u;
  };
}

Settings buffered(pelton::Index particles) {
  Settings s;
  s.particles = particles;
  s.transport = Transport::lagrangian;
  s.open_boundaries = OpenBoundaries::buffer;
  s.renormalise = true;
  s.h_over_dx = 1.97;
  return s;
}

struct UniformRun {
  Real max_du = 0, max_drho = 0;
  std::size_t min_fluid = SIZE_MAX, max_fluid = 0, max_buffer = 0;
  std::uint64_t created = 0;
};

/// A uniform flow at u through the faces for `flow_throughs` times L / u, checked at 40
/// times along the way.
UniformRun uniform_flow(BoundaryType lower, BoundaryType upper, Real u, Real flow_throughs) {
  pelton::Context ctx = open_context(lower, upper, uniform(1000.0, u));
  ctx.boundaries[0].u = u;    // inlet: u_b
  ctx.boundaries[1].p = 0.0;  // outlet: p_b = 0, rho_b = rho0
  auto d = make_domain<1>(ctx, buffered(200));
  const std::uint64_t first_new = d->next_global_id();
  Runner r{d.get()};
  UniformRun out;
  const Real t_end = flow_throughs * 1.0 / u;
  for (int k = 1; k <= 40; ++k) {
    EXPECT_FALSE(r.run_to(t_end * k / 40.0));
    const pelton::Samples s = d->samples();
    for (std::size_t i = 0; i < s.size(); ++i) {
      out.max_du = std::max(out.max_du, std::abs(s.v[i] - u) / u);
      out.max_drho = std::max(out.max_drho, std::abs(s.rho[i] - 1000.0) / 1000.0);
    }
    out.min_fluid = std::min(out.min_fluid, d->fluid_count());
    out.max_fluid = std::max(out.max_fluid, d->fluid_count());
    out.max_buffer = std::max(out.max_buffer, d->buffer_count());
  }
  out.created = d->next_global_id() - first_new;
  return out;
}

TEST(SphOpenBuffers, UniformFlowThroughInletAndOutletStaysUniformToOneInAMillionForTenFlowThroughTimes) {
  const UniformRun r = uniform_flow(BoundaryType::inlet, BoundaryType::outlet, 500.0, 10.0);
  EXPECT_LT(r.max_du, 1e-6);
  EXPECT_LT(r.max_drho, 1e-6);
  // Ten flow-through times: about 10 x 200 particles came in (and as many left).
  EXPECT_GT(r.created, 1900u);
}

TEST(SphOpenBuffers, UniformFlowThroughTransmissiveFacesStaysUniformToOneInAMillion) {
  for (Real u : {500.0, -500.0}) {
    const UniformRun r = uniform_flow(BoundaryType::transmissive, BoundaryType::transmissive, std::abs(u), 10.0);
    EXPECT_LT(r.max_du, 1e-6) << u;
    EXPECT_LT(r.max_drho, 1e-6) << u;
  }
}

TEST(SphOpenBuffers, ParticleCountStaysBoundedWhileParticlesAreCreatedAndRemoved) {
  const UniformRun r = uniform_flow(BoundaryType::inlet, BoundaryType::outlet, 500.0, 10.0);
  // One particle enters as one leaves (spacing dx): the fluid count moves by at most one
  // from the lattice's, the buffers hold at most 2 R / dx = 7.9 particles each.
  EXPECT_GE(r.min_fluid, 199u);
  EXPECT_LE(r.max_fluid, 201u);
  EXPECT_LE(r.max_buffer, 2u * 8u);
}

TEST(SphOpenBuffers, NewParticlesGetFreshGlobalIdsFromTheCounter) {
  pelton::Context ctx = open_context(BoundaryType::transmissive, BoundaryType::transmissive, uniform(1000.0, 300.0));
  auto d = make_domain<1>(ctx, buffered(100));
  Runner r{d.get()};
  ASSERT_FALSE(r.run_to(1.0e-2));  // three flow-through times
  const auto ids = d->global_ids();
  ASSERT_EQ(ids.size(), d->fluid_count() + d->buffer_count());
  const std::set<std::uint64_t> unique(ids.begin(), ids.end());
  EXPECT_EQ(unique.size(), ids.size());
  for (std::uint64_t id : ids) EXPECT_LT(id, d->next_global_id());
  // The lattice's particles have all left: every id is a created one.
  EXPECT_GE(*std::min_element(ids.begin(), ids.end()), 100u);
}

// The base shock tube (fluid at rest, ramp) and the one moving at +200 m/s through
// transmissive faces with buffers: the same L1(rho) against the exact solution to 10 %.
TEST(SphOpenBuffers, GalileanShiftedShockTubeHasTheErrorOfTheBaseCase) {
  const Real U = 200.0, t_end = 1.0e-4;
  pelton::Context base_ctx = open_context(BoundaryType::transmissive, BoundaryType::transmissive, shock_tube(0.5, 0.0));
  Settings base_s = buffered(400);
  base_s.open_boundaries = OpenBoundaries::ramp;
  auto base = make_domain<1>(base_ctx, base_s);
  Runner rb{base.get()};
  ASSERT_FALSE(rb.run_to(t_end));
  const Real l1_base = shock_tube_l1(base->samples(), t_end);

  pelton::Context ctx = open_context(BoundaryType::transmissive, BoundaryType::transmissive, shock_tube(0.5, U));
  auto d = make_domain<1>(ctx, buffered(400));
  Runner r{d.get()};
  ASSERT_FALSE(r.run_to(t_end));
  const Real l1 = shock_tube_l1(d->samples(), t_end, 0.5, U);
  EXPECT_LT(std::abs(l1 - l1_base), 0.1 * l1_base) << "shifted " << l1 << ", base " << l1_base;
}

/// Everything a run's future depends on: the state and the checkpoint extras.
struct Snapshot {
  std::vector<Real> state, extra;
};
Snapshot snapshot(pelton::sph::SphAle<1>& d) {
  const auto u = d.state();
  return {std::vector<Real>(u.begin(), u.end()), d.checkpoint_extra()};
}

// A run continued from a checkpoint's data (state and extras, the particle count among
// them) in a new domain ends in the same bits as the uninterrupted one, across steps that
// created and removed particles.
TEST(SphOpenBuffers, RestartWithCreatedAndRemovedParticlesIsBitIdentical) {
  // Inflow at 300 m/s through xmin into fluid at rest: particles come in, none leave, so
  // the count at the checkpoint differs from the lattice's.
  const auto make = [] {
    const pelton::InitialState inflow = [](const Real* x, Real& rho, Real* v) {
      rho = x[0] < 0.5 ? 1100.0 : 1000.0;
      v[0] = x[0] < 0.5 ? 300.0 : 0.0;
    };
    return make_domain<1>(open_context(BoundaryType::transmissive, BoundaryType::transmissive, inflow), buffered(200));
  };
  auto a = make();
  Runner ra{a.get()};
  ASSERT_FALSE(ra.run_to(3.0e-5));
  const Snapshot mid = snapshot(*a);
  const Real t_mid = ra.t;
  const std::size_t steps_mid = ra.steps;
  const std::uint64_t ids_mid = a->next_global_id();
  const std::size_t n_mid = a->fluid_count() + a->buffer_count();
  ASSERT_FALSE(ra.run_to(1.0e-4));
  EXPECT_GT(a->next_global_id(), ids_mid);  // particles were created after the checkpoint

  auto e = make();
  ASSERT_NE(e->state().size(), mid.state.size());  // the count changed before the checkpoint
  ASSERT_TRUE(e->resize_for_restore(mid.state.size(), mid.extra));
  std::copy(mid.state.begin(), mid.state.end(), e->state().begin());
  e->restore(t_mid, mid.extra);
  EXPECT_EQ(e->fluid_count() + e->buffer_count(), n_mid);
  EXPECT_EQ(e->next_global_id(), ids_mid);
  Runner re{e.get()};
  re.t = t_mid;
  re.steps = steps_mid;
  ASSERT_FALSE(re.run_to(1.0e-4));
  EXPECT_EQ(re.steps, ra.steps);
  const Snapshot end_a = snapshot(*a), end_e = snapshot(*e);
  EXPECT_EQ(end_a.state, end_e.state);
  EXPECT_EQ(end_a.extra, end_e.extra);
  EXPECT_TRUE(std::equal(a->global_ids().begin(), a->global_ids().end(), e->global_ids().begin(),
                         e->global_ids().end()));
}

// More particles than the serial threshold (parallel_min), so the pair loops run on two
// threads; the buffers' creation and removal is serial: 1 and 2 threads agree in every bit,
// ids included.
TEST(SphOpenBuffers, OneAndTwoThreadsGiveTheSameBitsAndIds) {
  std::array<Snapshot, 2> out;
  std::array<std::vector<std::uint64_t>, 2> ids;
  const int saved = omp_get_max_threads();
  for (int k = 0; k < 2; ++k) {
    omp_set_num_threads(k + 1);
    pelton::Context ctx = open_context(BoundaryType::inlet, BoundaryType::transmissive, shock_tube(0.5, 300.0));
    ctx.boundaries[0].u = 300.0;
    auto d = make_domain<1>(ctx, buffered(12000));
    Runner r{d.get()};
    EXPECT_FALSE(r.run_to(1.0e-6));
    out[static_cast<std::size_t>(k)] = snapshot(*d);
    ids[static_cast<std::size_t>(k)].assign(d->global_ids().begin(), d->global_ids().end());
    EXPECT_GT(d->next_global_id(), 12000u);  // created particles on the way
  }
  omp_set_num_threads(saved);
  EXPECT_EQ(out[0].state, out[1].state);
  EXPECT_EQ(out[0].extra, out[1].extra);
  EXPECT_EQ(ids[0], ids[1]);
}

// 2D (docs/theory.md §2.10, the buffers column by column along the face): a uniform flow
// at 500 m/s along x through an inlet and an outlet, y periodic or between walls, for
// 10 flow-through times: uniform to 1e-6, the particle count within one layer (16
// particles along the face) of the lattice's.
TEST(SphOpenBuffers, UniformFlowThroughInletAndOutletStaysUniformIn2D) {
  for (BoundaryType side : {BoundaryType::periodic, BoundaryType::wall}) {
    Problem su;
    su.dim = 2;
    su.upper = {1.0, 0.4, 1.0};
    su.faces = all(side);
    su.faces[0] = BoundaryType::inlet;
    su.faces[1] = BoundaryType::outlet;
    su.initial = [](const Real*, Real& rho, Real* v) {
      rho = 1000.0;
      v[0] = 500.0;
      v[1] = 0.0;
    };
    pelton::Context ctx = make_context(su);
    ctx.boundaries[0].u = 500.0;
    auto d = make_domain<2>(ctx, buffered(40));  // 40 x 16
    const std::size_t n0 = d->fluid_count();
    ASSERT_EQ(n0, 640u);
    Runner r{d.get()};
    Real max_du = 0, max_v = 0, max_drho = 0;
    std::size_t lo = n0, hi = n0;
    for (int k = 1; k <= 20; ++k) {
      ASSERT_FALSE(r.run_to(10.0 / 500.0 * k / 20.0));
      const pelton::Samples s = d->samples();
      for (std::size_t i = 0; i < s.size(); ++i) {
        max_du = std::max(max_du, std::abs(s.v[i * 2] - 500.0) / 500.0);
        max_v = std::max(max_v, std::abs(s.v[i * 2 + 1]) / 500.0);
        max_drho = std::max(max_drho, std::abs(s.rho[i] - 1000.0) / 1000.0);
      }
      lo = std::min(lo, d->fluid_count());
      hi = std::max(hi, d->fluid_count());
    }
    EXPECT_LT(max_du, 1e-6) << (side == BoundaryType::wall ? "walls" : "periodic");
    EXPECT_LT(max_v, 1e-6);
    EXPECT_LT(max_drho, 1e-6);
    EXPECT_GE(lo, n0 - 16);  // one layer of 16 particles along the face
    EXPECT_LE(hi, n0 + 16);
    EXPECT_GT(d->next_global_id(), 10u * 640u);  // ten times the lattice came in
  }
}

// docs/theory.md §2.4: two rarefactions at -+100 m/s (exact p* = -0.42 B) through
// transmissive faces with buffers, 1000 particles, t = 1e-4. Lagrangian particles without
// shifting clump and separate in the tension (L1(rho) 14.5 measured); with shifting = 0.2
// the error is of the order of FV alone at the same spacing (0.21 with shock_tube_fv.toml,
// 1000 cells; measured here 0.34 through the plugins).
Real two_rarefaction_l1(const pelton::Samples& s, Real t) {
  const auto ex = pelton::ExactRiemann::solve(water(), {1000.0, -100.0}, {1000.0, 100.0});
  Real e = 0, wsum = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    e += s.weight[i] * std::abs(s.rho[i] - ex->sample((s.x[i] - 0.5) / t).rho);
    wsum += s.weight[i];
  }
  return e / wsum;
}

TEST(SphShifting, TwoRarefactionsHaveAnErrorOfTheOrderOfFvWithShifting) {
  const pelton::InitialState apart = [](const Real* x, Real& rho, Real* v) {
    rho = 1000.0;
    v[0] = x[0] < 0.5 ? -100.0 : 100.0;
  };
  const Real t_end = 1.0e-4;
  std::array<Real, 2> l1{};
  for (int k = 0; k < 2; ++k) {
    Settings s = buffered(1000);
    s.shifting = k == 0 ? 0.0 : 0.2;
    auto d = make_domain<1>(open_context(BoundaryType::transmissive, BoundaryType::transmissive, apart), s);
    Runner r{d.get()};
    ASSERT_FALSE(r.run_to(t_end));
    l1[static_cast<std::size_t>(k)] = two_rarefaction_l1(d->samples(), t_end);
  }
  EXPECT_GT(l1[0], 5.0) << "without shifting";  // the tensile instability (documents it)
  EXPECT_LT(l1[1], 0.5) << "with shifting";
}

}  // namespace
