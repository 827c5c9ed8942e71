// Output streams each domain in pieces of Simulation::kSamplePiece points
// (Domain::sample_range()), so that writing final.csv or a profile holds a piece of a
// domain, not a copy of it. The pieces, laid end to end, are the domain's samples bit for
// bit (positions, state, the coupling's norm weights), for particles and blocks in 1D-3D.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"

namespace {

using namespace pelton;

const std::string kScenes = std::string(PELTON_SOURCE_DIR) + "/share/scenes/";

struct PieceCase {
  const char* name;
  const char* scene;
  std::vector<std::string> sets;
};

void PrintTo(const PieceCase& c, std::ostream* os) { *os << c.name; }

class SamplePieces : public ::testing::TestWithParam<PieceCase> {};

void append(std::vector<Real>& to, const std::vector<Real>& from) { to.insert(to.end(), from.begin(), from.end()); }

TEST_P(SamplePieces, PiecesEndToEndAreTheWholeSamplesBitForBit) {
  const auto& c = GetParam();
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  std::vector<Override> ov;
  for (const auto& s : c.sets) ov.push_back(parse_override(s));
  const Scene scene = Scene::load(kScenes + c.scene, ov, reg);
  Simulation sim(scene, reg);
  // A step or two, so that the states are no longer the initial ones; no files.
  const RunResult r = sim.run({.output_dir = {}, .progress = false, .write_files = false});
  ASSERT_EQ(r.exit_code, 0);

  std::vector<Samples> joined(sim.domains().size());
  std::vector<std::size_t> pieces(sim.domains().size(), 0);
  sim.for_each_sample_piece([&](std::size_t k, const Samples& s) {
    ASSERT_LE(s.size(), Simulation::kSamplePiece);
    EXPECT_FALSE(s.is_block()) << "a piece is a list of points";
    Samples& j = joined[k];
    j.dim = s.dim;
    append(j.x, s.x), append(j.weight, s.weight), append(j.rho, s.rho), append(j.p, s.p), append(j.v, s.v);
    append(j.volume, s.volume);
    ++pieces[k];
  });
  std::size_t most = 0;
  for (std::size_t k = 0; k < joined.size(); ++k) {
    const Samples whole = sim.samples(k);
    const Samples& j = joined[k];
    most = std::max(most, pieces[k]);
    EXPECT_EQ(j.x, whole.x) << k;
    EXPECT_EQ(j.weight, whole.weight) << k;
    EXPECT_EQ(j.rho, whole.rho) << k;
    EXPECT_EQ(j.p, whole.p) << k;
    EXPECT_EQ(j.v, whole.v) << k;
    EXPECT_EQ(j.volume, whole.volume) << k;
  }
  EXPECT_GE(most, 2U) << "the case must span more than one piece";
}

INSTANTIATE_TEST_SUITE_P(
    Output, SamplePieces,
    ::testing::Values(
        PieceCase{"sph_1d", "shock_tube_sph.toml", {"domains.sph.particles=20000", "run.end_time=1e-9"}},
        PieceCase{"fv_2d",
                  "shock_tube_fv.toml",
                  {"run.dimension=2", "geometry.lower=[0, 0]", "geometry.upper=[1, 0.3]", "domains.fv.cells=200",
                   "run.end_time=1e-8"}},
        PieceCase{"coupled_1d",
                  "shock_tube_coupled.toml",
                  {"domains.sph.particles=20000", "domains.fv.cells=4000", "run.end_time=1e-9"}},
        PieceCase{"sph_2d", "taylor_green_2d.toml", {"domains.sph.particles=100", "run.end_time=1e-3"}}),
    [](const auto& p) { return std::string(p.param.name); });

}  // namespace
