// VTK XML files (PolyData .vtp, RectilinearGrid .vtr, collection .pvd) without the VTK
// library. Layout of a data file: the XML header names every array with its byte offset
// into the appended section; after `<AppendedData encoding="raw">` and the mark '_' come
// the arrays in the order of the header, each as a UInt64 byte count followed by its bytes
// (Float64 values, or Int32 / Int64 for the domain ids and the vertex cells), in the
// machine's byte order, which the header states.
#include "pelton/vtk.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace pelton::vtk {

namespace {

static_assert(sizeof(Real) == 8, "VTK arrays are written as Float64");
static_assert(std::endian::native == std::endian::little || std::endian::native == std::endian::big,
              "mixed-endian machines are not supported");

constexpr const char* kByteOrder = std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";

using Put = std::function<void(std::string_view)>;

std::string xml_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string xml_unescape(std::string_view s) {
  static constexpr std::array<std::pair<std::string_view, char>, 5> kEntities = {
      {{"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}}};
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    bool done = false;
    if (s[i] == '&') {
      for (const auto& [e, c] : kEntities)
        if (s.substr(i, e.size()) == e) {
          out += c;
          i += e.size();
          done = true;
          break;
        }
    }
    if (!done) out += s[i++];
  }
  return out;
}

/// The printf %.17g characters of a double (round-trips).
std::string real_text(Real v) { return fmt::format("{:.17g}", v); }

/// One array of the appended section: its XML element (without the offset) and its size.
struct ArraySpec {
  std::string type;  ///< Float64, Int32, Int64
  std::string name;
  int components = 1;
  std::uint64_t bytes = 0;  ///< payload, without the UInt64 header
};

std::string data_array_xml(const ArraySpec& a, std::uint64_t offset, std::string_view indent) {
  std::string s = fmt::format("{}<DataArray type=\"{}\" Name=\"{}\"", indent, a.type, xml_escape(a.name));
  if (a.components != 1) s += fmt::format(" NumberOfComponents=\"{}\"", a.components);
  s += fmt::format(" format=\"appended\" offset=\"{}\"/>\n", offset);
  return s;
}

/// Writes the appended arrays in pieces of at most 64 KiB through `put`.
class Appended {
 public:
  explicit Appended(const Put& put) : put_(put) {}

  void header(std::uint64_t bytes) {
    std::array<char, 8> b{};
    std::memcpy(b.data(), &bytes, 8);
    put_({b.data(), b.size()});
  }
  /// A contiguous array as it is in memory.
  template <class T>
  void raw(const std::vector<T>& v) {
    header(v.size() * sizeof(T));
    payload(v);
  }
  /// The values of v, after a header() that counted them (one piece of an array).
  template <class T>
  void payload(const std::vector<T>& v) {
    const char* p = reinterpret_cast<const char*>(v.data());
    std::size_t left = v.size() * sizeof(T);
    while (left > 0) {
      const std::size_t n = std::min(left, kChunk * 8);
      put_({p, n});
      p += n;
      left -= n;
    }
  }
  /// `count` values f(0), ..., f(count - 1), of type T (8 or 4 bytes).
  template <class T, class F>
  void values(std::size_t count, F f) {
    header(count * sizeof(T));
    values_payload<T>(count, f);
  }
  /// f(0), ..., f(count - 1) after a header() that counted them (one piece of an array).
  template <class T, class F>
  void values_payload(std::size_t count, F f) {
    static_assert(sizeof(T) == 8 || sizeof(T) == 4);
    std::array<T, kChunk> buf{};
    std::size_t used = 0;
    for (std::size_t i = 0; i < count; ++i) {
      buf[used++] = static_cast<T>(f(i));
      if (used == kChunk) {
        put_({reinterpret_cast<const char*>(buf.data()), used * sizeof(T)});
        used = 0;
      }
    }
    if (used > 0) put_({reinterpret_cast<const char*>(buf.data()), used * sizeof(T)});
  }

 private:
  static constexpr std::size_t kChunk = 8192;
  const Put& put_;
};

/// The arrays of one piece of `points` points (of the whole domain, or of a slice).
void check_piece(const Samples& s, int dim, std::size_t points) {
  if (s.dim != dim) throw std::invalid_argument(fmt::format("vtk: a piece of dimension {} in a {}D domain", s.dim, dim));
  const auto ud = static_cast<std::size_t>(dim);
  auto need = [&](const char* what, std::size_t have, std::size_t want) {
    if (have != want)
      throw std::invalid_argument(fmt::format("vtk: samples have {} {} values for {} points (expected {})", have,
                                              what, points, want));
  };
  need("rho", s.rho.size(), points);
  need("x", s.x.size(), points * ud);
  need("v", s.v.size(), points * ud);
  need("p", s.p.size(), points);
  need("weight", s.weight.size(), points);
  if (!s.volume.empty()) need("volume", s.volume.size(), points);
}

/// The domain as a whole: its dimension and, for a block, faces that make its cell count.
void check_source(const SampleSource& s) {
  if (s.dim < 1 || s.dim > 3) throw std::invalid_argument(fmt::format("vtk: dimension {} is not 1, 2 or 3", s.dim));
  if (!s.piece) throw std::invalid_argument("vtk: a sample source without a piece function");
  const auto ud = static_cast<std::size_t>(s.dim);
  if (!s.is_block()) {
    for (std::size_t d = 1; d < 3; ++d)
      if (!s.faces[d].empty()) throw std::invalid_argument("vtk: faces along y or z but none along x");
    return;
  }
  std::size_t cells = 1;
  for (std::size_t d = 0; d < 3; ++d) {
    const auto& f = s.faces[d];
    if (d < ud && f.size() < 2)
      throw std::invalid_argument(fmt::format("vtk: a block needs at least 2 faces along axis {} (has {})", d, f.size()));
    if (d >= ud && !f.empty())
      throw std::invalid_argument(fmt::format("vtk: a {}D block has faces along axis {}", s.dim, d));
    if (d < ud) cells *= f.size() - 1;
  }
  if (cells != s.size)
    throw std::invalid_argument(fmt::format("vtk: a block of {} cells (faces {} x {} x {}) has {} samples", cells,
                                            s.faces[0].size(), s.faces[1].size(), s.faces[2].size(), s.size));
}

std::string field_data_xml(const DomainTag& tag, std::string_view indent) {
  if (!tag.time && tag.names.empty()) return {};
  std::string s = fmt::format("{}<FieldData>\n", indent);
  if (tag.time)
    s += fmt::format("{}  <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>\n",
                     indent, real_text(*tag.time));
  if (!tag.names.empty()) {
    // A string array in ASCII: the bytes of each string as numbers, each string ended by 0.
    s += fmt::format("{}  <DataArray type=\"String\" Name=\"domain_names\" NumberOfTuples=\"{}\" format=\"ascii\">", indent,
                     tag.names.size());
    bool first = true;
    for (const auto& name : tag.names) {
      for (const char c : name) {
        s += fmt::format("{}{}", first ? "" : " ", static_cast<unsigned>(static_cast<unsigned char>(c)));
        first = false;
      }
      s += first ? "0" : " 0";
      first = false;
    }
    s += "</DataArray>\n";
  }
  s += fmt::format("{}</FieldData>\n", indent);
  return s;
}

void write_impl(const Put& put, const SampleSource& s, const DomainTag& tag) {
  check_source(s);
  const std::size_t n = s.size;
  const auto ud = static_cast<std::size_t>(s.dim);
  const bool block = s.is_block();
  const std::uint64_t reals = n * sizeof(Real);
  const std::size_t step = std::max<std::size_t>(1, s.piece_points);
  // Each array of the appended section is written piece by piece: one piece of the domain's
  // samples in memory at a time (docs/output.md), the same bytes as the whole at once.
  const auto for_pieces = [&](const auto& f) {
    for (std::size_t b = 0; b < n; b += step) {
      const std::size_t e = std::min(n, b + step);
      const Samples p = s.piece(b, e);
      check_piece(p, s.dim, e - b);
      f(p);
    }
  };
  const auto volume_of = [](const Samples& p) -> const std::vector<Real>& { return p.volume.empty() ? p.weight : p.volume; };

  // The arrays in the order of the appended section.
  std::vector<ArraySpec> data = {{"Float64", "rho", 1, reals},    {"Float64", "p", 1, reals},
                                 {"Float64", "velocity", 3, 3 * reals}, {"Float64", "volume", 1, reals},
                                 {"Float64", "mass", 1, reals},   {"Float64", "weight", 1, reals},
                                 {"Int32", "domain", 1, n * 4}};
  std::vector<ArraySpec> geometry;
  std::array<std::size_t, 3> cells{1, 1, 1};
  if (block) {
    static constexpr const char* kAxis[] = {"x", "y", "z"};
    for (std::size_t d = 0; d < 3; ++d) {
      const std::size_t faces = d < ud ? s.faces[d].size() : 1;
      cells[d] = d < ud ? faces - 1 : 0;
      geometry.push_back({"Float64", kAxis[d], 1, faces * sizeof(Real)});
    }
  } else {
    geometry = {{"Float64", "Points", 3, 3 * reals}, {"Int64", "connectivity", 1, n * 8}, {"Int64", "offsets", 1, n * 8}};
  }

  std::vector<std::uint64_t> offset;
  std::uint64_t at = 0;
  for (const auto* list : {&data, &geometry})
    for (const auto& a : *list) {
      offset.push_back(at);
      at += 8 + a.bytes;
    }

  const char* type = block ? "RectilinearGrid" : "PolyData";
  std::string h = fmt::format("<?xml version=\"1.0\"?>\n<VTKFile type=\"{}\" version=\"1.0\" byte_order=\"{}\" header_type=\"UInt64\">\n",
                              type, kByteOrder);
  const std::string extent = fmt::format("0 {} 0 {} 0 {}", cells[0], cells[1], cells[2]);
  if (block) h += fmt::format("  <RectilinearGrid WholeExtent=\"{}\">\n", extent);
  else h += "  <PolyData>\n";
  h += field_data_xml(tag, "    ");
  if (block) h += fmt::format("    <Piece Extent=\"{}\">\n", extent);
  else
    h += fmt::format("    <Piece NumberOfPoints=\"{0}\" NumberOfVerts=\"{0}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
                     "NumberOfPolys=\"0\">\n", n);
  h += fmt::format("      <{} Scalars=\"rho\" Vectors=\"velocity\">\n", block ? "CellData" : "PointData");
  std::size_t k = 0;
  for (const auto& a : data) h += data_array_xml(a, offset[k++], "        ");
  h += fmt::format("      </{}>\n", block ? "CellData" : "PointData");
  if (block) {
    h += "      <Coordinates>\n";
    for (const auto& a : geometry) h += data_array_xml(a, offset[k++], "        ");
    h += "      </Coordinates>\n";
  } else {
    h += "      <Points>\n";
    h += data_array_xml(geometry[0], offset[k++], "        ");
    h += "      </Points>\n      <Verts>\n";
    h += data_array_xml(geometry[1], offset[k++], "        ");
    h += data_array_xml(geometry[2], offset[k++], "        ");
    h += "      </Verts>\n";
  }
  h += "    </Piece>\n";
  h += block ? "  </RectilinearGrid>\n" : "  </PolyData>\n";
  h += "  <AppendedData encoding=\"raw\">\n   _";
  put(h);

  Appended out(put);
  out.header(reals);
  for_pieces([&](const Samples& p) { out.payload(p.rho); });
  out.header(reals);
  for_pieces([&](const Samples& p) { out.payload(p.p); });
  out.header(3 * reals);
  for_pieces([&](const Samples& p) {
    out.values_payload<Real>(3 * p.size(), [&](std::size_t i) {
      const std::size_t d = i % 3;
      return d < ud ? p.v[(i / 3) * ud + d] : Real{0};
    });
  });
  out.header(reals);
  for_pieces([&](const Samples& p) { out.payload(volume_of(p)); });
  out.header(reals);
  for_pieces([&](const Samples& p) {
    const auto& vol = volume_of(p);
    out.values_payload<Real>(p.size(), [&](std::size_t i) { return p.rho[i] * vol[i]; });
  });
  out.header(reals);
  for_pieces([&](const Samples& p) { out.payload(p.weight); });
  out.values<std::int32_t>(n, [&](std::size_t) { return tag.id; });
  if (block) {
    for (std::size_t d = 0; d < 3; ++d) {
      if (d < ud) out.raw(s.faces[d]);
      else out.values<Real>(1, [](std::size_t) { return Real{0}; });
    }
  } else {
    out.header(3 * reals);
    for_pieces([&](const Samples& p) {
      out.values_payload<Real>(3 * p.size(), [&](std::size_t i) {
        const std::size_t d = i % 3;
        return d < ud ? p.x[(i / 3) * ud + d] : Real{0};
      });
    });
    out.values<std::int64_t>(n, [](std::size_t i) { return static_cast<std::int64_t>(i); });
    out.values<std::int64_t>(n, [](std::size_t i) { return static_cast<std::int64_t>(i + 1); });
  }
  put("\n  </AppendedData>\n</VTKFile>\n");
}

bool domain_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

/// NAME and SUFFIX of NAME_SUFFIX.vtp / NAME_SUFFIX.vtr (NAME of domain characters).
std::optional<std::pair<std::string_view, std::string_view>> split_data_file(std::string_view file) {
  if (!(file.ends_with(".vtp") || file.ends_with(".vtr"))) return std::nullopt;
  const std::string_view stem = file.substr(0, file.size() - 4);
  const auto us = stem.rfind('_');
  if (us == std::string_view::npos || us == 0 || us + 1 == stem.size()) return std::nullopt;
  const std::string_view name = stem.substr(0, us);
  if (!std::all_of(name.begin(), name.end(), domain_char)) return std::nullopt;
  return std::pair{name, stem.substr(us + 1)};
}

/// The value of attribute `key` in one XML element's text.
std::optional<std::string> attribute(std::string_view element, std::string_view key) {
  const std::string pat = " " + std::string(key) + "=\"";
  const auto at = element.find(pat);
  if (at == std::string_view::npos) return std::nullopt;
  const auto begin = at + pat.size();
  const auto end = element.find('"', begin);
  if (end == std::string_view::npos) return std::nullopt;
  return xml_unescape(element.substr(begin, end - begin));
}

}  // namespace

SampleSource whole(const Samples& s) {
  check_piece(s, s.dim, s.size());
  SampleSource src;
  src.dim = s.dim;
  src.size = s.size();
  src.faces = s.faces;
  src.piece = [&s](std::size_t b, std::size_t e) { return slice(s, b, e); };
  return src;
}

const char* extension(const Samples& s) { return s.is_block() ? "vtr" : "vtp"; }
const char* extension(const SampleSource& s) { return s.is_block() ? "vtr" : "vtp"; }

void write(AtomicFile& out, const SampleSource& s, const DomainTag& tag) {
  const Put put = [&out](std::string_view b) { out.write(b); };
  write_impl(put, s, tag);
}

void write(AtomicFile& out, const Samples& s, const DomainTag& tag) { write(out, whole(s), tag); }

std::string to_string(const Samples& s, const DomainTag& tag) {
  std::string text;
  const Put put = [&text](std::string_view b) { text.append(b); };
  write_impl(put, whole(s), tag);
  return text;
}

std::string collection_xml(std::span<const CollectionEntry> entries) {
  std::string s = fmt::format("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"{}\">\n"
                              "  <Collection>\n",
                              kByteOrder);
  for (const auto& e : entries)
    s += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" name=\"{}\" file=\"{}\"/>\n", real_text(e.time),
                     e.part, xml_escape(e.name), xml_escape(e.file));
  s += "  </Collection>\n</VTKFile>\n";
  return s;
}

std::vector<CollectionEntry> read_collection(const std::filesystem::path& pvd) {
  std::vector<CollectionEntry> out;
  std::ifstream in(pvd);
  for (std::string line; std::getline(in, line);) {
    if (line.find("<DataSet ") == std::string::npos) continue;
    const auto ts = attribute(line, "timestep"), part = attribute(line, "part"), file = attribute(line, "file");
    if (!ts || !part || !file) continue;
    CollectionEntry e;
    const auto [p1, e1] = std::from_chars(ts->data(), ts->data() + ts->size(), e.time);
    const auto [p2, e2] = std::from_chars(part->data(), part->data() + part->size(), e.part);
    if (e1 != std::errc{} || e2 != std::errc{} || p1 != ts->data() + ts->size() || p2 != part->data() + part->size())
      continue;
    e.name = attribute(line, "name").value_or("");
    e.file = *file;
    out.push_back(std::move(e));
  }
  return out;
}

std::size_t trim_collection(const std::filesystem::path& pvd, std::size_t next_snapshot) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(pvd, ec)) return 0;
  std::ifstream in(pvd);
  std::size_t listed = 0;
  for (std::string line; std::getline(in, line);) listed += line.find("<DataSet ") != std::string::npos ? 1 : 0;
  std::vector<CollectionEntry> kept;
  for (auto& e : read_collection(pvd)) {
    const auto n = snapshot_number(e.file);
    if (n && *n < next_snapshot) kept.push_back(std::move(e));
  }
  if (kept.size() == listed) return 0;
  write_file_atomic(pvd, collection_xml(kept));
  return listed - kept.size();
}

