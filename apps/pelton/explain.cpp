#include "explain.hpp"

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "pelton/checkpoint.hpp"
#include "pelton/registry.hpp"
#include "pelton/resources.hpp"
#include "pelton/scene.hpp"
#include "pelton/simulation.hpp"

using namespace pelton;

namespace {

/// VmRSS / VmHWM of /proc/self/status (given there in kB), in bytes; 0 where unknown.
std::size_t proc_status_bytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field + ":", 0) == 0) return static_cast<std::size_t>(std::stoull(line.substr(field.size() + 1))) * 1024;
  return 0;
}

std::string unquote(const std::string& v) {
  if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front()) return v.substr(1, v.size() - 2);
  return {};
}

void print_memory(std::ostream& os, const std::vector<MemoryUse>& uses, std::size_t& total) {
  std::size_t sum = 0;
  for (const auto& u : uses) {
    os << fmt::format("      {:>10}  {}{}\n", u.bytes ? format_bytes(static_cast<double>(u.bytes)) : "-", u.what,
                      u.why.empty() ? "" : " (" + u.why + ")");
    sum += u.bytes;
  }
  total += sum;
  os << fmt::format("      {:>10}  total\n", format_bytes(static_cast<double>(sum)));
}

}  // namespace

void explain_run(const Scene& scene, const Registry& registry, const Simulation& sim, std::ostream& os) {
  const Params run = scene.run();
  os << fmt::format("scene {}: dimension {}, {} to t = {:g} s at CFL {:g}; reference: {}\n", scene.file(), scene.dim(),
                    run.string("integrator"), run.real("end_time"), run.real("cfl"), scene.reference_name());

  // Which scene keys name a component of each plugin.
  std::map<std::string, std::vector<std::string>> reasons;
  for (const auto& [key, value] : scene_values(scene)) {
    const std::string name = unquote(value);
    if (name.empty()) continue;
    for (Category c : all_categories)
      if (const PluginManifest* m = registry.provider(c, name))
        reasons[m->plugin].push_back(fmt::format("{} = \"{}\"", key, name));
  }
  const auto loaded = registry.loaded_plugin_versions();
  const auto libs = registry.loaded_libraries();
  std::set<std::string> loaded_names;
  os << fmt::format("plugins loaded ({} of {}):\n", loaded.size(), registry.manifests().size());
  for (std::size_t k = 0; k < loaded.size(); ++k) {
    const auto& [plugin, version] = loaded[k];
    loaded_names.insert(plugin);
    std::string why;
    for (const auto& r : reasons[plugin]) why += (why.empty() ? "" : ", ") + r;
    os << fmt::format("  {:<14} {:<8} {}\n      because {}\n", plugin, version,
                      k < libs.size() ? libs[k].filename().string() : "", why.empty() ? "(a default)" : why);
  }
  std::string skipped;
  for (const auto& m : registry.manifests())
    if (!loaded_names.contains(m.plugin)) skipped += (skipped.empty() ? "" : ", ") + m.plugin;
  os << "not loaded (the scene names none of their components): " << (skipped.empty() ? "none" : skipped) << "\n";

  std::size_t total = 0;
  os << "memory held after building (capacity):\n";
  for (const auto& [name, d] : sim.domains()) {
    os << fmt::format("  domain {} ({}, {}, {} points):\n", name, scene.domain(name).type(), d->method(), d->points());
    const auto uses = d->memory();
    if (uses.empty())
      os << "      (this solver does not report its memory)\n";
    else
      print_memory(os, uses, total);
  }
  if (const CouplingManager* c = sim.coupling()) {
    os << "  coupling:\n";
    print_memory(os, c->memory(), total);
  } else {
    os << "  coupling: none (a single domain: no tags, weights or ghost exchange)\n";
  }
  os << fmt::format("  reported in all: {}; process resident now {}, peak {}\n", format_bytes(static_cast<double>(total)),
                    format_bytes(static_cast<double>(proc_status_bytes("VmRSS"))),
                    format_bytes(static_cast<double>(proc_status_bytes("VmHWM"))));
}
