#include "pelton/checkpoint.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "params_impl.hpp"
#include "pelton/output.hpp"
#include "pelton/scene.hpp"
#include "pelton/version.hpp"

namespace pelton {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kMagic = "PELTON-CHECKPOINT";
constexpr std::string_view kPrefix = "checkpoint_";
constexpr std::string_view kSuffix = ".ckpt";

constexpr std::uint64_t kFnvOffset = 14695981039346656037ULL;

/// FNV-1a over `bytes`, continuing from the hash `h` of what came before them.
std::uint64_t fnv1a_continue(std::uint64_t h, std::string_view bytes) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

std::uint64_t fnv1a(std::string_view bytes) { return fnv1a_continue(kFnvOffset, bytes); }

const char* byte_order() { return std::endian::native == std::endian::little ? "little" : "big"; }

std::string_view bytes_of(const std::vector<Real>& v) {
  if (v.empty()) return {};  // data() may be null
  // raw bytes: bit-exact doubles
  return {reinterpret_cast<const char*>(v.data()), v.size() * sizeof(Real)};
}

nlohmann::json pairs_json(const std::vector<std::pair<std::string, std::string>>& kv) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& [k, v] : kv) a.push_back({k, v});
  return a;
}

std::vector<std::pair<std::string, std::string>> pairs_from(const nlohmann::json& a) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& e : a) out.emplace_back(e.at(0).get<std::string>(), e.at(1).get<std::string>());
  return out;
}

void flatten(const toml::table& t, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table()) {
      flatten(*sub, key, out);
      continue;
    }
    std::ostringstream os;
    node.visit([&](const auto& v) { os << v; });
    out.emplace_back(key, os.str());
  }
}

std::optional<std::size_t> step_of(const fs::path& p) {
  const std::string name = p.filename().string();
  if (name.size() <= kPrefix.size() + kSuffix.size() || !name.starts_with(kPrefix) || !name.ends_with(kSuffix))
    return std::nullopt;
  const std::string_view digits(name.data() + kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  std::size_t step = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), step);
  if (ec != std::errc{} || end != digits.data() + digits.size()) return std::nullopt;
  return step;
}

}  // namespace

std::optional<std::size_t> checkpoint_step(std::string_view file_name) { return step_of(fs::path(file_name)); }

std::string checkpoint_file_name(std::size_t step) { return fmt::format("{}{:09d}{}", kPrefix, step, kSuffix); }

void write_checkpoint(const fs::path& file, const Checkpoint& c, const std::function<bool()>& stop) {
  // The payload is hashed and written straight from the arrays: no copy of the state.
  std::vector<const std::vector<Real>*> arrays;
  nlohmann::json doms = nlohmann::json::array();
  for (const auto& d : c.domains) {
    doms.push_back({{"name", d.name}, {"method", d.method}, {"state", d.state.size()}, {"extra", d.extra.size()}});
    arrays.push_back(&d.state);
    arrays.push_back(&d.extra);
  }
  arrays.push_back(&c.coupling);
  std::uint64_t hash = kFnvOffset;
  std::size_t payload_bytes = 0;
  for (const auto* v : arrays) {
    hash = fnv1a_continue(hash, bytes_of(*v));
    payload_bytes += v->size() * sizeof(Real);
  }

  const auto& k = c.clock;
  nlohmann::json h;
  h["format"] = checkpoint_format;
  h["pelton_version"] = c.pelton_version;
  h["scene_file"] = c.scene_file;
  h["scene"] = pairs_json(c.scene);
  h["plugins"] = pairs_json(c.plugins);
  // Reals of the clock go through the payload's bit pattern, not decimal text.
  h["clock"] = {{"t", std::bit_cast<std::uint64_t>(k.t)},
                {"t_readable", k.t},
                {"steps", k.steps},
                {"snapshot", k.snapshot},
                {"next_output", std::bit_cast<std::uint64_t>(k.next_output)},
                {"next_checkpoint", std::bit_cast<std::uint64_t>(k.next_checkpoint)},
                {"next_probe", std::bit_cast<std::uint64_t>(k.next_probe)},
                {"wall_time_s", k.wall_time_s},
                {"segments", k.segments},
                {"initial_mass", std::bit_cast<std::uint64_t>(k.initial.mass)},
                {"initial_momentum",
                 {std::bit_cast<std::uint64_t>(k.initial.momentum[0]), std::bit_cast<std::uint64_t>(k.initial.momentum[1]),
                  std::bit_cast<std::uint64_t>(k.initial.momentum[2])}}};
  h["domains"] = doms;
  h["coupling"] = c.coupling.size();
  h["byte_order"] = byte_order();
  h["real_bytes"] = sizeof(Real);
  h["payload_bytes"] = payload_bytes;
  h["payload_fnv1a64"] = fmt::format("{:016x}", hash);
  const std::string header = h.dump(1);
  AtomicFile out(file, stop);
  out.write(fmt::format("{} {}\n{}\n", kMagic, checkpoint_format, header.size()));
  out.write(header);
  out.write("\n");
  for (const auto* v : arrays) out.write(bytes_of(*v));
  out.commit();
}

