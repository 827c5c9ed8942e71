// The VTK XML writer (core/src/vtk.cpp) byte by byte: the header names every array with
// the offset of its block in the appended section, each block is a UInt64 byte count and
// the values, for 1D, 2D and 3D point sets and 2D and 3D blocks; the collection (.pvd), the
// file names a rerun removes, and a snapshot that is stopped leaving nothing behind.
#include "pelton/vtk.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "pelton/output.hpp"
#include "test_files.hpp"
#include "vtk_samples.hpp"

namespace fs = std::filesystem;
using pelton::Real;
using pelton::Samples;
using pelton_test::block;
using pelton_test::points;
namespace vtk = pelton::vtk;

namespace {

fs::path temp_dir(const std::string& tag) { return pelton::test::temp_dir("vtk", tag); }

/// The parsed file: the header's arrays (name -> offset, type, components) and the appended bytes.
struct Parsed {
  std::string header;  ///< everything before the appended section's '_'
  struct Array {
    std::string type;
    int components = 1;
    std::uint64_t offset = 0;
  };
  std::map<std::string, Array> arrays;
  std::vector<std::string> order;  ///< array names in header order
  std::string appended;            ///< bytes after '_' up to "\n  </AppendedData>"
};

std::string attr(const std::string& element, const std::string& key) {
  const std::string pat = " " + key + "=\"";
  const auto at = element.find(pat);
  if (at == std::string::npos) return "";
  const auto b = at + pat.size();
  return element.substr(b, element.find('"', b) - b);
}

Parsed parse(const std::string& text) {
  Parsed p;
  const std::string mark = "<AppendedData encoding=\"raw\">\n   _";
  const auto at = text.find(mark);
  EXPECT_NE(at, std::string::npos);
  if (at == std::string::npos) return p;
  p.header = text.substr(0, at);
  const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
  EXPECT_TRUE(text.ends_with(tail));
  p.appended = text.substr(at + mark.size(), text.size() - at - mark.size() - tail.size());
  for (std::size_t pos = 0; (pos = p.header.find("<DataArray ", pos)) != std::string::npos; ++pos) {
    const std::string el = p.header.substr(pos, p.header.find('>', pos) - pos);
    if (attr(el, "format") != "appended") continue;
    Parsed::Array a;
    a.type = attr(el, "type");
    const std::string nc = attr(el, "NumberOfComponents");
    a.components = nc.empty() ? 1 : std::stoi(nc);
    a.offset = std::stoull(attr(el, "offset"));
    p.arrays[attr(el, "Name")] = a;
    p.order.push_back(attr(el, "Name"));
  }
  return p;
}

std::uint64_t block_bytes(const Parsed& p, const std::string& name) {
  const auto& a = p.arrays.at(name);
  std::uint64_t n = 0;
  EXPECT_LE(a.offset + 8, p.appended.size()) << name;
  std::memcpy(&n, p.appended.data() + a.offset, 8);
  return n;
}

template <class T>
std::vector<T> values(const Parsed& p, const std::string& name) {
  const std::uint64_t bytes = block_bytes(p, name);
  EXPECT_EQ(bytes % sizeof(T), 0u) << name;
  std::vector<T> v(bytes / sizeof(T));
  if (bytes > 0) std::memcpy(v.data(), p.appended.data() + p.arrays.at(name).offset + 8, bytes);
  return v;
}

/// Every block starts where the one before ends, and the last one ends the section.
void expect_contiguous_blocks(const Parsed& p) {
  std::uint64_t at = 0;
  for (const auto& name : p.order) {
    EXPECT_EQ(p.arrays.at(name).offset, at) << name;
    at += 8 + block_bytes(p, name);
  }
  EXPECT_EQ(at, p.appended.size());
}

std::vector<Real> padded(const std::vector<Real>& v, int dim) {
  std::vector<Real> out;
  const auto ud = static_cast<std::size_t>(dim);
  for (std::size_t i = 0; i < v.size() / ud; ++i)
    for (std::size_t d = 0; d < 3; ++d) out.push_back(d < ud ? v[i * ud + d] : 0.0);
  return out;
}

const std::vector<std::string> kNames = {"sph", "fv-left", "fv_2"};
constexpr const char* kOrder = std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";

void expect_point_file(const Samples& s, int id) {
  const std::string text = vtk::to_string(s, {id, kNames, 2.5e-5});
  const Parsed p = parse(text);
  const std::size_t n = s.size();
  EXPECT_TRUE(p.header.starts_with(std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"") +
                                   kOrder + "\" header_type=\"UInt64\">\n  <PolyData>\n"))
      << p.header;
  EXPECT_NE(p.header.find("<Piece NumberOfPoints=\"" + std::to_string(n) + "\" NumberOfVerts=\"" + std::to_string(n) +
                          "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"),
            std::string::npos)
      << p.header;
  EXPECT_NE(p.header.find("<PointData Scalars=\"rho\" Vectors=\"velocity\">"), std::string::npos);
  EXPECT_NE(p.header.find("<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">2.5000000000000001e-05</DataArray>"),
            std::string::npos)
      << p.header;
  // "sph", "fv-left", "fv_2" as character codes, each ended by 0.
  EXPECT_NE(p.header.find("Name=\"domain_names\" NumberOfTuples=\"3\" format=\"ascii\">115 112 104 0 102 118 45 108 101 "
                          "102 116 0 102 118 95 50 0</DataArray>"),
            std::string::npos)
      << p.header;
  const std::vector<std::string> order = {"rho", "p", "velocity", "volume", "mass", "weight", "domain", "Points",
                                          "connectivity", "offsets"};
  EXPECT_EQ(p.order, order);
  EXPECT_EQ(p.arrays.at("velocity").components, 3);
  EXPECT_EQ(p.arrays.at("Points").components, 3);
  EXPECT_EQ(p.arrays.at("domain").type, "Int32");
  EXPECT_EQ(p.arrays.at("connectivity").type, "Int64");
  EXPECT_EQ(p.arrays.at("rho").type, "Float64");
  expect_contiguous_blocks(p);
  EXPECT_EQ(block_bytes(p, "rho"), 8 * n);
  EXPECT_EQ(block_bytes(p, "velocity"), 24 * n);
  EXPECT_EQ(block_bytes(p, "domain"), 4 * n);

  EXPECT_EQ(values<Real>(p, "rho"), s.rho);
  EXPECT_EQ(values<Real>(p, "p"), s.p);
  EXPECT_EQ(values<Real>(p, "weight"), s.weight);
  const auto& vol = s.volume.empty() ? s.weight : s.volume;
  EXPECT_EQ(values<Real>(p, "volume"), vol);
  const auto mass = values<Real>(p, "mass");
  ASSERT_EQ(mass.size(), n);
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(mass[i], s.rho[i] * vol[i]);
  EXPECT_EQ(values<Real>(p, "velocity"), padded(s.v, s.dim));
  EXPECT_EQ(values<Real>(p, "Points"), padded(s.x, s.dim));
  EXPECT_EQ(values<std::int32_t>(p, "domain"), std::vector<std::int32_t>(n, id));
  std::vector<std::int64_t> conn(n), off(n);
  for (std::size_t i = 0; i < n; ++i) conn[i] = static_cast<std::int64_t>(i), off[i] = static_cast<std::int64_t>(i + 1);
  EXPECT_EQ(values<std::int64_t>(p, "connectivity"), conn);
  EXPECT_EQ(values<std::int64_t>(p, "offsets"), off);
}

void expect_block_file(const Samples& s, const std::string& extent) {
  const std::string text = vtk::to_string(s, {1, kNames, std::nullopt});
  const Parsed p = parse(text);
  EXPECT_TRUE(p.header.starts_with(std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"RectilinearGrid\" version=\"1.0\" "
                                               "byte_order=\"") +
                                   kOrder + "\" header_type=\"UInt64\">\n  <RectilinearGrid WholeExtent=\"" + extent + "\">\n"))
      << p.header;
  EXPECT_NE(p.header.find("<Piece Extent=\"" + extent + "\">"), std::string::npos) << p.header;
  EXPECT_NE(p.header.find("<CellData Scalars=\"rho\" Vectors=\"velocity\">"), std::string::npos);
  EXPECT_EQ(p.header.find("TimeValue"), std::string::npos);  // no time given
  const std::vector<std::string> order = {"rho", "p", "velocity", "volume", "mass", "weight", "domain", "x", "y", "z"};
  EXPECT_EQ(p.order, order);
  expect_contiguous_blocks(p);
  EXPECT_EQ(values<Real>(p, "rho"), s.rho);
  EXPECT_EQ(values<Real>(p, "p"), s.p);
  EXPECT_EQ(values<Real>(p, "volume"), s.weight);
  EXPECT_EQ(values<Real>(p, "velocity"), padded(s.v, s.dim));
  EXPECT_EQ(values<std::int32_t>(p, "domain"), std::vector<std::int32_t>(s.size(), 1));
  const char* axis[] = {"x", "y", "z"};
  for (std::size_t d = 0; d < 3; ++d)
    EXPECT_EQ(values<Real>(p, axis[d]), d < static_cast<std::size_t>(s.dim) ? s.faces[d] : std::vector<Real>{0.0}) << d;
}

}  // namespace

