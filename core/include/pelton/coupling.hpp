#pragma once
// Coupling manager: joins particle (SPH-ALE) and mesh (FV) domains that overlap
// (docs/theory.md §7). Per geometry change it tags cut/covered particles, computes
// w_bar and x_bar and builds interpolation weights particles -> FV coupled ghosts; per
// step it exchanges data and advances the domains (global step or FV sub-cycling).
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/integrator.hpp"
#include "pelton/interpolator.hpp"

namespace pelton {

enum class CouplingTimeStepping { global, subcycle };

struct CouplingStats {
  std::size_t cut = 0;       ///< particles partly covered by FV cells (last step)
  std::size_t covered = 0;   ///< particles fully covered (w_bar = 0)
  std::size_t retags = 0;    ///< geometry updates
  std::size_t substeps = 0;  ///< FV steps taken in total
  double seconds = 0;        ///< wall time spent in coupling work (tagging, weights, exchange)
};

class CouplingManager {
 public:
  /// `coupling` is the validated [coupling] table; `domains` all domains of the scene
  /// by name. Throws SceneError (positioned via coupling.diag) for unsupported layouts.
  CouplingManager(const Params& coupling, std::vector<std::pair<std::string, Domain*>> domains,
                  std::shared_ptr<Interpolator> interpolator, const Context& ctx);
  ~CouplingManager();

  [[nodiscard]] CouplingTimeStepping time_stepping() const;
  /// The step the run loop takes: global mode = min over all domains; subcycle = min
  /// over particle domains only (FV sub-cycles inside advance()).
  [[nodiscard]] Real stable_dt(Real cfl) const;
  /// Advances every domain from t to t + dt, exchanging coupling data.
  std::optional<StepFailure> advance(Integrator& integrator, Real t, Real dt, Real cfl);
  /// Conserved totals of the coupled system (particles with w_bar, plus cells).
  [[nodiscard]] Totals totals() const;
  /// Samples of a domain with norm weights of the composite solution (particles: w_bar).
  [[nodiscard]] Samples samples(const std::string& domain) const;
  /// Points [begin, end) of samples(domain), without faces (Domain::sample_range()).
  [[nodiscard]] Samples sample_range(const std::string& domain, std::size_t begin, std::size_t end) const;
  [[nodiscard]] const CouplingStats& stats() const;
  /// run.max_steps for the FV side too: sub-cycling fails (before stepping) when the FV
  /// steps of the run would exceed it, instead of running practically for ever.
  void limit_fv_steps(std::size_t max_steps);
  /// What the coupling holds (tags, weights, ghost values), for `pelton run --explain`.
  [[nodiscard]] std::vector<MemoryUse> memory() const;

  /// What a restart needs besides the domains' own checkpoints (the particle geometry of
  /// the last re-tag, counters).
  [[nodiscard]] std::vector<Real> checkpoint() const;
  /// After every domain was restored: tags, weights, overlap and ghost values as they were.
  /// Throws std::invalid_argument for data that does not fit.
  void restore(std::span<const Real> data);

 private:
  [[nodiscard]] Samples samples_of(const std::string& domain,
                                   std::optional<std::pair<std::size_t, std::size_t>> range) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pelton
