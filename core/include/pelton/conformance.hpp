#pragma once
// Contract tests of each interface, run by `pelton selftest` (and ctest) against every
// discovered component, in-tree or out-of-tree: plugin authors get them for free.
#include <string>
#include <vector>

#include "pelton/interpolator.hpp"
#include "pelton/kernel.hpp"
#include "pelton/riemann.hpp"

namespace pelton {

struct CheckResult {
  std::string check;   ///< short name, e.g. "consistency", "mirror-symmetry"
  bool passed = false;
  std::string detail;  ///< measured values, tolerance
};

/// Riemann solver contract (core/include/pelton/riemann.hpp): consistency (equal states
/// give the physical flux in the moving frame), mirror symmetry, Galilean consistency,
/// positivity of the interface density on strong cases (no NaN), batch = one-interface
/// calls with the first failing index or RiemannResult::none, weak waves vs the exact flux
/// (mass and momentum) within the tolerance of the class the solver declares by
/// accuracy() (exact: 1e-12; second order: 2 eps^2; first order: 1 eps, in units of rho c
/// and rho c^2), and the vacuum contract (beyond the vacuum threshold ok = false with mass
/// 0 and momentum -B, unless runs_through_vacuum(); the same values wherever ok = false).
/// For the solver named `exact`, also the docs/theory.md §9.1 reference to 1e-7 and the
/// vacuum threshold itself.
std::vector<CheckResult> check_riemann(const RiemannSolver& solver, const std::string& name);

/// Kernel contract in 1D, 2D and 3D: integrates to 1, derivative matches finite
/// differences, compact support, non-negative, monotone non-increasing. With
/// h_over_dx > 0 (pass the schema default of the kernel's `h_over_dx`), also the first
/// moment M1 = sum_j w_j (x_j - x_i) dW/dx_i on a uniform 1D lattice, |M1 - 1| <= 5e-3
/// (docs/theory.md §2.6).
std::vector<CheckResult> check_kernel(const Kernel& kernel, const std::string& name,
                                      Real h_over_dx = 0);

/// M1 = sum_j w_j (x_j - x_i) dW/dx_i on a uniform 1D lattice (dx = 1, h = h_over_dx);
/// 1 for an exact discrete derivative of linear fields, see docs/theory.md §2.6.
[[nodiscard]] Real lattice_first_moment(const Kernel& kernel, Real h_over_dx);

/// Interpolator contract on scattered points in 1D (and 2D): reproduces polynomials up to
/// order(); weights of each target sum to 1.
std::vector<CheckResult> check_interpolator(const Interpolator& interp, const Kernel& kernel,
                                            const std::string& name);

}  // namespace pelton