TEST(VtkWriter, OneDimensionalParticlesArePolyDataWithPaddedPointsAndOneVertexEach) {
  expect_point_file(points(1, 7, false), 0);
}

TEST(VtkWriter, TwoDimensionalParticlesKeepTheirOwnVolumeBesideTheCutWeight) {
  expect_point_file(points(2, 20000, true), 2);  // more than one 64 KiB piece per array
}

TEST(VtkWriter, ThreeDimensionalParticles) { expect_point_file(points(3, 33, true), 1); }

TEST(VtkWriter, EmptyPointSetIsAValidFile) { expect_point_file(points(2, 0, false), 0); }

TEST(VtkWriter, TwoDimensionalBlockIsARectilinearGridWithCellData) {
  const Samples s = block(2, {{0.0, 0.1, 0.25, 0.3}, {1.0, 1.5}});
  EXPECT_STREQ(vtk::extension(s), "vtr");
  expect_block_file(s, "0 3 0 1 0 0");
}

TEST(VtkWriter, ThreeDimensionalBlock) {
  expect_block_file(block(3, {{0.0, 1.0, 2.0}, {0.0, 0.5, 0.75, 1.0}, {-1.0, 0.0, 2.0, 3.0, 4.0}}), "0 2 0 3 0 4");
}

