// The Riemann conformance checks themselves: each must fail on a solver broken in the way
// it guards against (and say by how much).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "exact/exact_solver.hpp"
#include "hll/hll.hpp"
#include "linearized/linearized.hpp"
#include "pelton/conformance.hpp"
#include "roe/roe.hpp"
#include "rusanov/rusanov.hpp"

namespace {

using pelton::CheckResult;
using pelton::PointwiseRiemann;
using pelton::Real;
using pelton::RiemannAccuracy;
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

/// What an acoustic (averaged) mutant does with its star state; the side states outside the
/// acoustic fan and vacuum beyond the threshold are handled by AcousticMutant.
enum class AcousticFlaw {
  donor_cell_mass,  ///< mass flux with the upwind side's density instead of the star one
  early_vacuum,     ///< vacuum reported where the acoustic star pressure reaches -B
};

// donor_cell_mass: consistent, symmetric and Galilean, momentum right, mass off by
// O(eps c rho) on weak waves (the old weak-wave check looked at momentum only); where the
// acoustic star pressure has no density, the HLL flux.
// early_vacuum: the acoustic solver as it was, vacuum from 43 % of the true threshold on.
template <AcousticFlaw F>
class AcousticMutant final : public PointwiseRiemann<AcousticMutant<F>> {
 public:
  explicit AcousticMutant(const Tait& eos) : PointwiseRiemann<AcousticMutant<F>>(eos) {}
  [[nodiscard]] RiemannAccuracy accuracy() const override { return RiemannAccuracy::second_order; }
  RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const Tait& eos = this->eos_;
    const Real pl = eos.pressure(l.rho), pr = eos.pressure(r.rho);
    const Real cl = eos.sound_speed(l.rho), cr = eos.sound_speed(r.rho);
    if (pelton::beyond_vacuum(l.u, r.u, cl, cr, eos.gamma)) return pelton::vacuum_flux(eos);
    if (s < l.u - cl) return pelton::physical_flux(eos, l, s);
    if (s > r.u + cr) return pelton::physical_flux(eos, r, s);
    const Real z = 0.25 * (l.rho + r.rho) * (cl + cr);
    const Real u = 0.5 * (l.u + r.u) - (pr - pl) / (2.0 * z);
    const Real p = 0.5 * (pl + pr) - 0.5 * z * (r.u - l.u);
    if constexpr (F == AcousticFlaw::early_vacuum) {
      if (!(p > -eos.B())) return pelton::vacuum_flux(eos);
      return pelton::physical_flux(eos, {eos.density(p), u}, s);
    } else {
      if (!(p > -eos.B())) return pelton::hll_flux(eos, l, r, s);
      const Real donor = u > s ? l.rho : r.rho;
      return {donor * (u - s), eos.density(p) * (u - s) * u + p, true};
    }
  }
};
using DonorCellMassFlux = AcousticMutant<AcousticFlaw::donor_cell_mass>;
using AcousticVacuum = AcousticMutant<AcousticFlaw::early_vacuum>;

// A correct solver that claims a stricter accuracy class than its own.
template <class Solver>
class ClaimsStricter final : public RiemannSolver {
 public:
  ClaimsStricter(const Solver& solver, RiemannAccuracy claim) : RiemannSolver(solver.eos()), solver_(solver), claim_(claim) {}
  pelton::RiemannResult solve(const pelton::RiemannBatch& b) const override { return solver_.solve(b); }
  [[nodiscard]] RiemannAccuracy accuracy() const override { return claim_; }
  [[nodiscard]] bool runs_through_vacuum() const override { return solver_.runs_through_vacuum(); }

 private:
  Solver solver_;
  RiemannAccuracy claim_;
};

// Exact where a solution exists; beyond the vacuum threshold some other answer.
enum class VacuumAnswer {
  nan,           ///< ok = false with NaN fluxes
  zero,          ///< ok = false with (0, 0): the plugin guide's old advice
  rusanov_ok,    ///< ok = true with the Rusanov flux, without declaring runs_through_vacuum()
};
class BadVacuum final : public PointwiseRiemann<BadVacuum> {
 public:
  BadVacuum(const Tait& eos, VacuumAnswer answer) : PointwiseRiemann(eos), exact_(eos), rusanov_(eos), answer_(answer) {}
  RiemannFlux flux(RiemannState l, RiemannState r, Real s) const {
    const RiemannFlux f = exact_.flux(l, r, s);
    if (f.ok) return f;
    switch (answer_) {
      case VacuumAnswer::nan: return {std::nan(""), std::nan(""), false};
      case VacuumAnswer::zero: return {0.0, 0.0, false};
      case VacuumAnswer::rusanov_ok: return rusanov_.flux(l, r, s);
    }
    return f;
  }

 private:
  Exact exact_;
  Rusanov rusanov_;
  VacuumAnswer answer_;
};

// Exact fluxes, but its batch reports failed = n when every interface was solved (what
// riemann.hpp's comment once said) instead of RiemannResult::none.
class FailedIsN final : public RiemannSolver {
 public:
  explicit FailedIsN(const Tait& eos) : RiemannSolver(eos), exact_(eos) {}
  pelton::RiemannResult solve(const pelton::RiemannBatch& b) const override {
    pelton::RiemannResult r = exact_.solve(b);
    if (r.ok()) r.failed = b.n;
    return r;
  }

