#pragma once
// VTK XML output that ParaView opens, written by Pelton itself (no VTK library): a domain's
// samples as PolyData (.vtp: particles, or any point set) or RectilinearGrid (.vtr: a
// Cartesian FV block, Samples::is_block()), with raw appended binary data (UInt64 block
// headers, Float64 values), and a ParaView collection snapshots.pvd listing every snapshot
// of a run with its time. docs/output.md describes the files.
#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/output.hpp"

namespace pelton::vtk {

/// What a file says about its domain besides the samples.
struct DomainTag {
  int id = 0;                                 ///< the domain's index in the scene (point/cell array "domain")
  std::span<const std::string> names;         ///< every domain's name by index (FieldData "domain_names")
  std::optional<Real> time;                   ///< simulated time (FieldData "TimeValue")
};

/// A domain's samples read in pieces (Domain::sample_range()): the writer holds one piece
/// at a time and writes each array piece by piece (the same bytes as the whole at once).
/// `dim`, `size` and a block's `faces` describe the whole domain.
struct SampleSource {
  int dim = 1;
  std::size_t size = 0;
  std::array<std::vector<Real>, 3> faces;  ///< a block's faces per axis; empty for points
  std::function<Samples(std::size_t begin, std::size_t end)> piece;  ///< points [begin, end)
  std::size_t piece_points = std::size_t{1} << 13;
  [[nodiscard]] bool is_block() const { return !faces[0].empty(); }
};
/// A source over samples held whole (valid while `s` lives).
[[nodiscard]] SampleSource whole(const Samples& s);

/// "vtp" for a point set, "vtr" for a Cartesian block.
[[nodiscard]] const char* extension(const Samples& s);
[[nodiscard]] const char* extension(const SampleSource& s);

/// Streams one domain's samples as a VTK XML file into `out` (the caller commits it).
/// Arrays: rho, p, velocity (3 components, zero-padded below 3D), volume (Samples::volume,
/// or weight where that is empty), mass = rho volume, weight (Samples::weight) and domain
/// (Int32), as point data (.vtp, one vertex cell per point) or cell data (.vtr, with the
/// block's faces as coordinates). Throws std::invalid_argument for inconsistent samples
/// (array sizes, a block whose cell count is not the product of its face counts).
void write(AtomicFile& out, const Samples& s, const DomainTag& tag);
void write(AtomicFile& out, const SampleSource& s, const DomainTag& tag);
/// The same bytes as a string (tests, small outputs).
[[nodiscard]] std::string to_string(const Samples& s, const DomainTag& tag);

/// One data set of a collection: the file of one domain (part) at one time.
struct CollectionEntry {
  Real time = 0;
  int part = 0;       ///< the domain's index
  std::string name;   ///< the domain's name (ParaView's block name)
  std::string file;   ///< relative to the .pvd
};

/// Name of a run's collection in its output folder.
inline constexpr const char* collection_name = "snapshots.pvd";
/// The text of a .pvd listing `entries` in order.
[[nodiscard]] std::string collection_xml(std::span<const CollectionEntry> entries);
/// The entries of a .pvd this module wrote (empty when the file is missing; lines it does not
/// recognise are skipped).
[[nodiscard]] std::vector<CollectionEntry> read_collection(const std::filesystem::path& pvd);
/// Restart: drops from `pvd` the entries that are not numbered snapshots below `next_snapshot`
/// (later snapshots, the final state) and rewrites it atomically; returns how many went.
std::size_t trim_collection(const std::filesystem::path& pvd, std::size_t next_snapshot);

/// NAME_NNNN.EXT (EXT: vtp or vtr).
[[nodiscard]] std::string snapshot_file_name(std::string_view domain, std::size_t snapshot, std::string_view ext);
/// NAME_final.EXT.
[[nodiscard]] std::string final_file_name(std::string_view domain, std::string_view ext);
/// The N of NAME_NNNN.vtp / NAME_NNNN.vtr, if `file_name` is one.
[[nodiscard]] std::optional<std::size_t> snapshot_number(std::string_view file_name);
/// NAME_NNNN.vt[pr], NAME_final.vt[pr] (NAME: letters, digits, '_', '-') or snapshots.pvd.
[[nodiscard]] bool is_vtk_output(std::string_view file_name);

/// The VTK files of a run: one file per domain and snapshot, and the collection, rewritten
/// after each snapshot. A snapshot's files are renamed into place together by commit(), after
/// every domain was written; destroyed or abandoned before, it leaves none of them.
class Series {
 public:
  Series(std::filesystem::path dir, std::vector<std::string> domain_names);
  ~Series();
  Series(const Series&) = delete;
  Series& operator=(const Series&) = delete;

  /// Restart: takes over the collection's numbered snapshots below `next_snapshot`.
  void resume(std::size_t next_snapshot);
  /// Starts snapshot `number` (std::nullopt: the final state) at time `t`. `stop` is polled
  /// by add() at every MiB written (WriteInterrupted; the snapshot's files are then dropped
  /// by abandon(), the next begin() or the destructor), never by commit().
  void begin(std::optional<std::size_t> number, Real t, std::function<bool()> stop = {});
  /// Writes domain k's file of the current snapshot (under a temporary name).
  void add(std::size_t k, const Samples& s);
  /// The same from a source read in pieces (what the run loop uses).
  void add(std::size_t k, const SampleSource& s);
  /// Puts every file of the snapshot in place and rewrites the collection. The final state is
  /// listed unless the last snapshot listed has its time (the same state). Throws
  /// std::runtime_error when a file cannot be written (disk full), never WriteInterrupted.
  void commit();
  /// Drops the current snapshot's files.
  void abandon() noexcept;

  [[nodiscard]] const std::vector<CollectionEntry>& entries() const { return entries_; }
  [[nodiscard]] std::filesystem::path collection_path() const { return dir_ / collection_name; }

 private:
  std::filesystem::path dir_;
  std::vector<std::string> names_;
  std::vector<CollectionEntry> entries_;
  // The current snapshot.
  std::optional<std::size_t> number_;
  Real t_ = 0;
  bool open_ = false;
  std::function<bool()> stop_;
  std::vector<std::unique_ptr<AtomicFile>> files_;
  std::vector<CollectionEntry> pending_;
};

}  // namespace pelton::vtk
