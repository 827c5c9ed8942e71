#pragma once
// What the user hands Pelton, checked before it is trusted: text quoted back in messages
// (escape_user), input files (scene, study, checkpoint, summary: regular files only, read
// without blocking), output folders and files (checked before a run starts), and the
// inputs a run summary records (provenance, `pelton run summary.json`).
#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pelton {

/// `s` safe to print in a diagnostic: control characters as \n, \r, \t, \xNN (NUL is
/// \x00), C1 controls, bidi controls (U+202A-U+202E, U+2066-U+2069, U+200E, U+200F,
/// U+061C) and invisible format characters (U+200B-U+200D, U+2028, U+2029, U+FEFF,
/// U+00AD) as \uXXXX, and bytes that are not UTF-8 as \xNN. Other text is unchanged.
/// Every message that quotes user input goes through it (Diagnostic::str does).
[[nodiscard]] std::string escape_user(std::string_view s);

/// An input or output path that cannot be used; what() is the whole message
/// ("PATH: error: ..." or "error: --output PATH: ..."), already escaped.
class PathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output that could not be written at the end of a run (disk full): what() names
/// every file that failed; the others, and everything written before, were kept.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// "a directory", "a FIFO (named pipe)", "a character device", "a block device",
/// "a socket", "a regular file", "a symbolic link", or "missing".
[[nodiscard]] std::string file_kind(const std::filesystem::path& path);

/// Reads the regular file `file` (at most `max_bytes`) into `out` without blocking;
/// returns why it could not ("it is a directory", "it is a FIFO (named pipe), not a
/// regular file", "it is larger than N MiB", strerror), or "" on success.
[[nodiscard]] std::string read_regular_file(const std::filesystem::path& file, std::size_t max_bytes, std::string& out);

/// The content of `file`, a regular file of at most `max_bytes`. Anything else (a folder,
/// a FIFO, a device, a socket) is refused without blocking: the path is checked with
/// stat, then opened with O_NONBLOCK and checked again with fstat. `what` names it in
/// the message ("scene file", "study file", "checkpoint", "summary").
/// Throws PathError "FILE: error: cannot read the WHAT: REASON".
[[nodiscard]] std::string read_input_file(const std::filesystem::path& file, std::string_view what,
                                          std::size_t max_bytes);

/// The names `pelton run` writes into its output folder.
[[nodiscard]] const std::vector<std::string>& run_output_names();

/// Checks that `dir` can be `option`'s output folder before anything runs: the path fits
/// PATH_MAX and NAME_MAX, every existing part of it is a folder, it exists or can be
/// created (it is created), a file can be created in it, and none of `names` (nor an
/// existing profile_*.csv or checkpoint_*.ckpt) is taken there by something that is not
/// a regular file. Throws PathError "error: OPTION DIR: REASON; VALID".
void check_output_folder(const std::filesystem::path& dir, std::string_view option,
                         const std::vector<std::string>& names);
/// The same for an output file (`pelton reference --output FILE`): its folder exists and
/// is writable, and the path is not a folder or anything else that is not a regular file.
void check_output_file(const std::filesystem::path& file, std::string_view option);

/// The process's command line as given (/proc/self/cmdline; empty where unavailable).
[[nodiscard]] std::vector<std::string> command_line();

/// The inputs recorded in a summary.json ("provenance"), to run it again.
struct RecordedRun {
  std::string scene_file;  ///< the scene's path as given then
  std::string scene_text;  ///< the scene file's text as read then
  std::vector<std::string> overrides;  ///< the --set arguments, KEY=VALUE, in order
  std::vector<std::pair<std::string, std::string>> scene;    ///< validated scene (scene_values)
  std::vector<std::pair<std::string, std::string>> plugins;  ///< plugin -> version
  std::string pelton_version;
};
/// True for a file that looks like a run summary (name ends in .json).
[[nodiscard]] bool is_summary_file(const std::filesystem::path& file);
/// Reads a summary.json written by `pelton run`. Throws PathError "FILE: error: ..." for
/// a file that is not one (or one from before summaries recorded their inputs).
[[nodiscard]] RecordedRun read_recorded_run(const std::filesystem::path& file);

}  // namespace pelton
