// A scene maps exactly the libraries providing the components it names.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "pelton/registry.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"

namespace fs = std::filesystem;
using namespace pelton;

namespace {

std::set<std::string> mapped_pelton_plugins() {
  std::set<std::string> out;
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    const auto slash = line.rfind('/');
    if (slash == std::string::npos) continue;
    const auto file = line.substr(slash + 1);
    if (file.rfind("libpelton_", 0) == 0 && file != "libpelton_core.so" && file.find("libpelton_core.so") != 0)
      out.insert(file);
  }
  return out;
}

std::string library_of(const Registry& reg, Category c, const std::string& name) {
  const PluginManifest* m = reg.provider(c, name);
  return m ? m->library.filename().string() : "";
}

const fs::path kScenes = fs::path(PELTON_SOURCE_DIR) / "share" / "scenes";

}  // namespace

TEST(LazyLoading, SphOnlySceneNeverMapsFvSolverOrInterpolators) {
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  ASSERT_TRUE(reg.provides(Category::solver, "fv")) << "fv plugin not built";
  const std::string fv = library_of(reg, Category::solver, "fv");
  std::vector<std::string> interps;
  for (const auto& n : reg.names(Category::interpolator)) interps.push_back(library_of(reg, Category::interpolator, n));
  ASSERT_FALSE(interps.empty());

  const Scene scene = Scene::load(kScenes / "shock_tube_sph.toml", {{"run.end_time", "2.0e-7"}}, reg);
  Simulation sim(scene, reg);
  RunOptions opt;
  opt.progress = false;
  opt.write_files = false;
  const RunResult r = sim.run(opt);
  ASSERT_EQ(r.exit_code, 0);

  const auto maps = mapped_pelton_plugins();
  EXPECT_TRUE(maps.count(library_of(reg, Category::solver, "sph-ale"))) << "sph-ale not mapped?";
  EXPECT_FALSE(maps.count(fv)) << fv << " was mapped by an SPH-only scene";
  for (const auto& lib : interps) EXPECT_FALSE(maps.count(lib)) << lib << " was mapped by an SPH-only scene";
  // Exactly the solver, its kernel and its Riemann solver.
  std::set<std::string> expected{library_of(reg, Category::solver, "sph-ale"),
                                 library_of(reg, Category::kernel, scene.domain("sph").sub("kernel").type()),
                                 library_of(reg, Category::riemann, scene.domain("sph").sub("riemann").type())};
  std::set<std::string> loaded;
  for (const auto& p : reg.loaded_libraries()) loaded.insert(p.filename().string());
  EXPECT_EQ(loaded, expected);
}

TEST(LazyLoading, RemovingAnUnusedPluginBreaksNothing) {
  // A plugin folder holding only what the SPH shock tube needs.
  const fs::path dir = fs::temp_directory_path() / ("pelton_lazy_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Registry full({PELTON_TEST_PLUGIN_DIR});
  for (auto [c, n] : {std::pair{Category::solver, "sph-ale"}, {Category::kernel, "wendland-c2"},
                      {Category::riemann, "linearized"}}) {
    const PluginManifest* m = full.provider(c, n);
    ASSERT_NE(m, nullptr) << n;
    fs::copy_file(m->library, dir / m->library.filename(), fs::copy_options::overwrite_existing);
    fs::copy_file(m->manifest, dir / m->manifest.filename(), fs::copy_options::overwrite_existing);
  }
  Registry reg({dir});
  EXPECT_FALSE(reg.provides(Category::solver, "fv"));
  const Scene scene = Scene::load(kScenes / "shock_tube_sph.toml",
                                  {{"run.end_time", "2.0e-7"}, {"domains.sph.kernel.type", "wendland-c2"},
                                   {"domains.sph.riemann.type", "linearized"}},
                                  reg);
  Simulation sim(scene, reg);
  RunOptions opt;
  opt.progress = false;
  opt.write_files = false;
  EXPECT_EQ(sim.run(opt).exit_code, 0);
  fs::remove_all(dir);
}

TEST(LazyLoading, RunSummaryListsExactlyThePluginsLoaded) {
  const fs::path out = fs::temp_directory_path() / ("pelton_lazy_run_" + std::to_string(::getpid()));
  const std::string cmd = std::string("PELTON_PLUGIN_PATH= \"") + PELTON_BINARY + "\" --log-level warn run \"" +
                          (kScenes / "shock_tube_sph.toml").string() + "\" --set run.end_time=2.0e-7 --output \"" +
                          out.string() + "\" --no-progress";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out / "summary.json");
  const auto j = nlohmann::json::parse(in);
  std::set<std::string> loaded;
  for (const auto& p : j.at("plugins_loaded")) loaded.insert(p.get<std::string>());
  Registry reg({PELTON_TEST_PLUGIN_DIR});
  const std::set<std::string> expected{reg.provider(Category::solver, "sph-ale")->plugin,
                                       reg.provider(Category::kernel, "wendland-c2")->plugin,
                                       reg.provider(Category::riemann, "linearized")->plugin};
  EXPECT_EQ(loaded, expected) << j.dump(2);
  EXPECT_FALSE(loaded.count(reg.provider(Category::solver, "fv")->plugin));
  fs::remove_all(out);
}
