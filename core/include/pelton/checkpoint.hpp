#pragma once
// Checkpoints: everything a run needs to continue bit-for-bit where it stopped (every
// domain's evolved state and the derived data its future depends on, the coupling's
// geometry key, the clock), plus what it was made with (the validated scene, the plugin
// versions), so that a restart with a different scene or build is refused clearly.
//
// File layout (docs/checkpoints.md): a text line "PELTON-CHECKPOINT <format>", a line with
// the byte length of a JSON header, the header, then the arrays as raw IEEE-754 doubles
// in the byte order the header names, checked by a 64-bit FNV-1a hash of the payload.
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/types.hpp"

namespace pelton {

class Scene;

/// A checkpoint that cannot be read or does not fit the scene; the message names the file.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int checkpoint_format = 1;

/// The run loop's clock and counters at the checkpoint.
struct CheckpointClock {
  Real t = 0;
  std::size_t steps = 0;
  std::size_t snapshot = 0;  ///< index of the next profile_NNNN.csv
  Real next_output = std::numeric_limits<Real>::infinity();
  Real next_checkpoint = std::numeric_limits<Real>::infinity();
  /// The next probes.csv row (infinity without probes). Absent from checkpoints written
  /// before probes: such a restart schedules them from its own time.
  Real next_probe = std::numeric_limits<Real>::infinity();
  double wall_time_s = 0;  ///< wall time of the run so far, over all its segments
  std::size_t segments = 1;  ///< 1 + number of restarts behind this checkpoint
  Totals initial;            ///< totals at t = 0, so that drifts stay relative to the start
};

struct Checkpoint {
  struct DomainData {
    std::string name, method;
    std::vector<Real> state;  ///< Domain::state()
    std::vector<Real> extra;  ///< Domain::checkpoint_extra()
  };
  std::string pelton_version;
  std::string scene_file;
  /// The validated scene, every key with its value (defaults included): dotted key -> TOML.
  std::vector<std::pair<std::string, std::string>> scene;
  std::vector<std::pair<std::string, std::string>> plugins;  ///< plugin -> version
  CheckpointClock clock;
  std::vector<DomainData> domains;
  std::vector<Real> coupling;  ///< CouplingManager::checkpoint()
};

/// Atomic (temporary file + rename), streamed from the arrays (no copy of the payload).
/// Throws std::runtime_error when the file cannot be written.
void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c);
/// The same, abandoned (WriteInterrupted, no file) when `stop` returns true at a flush.
void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c, const std::function<bool()>& stop);
/// Size of a checkpoint holding `reals` reals (payload plus a header allowance).
[[nodiscard]] std::size_t checkpoint_bytes_estimate(std::size_t reals);
/// Throws CheckpointError for a missing, truncated, corrupted or foreign file.
[[nodiscard]] Checkpoint read_checkpoint(const std::filesystem::path& file);

/// `path` itself if it is a file; for a folder, its checkpoint with the highest step.
/// Throws CheckpointError when there is none.
[[nodiscard]] std::filesystem::path find_checkpoint(const std::filesystem::path& path);
/// checkpoint_<step>.ckpt
[[nodiscard]] std::string checkpoint_file_name(std::size_t step);
/// The step of a checkpoint_<step>.ckpt file name; nullopt for other names.
[[nodiscard]] std::optional<std::size_t> checkpoint_step(std::string_view file_name);
/// The checkpoints in `dir`, oldest (lowest step) first.
[[nodiscard]] std::vector<std::filesystem::path> list_checkpoints(const std::filesystem::path& dir);

/// Every key of the validated scene with its value as TOML, in a stable order.
[[nodiscard]] std::vector<std::pair<std::string, std::string>> scene_values(const Scene& scene);
/// A key whose value differs between a recorded scene (a checkpoint's, a summary's) and
/// `scene`: `then` or `now` is empty where the key exists on one side only.
struct SceneValueDifference {
  std::string key;
  std::optional<std::string> then, now;
};
/// The differences between `recorded` (scene_values() of an earlier scene) and `scene`,
/// recorded keys first, in key order; keys for which `ignore` returns true are left out.
[[nodiscard]] std::vector<SceneValueDifference> scene_value_differences(
    const std::vector<std::pair<std::string, std::string>>& recorded, const Scene& scene,
    bool (*ignore)(std::string_view) = nullptr);
/// Keys a restart may change: how long to run and what to write (run.end_time,
/// run.max_steps, run.output_every, run.stop_writes, run.checkpoint_*). Everything else is physics.
[[nodiscard]] bool restart_may_change(std::string_view key);
/// The restart would have nothing to run: the scene's run.end_time is at or before the
/// checkpoint's time. The message gives both times (restart_mismatches() includes it).
[[nodiscard]] std::optional<std::string> restart_end_time_problem(const Checkpoint& c, const Scene& scene);
/// Why `c` cannot continue `scene` with these plugins: one line per difference (scene keys
/// with both values, plugin versions, Pelton version); empty when the restart is exact.
[[nodiscard]] std::vector<std::string> restart_mismatches(
    const Checkpoint& c, const Scene& scene, const std::vector<std::pair<std::string, std::string>>& plugins);

}  // namespace pelton
