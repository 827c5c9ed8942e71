#pragma once
// Helpers of the study tests: temporary folders, study options, diagnostics, study.csv.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "pelton/output.hpp"
#include "pelton/study.hpp"

namespace pelton_test {

namespace fs = std::filesystem;
using pelton::Diagnostic;
using pelton::SceneError;

inline const fs::path kSource = PELTON_SOURCE_DIR;
inline const fs::path kScenes = kSource / "share" / "scenes";

inline fs::path temp_dir(const std::string& tag) {
  const auto d = fs::temp_directory_path() / ("pelton_study_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

inline pelton::StudyOptions options(const fs::path& out, bool plot = false) {
  pelton::StudyOptions o;
  o.output_dir = out;
  o.plot = plot;
  o.plugin_path = {PELTON_TEST_PLUGIN_DIR};
  return o;
}

inline std::vector<Diagnostic> diagnostics_of(const std::string& text, const fs::path& base = kScenes) {
  try {
    (void)pelton::parse_study(text, "study.toml", base);
  } catch (const SceneError& e) {
    return e.diagnostics();
  }
  return {};
}

inline bool has(const std::vector<Diagnostic>& diags, int line, int column, const std::string& part) {
  for (const auto& d : diags)
    if (d.pos.file == "study.toml" && d.pos.line == line && d.pos.column == column &&
        d.message.find(part) != std::string::npos)
      return true;
  return false;
}

inline std::string all(const std::vector<Diagnostic>& diags) {
  std::string s;
  for (const auto& d : diags) s += d.str() + "\n";
  return s;
}


/// One CSV line as Pelton writes it (pelton::csv_split: quoted fields with "" escapes).
inline std::vector<std::string> split_csv_line(const std::string& line) { return pelton::csv_split(line); }

using CsvRow = std::map<std::string, std::string>;

inline std::vector<CsvRow> read_csv(const fs::path& p, std::vector<std::string>* header = nullptr) {
  std::ifstream in(p);
  std::string line;
  std::vector<CsvRow> rows;
  if (!std::getline(in, line)) return rows;
  const auto cols = split_csv_line(line);
  if (header) *header = cols;
  while (std::getline(in, line)) {
    const auto f = split_csv_line(line);
    EXPECT_EQ(f.size(), cols.size()) << line;
    CsvRow r;
    for (std::size_t k = 0; k < cols.size() && k < f.size(); ++k) r[cols[k]] = f[k];
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace pelton_test
