#pragma once
// Component registry and lazy plugin loader.
//
// Discovery reads the small manifest `<library>.pelton.toml` that the build writes beside
// each plugin library (plugin name, library file, components it provides); it never
// dlopens. A library is loaded (Boost.DLL, RTLD_NOW) the first time one of its
// components is needed, its ABI version and build fingerprint are checked, it registers
// its components, and those must be exactly the ones its manifest declares.
// Objects created here keep their library mapped for as long as they live.
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "pelton/plugin.hpp"

namespace pelton {

class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PluginManifest {
  std::string plugin;
  std::string version;
  std::filesystem::path library;   ///< absolute path
  std::filesystem::path manifest;  ///< the manifest file
  std::vector<std::pair<Category, std::string>> components;
};

class Registry {
 public:
  /// Discovers manifests in each folder of `search_path` (non-recursive); later folders
  /// do not override earlier ones: a component provided twice is a PluginError naming
  /// both plugins.
  explicit Registry(std::vector<std::filesystem::path> search_path);
  ~Registry();
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  /// The build/install plugin folder next to the running executable
  /// (<exe>/../lib/pelton/plugins), then each entry of $PELTON_PLUGIN_PATH (':'-separated).
  [[nodiscard]] static std::vector<std::filesystem::path> default_search_path();

  [[nodiscard]] const std::vector<std::filesystem::path>& search_path() const { return search_path_; }
  [[nodiscard]] const std::vector<PluginManifest>& manifests() const { return manifests_; }
  /// Component names of a category, from the manifests (no loading), sorted.
  [[nodiscard]] std::vector<std::string> names(Category c) const;
  [[nodiscard]] bool provides(Category c, std::string_view name) const;
  [[nodiscard]] const PluginManifest* provider(Category c, std::string_view name) const;

  /// The component's registration (schema, factory). Loads its library on first use.
  /// Throws PluginError (unknown name, load failure, ABI mismatch...).
  const ComponentInfo& info(Category c, std::string_view name);
  /// Creates the component named by p.type(); the object keeps its library loaded.
  std::shared_ptr<void> create(Category c, const Params& p, const Context& ctx);
  template <class I>
  std::shared_ptr<I> create(const Params& p, const Context& ctx) {
    return std::static_pointer_cast<I>(create(I::category, p, ctx));
  }

  /// Loads one library directly (its manifest, if any, is not consulted). For tests and
  /// for `pelton plugins` on a single file. Returns the plugin name.
  std::string load_library(const std::filesystem::path& lib);
  /// Names of the plugin libraries loaded so far, in load order.
  [[nodiscard]] std::vector<std::string> loaded_plugins() const;
  /// (plugin, version) of the libraries loaded so far, in load order.
  [[nodiscard]] std::vector<std::pair<std::string, std::string>> loaded_plugin_versions() const;
  /// Paths of the libraries loaded so far.
  [[nodiscard]] std::vector<std::filesystem::path> loaded_libraries() const;

 private:
  struct Loaded;
  void discover(const std::filesystem::path& dir);
  Loaded& load(const std::filesystem::path& lib, const PluginManifest* manifest);

  std::vector<std::filesystem::path> search_path_;
  std::vector<PluginManifest> manifests_;
  std::map<std::pair<Category, std::string>, std::size_t> index_;  ///< -> manifests_
  std::vector<std::unique_ptr<Loaded>> loaded_;
  std::map<std::pair<Category, std::string>, ComponentInfo> components_;
  std::map<std::pair<Category, std::string>, std::size_t> component_lib_;  ///< -> loaded_
};

}  // namespace pelton
