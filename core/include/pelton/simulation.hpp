#pragma once
// The run loop: builds the domains of a validated scene, advances them to run.end_time
// (through the CouplingManager when domains overlap), checks the state every step, and
// writes outputs (final.csv, summary.json) into the output folder.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pelton/coupling.hpp"
#include "pelton/integrator.hpp"
#include "pelton/registry.hpp"
#include "pelton/scene.hpp"

namespace pelton {

struct RunOptions {
  std::filesystem::path output_dir;
  bool progress = true;   ///< progress line (simulated time, step, ETA) on long runs
  bool write_files = true;
};

struct ErrorNorms {
  Real L1 = 0, L2 = 0, Linf = 0;
};

struct RunResult {
  int exit_code = 0;  ///< 0 ok, 3 numerical failure
  std::size_t steps = 0;
  Real end_time = 0;       ///< time of the state in final.csv (the last good one on failure)
  Real failure_time = 0;   ///< time at which the failing step started
  double wall_time_s = 0;
  std::optional<StepFailure> failure;
  std::optional<ErrorNorms> err_rho, err_u, err_p;
  Real mass_drift = 0, momentum_drift = 0;
  std::size_t points = 0;
  std::optional<CouplingStats> coupling;
};

class Simulation {
 public:
  Simulation(const Scene& scene, Registry& registry);
  ~Simulation();
  RunResult run(const RunOptions& options);

  /// Built domains, by scene order (for tests).
  [[nodiscard]] const std::vector<std::pair<std::string, std::shared_ptr<Domain>>>& domains() const {
    return domains_;
  }
  /// Samples of every domain with composite norm weights, for output and error norms.
  [[nodiscard]] std::vector<std::pair<std::string, Samples>> samples() const;
  [[nodiscard]] Totals totals() const;

 private:
  const Scene& scene_;
  Registry& registry_;
  Context ctx_;
  std::vector<std::pair<std::string, std::shared_ptr<Domain>>> domains_;
  std::unique_ptr<CouplingManager> coupling_;
  std::shared_ptr<Interpolator> interpolator_;
};

/// Error norms of a sample set against the reference at time t (volume-weighted:
/// L1 = sum w|e| / sum w, L2 = sqrt(sum w e^2 / sum w), Linf = max |e| over w > 0).
void error_norms(const std::vector<std::pair<std::string, Samples>>& samples,
                 const ReferenceSolution& ref, Real t, const Tait& eos, ErrorNorms& rho,
                 ErrorNorms& u, ErrorNorms& p);

}  // namespace pelton
