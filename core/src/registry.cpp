// Plugin discovery (manifests only), lazy loading with Boost.DLL, ABI checks, and
// lifetime management: every object handed out keeps its library mapped.
#include "pelton/registry.hpp"

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <set>
#include <sstream>
#include <toml++/toml.h>
#include <grp.h>
#include <pwd.h>
#include <sys/stat.h>

#include "pelton/log.hpp"

namespace pelton {

namespace fs = std::filesystem;

struct Registry::Loaded {
  std::shared_ptr<boost::dll::shared_library> lib;
  std::string plugin;
  std::string version;
  fs::path path;
};

namespace {

constexpr const char* kManifestSuffix = ".pelton.toml";
constexpr const char* kEntryPoint = "pelton_plugin_entry";

std::string key_str(Category c, std::string_view name) {
  return std::string(to_string(c)) + "/" + std::string(name);
}

bool valid_component_name(const std::string& n) {
  auto ok = [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-'; };
  return !n.empty() && n.front() != '-' && std::all_of(n.begin(), n.end(), ok);
}

class CollectingHost final : public Host {
 public:
  void add_component(ComponentInfo info) override { components.push_back(std::move(info)); }
  std::vector<ComponentInfo> components;
};

/// Holds the object first and the library second, so the object (whose destructor and
/// control block live in the library's code) is destroyed while the library is mapped.
struct KeepAlive {
  std::shared_ptr<boost::dll::shared_library> lib;
  std::shared_ptr<void> obj;
  ~KeepAlive() { obj.reset(); }
};

PluginManifest read_manifest(const fs::path& file) {
  toml::table t;
  try {
    t = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << file.string() << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": error: malformed plugin manifest: " << e.description();
    throw PluginError(os.str());
  }
  auto fail = [&](const std::string& what) -> PluginError {
    return PluginError(file.string() + ": error: malformed plugin manifest: " + what);
  };
  PluginManifest m;
  m.manifest = file;
  const auto plugin = t["plugin"].value<std::string>();
  const auto library = t["library"].value<std::string>();
  if (!plugin) throw fail("missing string key 'plugin'");
  if (!library) throw fail("missing string key 'library'");
  m.plugin = *plugin;
  m.version = t["version"].value_or(std::string("unknown"));
  m.library = fs::absolute(file.parent_path() / *library).lexically_normal();
  const toml::array* comps = t["components"].as_array();
  if (!comps) throw fail("missing array 'components'");
  for (const auto& node : *comps) {
    const auto s = node.value<std::string>();
    const auto slash = s ? s->find('/') : std::string::npos;
    if (!s || slash == std::string::npos)
      throw fail("component entries must be strings '<category>/<name>'");
    const auto cat = category_from_string(s->substr(0, slash));
    if (!cat) throw fail("unknown category in '" + *s + "' (valid: solver, kernel, riemann, interpolator)");
    m.components.emplace_back(*cat, s->substr(slash + 1));
  }
  return m;
}

/// Whether group `gid` is the user-private group of user `uid` (same name, no other
/// members), as Debian creates for every user: group write bits are then harmless, and
/// with umask 002 every folder the user makes has them.
bool private_group(uid_t uid, gid_t gid) {
  std::vector<char> buf(16384);
  passwd pw{};
  passwd* pwp = nullptr;
  group gr{};
  group* grp = nullptr;
  if (::getpwuid_r(uid, &pw, buf.data(), buf.size() / 2, &pwp) != 0 || !pwp) return false;
  if (::getgrgid_r(gid, &gr, buf.data() + buf.size() / 2, buf.size() / 2, &grp) != 0 || !grp) return false;
  if (pw.pw_gid != gid || std::strcmp(pw.pw_name, gr.gr_name) != 0) return false;
  for (char** m = gr.gr_mem; m && *m; ++m)
    if (std::strcmp(*m, pw.pw_name) != 0) return false;
  return true;
}

/// Loading a library runs its code: a plugin folder, manifest or library that someone
/// other than its owner may change (world-writable, or group-writable by a group other
/// than the owner's private one) is skipped with a warning, unless
/// PELTON_ALLOW_INSECURE_PLUGIN_PATH=1. A missing library is left to the loader, which
/// reports it when the component is needed.
bool trusted(const fs::path& p, const char* what) {
  struct stat st{};
  if (::stat(p.c_str(), &st) != 0) return true;
  const bool others = (st.st_mode & S_IWOTH) != 0;
  const bool group = (st.st_mode & S_IWGRP) != 0 && !private_group(st.st_uid, st.st_gid);
  if (!others && !group) return true;
  const char* allow = std::getenv("PELTON_ALLOW_INSECURE_PLUGIN_PATH");
  const bool allowed = allow && std::string_view(allow) == "1";
  const char* who = others ? "anyone" : "its group";
  const auto mode = static_cast<unsigned>(st.st_mode & 07777);
  if (allowed) {
    log().warn("{} {} is writable by {} (mode {:04o}); used anyway because PELTON_ALLOW_INSECURE_PLUGIN_PATH=1", what,
               p.string(), who, mode);
    return true;
  }
  log().warn("{} {} is writable by {} (mode {:04o}); skipped, since loading a plugin runs its code "
             "(chmod go-w it, or set PELTON_ALLOW_INSECURE_PLUGIN_PATH=1 to use it anyway)",
             what, p.string(), who, mode);
  return false;
}

}  // namespace

Registry::Registry(std::vector<fs::path> search_path) : search_path_(std::move(search_path)) {
  for (const auto& dir : search_path_) discover(dir);
}

Registry::~Registry() {
  // Component factories are code in the libraries: drop them before unmapping.
  components_.clear();
  while (!loaded_.empty()) loaded_.pop_back();
}

std::vector<fs::path> Registry::default_search_path() {
  std::vector<fs::path> out;
  boost::system::error_code ec;
  const auto exe = boost::dll::program_location(ec);
  if (!ec) {
    // The build tree and a default install put plugins in <prefix>/lib/pelton/plugins;
    // an install with a multiarch libdir puts them under that libdir.
    const fs::path exe_dir = fs::path(exe.string()).parent_path();
    const fs::path build_dir = (exe_dir / ".." / "lib" / "pelton" / "plugins").lexically_normal();
    const fs::path install_dir = (exe_dir / ".." / PELTON_PLUGIN_INSTALL_DIR).lexically_normal();
    out.push_back(build_dir);
    if (install_dir != build_dir) out.push_back(install_dir);
  }
  if (const char* env = std::getenv("PELTON_PLUGIN_PATH")) {
    std::string_view s(env);
    while (!s.empty()) {
      const auto colon = s.find(':');
      const auto part = s.substr(0, colon);
      if (!part.empty()) out.emplace_back(std::string(part));
      if (colon == std::string_view::npos) break;
      s.remove_prefix(colon + 1);
    }
  }
  return out;
}

void Registry::discover(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    log().debug("plugin folder {} does not exist; skipped", dir.string());
    return;
  }
  if (!trusted(dir, "plugin folder")) return;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const auto name = e.path().filename().string();
    if (name.size() > std::strlen(kManifestSuffix) &&
        name.ends_with(kManifestSuffix) && e.is_regular_file())
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    if (!trusted(f, "plugin manifest")) continue;
    PluginManifest m = read_manifest(f);
    if (!trusted(m.library, "plugin library")) continue;
    if (const fs::path lib_dir = m.library.parent_path(); lib_dir != fs::absolute(dir).lexically_normal() &&
                                                          !trusted(lib_dir, "plugin library folder"))
      continue;
    for (const auto& [cat, name] : m.components) {
      const auto key = std::make_pair(cat, name);
      if (auto it = index_.find(key); it != index_.end()) {
        const auto& other = manifests_[it->second];
        throw PluginError("component " + key_str(cat, name) + " is provided by two plugins: '" +
                          other.plugin + "' (" + other.library.string() + ") and '" + m.plugin +
                          "' (" + m.library.string() + "); remove one from the plugin path");
      }
      index_[key] = manifests_.size();
    }
    manifests_.push_back(std::move(m));
  }
}

