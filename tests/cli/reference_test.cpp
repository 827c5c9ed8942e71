// `pelton reference`: the exact solution along x in 1D, on a lattice of cell centres in
// 2D/3D, and at the positions of a run's final.csv (--at), with the columns of final.csv.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"

namespace fs = std::filesystem;

namespace {

using pelton_test::run_pelton;
const std::string kScenes = std::string(PELTON_SOURCE_DIR) + "/share/scenes/";

fs::path temp_dir(const std::string& tag) {
  const auto d = fs::temp_directory_path() / ("pelton_reference_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  [[nodiscard]] std::size_t col(const std::string& name) const {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return k;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  [[nodiscard]] double num(std::size_t row, const std::string& name) const { return std::stod(rows[row][col(name)]); }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == ',') out.emplace_back();
    else out.back() += c;
  }
  return out;
}

Csv read_csv(const fs::path& p) {
  Csv c;
  std::ifstream in(p);
  std::string line;
  if (std::getline(in, line)) c.header = split(line);
  while (std::getline(in, line))
    if (!line.empty()) c.rows.push_back(split(line));
  return c;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

}  // namespace

TEST(Reference, OneDimensionalSceneKeepsItsColumnsAndPointsAlongX) {
  const auto d = temp_dir("1d");
  const auto r = run_pelton("reference " + kScenes + "shock_tube_sph.toml --points 10 --output " + (d / "ref.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("10 points -> " + (d / "ref.csv").string() + "\n"), std::string::npos) << r.out;
  const Csv c = read_csv(d / "ref.csv");
  EXPECT_EQ(joined(c.header), "x,rho,u,p");
  ASSERT_EQ(c.rows.size(), 10u);
  EXPECT_DOUBLE_EQ(c.num(0, "x"), 0.05);
  EXPECT_DOUBLE_EQ(c.num(0, "rho"), 1100.0);  // left of every wave at t = 10 us
  EXPECT_DOUBLE_EQ(c.num(9, "rho"), 1000.0);
  fs::remove_all(d);
}

TEST(Reference, TwoDimensionalSceneGivesALatticeOfCellCentresWithEveryVelocityComponent) {
  const auto d = temp_dir("2d");
  // The strip [0, 1] x [0, 0.2]: 40 centres along x, spacing 0.025, so 8 along y.
  const auto r = run_pelton("reference " + kScenes + "shock_tube_2d_coupled.toml --points 40 --output " +
                            (d / "ref.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("320 points (40 x 8 lattice)"), std::string::npos) << r.out;
  const Csv c = read_csv(d / "ref.csv");
  EXPECT_EQ(joined(c.header), "x,y,rho,u,v,p");
  ASSERT_EQ(c.rows.size(), 320u);
  // x fastest, then y; cell centres.
  EXPECT_DOUBLE_EQ(c.num(0, "x"), 0.0125);
  EXPECT_DOUBLE_EQ(c.num(0, "y"), 0.0125);
  EXPECT_DOUBLE_EQ(c.num(1, "x"), 0.0375);
  EXPECT_DOUBLE_EQ(c.num(40, "y"), 0.0375);
  EXPECT_DOUBLE_EQ(c.num(319, "y"), 0.1875);
  for (std::size_t k = 0; k < c.rows.size(); ++k) {
    EXPECT_EQ(c.num(k, "v"), 0.0);  // the 1D solution along x: no tangential velocity
    // The same along every row of the lattice: the solution depends on x only.
    EXPECT_EQ(c.num(k, "rho"), c.num(k % 40, "rho"));
  }
  EXPECT_DOUBLE_EQ(c.num(0, "rho"), 1100.0);
  EXPECT_DOUBLE_EQ(c.num(39, "rho"), 1000.0);
  // The star state between the waves (rho* = 1052.33 kg/m^3, u* = 80.06 m/s) at x = 0.5 -+ 0.0125.
  EXPECT_NEAR(c.num(19, "rho"), 1052.3324349, 1e-6);
  EXPECT_NEAR(c.num(20, "u"), 80.0609390, 1e-6);

  const auto many = run_pelton("reference " + kScenes + "shock_tube_2d_coupled.toml --points 100000000 --output " +
                               (d / "big.csv").string());
  EXPECT_EQ(many.code, 2) << many.out;
  EXPECT_NE(many.out.find("use fewer --points"), std::string::npos) << many.out;
  EXPECT_FALSE(fs::exists(d / "big.csv"));
  fs::remove_all(d);
}

TEST(Reference, AtAFinalCsvSamplesItsPositionsAndKeepsDomainAndWeight) {
  const auto d = temp_dir("at");
  std::ofstream(d / "final.csv") << "x,y,rho,u,v,p,domain,weight\n"
                                    "0.1,0.05,1099,0,0,1,sph,6.25e-06\n"
                                    "0.5,0.1,1050,80,0.5,1,fv,1.5625e-06\n"
                                    "0.9,0.15,1000,0,0,0,sph,0\n";
  const auto r = run_pelton("reference " + kScenes + "shock_tube_2d_coupled.toml --at " + (d / "final.csv").string() +
                            " --output " + (d / "ref.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("3 points of"), std::string::npos) << r.out;
  const Csv c = read_csv(d / "ref.csv");
  EXPECT_EQ(joined(c.header), "x,y,rho,u,v,p,domain,weight");
  ASSERT_EQ(c.rows.size(), 3u);
  EXPECT_DOUBLE_EQ(c.num(0, "x"), 0.1);
  EXPECT_DOUBLE_EQ(c.num(1, "y"), 0.1);
  EXPECT_DOUBLE_EQ(c.num(0, "rho"), 1100.0);
  EXPECT_NEAR(c.num(1, "rho"), 1052.3324349, 1e-6);
  EXPECT_DOUBLE_EQ(c.num(2, "rho"), 1000.0);
  EXPECT_EQ(c.rows[1][c.col("domain")], "fv");
  EXPECT_EQ(c.rows[1][c.col("weight")], "1.5625e-06");

  // A 1D file for a 2D scene, --at with --points, and a file that is not a samples CSV.
  std::ofstream(d / "one.csv") << "x,rho,u,p\n0.5,1000,0,0\n";
  const auto wrong_dim = run_pelton("reference " + kScenes + "shock_tube_2d_coupled.toml --at " +
                                    (d / "one.csv").string() + " --output " + (d / "r1.csv").string());
  EXPECT_EQ(wrong_dim.code, 2);
  EXPECT_NE(wrong_dim.out.find("its positions are 1D (columns x), the scene is 2D"), std::string::npos) << wrong_dim.out;
  const auto both = run_pelton("reference " + kScenes + "shock_tube_2d_coupled.toml --points 10 --at " +
                               (d / "final.csv").string() + " --output " + (d / "r2.csv").string());
  EXPECT_EQ(both.code, 2);
  EXPECT_NE(both.out.find("--at and --points exclude each other"), std::string::npos) << both.out;
  std::ofstream(d / "junk.csv") << "a,b\n1,2\n";
  const auto junk = run_pelton("reference " + kScenes + "shock_tube_2d_coupled.toml --at " +
                               (d / "junk.csv").string() + " --output " + (d / "r3.csv").string());
  EXPECT_EQ(junk.code, 2);
  EXPECT_NE(junk.out.find("no column x"), std::string::npos) << junk.out;
  std::ofstream(d / "bad.csv") << "x,y,rho\n0.5,oops,1000\n";
  const auto bad = run_pelton("reference " + kScenes + "shock_tube_2d_coupled.toml --at " + (d / "bad.csv").string() +
                              " --output " + (d / "r4.csv").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("line 2: y = 'oops' is not a finite number"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(d / "r1.csv") || fs::exists(d / "r2.csv") || fs::exists(d / "r3.csv") ||
               fs::exists(d / "r4.csv"));
  fs::remove_all(d);
}

TEST(Reference, AtARunsFinalCsvGivesBackTheNormsOfItsSummary) {
  const auto d = temp_dir("norms");
  const std::string scene = kScenes + "shock_tube_2d_coupled.toml --set domains.sph.particles=100 --set domains.fv.cells=16";
  const auto run = run_pelton("--log-level warn run " + scene + " --no-progress --output " + (d / "run").string());
  ASSERT_EQ(run.code, 0) << run.out;
  const auto r = run_pelton("reference " + scene + " --at " + (d / "run" / "final.csv").string() + " --output " +
                            (d / "exact.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Csv got = read_csv(d / "run" / "final.csv"), exact = read_csv(d / "exact.csv");
  EXPECT_EQ(joined(exact.header), joined(got.header));
  ASSERT_EQ(exact.rows.size(), got.rows.size());
  double sw = 0, e_rho = 0, e_v = 0;
  for (std::size_t k = 0; k < got.rows.size(); ++k) {
    for (const char* same : {"x", "y", "domain", "weight"})
      ASSERT_EQ(exact.rows[k][exact.col(same)], got.rows[k][got.col(same)]) << same << " of row " << k;
    const double w = got.num(k, "weight");
    sw += w;
    e_rho += w * std::abs(got.num(k, "rho") - exact.num(k, "rho"));
    e_v += w * std::abs(got.num(k, "v") - exact.num(k, "v"));
  }
  std::ifstream in(d / "run" / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_NEAR(e_rho / sw, j["errors"]["rho"]["L1"].get<double>(), 1e-12 * j["errors"]["rho"]["L1"].get<double>());
  const double l1_v = j["errors"]["v"]["L1"].get<double>();
  EXPECT_NEAR(e_v / sw, l1_v, 1e-12 + 1e-9 * l1_v);
  fs::remove_all(d);
}
