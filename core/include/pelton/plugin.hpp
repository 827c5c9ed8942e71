#pragma once
// The plugin contract. A plugin is a shared library exporting one C function,
//     extern "C" const pelton_plugin_info* pelton_plugin_entry();
// returning a plain struct (ABI version, build fingerprint, name, version and a
// registration callback). Write it with PELTON_PLUGIN(...) rather than by hand.
//
// The loader compares abi_version and fingerprint with its own before calling anything
// else: objects cross the boundary as C++ types, so core API version, sizeof(Real) and
// compiler must match. Registration is explicit (no static initialisers).
#include <functional>
#include <memory>
#include <string>
#include <type_traits>

#include "pelton/domain.hpp"
#include "pelton/params.hpp"
#include "pelton/version.hpp"

#define PELTON_STRINGIFY2(x) #x
#define PELTON_STRINGIFY(x) PELTON_STRINGIFY2(x)

/// Compiled into both sides; must be equal.
#define PELTON_BUILD_FINGERPRINT                                                        \
  "api=" PELTON_STRINGIFY(PELTON_API_MAJOR) "." PELTON_STRINGIFY(PELTON_API_MINOR)     \
  ";real=" PELTON_STRINGIFY(__SIZEOF_DOUBLE__) ";cxx=" __VERSION__

namespace pelton {

/// Factory of every category: validated own parameters plus the run context.
using Factory = std::function<std::shared_ptr<void>(const Params&, const Context&)>;
/// Optional cross-parameter check run during scene validation (after schema checks).
using Checker = std::function<void(const Params&, const Context&, std::vector<Diagnostic>&)>;

struct ComponentInfo {
  Category category = Category::riemann;
  std::string name;  ///< kebab-case, unique within its category
  std::string doc;   ///< one line
  Schema schema;
  Factory factory;
  Checker check;
  std::string plugin;   ///< filled by the loader
  std::string library;  ///< filled by the loader: path of the shared library
};

/// Handed to a plugin's registration callback.
class Host {
 public:
  virtual ~Host() = default;
  virtual void add_component(ComponentInfo info) = 0;

  /// Register an implementation of interface I (RiemannSolver, Kernel, Interpolator,
  /// Domain) under `name`, with its parameter schema and a factory.
  template <class I, class F>
  void add(std::string name, std::string doc, Schema schema, F make, Checker check = {}) {
    ComponentInfo c;
    c.category = I::category;
    c.name = std::move(name);
    c.doc = std::move(doc);
    c.schema = std::move(schema);
    c.factory = [make = std::move(make)](const Params& p, const Context& ctx) -> std::shared_ptr<void> {
      std::shared_ptr<I> obj = make(p, ctx);
      return obj;
    };
    c.check = std::move(check);
    add_component(std::move(c));
  }
};

}  // namespace pelton

extern "C" {
struct pelton_plugin_info {
  unsigned abi_version;
  const char* fingerprint;
  const char* name;
  const char* version;
  /// Registers the components; returns nullptr on success or an error message
  /// (valid until the next call) if registration threw.
  const char* (*register_components)(pelton::Host* host);
};
}

/// Defines the plugin's one exported entry point: `PELTON_PLUGIN(fn)`, with `fn` a
/// `void fn(pelton::Host&)` that registers the components.
///
/// The plugin's name and version have one source, the build: `pelton_add_plugin()` passes
/// its PLUGIN name and its VERSION (default: the project's VERSION) to the compiler as
/// PELTON_PLUGIN_NAME / PELTON_PLUGIN_VERSION and writes the same two strings into the
/// manifest; the loader refuses a library whose name or version differs from its manifest.
#define PELTON_PLUGIN(...) PELTON_PLUGIN_SELECT_(__VA_ARGS__, PELTON_PLUGIN_OLD_FORM_, PELTON_PLUGIN_OLD_FORM_, \
                                                 PELTON_PLUGIN_ENTRY_, )(__VA_ARGS__)
#define PELTON_PLUGIN_SELECT_(a, b, c, macro, ...) macro
#define PELTON_PLUGIN_OLD_FORM_(...)                                                    \
  static_assert(false, "PELTON_PLUGIN takes one argument, the registration function: "  \
                       "write PELTON_PLUGIN(fn); the name and version come from "       \
                       "pelton_add_plugin(... PLUGIN <name> VERSION <version>)");
#if defined(PELTON_PLUGIN_NAME) && defined(PELTON_PLUGIN_VERSION)
#define PELTON_PLUGIN_ENTRY_(fn) PELTON_PLUGIN_DEFINE_ENTRY_(PELTON_PLUGIN_NAME, PELTON_PLUGIN_VERSION, fn)
#else
#define PELTON_PLUGIN_ENTRY_(fn)                                                        \
  static_assert(false, "PELTON_PLUGIN_NAME / PELTON_PLUGIN_VERSION are not defined: build "  \
                       "the plugin with pelton_add_plugin() (find_package(Pelton))");
#endif
/// The entry point itself, for the macro above (and for test fixtures that must lie).
#define PELTON_PLUGIN_DEFINE_ENTRY_(plugin_name, plugin_version, fn)                    \
  namespace {                                                                           \
  const char* pelton_plugin_register_trampoline(pelton::Host* host) {                  \
    static std::string error;                                                           \
    try {                                                                               \
      fn(*host);                                                                        \
      return nullptr;                                                                   \
    } catch (const std::exception& e) {                                                 \
      error = e.what();                                                                 \
    } catch (...) {                                                                     \
      error = "unknown exception";                                                      \
    }                                                                                   \
    return error.c_str();                                                               \
  }                                                                                     \
  }                                                                                     \
  extern "C" __attribute__((visibility("default"))) const pelton_plugin_info*           \
  pelton_plugin_entry() {                                                               \
    static const pelton_plugin_info info{PELTON_PLUGIN_ABI, PELTON_BUILD_FINGERPRINT,   \
                                         plugin_name, plugin_version,                   \
                                         &pelton_plugin_register_trampoline};           \
    return &info;                                                                       \
  }
