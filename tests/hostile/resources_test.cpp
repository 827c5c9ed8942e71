// Resource checks before allocating (core/include/pelton/resources.hpp) and the scene-level
// refusal of point counts that cannot fit into memory.
#include <gtest/gtest.h>

#include <string>

#include "pelton/registry.hpp"
#include "pelton/resources.hpp"
#include "pelton/scene.hpp"

namespace {

constexpr std::uint64_t GiB = std::uint64_t{1} << 30;

TEST(Resources, AvailableMemoryIsReadFromTheSystem) {
  const auto m = pelton::available_memory();
  ASSERT_TRUE(m.has_value());
  // Some memory is free (this test runs), and no more than a petabyte is.
  EXPECT_GT(*m, std::uint64_t{16} << 20);
  EXPECT_LT(*m, std::uint64_t{1} << 50);
}

TEST(Resources, CheckAllocationRefusesOnlyWhatExceedsTheAvailableMemory) {
  EXPECT_FALSE(pelton::check_allocation(10 * GiB, 10 * GiB).has_value());
  EXPECT_FALSE(pelton::check_allocation(0, 0).has_value());
  const auto why = pelton::check_allocation(10 * GiB + 1, 10 * GiB);
  ASSERT_TRUE(why.has_value());
  EXPECT_EQ(*why, "needs about 10 GiB, more than the 10 GiB available");
  EXPECT_EQ(*pelton::check_allocation(2000 * GiB, 22 * GiB + GiB / 2), "needs about 2000 GiB, more than the 22.5 GiB available");
  EXPECT_EQ(*pelton::check_allocation(512u << 20, 100u << 20), "needs about 512 MiB, more than the 100 MiB available");
  // Against the real system: a few bytes always fit, an exabyte never does.
  EXPECT_FALSE(pelton::check_allocation(4096).has_value());
  EXPECT_TRUE(pelton::check_allocation(std::size_t{1} << 60).has_value());
}

TEST(Resources, BytesPerPointGrowWithTheDimension) {
  for (int d = 1; d < 3; ++d) {
    EXPECT_LT(pelton::bytes_per_particle(d), pelton::bytes_per_particle(d + 1));
    EXPECT_LE(pelton::bytes_per_cell(d), pelton::bytes_per_cell(d + 1));
  }
}

pelton::Registry& registry() {
  static pelton::Registry reg({PELTON_TEST_PLUGIN_DIR});
  return reg;
}

std::string scene(const std::string& dim_and_geometry, const std::string& domain) {
  return "[run]\nend_time = 1.0e-5\n" + dim_and_geometry +
         "\n[initial]\ntype = \"uniform\"\n\n[domains.sph]\nsolver = \"sph-ale\"\n" + domain;
}

std::vector<std::string> errors(const std::string& text) {
  try {
    (void)pelton::Scene::parse(text, "scene.toml", {}, registry());
  } catch (const pelton::SceneError& e) {
    std::vector<std::string> out;
    for (const auto& d : e.diagnostics()) out.push_back(d.str());
    return out;
  }
  return {};
}

TEST(Resources, SceneRefusesParticleCountsBeyondTheMemoryAtTheValue) {
  const auto e = errors(scene("", "particles = 1000000000000\n"));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].rfind("scene.toml:9:13: error: domains.sph.particles = 1000000000000 needs about ", 0), 0u) << e[0];
  EXPECT_NE(e[0].find("GiB available (1e+12 particles in 1D at about 920 bytes each)"), std::string::npos) << e[0];
}

TEST(Resources, SceneCountsTheOtherAxesFromTheAspectRatio) {
  // The point count a run of this scene would allocate, for a given count along x: a
  // count that fits in 1D is refused in 2D once count * count * Ly/Lx points no longer fit.
  const auto avail = static_cast<double>(*pelton::available_memory());
  const auto per_axis = static_cast<long long>(std::sqrt(avail / static_cast<double>(pelton::bytes_per_particle(2))));
  const std::string square = "dimension = 2\n[geometry]\nlower = [0.0, 0.0]\nupper = [1.0, 1.0]\n";
  const std::string thin = "dimension = 2\n[geometry]\nlower = [0.0, 0.0]\nupper = [1.0, 0.01]\n";
  const std::string too_many = "particles = " + std::to_string(per_axis * 2) + "\n";
  EXPECT_TRUE(errors(scene("", too_many)).empty());  // 1D: tiny
  const auto e = errors(scene(square, too_many));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NE(e[0].find("domains.sph.particles = " + std::to_string(per_axis * 2) + " needs about"), std::string::npos)
      << e[0];
  EXPECT_NE(e[0].find("particles in 2D at about 3667 bytes each"), std::string::npos) << e[0];
  // A thin strip has a hundred times fewer particles across.
  EXPECT_TRUE(errors(scene(thin, too_many)).empty());
}

TEST(Resources, OverridesAreCheckedLikeTheFile) {
  try {
    (void)pelton::Scene::parse(scene("", "particles = 100\n"), "scene.toml",
                               {pelton::parse_override("domains.sph.particles=9223372036854775807")}, registry());
    FAIL() << "accepted";
  } catch (const pelton::SceneError& e) {
    ASSERT_EQ(e.diagnostics().size(), 1u);
    EXPECT_EQ(e.diagnostics()[0].str().rfind(
                  "--set domains.sph.particles: error: domains.sph.particles = 9223372036854775807 needs about", 0),
              0u)
        << e.diagnostics()[0].str();
  }
}

}  // namespace