 private:
  Exact exact_;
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

TEST(RiemannConformance, BatchConsistencyFailsWhenNoFailureIsReportedAsN) {
  expect_fails(FailedIsN(water), "failed-is-n", "batch-consistency");
}

TEST(RiemannConformance, WeakWaveAgreementFailsOnAWrongMassFluxWithTheRightMomentum) {
  const DonorCellMassFlux solver(water);
  expect_fails(solver, "donor-cell-mass", "weak-waves-vs-exact");
  // Consistency, symmetry and the vacuum contract cannot see it (Galilean consistency does,
  // through M' = M + a m on strong waves; on weak waves only the mass half of this check).
  const auto all = pelton::check_riemann(solver, "donor-cell-mass");
  for (const char* check : {"consistency", "mirror-symmetry", "positivity", "vacuum-contract"})
    EXPECT_TRUE(result(all, check).passed) << check << ": " << result(all, check).detail;
  EXPECT_NE(result(all, "weak-waves-vs-exact").detail.find("accuracy class second-order"), std::string::npos);
}

TEST(RiemannConformance, WeakWaveAgreementFailsForASolverClaimingAStricterClass) {
  // Rusanov is first order: claiming second order fails, its own class passes.
  expect_fails(ClaimsStricter<Rusanov>(Rusanov(water), RiemannAccuracy::second_order), "rusanov-as-second",
               "weak-waves-vs-exact");
  EXPECT_TRUE(result(pelton::check_riemann(Rusanov(water), "rusanov"), "weak-waves-vs-exact").passed);
  // Second-order solvers claiming exact (the default of a solver that declares nothing).
  expect_fails(ClaimsStricter<Hll>(Hll(water), RiemannAccuracy::exact), "hll-as-exact", "weak-waves-vs-exact");
  expect_fails(ClaimsStricter<Roe>(Roe(water, 0.1), RiemannAccuracy::exact), "roe-as-exact", "weak-waves-vs-exact");
}

TEST(RiemannConformance, VacuumContractFailsOnNanBeyondTheThreshold) {
  expect_fails(BadVacuum(water, VacuumAnswer::nan), "nan-vacuum", "vacuum-contract");
}

TEST(RiemannConformance, VacuumContractFailsOnZeroFluxesBeyondTheThreshold) {
  expect_fails(BadVacuum(water, VacuumAnswer::zero), "zero-vacuum", "vacuum-contract");
}

TEST(RiemannConformance, VacuumContractFailsOnOkTrueBeyondTheThreshold) {
  expect_fails(BadVacuum(water, VacuumAnswer::rusanov_ok), "ok-beyond-vacuum", "vacuum-contract");
}

TEST(RiemannConformance, VacuumContractFailsWhenAFailedInterfaceHasOtherValues) {
  // RefusesStrongWaves says ok = false on strong waves but leaves HLL's fluxes there.
  expect_fails(RefusesStrongWaves(water), "refuses-strong", "vacuum-contract");
}

TEST(RiemannConformance, VacuumThresholdFailsForASolverThatReportsVacuumAtTheAcousticLimit) {
  const auto all = pelton::check_riemann(AcousticVacuum(water), "acoustic-vacuum");
  const auto& r = result(all, "vacuum-threshold");
  EXPECT_FALSE(r.passed) << r.detail;
  // The bisection names where it stops: 2 c0 / gamma of 4 c0 / (gamma - 1) = 0.4286 at rho0.
  EXPECT_NE(r.detail.find("rho0 | rho0: 0.4286"), std::string::npos) << r.detail;
  // The other contracts are met: only this check sees it.
  for (const char* check : {"consistency", "mirror-symmetry", "vacuum-contract", "batch-consistency"})
    EXPECT_TRUE(result(all, check).passed) << check << ": " << result(all, check).detail;
}

TEST(RiemannConformance, InTreeSolversPassTheNewChecksInTheirDeclaredClass) {
  const Linearized<AcousticVariant::averaged> averaged(water);
  const Linearized<AcousticVariant::impedance> impedance(water);
  const Exact exact(water);
  const Hll hll(water);
  const Rusanov rusanov(water);
  const Roe roe(water, 0.1);
  const std::vector<std::pair<const RiemannSolver*, std::string>> solvers = {
      {&averaged, "linearized"}, {&impedance, "linearized-impedance"}, {&exact, "exact"},
      {&hll, "hll"},             {&rusanov, "rusanov"},                 {&roe, "roe"}};
  for (const auto& [solver, name] : solvers) {
    const auto all = pelton::check_riemann(*solver, name);
    for (const auto& r : all) EXPECT_TRUE(r.passed) << name << " " << r.check << ": " << r.detail;
    std::cout << "  " << name << ": " << result(all, "weak-waves-vs-exact").detail << "\n";
  }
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
  EXPECT_EQ(pelton::check_riemann(Hll(water), "hll").size(), 8u);
  EXPECT_EQ(pelton::check_riemann(Exact(water), "exact").size(), 10u);
}

}  // namespace
