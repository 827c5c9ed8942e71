#pragma once
// Explicit time integration shared by every domain (forward Euler, SSP-RK2, SSP-RK3 in
// Shu-Osher form). The integrator only combines state vectors; domains provide rhs().
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pelton/domain.hpp"

namespace pelton {

enum class TimeScheme { euler, ssp_rk2, ssp_rk3 };
std::optional<TimeScheme> time_scheme_from_string(std::string_view s);
inline constexpr const char* time_scheme_names[] = {"euler", "ssp-rk2", "ssp-rk3"};

/// A failure with the domain it happened in (empty: a failure of the run as a whole, such
/// as run.max_steps or a collapsed time step).
struct StepFailure {
  std::string domain;
  Failure failure;
  /// Which parts of `failure` describe a point: its index and position (false for failures
  /// of a domain as a whole), and its state rho, v (false when only a position is known).
  bool has_point = true;
  bool has_state = true;
  /// Why it probably happened, when the run loop can tell (e.g. a time step above the
  /// stable CFL number); printed next to `failure.what`.
  std::string likely_cause = {};
  /// Not a failure of the state: the step was abandoned at a stop request
  /// (Integrator::set_stop()); the states are partly advanced, for the caller to roll back.
  bool abandoned = false;
  /// A distributed run: another rank failed (its diagnostic is shared by the run loop).
  bool remote = false;
};

class Integrator {
 public:
  explicit Integrator(TimeScheme scheme) : scheme_(scheme) {}
  [[nodiscard]] TimeScheme scheme() const { return scheme_; }
  [[nodiscard]] int stages() const;

  /// Advances `domains` together from t to t + dt. Before each stage's right-hand
  /// sides, before_stage(stage_time) is called (coupling exchange); it may be empty.
  /// Returns the first failure (Riemann vacuum reported by rhs), leaving states as they
  /// were at the failing stage.
  std::optional<StepFailure> step(std::span<Domain* const> domains,
                                  std::span<const std::string> names, Real t, Real dt,
                                  const std::function<void(Real)>& before_stage = {});
  /// Asked before every stage and between the domains' right-hand sides: true abandons
  /// the step (a StepFailure with `abandoned`), so that a stop waits for one stage, not a
  /// whole step. Empty (the default): steps are never abandoned.
  void set_stop(std::function<bool()> stop) { stop_ = std::move(stop); }
  /// A distributed run (docs/adr/0012-distributed-runs.md): after each stage the ranks
  /// agree whether any of them failed, so that all leave the step together (a rank that
  /// left alone would leave the others waiting at its next halo exchange). A rank whose
  /// own domains did not fail returns a failure with `remote` set.
  void set_communicator(std::shared_ptr<const Communicator> comm) { comm_ = std::move(comm); }

 private:
  std::function<bool()> stop_;
  std::shared_ptr<const Communicator> comm_;
  TimeScheme scheme_;
  std::vector<std::vector<Real>> u0_, k_;
};

}  // namespace pelton