TEST(VtkWriter, OneDimensionalBlock) { expect_block_file(block(1, {{0.0, 0.5, 0.75, 1.0}}), "0 3 0 0 0 0"); }

TEST(VtkWriter, InconsistentSamplesAreRefusedNotWritten) {
  Samples s = points(2, 4, false);
  EXPECT_STREQ(vtk::extension(s), "vtp");
  s.p.pop_back();
  EXPECT_THROW((void)vtk::to_string(s, {}), std::invalid_argument);
  Samples b = block(2, {{0.0, 1.0, 2.0}, {0.0, 1.0}});
  b.faces[1].push_back(2.0);  // 2 x 2 cells for 2 samples
  EXPECT_THROW((void)vtk::to_string(b, {}), std::invalid_argument);
  Samples c = block(2, {{0.0, 1.0, 2.0}, {0.0, 1.0}});
  c.faces[2] = {0.0, 1.0};  // faces along z in 2D
  EXPECT_THROW((void)vtk::to_string(c, {}), std::invalid_argument);
  Samples v = points(1, 3, true);
  v.volume.pop_back();
  EXPECT_THROW((void)vtk::to_string(v, {}), std::invalid_argument);
}

/// The file written from a source that hands out pieces of `piece` points of `s`, counting
/// the largest piece asked for.
std::string written_in_pieces(const Samples& s, std::size_t piece, std::size_t& largest) {
  const auto dir = temp_dir("pieces");
  vtk::SampleSource src;
  src.dim = s.dim;
  src.size = s.size();
  src.faces = s.faces;
  src.piece_points = piece;
  largest = 0;
  src.piece = [&](std::size_t b, std::size_t e) {
    largest = std::max(largest, e - b);
    return pelton::slice(s, b, e);
  };
  {
    pelton::AtomicFile f(dir / "d.vtx");
    vtk::write(f, src, {1, kNames, 2.5e-5});
    f.commit();
  }
  const std::string text = pelton::test::slurp(dir / "d.vtx");
  fs::remove_all(dir);
  return text;
}

