// The Riemann conformance checks themselves: each must fail on a solver broken in the way
// it guards against (and say by how much).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "exact/exact_solver.hpp"
#include "hll/hll.hpp"
#include "linearized/linearized.hpp"
#include "pelton/conformance.hpp"
#include "rusanov/rusanov.hpp"

namespace {

using pelton::CheckResult;
using pelton::PointwiseRiemann;
using pelton::Real;
using pelton::RiemannFlux;
using pelton::RiemannSolver;
using pelton::RiemannState;
using pelton::Tait;
using namespace pelton::riemann;

const Tait water{};

const CheckResult& result(const std::vector<CheckResult>& all, const std::string& check) {
  for (const auto& r : all)
    if (r.check == check) return r;
  throw std::runtime_error("no check named " + check);
}

/// Runs the suite; the named check must fail, with a non-empty explanation.
void expect_fails(const RiemannSolver& solver, const std::string& name, const std::string& check) {
  const auto all = pelton::check_riemann(solver, name);
  const CheckResult& r = result(all, check);
  std::cout << "  " << (r.passed ? "PASS " : "FAIL ") << check << " on broken '" << name << "': " << r.detail << "\n";
  EXPECT_FALSE(r.passed) << check << ": " << r.detail;
  EXPECT_FALSE(r.detail.empty());
}

// Acoustic star state (averaged), fluxes without the frame shift.
class NoFrameShift final : public PointwiseRiemann<NoFrameShift> {
 public:
  explicit NoFrameShift(const Tait& eos) : PointwiseRiemann(eos) {}
  RiemannFlux flux(RiemannState l, RiemannState r, Real) const {
    const Real p = 0.5 * (eos_.pressure(l.rho) + eos_.pressure(r.rho)), u = 0.5 * (l.u + r.u);
    const Real rho = eos_.density(p);
    return {rho * u, rho * u * u + p, true};
  }
};

// Always the left state's flux: consistent, but not mirror symmetric.
class LeftUpwind final : public PointwiseRiemann<LeftUpwind> {
 public:
  explicit LeftUpwind(const Tait& eos) : PointwiseRiemann(eos) {}
  RiemannFlux flux(RiemannState l, RiemannState, Real s) const { return pelton::physical_flux(eos_, l, s); }
};

// Rusanov whose dissipation speed ignores the interface velocity.
class AbsoluteSpeedRusanov final : public PointwiseRiemann<AbsoluteSpeedRusanov> {
 public:
  explicit AbsoluteSpeedRusanov(const Tait& eos) : PointwiseRiemann(eos) {}
  RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const RiemannFlux fl = pelton::physical_flux(eos_, l, s), fr = pelton::physical_flux(eos_, r, s);
    const Real a = std::max(std::abs(l.u) + eos_.sound_speed(l.rho), std::abs(r.u) + eos_.sound_speed(r.rho));
    return {0.5 * (fl.mass + fr.mass) - 0.5 * a * (r.rho - l.rho),
            0.5 * (fl.momentum + fr.momentum) - 0.5 * a * (r.rho * r.u - l.rho * l.u), true};
  }
};

// HLL that produces NaN above 2 GPa.
class NanAtHighPressure final : public PointwiseRiemann<NanAtHighPressure> {
 public:
  explicit NanAtHighPressure(const Tait& eos) : PointwiseRiemann(eos), hll_(eos) {}
  RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    if (std::max(eos_.pressure(l.rho), eos_.pressure(r.rho)) > 2e9) return {std::nan(""), std::nan(""), true};
    return hll_.flux(l, r, s);
  }

 private:
  Hll hll_;
};

// Rusanov with the dissipation's sign flipped and tripled.
class AntiDiffusive final : public PointwiseRiemann<AntiDiffusive> {
 public:
  explicit AntiDiffusive(const Tait& eos) : PointwiseRiemann(eos) {}
  RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const RiemannFlux fl = pelton::physical_flux(eos_, l, s), fr = pelton::physical_flux(eos_, r, s);
    const Real a = std::max(std::abs(l.u - s) + eos_.sound_speed(l.rho), std::abs(r.u - s) + eos_.sound_speed(r.rho));
    return {0.5 * (fl.mass + fr.mass) + 1.5 * a * (r.rho - l.rho),
            0.5 * (fl.momentum + fr.momentum) + 1.5 * a * (r.rho * r.u - l.rho * l.u), true};
  }
};

// HLL that gives up (ok = false) on any pressure jump above 0.5 GPa.
class RefusesStrongWaves final : public PointwiseRiemann<RefusesStrongWaves> {
 public:
  explicit RefusesStrongWaves(const Tait& eos) : PointwiseRiemann(eos), hll_(eos) {}
  RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    RiemannFlux f = hll_.flux(l, r, s);
    if (std::abs(eos_.pressure(l.rho) - eos_.pressure(r.rho)) > 5e8) f.ok = false;
    return f;
  }

 private:
  Hll hll_;
};

