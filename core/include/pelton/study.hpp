#pragma once
// Parameter studies (`pelton study`): a sweep of scenes and overrides, run in-process one
// after the other, summarised as error against run time (work-precision).
//
// A study file (TOML, docs/studies.md) has a [study] table and one [[series]] table per
// line of the plot; each series names a scene (relative to the study file), overrides
// applied to every run, and an optional sweep of one key (or several keys in step).
// run_study writes study.csv, work_precision.png and report.md into its output folder and
// every run's summary.json and final.csv into runs/<label>_<value>/.
#include <filesystem>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pelton/params.hpp"
#include "pelton/scene.hpp"

namespace pelton {

/// One override as the study file gave it, with where it was given.
struct StudyOverride {
  std::string key;    ///< dotted scene key
  std::string value;  ///< TOML text
  SourcePos pos;      ///< where the study file gave it
  [[nodiscard]] Override to_override() const { return {key, value}; }
};

/// What a run is expected to do (docs/studies.md, "Expected outcomes").
enum class Expect {
  success,  ///< completes (exit 0)
  failure,  ///< stops with a numerical failure (exit 3), optionally with a given diagnostic
  any,      ///< completes with finite values, or stops with a numerical failure (exit 3)
  probe,    ///< a bisection probe: stable or unstable are both outcomes, not failures
};

/// Per-series options for hard (stability) cases.
struct StudyCaseOptions {
  Expect expect = Expect::success;
  std::string diagnostic;  ///< with expect = failure: text the failure message must contain
  Real jitter = 0;         ///< random particle displacement, a fraction of the local spacing
  std::int64_t seed = 1;   ///< of the jitter
  Real periods = 0;        ///< > 0: report the amplitude ratio per period over that many periods
};

/// Bisection of one scene key for the largest stable value (docs/studies.md, "Bisection").
struct StudyBisection {
  std::string key;
  Real lo = 0, hi = 0, tol = 0;
  Real max_error_ratio = 2.0;  ///< stable: L1(rho) <= this times the L1(rho) of the lo run
  Real max_tv_ratio = 1.1;     ///< stable: total variation of rho <= this times that of the lo run
  SourcePos pos;
};

/// One run of a series: the scene with the series' overrides and one sweep point.
struct StudyRun {
  std::string label;       ///< the series label
  std::string value;       ///< the sweep point as shown ("500", "800/200"); "" without a sweep
  std::string name;        ///< run folder name under runs/, unique within the study
  std::filesystem::path scene;        ///< resolved scene path
  std::string scene_text;             ///< the scene path as written in the study file
  std::vector<StudyOverride> overrides;  ///< series `set` first, then the sweep keys
  std::size_t series = 0;                ///< index of the series in the study
  StudyCaseOptions options;
  std::optional<Real> bisect_value;      ///< a bisection probe: the value of the bisected key
};

/// One point of a sweep: a TOML value per sweep key.
struct SweepPoint {
  std::vector<std::string> values;  ///< TOML text, one per key
  std::string shown;                ///< as a person reads it: "500", "800/200", "minmod"
  SourcePos pos;
};

struct StudySeries {
  std::string label;
  std::filesystem::path scene;  ///< resolved (relative to the study file's folder)
  std::string scene_text;       ///< as written
  SourcePos pos;                ///< the [[series]] table
  std::vector<StudyOverride> set;
  std::vector<std::string> sweep_keys;  ///< empty: a single run
  std::vector<SweepPoint> sweep;
  StudyCaseOptions options;
  std::optional<StudyBisection> bisect;  ///< instead of a sweep
};

struct Study {
  std::filesystem::path file;
  std::string title;
  int repeat = 1;
  std::vector<StudySeries> series;
  /// Every run of every series, in file order; a bisection contributes its first two
  /// probes (lo and hi), the others depend on their outcomes.
  [[nodiscard]] std::vector<StudyRun> runs() const;
};

/// Parses and validates a study file. Throws SceneError with every problem found, each
/// positioned (study.toml:LINE:COL). Scenes are not loaded here (only checked to exist).
Study load_study(const std::filesystem::path& file);
/// Same from text; `name` is the file name used in diagnostics and `base_dir` the folder
/// scene paths are relative to.
Study parse_study(std::string_view text, std::string_view name, const std::filesystem::path& base_dir);

struct StudyOptions {
  std::filesystem::path output_dir;  ///< default: a folder named after the study file, in the working folder
  std::optional<int> repeat;         ///< overrides [study] repeat
  bool plot = true;                  ///< draw work_precision.png
  std::filesystem::path plot_script; ///< default: share/plot/plot_study.py, found automatically
  std::filesystem::path python = "/usr/bin/python3";  ///< Debian's python3 (with matplotlib)
  std::vector<std::filesystem::path> plugin_path;     ///< default: Registry::default_search_path()
};

/// Runs the study. Returns 0 if every run had its expected outcome (by default: succeeded;
/// bisection probes always count as expected), 3 if one did not (a run failed numerically,
/// or a run expected to fail completed or failed otherwise), 2 for a bad study file
/// (nothing is run; diagnostics go to stderr) or a run whose scene was invalid (recorded in
/// study.csv; the other runs still happen), 1 for an internal error of a run. Scene errors
/// take precedence over internal errors over unexpected outcomes.
int run_study(const std::filesystem::path& file, const StudyOptions& options);

}  // namespace pelton
