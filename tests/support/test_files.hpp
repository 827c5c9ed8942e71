#pragma once
// Files for tests: a fresh temporary folder per test and process, and whole-file reads.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace pelton::test {

/// An empty folder named after the suite, the tag and the process (tests run in parallel).
inline std::filesystem::path temp_dir(const std::string& suite, const std::string& tag) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("pelton_" + suite + "_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// The file's bytes ("" if it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

#ifdef PELTON_SOURCE_DIR
/// The text of a scene shipped in share/scenes/ (throws if it cannot be read).
inline std::string shipped_scene(const std::string& file) {
  const std::filesystem::path p = std::filesystem::path(PELTON_SOURCE_DIR) / "share" / "scenes" / file;
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read scene " + p.string());
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
#endif

}  // namespace pelton::test