// The run loop writes VTK files from Domain::sample_range() pieces (one piece in memory):
// every array written piece by piece gives the bytes of the whole samples at once.
TEST(VtkWriter, FileWrittenPieceByPieceHasTheBytesOfTheWholeSamples) {
  for (const Samples& s : {points(1, 50, false), points(2, 37, true), points(3, 33, true),
                           block(2, {{0.0, 0.1, 0.25, 0.3, 0.4, 0.5, 0.6, 0.7}, {1.0, 1.5, 2.0, 2.5}})}) {
    const std::string whole = vtk::to_string(s, {1, kNames, 2.5e-5});
    for (std::size_t piece : {std::size_t{1}, std::size_t{7}, s.size()}) {
      std::size_t largest = 0;
      EXPECT_EQ(written_in_pieces(s, piece, largest), whole) << s.dim << "D, pieces of " << piece;
      EXPECT_LE(largest, piece);
    }
  }
}

TEST(VtkWriter, FileNamesOfSnapshotsAreOutputsOfARun) {
  EXPECT_EQ(vtk::snapshot_file_name("sph", 3, "vtp"), "sph_0003.vtp");
  EXPECT_EQ(vtk::snapshot_file_name("fv-1", 12345, "vtr"), "fv-1_12345.vtr");
  EXPECT_EQ(vtk::final_file_name("my_fv", "vtr"), "my_fv_final.vtr");
  EXPECT_EQ(vtk::snapshot_number("sph_0003.vtp"), 3u);
  EXPECT_EQ(vtk::snapshot_number("my_fv_0010.vtr"), 10u);
  for (const char* yes : {"sph_0000.vtp", "fv_0001.vtr", "a-b_c_final.vtp", "x_final.vtr", "snapshots.pvd",
                          ".tmp.sph_0002.vtp.1234", ".tmp.snapshots.pvd.99"}) {
    EXPECT_TRUE(pelton::is_pelton_output(yes)) << yes;
  }
  for (const char* no : {"sph.vtp", "_0001.vtp", "sph_.vtp", "sph_01a.vtp", "sph_0001.vtu", "sph_final.vtk",
                         "my.data_0001.vtp", "other.pvd", "sph_0001.vtp.bak", ".tmp.sph_0001.vtp.x"}) {
    EXPECT_FALSE(pelton::is_pelton_output(no)) << no;
  }
  EXPECT_FALSE(vtk::snapshot_number("sph_final.vtp"));
}

TEST(VtkWriter, CollectionListsEveryDataSetWithItsTimeAndReadsBack) {
  const std::vector<vtk::CollectionEntry> e = {
      {1e-6, 0, "sph", "sph_0000.vtp"}, {1e-6, 1, "fv", "fv_0000.vtr"}, {0.1, 0, "sph", "sph_final.vtp"}};
  const std::string xml = vtk::collection_xml(e);
  EXPECT_EQ(xml, std::string("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"") + kOrder +
                     "\">\n  <Collection>\n"
                     "    <DataSet timestep=\"9.9999999999999995e-07\" group=\"\" part=\"0\" name=\"sph\" file=\"sph_0000.vtp\"/>\n"
                     "    <DataSet timestep=\"9.9999999999999995e-07\" group=\"\" part=\"1\" name=\"fv\" file=\"fv_0000.vtr\"/>\n"
                     "    <DataSet timestep=\"0.10000000000000001\" group=\"\" part=\"0\" name=\"sph\" file=\"sph_final.vtp\"/>\n"
                     "  </Collection>\n</VTKFile>\n");
  const auto dir = temp_dir("collection");
  pelton::write_file_atomic(dir / "c.pvd", xml);
  const auto back = vtk::read_collection(dir / "c.pvd");
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].time, e[i].time);
    EXPECT_EQ(back[i].part, e[i].part);
    EXPECT_EQ(back[i].name, e[i].name);
    EXPECT_EQ(back[i].file, e[i].file);
  }
  // A restart from snapshot 1 on keeps snapshot 0 and drops the final state.
  EXPECT_EQ(vtk::trim_collection(dir / "c.pvd", 1), 1u);
  EXPECT_EQ(vtk::read_collection(dir / "c.pvd").size(), 2u);
  EXPECT_EQ(vtk::trim_collection(dir / "c.pvd", 1), 0u);
  EXPECT_EQ(vtk::trim_collection(dir / "c.pvd", 0), 2u);
  EXPECT_TRUE(vtk::read_collection(dir / "c.pvd").empty());
  EXPECT_EQ(vtk::trim_collection(dir / "missing.pvd", 0), 0u);
  fs::remove_all(dir);
}