std::string snapshot_file_name(std::string_view domain, std::size_t snapshot, std::string_view ext) {
  return fmt::format("{}_{:04d}.{}", domain, snapshot, ext);
}

std::string final_file_name(std::string_view domain, std::string_view ext) { return fmt::format("{}_final.{}", domain, ext); }

std::optional<std::size_t> snapshot_number(std::string_view file_name) {
  const auto parts = split_data_file(file_name);
  if (!parts) return std::nullopt;
  const std::string_view digits = parts->second;
  std::size_t n = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  if (ec != std::errc{} || end != digits.data() + digits.size()) return std::nullopt;
  return n;
}

bool is_vtk_output(std::string_view file_name) {
  if (file_name == collection_name) return true;
  const auto parts = split_data_file(file_name);
  return parts && (parts->second == "final" || snapshot_number(file_name));
}

// ---- Series ---------------------------------------------------------------------------------

Series::Series(std::filesystem::path dir, std::vector<std::string> domain_names)
    : dir_(std::move(dir)), names_(std::move(domain_names)) {}

Series::~Series() { abandon(); }

void Series::resume(std::size_t next_snapshot) {
  trim_collection(collection_path(), next_snapshot);
  entries_ = read_collection(collection_path());
}

void Series::begin(std::optional<std::size_t> number, Real t, std::function<bool()> stop) {
  abandon();
  number_ = number;
  t_ = t;
  stop_ = std::move(stop);
  open_ = true;
}

