#pragma once
// The run loop: builds the domains of a validated scene, advances them to run.end_time
// (through the CouplingManager when domains overlap), checks the state every step, and
// writes outputs (final.csv, summary.json) into the output folder.
#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pelton/checkpoint.hpp"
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

/// Where a run starts and what may stop it. Kept apart from RunOptions so that the
/// designated initialisers callers write for RunOptions stay complete.
struct RunControl {
  /// Continue from this checkpoint (checked against the scene with restart_mismatches()).
  std::shared_ptr<const Checkpoint> restart;
  std::filesystem::path restart_file;  ///< where `restart` came from, for the summary
  /// Set (to the signal number) by a signal handler: the run stops at the end of the
  /// current step, writes a checkpoint, final.csv and summary.json ("interrupted") and
  /// returns exit code 128 + signal.
  const std::atomic<int>* interrupt = nullptr;
};

struct ErrorNorms {
  Real L1 = 0, L2 = 0, Linf = 0;
};

/// Running sums of error_norms(), fed one domain's samples at a time (same bits as
/// error_norms() over the same domains in the same order).
struct ErrorNormSums {
  Real wsum = 0;
  ErrorNorms rho, u, p;
  /// 2D/3D: the y and z velocity components, and |v - v_ref| (every component at once).
  ErrorNorms v, w, velocity;
  void add(const Samples& s, const ReferenceSolution& ref, Real t, const Tait& eos);
  void finish(ErrorNorms& rho_out, ErrorNorms& u_out, ErrorNorms& p_out) const;
  /// v, w and |v - v_ref| normalised like finish() (meaningful in 2D/3D; w in 3D).
  void finish_velocity(ErrorNorms& v_out, ErrorNorms& w_out, ErrorNorms& velocity_out) const;
};

struct RunResult {
  int exit_code = 0;  ///< 0 ok, 3 numerical failure, 128 + signal when interrupted
  std::size_t steps = 0;
  Real end_time = 0;       ///< time of the state in final.csv (the last good one on failure)
  Real failure_time = 0;   ///< time at which the failing step started
  double wall_time_s = 0;
  std::optional<StepFailure> failure;
  std::optional<ErrorNorms> err_rho, err_u, err_p;
  /// 2D/3D: the y (and 3D: z) velocity component, and |v - v_ref| (summary.json errors.v,
  /// errors.w, errors.velocity); empty in 1D.
  std::optional<ErrorNorms> err_v, err_w, err_velocity;
  Real mass_drift = 0, momentum_drift = 0;
  std::size_t points = 0;
  std::optional<CouplingStats> coupling;
  int signal = 0;  ///< the signal that interrupted the run (0: not interrupted)
  /// The stop abandoned the step in progress (steps longer than 0.25 s, simulation.cpp):
  /// the run ends at the state before it, restored from the in-memory checkpoint.
  bool abandoned_step = false;
  std::vector<std::filesystem::path> checkpoints;  ///< written by this run, in order
  /// final.csv was written (false: not asked for, run.stop_writes, or abandoned by a stop
  /// that ran out of its time budget).
  bool final_csv_written = false;
};

class Simulation {
 public:
  Simulation(const Scene& scene, Registry& registry);
  ~Simulation();
  RunResult run(const RunOptions& options, const RunControl& control = {});