// Exact fluxes, but its batch reports the last failing interface instead of the first.
class WrongFailedIndex final : public RiemannSolver {
 public:
  explicit WrongFailedIndex(const Tait& eos) : RiemannSolver(eos), exact_(eos) {}
  pelton::RiemannResult solve(const pelton::RiemannBatch& b) const override {
    pelton::RiemannResult r;
    for (std::size_t i = 0; i < b.n; ++i) {
      const RiemannFlux f = exact_.flux({b.rho_l[i], b.u_l[i]}, {b.rho_r[i], b.u_r[i]}, b.s[i]);
      b.mass_flux[i] = f.mass;
      b.momentum_flux[i] = f.momentum;
      if (!f.ok) r.failed = i;
    }
    return r;
  }

 private:
  Exact exact_;
};

// Acoustic solver with the sign of both dissipation terms flipped.
class FlippedDissipation final : public PointwiseRiemann<FlippedDissipation> {
 public:
  explicit FlippedDissipation(const Tait& eos) : PointwiseRiemann(eos) {}
  RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const Real pl = eos_.pressure(l.rho), pr = eos_.pressure(r.rho);
    const Real z = 0.25 * (l.rho + r.rho) * (eos_.sound_speed(l.rho) + eos_.sound_speed(r.rho));
    const Real u = 0.5 * (l.u + r.u) + (pr - pl) / (2.0 * z);
    const Real p = 0.5 * (pl + pr) + 0.5 * z * (r.u - l.u);
    if (!(p > -eos_.B())) return {0.0, -eos_.B(), false};
    const Real m = eos_.density(p) * (u - s);
    return {m, m * u + p, true};
  }
};

TEST(RiemannConformance, ConsistencyFailsWithoutTheFrameShift) {
  expect_fails(NoFrameShift(water), "no-frame-shift", "consistency");
}

TEST(RiemannConformance, MirrorSymmetryFailsForAOneSidedFlux) {
  const LeftUpwind solver(water);
  expect_fails(solver, "left-upwind", "mirror-symmetry");
  // ...which is nevertheless consistent: the checks are independent.
  EXPECT_TRUE(result(pelton::check_riemann(solver, "left-upwind"), "consistency").passed);
}

TEST(RiemannConformance, GalileanConsistencyFailsWhenDissipationIgnoresTheInterfaceVelocity) {
  const AbsoluteSpeedRusanov solver(water);
  expect_fails(solver, "absolute-rusanov", "galilean-consistency");
  EXPECT_TRUE(result(pelton::check_riemann(solver, "absolute-rusanov"), "mirror-symmetry").passed);
}

TEST(RiemannConformance, PositivityFailsOnNonFiniteOutput) {
  expect_fails(NanAtHighPressure(water), "nan-above-2-gpa", "positivity");
}

TEST(RiemannConformance, PositivityFailsForAnAntiDiffusiveFlux) {
  expect_fails(AntiDiffusive(water), "anti-diffusive", "positivity");
}

TEST(RiemannConformance, PositivityFailsWhenStrongNonVacuumCasesAreRefused) {
  expect_fails(RefusesStrongWaves(water), "refuses-strong", "positivity");
}

TEST(RiemannConformance, BatchConsistencyFailsOnAWrongFailedIndex) {
  expect_fails(WrongFailedIndex(water), "wrong-index", "batch-consistency");
}

TEST(RiemannConformance, WeakWaveAgreementFailsForFlippedDissipation) {
  expect_fails(FlippedDissipation(water), "flipped-dissipation", "weak-waves-vs-exact");
}

TEST(RiemannConformance, ExactReferenceFailsForTheAcousticSolver) {
  expect_fails(Linearized<AcousticVariant::averaged>(water), "exact", "exact-reference");
}

TEST(RiemannConformance, ExactVacuumFailsForASolverThatNeverReportsVacuum) {
  expect_fails(Hll(water), "exact", "exact-vacuum");
}

TEST(RiemannConformance, ExactReferenceFailsForAnotherEquationOfState) {
  expect_fails(Exact(Tait{1000.0, 1500.0, 7.0}), "exact", "exact-reference");
}

TEST(RiemannConformance, ExactOnlyChecksRunOnlyForTheSolverNamedExact) {
  EXPECT_EQ(pelton::check_riemann(Hll(water), "hll").size(), 6u);
  EXPECT_EQ(pelton::check_riemann(Exact(water), "exact").size(), 8u);
}

}  // namespace