void Series::add(std::size_t k, const Samples& s) { add(k, whole(s)); }

void Series::add(std::size_t k, const SampleSource& s) {
  if (!open_) throw std::logic_error("vtk::Series::add before begin");
  const std::string& name = names_.at(k);
  const char* ext = extension(s);
  const std::string file = number_ ? snapshot_file_name(name, *number_, ext) : final_file_name(name, ext);
  // The stop is polled here, every 1 MiB, not by the AtomicFile: commit() then renames every
  // file of the snapshot without a stop coming in between.
  auto f = std::make_unique<AtomicFile>(dir_ / file);
  std::size_t since_poll = 0;
  const Put put = [&](std::string_view b) {
    f->write(b);
    since_poll += b.size();
    if (since_poll >= (std::size_t{1} << 20)) {
      since_poll = 0;
      if (stop_ && stop_())
        throw WriteInterrupted(fmt::format("{} was not written: stopped while writing it", (dir_ / file).string()));
    }
  };
  write_impl(put, s, DomainTag{static_cast<int>(k), names_, t_});
  files_.push_back(std::move(f));
  pending_.push_back({t_, static_cast<int>(k), name, file});
}

void Series::commit() {
  if (!open_) throw std::logic_error("vtk::Series::commit before begin");
  for (auto& f : files_) f->commit();
  files_.clear();
  open_ = false;
  if (!number_) {
    // One final state: drop an earlier one, and list it only if it is not the last snapshot's.
    std::erase_if(entries_, [](const CollectionEntry& e) { return !snapshot_number(e.file); });
    if (!entries_.empty() && entries_.back().time == t_) pending_.clear();
  }
  for (auto& e : pending_) entries_.push_back(std::move(e));
  pending_.clear();
  write_file_atomic(collection_path(), collection_xml(entries_));
}

void Series::abandon() noexcept {
  files_.clear();  // each AtomicFile removes its temporary
  pending_.clear();
  open_ = false;
}

}  // namespace pelton::vtk