std::vector<std::string> Registry::names(Category c) const {
  std::vector<std::string> out;
  for (const auto& [key, idx] : index_)
    if (key.first == c) out.push_back(key.second);
  for (const auto& [key, info] : components_)
    if (key.first == c && std::find(out.begin(), out.end(), key.second) == out.end())
      out.push_back(key.second);
  std::sort(out.begin(), out.end());
  return out;
}

bool Registry::provides(Category c, std::string_view name) const {
  const auto key = std::make_pair(c, std::string(name));
  return index_.count(key) != 0 || components_.count(key) != 0;
}

const PluginManifest* Registry::provider(Category c, std::string_view name) const {
  const auto it = index_.find(std::make_pair(c, std::string(name)));
  return it == index_.end() ? nullptr : &manifests_[it->second];
}

const ComponentInfo& Registry::info(Category c, std::string_view name) {
  const auto key = std::make_pair(c, std::string(name));
  if (auto it = components_.find(key); it != components_.end()) return it->second;
  const PluginManifest* m = provider(c, name);
  if (!m) {
    std::string valid;
    for (const auto& n : names(c)) valid += (valid.empty() ? "" : ", ") + n;
    throw PluginError("no " + std::string(to_string(c)) + " component named '" + std::string(name) +
                      "' (available: " + (valid.empty() ? "none" : valid) + ")");
  }
  load(m->library, m);
  return components_.at(key);
}

