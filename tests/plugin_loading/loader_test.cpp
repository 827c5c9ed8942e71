// The plugin loader against fixture libraries that are broken on purpose.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "pelton/registry.hpp"
#include "pelton/riemann.hpp"
#include "pelton/version.hpp"

namespace fs = std::filesystem;
using namespace pelton;

namespace {

fs::path fixture_dir(const std::string& name) { return fs::path(LOADING_FIXTURES) / name; }
fs::path fixture_lib(const std::string& name) {
  return fixture_dir(name) / ("libpelton_fixture_" + name + ".so");
}

std::string load_error(const fs::path& lib) {
  Registry reg({});
  try {
    reg.load_library(lib);
  } catch (const PluginError& e) {
    return e.what();
  }
  return "";
}

bool mapped(const std::string& needle) {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line))
    if (line.find(needle) != std::string::npos) return true;
  return false;
}

Context default_context() { return Context{}; }

}  // namespace

TEST(PluginLoader, DiscoveryReadsManifestsWithoutMappingLibraries) {
  Registry reg({fixture_dir("good")});
  EXPECT_TRUE(reg.provides(Category::riemann, "fixture-good"));
  ASSERT_EQ(reg.manifests().size(), 1u);
  EXPECT_EQ(reg.manifests()[0].plugin, "fixture-good");
  EXPECT_TRUE(reg.loaded_plugins().empty());
  EXPECT_FALSE(mapped("libpelton_fixture_good.so"));
}

TEST(PluginLoader, LoadsGoodPluginAndItsComponentSolves) {
  Registry reg({fixture_dir("good")});
  const ComponentInfo& info = reg.info(Category::riemann, "fixture-good");
  EXPECT_EQ(info.plugin, "fixture-good");
  EXPECT_NE(info.library.find("libpelton_fixture_good.so"), std::string::npos);
  auto solver = reg.create<RiemannSolver>(Params::defaults(info.schema, "fixture-good"), default_context());
  Real rl = 1000, ul = 0, rr = 1000, ur = 0, s = 0, m = -1, mom = -1;
  solver->solve({1, &rl, &ul, &rr, &ur, &s, &m, &mom});
  EXPECT_DOUBLE_EQ(m, 0.0);
  EXPECT_DOUBLE_EQ(mom, 0.0);  // p(rho0) = 0
  EXPECT_EQ(reg.loaded_plugins(), std::vector<std::string>{"fixture-good"});
}

TEST(PluginLoader, LibraryStaysMappedWhileAnObjectItMadeLives) {
  std::shared_ptr<RiemannSolver> solver;
  {
    Registry reg({fixture_dir("good")});
    const ComponentInfo& info = reg.info(Category::riemann, "fixture-good");
    solver = reg.create<RiemannSolver>(Params::defaults(info.schema, "fixture-good"), default_context());
  }  // registry gone; the object must still work: its code is in the library
  EXPECT_TRUE(mapped("libpelton_fixture_good.so"));
  Real rl = 1100, ul = 0, rr = 1000, ur = 0, s = 0, m = 0, mom = 0;
  solver->solve({1, &rl, &ul, &rr, &ur, &s, &m, &mom});
  EXPECT_GT(m, 0.0);
  solver.reset();
  EXPECT_FALSE(mapped("libpelton_fixture_good.so"));
}

TEST(PluginLoader, WrongAbiIsRefusedNamingFileAndBothVersions) {
  const auto msg = load_error(fixture_lib("wrong_abi"));
  EXPECT_NE(msg.find("libpelton_fixture_wrong_abi.so"), std::string::npos) << msg;
  EXPECT_NE(msg.find("ABI " + std::to_string(PELTON_PLUGIN_ABI + 41)), std::string::npos) << msg;
  EXPECT_NE(msg.find("expects ABI " + std::to_string(PELTON_PLUGIN_ABI)), std::string::npos) << msg;
}

TEST(PluginLoader, FingerprintMismatchIsRefusedShowingBothFingerprints) {
  const auto msg = load_error(fixture_lib("wrong_fingerprint"));
  EXPECT_NE(msg.find("libpelton_fixture_wrong_fingerprint.so"), std::string::npos) << msg;
  EXPECT_NE(msg.find("api=0.9;real=4;cxx=other"), std::string::npos) << msg;
  EXPECT_NE(msg.find(PELTON_BUILD_FINGERPRINT), std::string::npos) << msg;
}

