#pragma once
// Scene files (TOML): parsing, command-line overrides, validation of the whole scene
// against the core's and every named component's schema, before anything runs.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/params.hpp"
#include "pelton/registry.hpp"

namespace pelton {

/// `--set KEY=VALUE`: VALUE is parsed as TOML; if it does not parse, it is a string.
struct Override {
  std::string key;    ///< dotted path, e.g. "domains.sph.particles"
  std::string value;  ///< raw text after '='
};
/// Throws SceneError (pos.file = "--set") for a missing '=' or an empty/ill-formed key.
Override parse_override(std::string_view arg);

/// Exact solution of the scene's problem, where one exists: primitive state at (x, t).
using ReferenceSolution = std::function<void(const Real* x, Real t, Real& rho, Real* v)>;

class Scene {
 public:
  /// Parse `file`, apply overrides in order, validate everything (loading exactly the
  /// plugins the scene names, to read their schemas). Throws SceneError with every
  /// problem found, each positioned (file:line:col, or "--set KEY" for overrides).
  static Scene load(const std::filesystem::path& file, const std::vector<Override>& overrides,
                    Registry& registry);
  /// Same from text; `name` is used as the file name in diagnostics.
  static Scene parse(std::string_view text, std::string_view name,
                     const std::vector<Override>& overrides, Registry& registry);

  [[nodiscard]] const std::string& file() const { return file_; }
  /// Validated root: tables run, fluid, geometry, boundary, initial, domains, coupling, output.
  [[nodiscard]] const Params& root() const { return root_; }
  [[nodiscard]] Params run() const { return root_.sub("run"); }
  [[nodiscard]] std::vector<std::string> domain_names() const;
  /// A domain's validated solver parameters; type() is the solver name.
  [[nodiscard]] Params domain(std::string_view name) const;
  [[nodiscard]] bool has_coupling() const;
  [[nodiscard]] Params coupling() const { return root_.sub("coupling"); }
  /// The validated [output] table (every key with its default when the scene has none).
  [[nodiscard]] Params output() const { return root_.sub("output"); }

  [[nodiscard]] int dim() const { return context_.dim; }
  /// Shared context (eos, bounds, boundaries, initial state); `create` and
  /// `domain_name` are filled by the caller that owns the Registry.
  [[nodiscard]] const Context& context() const { return context_; }
  /// Exact solution if the scene has one (Riemann initial data; sinusoidal inlet into rest).
  [[nodiscard]] const ReferenceSolution& reference() const { return reference_; }
  [[nodiscard]] std::string reference_name() const { return reference_name_; }
  /// The scene as TOML text after overrides (no output file holds it; checkpoints record
  /// the validated values instead, scene_values()).
  [[nodiscard]] const std::string& effective_text() const { return text_; }
  /// The scene file's text as read, before the overrides (summary.json records it with
  /// overrides(), so that `pelton run summary.json` repeats the run).
  [[nodiscard]] const std::string& source_text() const { return source_text_; }
  /// The `--set` overrides as given, in order.
  [[nodiscard]] const std::vector<Override>& overrides() const { return overrides_; }

 private:
  std::string file_;
  std::string text_;
  std::string source_text_;
  std::vector<Override> overrides_;
  Params root_;
  Context context_;
  ReferenceSolution reference_;
  std::string reference_name_;
};

}  // namespace pelton