  /// Built domains, by scene order (for tests).
  [[nodiscard]] const std::vector<std::pair<std::string, std::shared_ptr<Domain>>>& domains() const {
    return domains_;
  }
  /// The coupling manager, when the scene has overlapping domains.
  [[nodiscard]] const CouplingManager* coupling() const { return coupling_.get(); }
  /// Samples of every domain with composite norm weights, for output and error norms.
  [[nodiscard]] std::vector<std::pair<std::string, Samples>> samples() const;
  /// Samples of domain k alone.
  [[nodiscard]] Samples samples(std::size_t k) const;
  /// Points [begin, end) of samples(k), without faces.
  [[nodiscard]] Samples sample_range(std::size_t k, std::size_t begin, std::size_t end) const;
  /// Points per piece when output streams a domain (sample_range): 8192 points, 0.3 to
  /// 0.6 MB of samples, a constant that stays small against the run even at 1e5 points.
  static constexpr std::size_t kSamplePiece = std::size_t{1} << 13;
  /// Calls f(domain index, piece) for every domain's samples in pieces of kSamplePiece
  /// points, in order: one piece in memory at a time. A distributed run (several ranks):
  /// collective; rank 0 gathers every domain whole, ordered by global id, and is the only
  /// one f is called on (docs/adr/0012-distributed-runs.md).
  void for_each_sample_piece(const std::function<void(std::size_t, const Samples&)>& f) const;
  /// Streams the samples CSV of every domain to `file` (atomically), one piece of a domain's
  /// samples in memory at a time; adds them to `norms` (against the reference at t) when given.
  /// Throws WriteInterrupted when `stop` returns true while writing (no file is left).
  void write_samples_csv(const std::filesystem::path& file, const std::function<bool()>& stop = {},
                         ErrorNormSums* norms = nullptr, Real t = 0) const;
  /// Summed over ranks (collective in a distributed run).
  [[nodiscard]] Totals totals() const;

  /// Everything needed to continue from the current state (at a step boundary).
  [[nodiscard]] Checkpoint checkpoint(const CheckpointClock& clock) const;
  /// The same into `c`, reusing its vectors' memory (the run loop refreshes one every step).
  void checkpoint_into(Checkpoint& c, const CheckpointClock& clock) const;
  /// Puts every domain and the coupling into the checkpoint's state. Throws
  /// CheckpointError when the checkpoint's domains do not fit this scene.
  void restore(const Checkpoint& c);

 private:
  /// Domain k's points' global ids from every rank, on rank 0 in rank order (collective).
  [[nodiscard]] std::vector<std::uint64_t> gathered_ids(std::size_t k) const;
  /// Domain k's samples from every rank, on rank 0 in global-id order (collective).
  [[nodiscard]] Samples gathered_samples(std::size_t k) const;
  /// Domain k's state from every rank, on rank 0 in the one-rank layout (collective).
  [[nodiscard]] std::vector<Real> gathered_state(std::size_t k) const;
  /// Refuses (SceneError, positioned) what a distributed run does not do yet.
  void check_distributed() const;

  const Scene& scene_;
  Registry& registry_;
  Context ctx_;
  /// Context::stop_requested is true while a step that may be abandoned runs (its start is
  /// kept as a checkpoint) and the run's interrupt flag is set.
  std::atomic<bool> abandonable_{false};
  std::atomic<const std::atomic<int>*> interrupt_{nullptr};
  std::vector<std::pair<std::string, std::shared_ptr<Domain>>> domains_;
  std::unique_ptr<CouplingManager> coupling_;
  std::shared_ptr<Interpolator> interpolator_;
};

/// The first time of the schedule next, next + every, next + 2 every, ... after `now`,
/// computed without repeated addition (an interval below the spacing of doubles at `now`
/// adds nothing, and a loop of additions would never end). When the schedule cannot be
/// represented that finely, the next double after `now`: an output is then due at every
/// step, never more than one. When one interval passed, it is next + every (one addition).
[[nodiscard]] Real next_scheduled_time(Real next, Real every, Real now);
/// A wall-clock duration of bounded width for the progress line: "12.3 s", "4.5 min",
/// "2.0 h", "3.1 days", or "> 1e6 s" (also for inf and NaN).
[[nodiscard]] std::string progress_duration_text(double seconds);

/// Error norms of a sample set against the reference at time t (volume-weighted:
/// L1 = sum w|e| / sum w, L2 = sqrt(sum w e^2 / sum w), Linf = max |e| over w > 0).
void error_norms(const std::vector<std::pair<std::string, Samples>>& samples,
                 const ReferenceSolution& ref, Real t, const Tait& eos, ErrorNorms& rho,
                 ErrorNorms& u, ErrorNorms& p);

}  // namespace pelton