void write_checkpoint(const fs::path& file, const Checkpoint& c) { write_checkpoint(file, c, {}); }

std::size_t checkpoint_bytes_estimate(std::size_t reals) { return reals * sizeof(Real) + 4096; }

Checkpoint read_checkpoint(const fs::path& file) {
  const std::string name = file.string();
  auto fail = [&](const std::string& what) -> CheckpointError {
    return CheckpointError(fmt::format("{}: error: {}", name, what));
  };
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw fail("no such checkpoint file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw fail("cannot be read");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  const std::string expected_magic = fmt::format("{} {}\n", kMagic, checkpoint_format);
  if (!bytes.starts_with(kMagic))
    throw fail(fmt::format("not a Pelton checkpoint (it does not start with '{}')", kMagic));
  if (!bytes.starts_with(expected_magic)) {
    const auto eol = bytes.find('\n');
    throw fail(fmt::format("checkpoint format '{}' is not supported (this Pelton reads format {})",
                           bytes.substr(kMagic.size() + 1, std::min<std::size_t>(eol, 40) - kMagic.size() - 1),
                           checkpoint_format));
  }
  std::size_t pos = expected_magic.size();
  const auto eol = bytes.find('\n', pos);
  std::size_t header_len = 0;
  if (eol == std::string::npos ||
      std::from_chars(bytes.data() + pos, bytes.data() + eol, header_len).ptr != bytes.data() + eol ||
      header_len > bytes.size() - eol - 1)
    throw fail("truncated or corrupted (bad header length)");
  pos = eol + 1;
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(bytes.substr(pos, header_len));
  } catch (const nlohmann::json::exception& e) {
    throw fail(fmt::format("header is not valid JSON ({})", e.what()));
  }
  pos += header_len + 1;
  if (pos > bytes.size()) throw fail("truncated (no payload)");
  const std::string_view payload(bytes.data() + pos, bytes.size() - pos);

  Checkpoint c;
  try {
    if (h.at("byte_order").get<std::string>() != byte_order())
      throw fail(fmt::format("written on a {}-endian machine; this one is {}-endian",
                             h.at("byte_order").get<std::string>(), byte_order()));
    if (h.at("real_bytes").get<std::size_t>() != sizeof(Real))
      throw fail(fmt::format("reals of {} bytes; this build uses {}", h.at("real_bytes").get<std::size_t>(), sizeof(Real)));
    if (h.at("payload_bytes").get<std::size_t>() != payload.size())
      throw fail(fmt::format("truncated or corrupted: payload of {} bytes, the header says {}", payload.size(),
                             h.at("payload_bytes").get<std::size_t>()));
    if (h.at("payload_fnv1a64").get<std::string>() != fmt::format("{:016x}", fnv1a(payload)))
      throw fail("corrupted: the payload's checksum does not match the header");
    c.pelton_version = h.at("pelton_version").get<std::string>();
    c.scene_file = h.at("scene_file").get<std::string>();
    c.scene = pairs_from(h.at("scene"));
    c.plugins = pairs_from(h.at("plugins"));
    const auto& k = h.at("clock");
    auto real = [&](const nlohmann::json& v) { return std::bit_cast<Real>(v.get<std::uint64_t>()); };
    c.clock.t = real(k.at("t"));
    c.clock.steps = k.at("steps").get<std::size_t>();
    c.clock.snapshot = k.at("snapshot").get<std::size_t>();
    c.clock.next_output = real(k.at("next_output"));
    c.clock.next_checkpoint = real(k.at("next_checkpoint"));
    if (k.contains("next_probe")) c.clock.next_probe = real(k.at("next_probe"));
    c.clock.wall_time_s = k.at("wall_time_s").get<double>();
    c.clock.segments = k.at("segments").get<std::size_t>();
    c.clock.initial.mass = real(k.at("initial_mass"));
    for (std::size_t d = 0; d < 3; ++d) c.clock.initial.momentum[d] = real(k.at("initial_momentum").at(d));

    std::size_t off = 0;
    auto take = [&](std::size_t n, std::vector<Real>& v) {
      if (n > (payload.size() - off) / sizeof(Real)) throw fail("corrupted: array sizes exceed the payload");
      v.resize(n);
      if (n > 0) std::memcpy(v.data(), payload.data() + off, n * sizeof(Real));  // data() may be null
      off += n * sizeof(Real);
    };
    for (const auto& d : h.at("domains")) {
      Checkpoint::DomainData dd;
      dd.name = d.at("name").get<std::string>();
      dd.method = d.at("method").get<std::string>();
      take(d.at("state").get<std::size_t>(), dd.state);
      take(d.at("extra").get<std::size_t>(), dd.extra);
      c.domains.push_back(std::move(dd));
    }
    take(h.at("coupling").get<std::size_t>(), c.coupling);
    if (off != payload.size()) throw fail("corrupted: payload longer than its arrays");
  } catch (const nlohmann::json::exception& e) {
    throw fail(fmt::format("header lacks a field or has a wrong type ({})", e.what()));
  }
  return c;
}

