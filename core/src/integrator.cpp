// SSP Runge-Kutta schemes in Shu-Osher form: every stage is
//     u <- a u0 + b (u + dt L(u)),
// a convex combination of forward-Euler steps, so any property forward Euler keeps under
// the CFL bound (positivity of rho and w) the scheme keeps too.
// docs/theory.md §6.1.
#include "pelton/integrator.hpp"

#include <omp.h>

#include <algorithm>

#include "pelton/parallel.hpp"

namespace pelton {

namespace {
struct Stage {
  Real a, b, c;  // weights of u0 and of the Euler step; stage time t + c dt
};
constexpr Stage kEuler[] = {{0.0, 1.0, 0.0}};
constexpr Stage kRk2[] = {{0.0, 1.0, 0.0}, {0.5, 0.5, 1.0}};
constexpr Stage kRk3[] = {{0.0, 1.0, 0.0}, {0.75, 0.25, 1.0}, {1.0 / 3.0, 2.0 / 3.0, 0.5}};

std::span<const Stage> stages_of(TimeScheme s) {
  switch (s) {
    case TimeScheme::euler: return kEuler;
    case TimeScheme::ssp_rk2: return kRk2;
    case TimeScheme::ssp_rk3: return kRk3;
  }
  return kEuler;
}
}  // namespace

std::optional<TimeScheme> time_scheme_from_string(std::string_view s) {
  if (s == "euler") return TimeScheme::euler;
  if (s == "ssp-rk2") return TimeScheme::ssp_rk2;
  if (s == "ssp-rk3") return TimeScheme::ssp_rk3;
  return std::nullopt;
}

int Integrator::stages() const { return static_cast<int>(stages_of(scheme_).size()); }

std::optional<StepFailure> Integrator::step(std::span<Domain* const> domains,
                                            std::span<const std::string> names, Real t, Real dt,
                                            const std::function<void(Real)>& before_stage) {
  const std::size_t nd = domains.size();
  u0_.resize(nd);
  k_.resize(nd);
  for (std::size_t d = 0; d < nd; ++d) {
    const auto u = domains[d]->state();
    assign_parallel(u0_[d], u);
    k_[d].resize(u.size());
  }
  const auto all = stages_of(scheme_);
  const bool distributed = comm_ && comm_->size() > 1;
  for (std::size_t s = 0; s < all.size(); ++s) {
    std::optional<StepFailure> failed;
    const Stage& st = all[s];
    const Real ts = t + st.c * dt;
    // The state written by this stage approximates the solution at the next stage's time.
    const Real t_after = t + (s + 1 < all.size() ? all[s + 1].c : 1.0) * dt;
    if (before_stage) before_stage(ts);
    for (std::size_t d = 0; d < nd; ++d) {
      if (stop_ && stop_()) {
        StepFailure f{d < names.size() ? names[d] : "", Failure{"step abandoned at a stop request"}};
        f.has_point = f.has_state = false;
        f.abandoned = true;
        return f;
      }
      if (auto f = domains[d]->rhs(ts, k_[d])) {
        StepFailure sf{d < names.size() ? names[d] : "", *f};
        // A domain that saw the stop request (Context::stop_requested) returns early with a
        // failure: the step is abandoned, not failed.
        if (stop_ && stop_()) sf.abandoned = true, sf.has_point = sf.has_state = false;
        if (!distributed) return sf;
        // The other domains' right-hand sides still run: their halo exchanges pair with
        // the other ranks'.
        if (!failed) failed = std::move(sf);
      }
    }
    if (distributed && comm_->any(failed.has_value())) {
      if (failed) return failed;
      StepFailure sf{"", Failure{"failure on another rank"}};
      sf.has_point = sf.has_state = false;
      sf.remote = true;
      return sf;
    }
    for (std::size_t d = 0; d < nd; ++d) {
      auto u = domains[d]->state();
      const Real* u0 = u0_[d].data();
      const Real* k = k_[d].data();
      Real* up = u.data();
      const std::size_t n = u.size();
      const Real a = st.a, b = st.b;
      // Element by element: the same result on any number of threads.
#pragma omp parallel for schedule(static) if (n > vector_parallel_min && omp_get_max_threads() > 1)
      for (std::size_t i = 0; i < n; ++i) up[i] = a * u0[i] + b * (up[i] + dt * k[i]);
      domains[d]->state_changed(t_after);
    }
  }
  return std::nullopt;
}

}  // namespace pelton