TEST(VtkSeries, SnapshotFilesAppearTogetherWithTheirCollectionEntries) {
  const auto dir = temp_dir("series");
  vtk::Series series(dir, {"sph", "fv"});
  const Samples p = points(1, 10, true), b = block(1, {{0.4, 0.5, 0.6}});
  series.begin(0, 1e-6);
  series.add(0, p);
  series.add(1, b);
  EXPECT_FALSE(fs::exists(dir / "sph_0000.vtp"));  // not before the whole snapshot is written
  series.commit();
  EXPECT_EQ(pelton::test::slurp(dir / "sph_0000.vtp"), vtk::to_string(p, {0, std::vector<std::string>{"sph", "fv"}, 1e-6}));
  EXPECT_TRUE(fs::is_regular_file(dir / "fv_0000.vtr"));
  EXPECT_EQ(vtk::read_collection(series.collection_path()).size(), 2u);

  series.begin(1, 2e-6);
  series.add(0, p);
  series.commit();  // a snapshot need not hold every domain
  // The final state at the last snapshot's time is the same state: not listed twice.
  series.begin(std::nullopt, 2e-6);
  series.add(0, p);
  series.add(1, b);
  series.commit();
  EXPECT_TRUE(fs::is_regular_file(dir / "sph_final.vtp"));
  EXPECT_TRUE(fs::is_regular_file(dir / "fv_final.vtr"));
  auto listed = vtk::read_collection(series.collection_path());
  ASSERT_EQ(listed.size(), 3u);
  EXPECT_EQ(listed.back().file, "sph_0001.vtp");
  // A final state after the last snapshot is listed, once.
  series.begin(std::nullopt, 3e-6);
  series.add(0, p);
  series.commit();
  series.begin(std::nullopt, 3e-6);
  series.add(0, p);
  series.commit();
  listed = vtk::read_collection(series.collection_path());
  ASSERT_EQ(listed.size(), 4u);
  EXPECT_EQ(listed.back().file, "sph_final.vtp");
  EXPECT_EQ(listed.back().time, 3e-6);

  // Abandoned (or destroyed) before commit(): nothing of the snapshot, no temporaries.
  series.begin(2, 4e-6);
  series.add(0, p);
  series.abandon();
  {
    vtk::Series other(dir, {"sph", "fv"});
    other.begin(2, 4e-6);
    other.add(1, b);
  }
  for (const auto& f : fs::directory_iterator(dir)) {
    const std::string name = f.path().filename().string();
    EXPECT_FALSE(name.starts_with(".tmp.")) << name;
    EXPECT_EQ(name.find("_0002."), std::string::npos) << name;
  }

  // A restart from snapshot 1 takes over snapshot 0 only.
  vtk::Series resumed(dir, {"sph", "fv"});
  resumed.resume(1);
  ASSERT_EQ(resumed.entries().size(), 2u);
  EXPECT_EQ(vtk::read_collection(resumed.collection_path()).size(), 2u);
  fs::remove_all(dir);
}

TEST(VtkSeries, AStopWhileWritingLeavesNeitherTheSnapshotNorATemporary) {
  const auto dir = temp_dir("stop");
  vtk::Series series(dir, {"big"});
  const Samples p = points(3, 200000, true);  // ~ 20 MB: the stop is polled at every 1 MiB flush
  series.begin(0, 1.0, [] { return true; });
  EXPECT_THROW(series.add(0, p), pelton::WriteInterrupted);
  series.abandon();
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}
