#pragma once
// Output files. Every file is written to a temporary name in the same folder and renamed
// into place, so a killed run never leaves a truncated file behind.
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "pelton/domain.hpp"

namespace pelton {

/// Writes `content` to `path` atomically (temporary file + rename). Throws std::runtime_error.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// A CSV field as Pelton's CSV files write it: in double quotes (a quote doubled) when it
/// holds a comma, a quote, CR or LF; as it is otherwise (study.csv, pelton reference).
[[nodiscard]] std::string csv_quote(std::string_view field);
/// The fields of one line written that way (no line breaks inside fields; CRs outside
/// quotes are dropped, so CRLF files read the same).
[[nodiscard]] std::vector<std::string> csv_split(std::string_view line);

/// CSV of samples: columns x[,y,z],rho,u[,v,w],p,domain,weight.
std::string samples_csv(const std::vector<std::pair<std::string, Samples>>& samples, const Tait& eos);

/// A stop request seen while writing: the file was abandoned (its temporary removed).
class WriteInterrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file written in pieces under a temporary name in the same folder and renamed into place
/// by commit(); destroyed without commit() (an exception, a stop), it removes the temporary,
/// so the path holds either the previous file or the complete new one, never a truncated one.
/// Bytes go through a 1 MiB buffer. `stop`, when given, is polled at every flush: when it
/// returns true the file is abandoned and WriteInterrupted is thrown.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path, std::function<bool()> stop = {});
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void write(std::string_view bytes);
  /// Flushes, closes and renames into place. Throws std::runtime_error (disk full...).
  void commit();
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  void flush();
  void abandon() noexcept;
  std::filesystem::path path_, tmp_;
  std::function<bool()> stop_;
  int fd_ = -1;
  std::string buf_;
};

/// Streams a samples CSV (the bytes of samples_csv()) domain by domain, so that no
/// copy of the whole output is ever held.
class SamplesCsvWriter {
 public:
  explicit SamplesCsvWriter(const std::filesystem::path& path, std::function<bool()> stop = {});
  /// Appends one domain's rows (the header comes before the first domain's rows).
  void add(const std::string& domain, const Samples& s);
  void commit();

 private:
  AtomicFile file_;
  bool header_ = false;
};

/// Bytes per CSV row of samples_csv() for a dimension, on average (an estimate for logs).
[[nodiscard]] std::size_t samples_csv_row_bytes(int dim);

/// Pelton's own output file names in a run folder: final.csv, summary.json,
/// failed_state.csv, profiles.csv (the snapshot index), probes.csv, profile_NNNN.csv,
/// checkpoint_NNNNNNNNN.ckpt, the VTK files (vtk::is_vtk_output(): NAME_NNNN.vtp/.vtr,
/// NAME_final.vtp/.vtr, snapshots.pvd) and their temporaries (.tmp.NAME.PID).
[[nodiscard]] bool is_pelton_output(std::string_view file_name);
/// The N of profile_NNNN.csv, if `file_name` is one.
[[nodiscard]] std::optional<std::size_t> profile_number(std::string_view file_name);
/// Name of the snapshot index in a run folder: profiles.csv (snapshot,file,t,step).
inline constexpr const char* profile_index_name = "profiles.csv";

}  // namespace pelton
