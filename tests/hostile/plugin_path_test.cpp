// Plugin folders, manifests and libraries that others can write are refused (loading a
// library runs its code), unless PELTON_ALLOW_INSECURE_PLUGIN_PATH=1.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <grp.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <vector>
#include <sstream>

#include "pelton/log.hpp"
#include "pelton/registry.hpp"

namespace fs = std::filesystem;

namespace {

constexpr const char* kLib = "libpelton_fixture_good.so";
constexpr const char* kManifest = "libpelton_fixture_good.so.pelton.toml";

/// A private copy of the good fixture plugin, with modes set per test; captures warnings.
class PluginPath : public testing::Test {
 protected:
  void SetUp() override {
    ::unsetenv("PELTON_ALLOW_INSECURE_PLUGIN_PATH");
    dir_ = fs::temp_directory_path() / ("pelton_plugin_path_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    for (const char* f : {kLib, kManifest}) fs::copy_file(fs::path(HOSTILE_GOOD_FIXTURE_DIR) / f, dir_ / f);
    fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);
    fs::permissions(dir_ / kManifest, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                                          fs::perms::others_read);
    fs::permissions(dir_ / kLib, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                     fs::perms::others_read | fs::perms::others_exec);
    sink_ = std::make_shared<spdlog::sinks::ostream_sink_mt>(log_);
    pelton::log().sinks().push_back(sink_);
  }
  void TearDown() override {
    auto& sinks = pelton::log().sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
    ::unsetenv("PELTON_ALLOW_INSECURE_PLUGIN_PATH");
    fs::remove_all(dir_);
  }
  bool finds_plugin() {
    pelton::Registry reg({dir_});
    return reg.provides(pelton::Category::riemann, "fixture-good");
  }
  std::string log() {
    pelton::log().flush();
    return log_.str();
  }

  fs::path dir_;
  std::ostringstream log_;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink_;
};

TEST_F(PluginPath, PrivateFolderIsUsedWithoutWarning) {
  EXPECT_TRUE(finds_plugin());
  EXPECT_EQ(log().find("writable"), std::string::npos) << log();
}

TEST_F(PluginPath, WorldWritableFolderIsSkippedWithAWarning) {
  fs::permissions(dir_, fs::perms::all);
  EXPECT_FALSE(finds_plugin());
  const std::string w = log();
  EXPECT_NE(w.find("plugin folder " + dir_.string() + " is writable by anyone (mode 0777); skipped"), std::string::npos) << w;
  EXPECT_NE(w.find("PELTON_ALLOW_INSECURE_PLUGIN_PATH=1"), std::string::npos) << w;
}

/// A group other than the owner's own, that the folder can be given (root: any group).
std::optional<gid_t> foreign_group(const fs::path& p) {
  struct stat st{};
  if (::stat(p.c_str(), &st) != 0) return std::nullopt;
  const passwd* pw = ::getpwuid(st.st_uid);
  if (!pw) return std::nullopt;
  const std::string owner = pw->pw_name;
  std::vector<gid_t> groups(256);
  const int n = ::getgroups(static_cast<int>(groups.size()), groups.data());
  groups.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  for (gid_t g : {gid_t{100}, gid_t{1}, gid_t{65534}}) groups.push_back(g);
  for (gid_t g : groups) {
    const group* gr = ::getgrgid(g);
    if (gr && owner != gr->gr_name && ::chown(p.c_str(), static_cast<uid_t>(-1), g) == 0) return g;
  }
  return std::nullopt;
}

TEST_F(PluginPath, FolderWritableByAnotherGroupIsSkipped) {
  if (!foreign_group(dir_)) GTEST_SKIP() << "no group other than the owner's own to give the folder";
  fs::permissions(dir_, fs::perms::group_write, fs::perm_options::add);
  EXPECT_FALSE(finds_plugin());
  EXPECT_NE(log().find("is writable by its group (mode 0775)"), std::string::npos) << log();
}

TEST_F(PluginPath, FolderWritableByTheOwnersPrivateGroupIsUsed) {
  // umask 002 with user-private groups (Debian's default for users) makes every folder
  // group-writable: harmless while the group is the owner's alone.
  struct stat st{};
  ASSERT_EQ(::stat(dir_.c_str(), &st), 0);
  const passwd* pw = ::getpwuid(st.st_uid);
  ASSERT_NE(pw, nullptr);
  const group* gr = ::getgrgid(pw->pw_gid);
  if (!gr || std::string(gr->gr_name) != pw->pw_name || (gr->gr_mem && gr->gr_mem[0]))
    GTEST_SKIP() << "the owner has no private group";
  ASSERT_EQ(::chown(dir_.c_str(), static_cast<uid_t>(-1), pw->pw_gid), 0);
  fs::permissions(dir_, fs::perms::group_write, fs::perm_options::add);
  EXPECT_TRUE(finds_plugin());
  EXPECT_EQ(log().find("writable"), std::string::npos) << log();
}

TEST_F(PluginPath, WritableManifestOrLibraryIsSkipped) {
  fs::permissions(dir_ / kManifest, fs::perms::others_write, fs::perm_options::add);
  EXPECT_FALSE(finds_plugin());
  EXPECT_NE(log().find("plugin manifest " + (dir_ / kManifest).string() + " is writable by anyone"), std::string::npos)
      << log();
  fs::permissions(dir_ / kManifest, fs::perms::others_write, fs::perm_options::remove);
  EXPECT_TRUE(finds_plugin());
  fs::permissions(dir_ / kLib, fs::perms::others_write, fs::perm_options::add);
  EXPECT_FALSE(finds_plugin());
  EXPECT_NE(log().find("plugin library " + (dir_ / kLib).string() + " is writable by anyone"), std::string::npos)
      << log();
}

TEST_F(PluginPath, EnvironmentVariableAllowsAnInsecureFolderWithAWarning) {
  fs::permissions(dir_, fs::perms::all);
  ::setenv("PELTON_ALLOW_INSECURE_PLUGIN_PATH", "1", 1);
  EXPECT_TRUE(finds_plugin());
  EXPECT_NE(log().find("used anyway because PELTON_ALLOW_INSECURE_PLUGIN_PATH=1"), std::string::npos) << log();
  ::setenv("PELTON_ALLOW_INSECURE_PLUGIN_PATH", "yes", 1);  // only "1" counts
  EXPECT_FALSE(finds_plugin());
}

TEST_F(PluginPath, TheBinaryWarnsAndDoesNotListTheInsecurePlugin) {
  fs::permissions(dir_, fs::perms::all);
  const std::string cmd = "PELTON_PLUGIN_PATH='" + dir_.string() + "' '" + PELTON_BINARY + "' plugins 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  EXPECT_EQ(::pclose(p), 0) << out;
  EXPECT_NE(out.find("is writable by anyone"), std::string::npos) << out;
  EXPECT_EQ(out.find("fixture-good"), std::string::npos) << out;
  EXPECT_NE(out.find("sph-ale"), std::string::npos) << out;  // the build's own plugins still load
}

}  // namespace