std::vector<fs::path> list_checkpoints(const fs::path& dir) {
  std::vector<std::pair<std::size_t, fs::path>> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (auto s = step_of(it->path()); s && it->is_regular_file(ec)) found.emplace_back(*s, it->path());
  std::sort(found.begin(), found.end());
  std::vector<fs::path> out;
  for (auto& [s, p] : found) out.push_back(std::move(p));
  return out;
}

fs::path find_checkpoint(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    const auto all = list_checkpoints(path);
    if (all.empty())
      throw CheckpointError(fmt::format("{}: error: no checkpoint ({}NNNNNNNNN{}) in this folder", path.string(),
                                        kPrefix, kSuffix));
    return all.back();
  }
  if (!fs::exists(path, ec)) throw CheckpointError(fmt::format("{}: error: no such checkpoint file or folder", path.string()));
  return path;
}

std::vector<std::pair<std::string, std::string>> scene_values(const Scene& scene) {
  std::vector<std::pair<std::string, std::string>> out;
  flatten(scene.root().impl().values, "", out);
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<std::string> restart_end_time_problem(const Checkpoint& c, const Scene& scene) {
  const Real end_time = scene.run().real("end_time");
  if (end_time > c.clock.t) return std::nullopt;
  return fmt::format("run.end_time = {:.6g} s is at or before the checkpoint's time t = {:.6g} s (step {}): "
                     "there is nothing left to run; give a later run.end_time",
                     end_time, c.clock.t, c.clock.steps);
}

bool restart_may_change(std::string_view key) {
  static constexpr std::string_view free_keys[] = {"run.end_time", "run.max_steps", "run.output_every",
                                                   "run.stop_writes", "run.abandon_after"};
  for (auto k : free_keys)
    if (key == k) return true;
  // What a run writes does not change what it computes; but probes.csv's columns and
  // rows continue the file the run wrote so far, so the probes stay as they were.
  if (key.starts_with("output.probe")) return false;
  return key.starts_with("run.checkpoint_") || key.starts_with("output.");
}

std::vector<SceneValueDifference> scene_value_differences(
    const std::vector<std::pair<std::string, std::string>>& recorded, const Scene& scene,
    bool (*ignore)(std::string_view)) {
  const std::map<std::string, std::string> then(recorded.begin(), recorded.end());
  std::map<std::string, std::string> now;
  for (auto& [k, v] : scene_values(scene)) now.emplace(k, v);
  std::vector<SceneValueDifference> out;
  for (const auto& [k, v] : then) {
    if (ignore && ignore(k)) continue;
    const auto it = now.find(k);
    if (it == now.end()) out.push_back({k, v, std::nullopt});
    else if (it->second != v) out.push_back({k, v, it->second});
  }
  for (const auto& [k, v] : now)
    if (!(ignore && ignore(k)) && !then.contains(k)) out.push_back({k, std::nullopt, v});
  return out;
}

std::vector<std::string> restart_mismatches(const Checkpoint& c, const Scene& scene,
                                            const std::vector<std::pair<std::string, std::string>>& plugins) {
  std::vector<std::string> out;
  if (auto e = restart_end_time_problem(c, scene)) out.push_back(*e);
  for (const auto& d : scene_value_differences(c.scene, scene, restart_may_change)) {
    if (!d.now)
      out.push_back(fmt::format("scene key {} = {} in the checkpoint is not in the scene", d.key, *d.then));
    else if (!d.then)
      out.push_back(fmt::format("scene key {} = {} is not in the checkpoint's scene", d.key, *d.now));
    else
      out.push_back(fmt::format("scene key {}: the checkpoint was made with {}, the scene says {}", d.key, *d.then, *d.now));
  }
  const std::map<std::string, std::string> p_then(c.plugins.begin(), c.plugins.end());
  const std::map<std::string, std::string> p_now(plugins.begin(), plugins.end());
  for (const auto& [p, v] : p_then) {
    const auto it = p_now.find(p);
    if (it == p_now.end())
      out.push_back(fmt::format("plugin {} {} made the checkpoint but is not used now", p, v));
    else if (it->second != v)
      out.push_back(fmt::format("plugin {}: the checkpoint was made with version {}, version {} is loaded", p, v, it->second));
  }
  for (const auto& [p, v] : p_now)
    if (!p_then.contains(p)) out.push_back(fmt::format("plugin {} {} is used now but not by the checkpoint", p, v));
  if (c.pelton_version != PELTON_VERSION_STRING)
    out.push_back(fmt::format("the checkpoint was made by Pelton {}, this is Pelton {}", c.pelton_version,
                              PELTON_VERSION_STRING));
  return out;
}

}  // namespace pelton