TEST(PluginLoader, MissingEntryPointIsRefused) {
  const auto msg = load_error(fixture_lib("no_entry"));
  EXPECT_NE(msg.find("libpelton_fixture_no_entry.so"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no entry point 'pelton_plugin_entry'"), std::string::npos) << msg;
}

TEST(PluginLoader, ThrowingRegistrationIsAnErrorWithTheExceptionText) {
  const auto msg = load_error(fixture_lib("throwing"));
  EXPECT_NE(msg.find("libpelton_fixture_throwing.so"), std::string::npos) << msg;
  EXPECT_NE(msg.find("fixture refuses to register"), std::string::npos) << msg;
  Registry reg({fixture_dir("throwing")});
  EXPECT_THROW(reg.info(Category::riemann, "fixture-throwing"), PluginError);
  EXPECT_FALSE(reg.provides(Category::riemann, "fixture-other"));
}

TEST(PluginLoader, DuplicateComponentAcrossLoadedLibrariesNamesBothPlugins) {
  Registry reg({});
  reg.load_library(fixture_lib("duplicate_a"));
  try {
    reg.load_library(fixture_lib("duplicate_b"));
    FAIL() << "duplicate accepted";
  } catch (const PluginError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("riemann/fixture-dup"), std::string::npos) << msg;
    EXPECT_NE(msg.find("fixture-dup-a"), std::string::npos) << msg;
    EXPECT_NE(msg.find("fixture-dup-b"), std::string::npos) << msg;
    EXPECT_NE(msg.find("libpelton_fixture_duplicate_b.so"), std::string::npos) << msg;
  }
}

TEST(PluginLoader, DuplicateComponentAcrossManifestsIsAnErrorAtDiscovery) {
  try {
    Registry reg({fixture_dir("duplicate_a"), fixture_dir("duplicate_b")});
    FAIL() << "duplicate accepted";
  } catch (const PluginError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("fixture-dup-a"), std::string::npos) << msg;
    EXPECT_NE(msg.find("fixture-dup-b"), std::string::npos) << msg;
  }
}

TEST(PluginLoader, ManifestThatDisagreesWithRegistrationIsRefused) {
  Registry reg({fixture_dir("mismatch")});
  try {
    reg.info(Category::riemann, "fixture-mismatch");
    FAIL() << "mismatch accepted";
  } catch (const PluginError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("missing riemann/fixture-mismatch"), std::string::npos) << msg;
    EXPECT_NE(msg.find("undeclared riemann/fixture-other-name"), std::string::npos) << msg;
  }
}

TEST(PluginLoader, LibraryWhoseVersionDiffersFromItsManifestIsRefusedNamingBoth) {
  Registry reg({fixture_dir("wrong_version")});
  try {
    reg.info(Category::riemann, "fixture-wrong-version");
    FAIL() << "a library of version 9.9.9 was accepted beside a manifest of " PELTON_VERSION_STRING;
  } catch (const PluginError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("is version '9.9.9'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("says '" PELTON_VERSION_STRING "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rebuild the plugin"), std::string::npos) << msg;
  }
}

TEST(PluginLoader, UnknownComponentListsTheAvailableOnes) {
  Registry reg({fixture_dir("good")});
  try {
    reg.info(Category::riemann, "nope");
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("available: fixture-good"), std::string::npos) << e.what();
  }
}

TEST(PluginLoader, MalformedManifestIsAPositionedError) {
  const fs::path dir = fs::temp_directory_path() / "pelton_bad_manifest";
  fs::create_directories(dir);
  {
    std::ofstream(dir / "libbroken.so.pelton.toml") << "plugin = \"broken\"\nlibrary = \n";
  }
  try {
    Registry reg({dir});
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("libbroken.so.pelton.toml:2:"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(PluginLoader, MissingSearchFolderIsSkipped) {
  Registry reg({"/nonexistent/pelton/plugins", fixture_dir("good")});
  EXPECT_TRUE(reg.provides(Category::riemann, "fixture-good"));
}