std::shared_ptr<void> Registry::create(Category c, const Params& p, const Context& ctx) {
  const auto name = p.type();
  const ComponentInfo& inf = info(c, name);
  const auto& owner = *loaded_[component_lib_.at(std::make_pair(c, name))];
  std::shared_ptr<void> obj = inf.factory(p, ctx);
  if (!obj)
    throw PluginError("plugin '" + owner.plugin + "' (" + owner.path.string() + ") returned no object for " +
                      key_str(c, name));
  auto holder = std::make_shared<KeepAlive>(KeepAlive{owner.lib, obj});
  void* raw = obj.get();
  obj.reset();
  return std::shared_ptr<void>(holder, raw);
}

std::string Registry::load_library(const fs::path& lib) { return load(lib, nullptr).plugin; }

Registry::Loaded& Registry::load(const fs::path& lib_path, const PluginManifest* manifest) {
  const fs::path path = fs::absolute(lib_path).lexically_normal();
  for (auto& l : loaded_)
    if (l->path == path) return *l;
  const std::string file = path.string();

  auto lib = std::make_shared<boost::dll::shared_library>();
  try {
    lib->load(boost::dll::fs::path(file), boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw PluginError(file + ": error: cannot load plugin library: " + e.what());
  }
  if (!lib->has(kEntryPoint))
    throw PluginError(file + ": error: not a Pelton plugin: no entry point '" + kEntryPoint +
                      "' (define it with PELTON_PLUGIN(register_function))");
  const pelton_plugin_info* pi = nullptr;
  try {
    pi = lib->get<const pelton_plugin_info*()>(kEntryPoint)();
  } catch (...) {
    throw PluginError(file + ": error: the plugin's entry point threw");
  }
  if (!pi) throw PluginError(file + ": error: the plugin's entry point returned no plugin description");
  if (pi->abi_version != PELTON_PLUGIN_ABI)
    throw PluginError(file + ": error: plugin ABI version mismatch: the plugin has ABI " +
                      std::to_string(pi->abi_version) + ", this Pelton expects ABI " +
                      std::to_string(PELTON_PLUGIN_ABI) + "; rebuild the plugin against this Pelton");
  const std::string host_fp = PELTON_BUILD_FINGERPRINT;
  const std::string plugin_fp = pi->fingerprint ? pi->fingerprint : "(none)";
  const std::string pname = pi->name ? pi->name : "(unnamed)";
  if (plugin_fp != host_fp)
    throw PluginError(file + ": error: plugin '" + pname + "' build fingerprint mismatch: plugin built with [" +
                      plugin_fp + "], this Pelton is [" + host_fp + "]; rebuild the plugin against this Pelton");
  if (manifest && manifest->plugin != pname)
    throw PluginError(file + ": error: plugin calls itself '" + pname + "' but its manifest " +
                      manifest->manifest.string() + " says '" + manifest->plugin + "'");
  const std::string pversion = pi->version ? pi->version : "";
  if (manifest && manifest->version != pversion)
    throw PluginError(file + ": error: plugin '" + pname + "' is version '" + pversion + "' but its manifest " +
                      manifest->manifest.string() + " says '" + manifest->version +
                      "'; the library and its manifest come from different builds: rebuild the plugin");

  CollectingHost host;
  const char* err = nullptr;
  try {
    err = pi->register_components ? pi->register_components(&host) : "no registration callback";
  } catch (const std::exception& e) {
    err = e.what();
  }
  if (err)
    throw PluginError(file + ": error: plugin '" + pname + "' failed while registering its components: " + err);

  std::set<std::pair<Category, std::string>> seen;
  for (const auto& c : host.components) {
    const auto key = std::make_pair(c.category, c.name);
    if (!valid_component_name(c.name))
      throw PluginError(file + ": error: plugin '" + pname + "' registers " + key_str(c.category, c.name) +
                        ": component names must be kebab-case ([a-z0-9-])");
    if (!seen.insert(key).second)
      throw PluginError(file + ": error: plugin '" + pname + "' registers " + key_str(c.category, c.name) + " twice");
    if (auto it = components_.find(key); it != components_.end())
      throw PluginError(file + ": error: duplicate component " + key_str(c.category, c.name) +
                        ": registered by plugin '" + pname + "' (" + file + ") and already by plugin '" +
                        it->second.plugin + "' (" + it->second.library + ")");
  }
  if (manifest) {
    std::set<std::pair<Category, std::string>> declared(manifest->components.begin(), manifest->components.end());
    if (declared != seen) {
      std::string diff;
      for (const auto& k : declared)
        if (!seen.count(k)) diff += " missing " + key_str(k.first, k.second) + ";";
      for (const auto& k : seen)
        if (!declared.count(k)) diff += " undeclared " + key_str(k.first, k.second) + ";";
      throw PluginError(file + ": error: plugin '" + pname + "' does not register what its manifest " +
                        manifest->manifest.string() + " declares:" + diff + " rebuild the plugin");
    }
  }

  auto loaded = std::make_unique<Loaded>();
  loaded->lib = std::move(lib);
  loaded->plugin = pname;
  loaded->version = pversion;
  loaded->path = path;
  const std::size_t idx = loaded_.size();
  for (auto& c : host.components) {
    const auto key = std::make_pair(c.category, c.name);
    c.plugin = pname;
    c.library = file;
    component_lib_[key] = idx;
    components_.emplace(key, std::move(c));
  }
  log().debug("loaded plugin '{}' {} from {}", pname, loaded->version, file);
  loaded_.push_back(std::move(loaded));
  return *loaded_.back();
}

std::vector<std::string> Registry::loaded_plugins() const {
  std::vector<std::string> out;
  for (const auto& l : loaded_) out.push_back(l->plugin);
  return out;
}

std::vector<std::pair<std::string, std::string>> Registry::loaded_plugin_versions() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& l : loaded_) out.emplace_back(l->plugin, l->version);
  return out;
}

std::vector<fs::path> Registry::loaded_libraries() const {
  std::vector<fs::path> out;
  for (const auto& l : loaded_) out.push_back(l->path);
  return out;
}

}  // namespace pelton
