// User input checked before it is trusted (see user_input.hpp), and the provenance that
// summary.json records (provenance.hpp).
#include "pelton/user_input.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "pelton/checkpoint.hpp"
#include "pelton/parallel.hpp"
#include "pelton/scene.hpp"
#include "pelton/version.hpp"
#include "pelton/vtk.hpp"
#include "provenance.hpp"

namespace fs = std::filesystem;

namespace pelton {

// ---- escaping ---------------------------------------------------------------------------

namespace {

/// Code points that change how text around them is shown, or are not shown at all.
bool invisible_or_bidi(char32_t c) {
  return (c >= 0x80 && c <= 0x9F) || c == 0x00AD || c == 0x061C || (c >= 0x200B && c <= 0x200F) ||
         (c >= 0x2028 && c <= 0x202E) || (c >= 0x2060 && c <= 0x2069) || c == 0xFEFF || (c >= 0xFFF9 && c <= 0xFFFB);
}

/// Length of the valid UTF-8 sequence at s[i] (0 if invalid) and its code point.
std::size_t utf8_at(std::string_view s, std::size_t i, char32_t& cp) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  std::size_t n = 0;
  if (c < 0x80) return cp = c, 1;
  if (c >= 0xC2 && c <= 0xDF) n = 2, cp = c & 0x1F;
  else if (c >= 0xE0 && c <= 0xEF) n = 3, cp = c & 0x0F;
  else if (c >= 0xF0 && c <= 0xF4) n = 4, cp = c & 0x07;
  else return 0;
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((b(k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b(k) & 0x3F);
  }
  // Overlong forms, surrogates and values above U+10FFFF are not UTF-8.
  if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

}  // namespace

std::string escape_user(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    char32_t cp = 0;
    const std::size_t n = utf8_at(s, i, cp);
    if (n == 0) {
      out += fmt::format("\\x{:02X}", static_cast<unsigned char>(s[i]));
      ++i;
      continue;
    }
    if (cp == '\n') out += "\\n";
    else if (cp == '\r') out += "\\r";
    else if (cp == '\t') out += "\\t";
    else if (cp < 0x20 || cp == 0x7F) out += fmt::format("\\x{:02X}", static_cast<unsigned>(cp));
    else if (invisible_or_bidi(cp)) out += fmt::format("\\u{:04X}", static_cast<unsigned>(cp));
    else out.append(s.substr(i, n));
    i += n;
  }
  return out;
}

// ---- input files ------------------------------------------------------------------------

namespace {

std::string kind_of(mode_t m) {
  if (S_ISREG(m)) return "a regular file";
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO (named pipe)";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  if (S_ISLNK(m)) return "a symbolic link";
  return "not a regular file";
}

std::string not_regular(mode_t m) {
  if (S_ISDIR(m)) return "it is a directory";
  return fmt::format("it is {}, not a regular file", kind_of(m));
}

/// Closes a file descriptor at scope exit.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string file_kind(const fs::path& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return "missing";
  return kind_of(st.st_mode);
}

std::string read_regular_file(const fs::path& file, std::size_t max_bytes, std::string& out) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return std::strerror(errno);
  if (!S_ISREG(st.st_mode)) return not_regular(st.st_mode);
  // O_NONBLOCK: should the path be swapped for a FIFO after the stat, open does not wait
  // for a writer; fstat then sees what was opened.
  Fd f{::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY)};
  if (f.fd < 0) return std::strerror(errno);
  if (::fstat(f.fd, &st) != 0) return std::strerror(errno);
  if (!S_ISREG(st.st_mode)) return not_regular(st.st_mode);
  const auto too_big = [&] { return fmt::format("it is larger than {} MiB", max_bytes >> 20); };
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes) return too_big();
  out.clear();
  std::array<char, 65536> chunk{};
  while (true) {
    const ssize_t n = ::read(f.fd, chunk.data(), chunk.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return std::strerror(errno);
    if (n == 0) break;
    out.append(chunk.data(), static_cast<std::size_t>(n));
    if (out.size() > max_bytes) return too_big();
  }
  return {};
}

std::string read_input_file(const fs::path& file, std::string_view what, std::size_t max_bytes) {
  std::string text;
  const std::string why = read_regular_file(file, max_bytes, text);
  if (!why.empty()) throw PathError(escape_user(fmt::format("{}: error: cannot read the {}: {}", file.string(), what, why)));
  return text;
}

// ---- output paths -----------------------------------------------------------------------

namespace {

[[noreturn]] void path_fail(std::string_view option, const fs::path& p, const std::string& why) {
  throw PathError(escape_user(fmt::format("error: {} {}: {}", option, p.string(), why)));
}

void check_length(const fs::path& p, std::string_view option) {
  const std::string s = p.string();
  if (s.empty()) path_fail(option, p, "the path is empty");
  if (s.size() >= PATH_MAX)
    path_fail(option, fs::path(s.substr(0, 60) + "..."),
              fmt::format("the path is {} bytes long; the system takes at most {} (PATH_MAX)", s.size(), PATH_MAX - 1));
  for (const auto& part : p)
    if (part.string().size() > NAME_MAX)
      path_fail(option, fs::path(s.size() > 80 ? s.substr(0, 60) + "..." : s),
                fmt::format("the name '{}...' in it is {} bytes long; a file or folder name has at most {} (NAME_MAX)",
                            part.string().substr(0, 24), part.string().size(), NAME_MAX));
}

/// Every existing leading part of `p` (not `p` itself) must be a folder.
void check_parents(const fs::path& p, std::string_view option) {
  fs::path prefix;
  const fs::path parent = p.parent_path();
  for (const auto& part : parent) {
    prefix /= part;
    struct stat st {};
    if (::stat(prefix.c_str(), &st) != 0) {
      if (errno == ENOENT) return;  // created with the folder
      path_fail(option, p, fmt::format("{}: {}", prefix.string(), std::strerror(errno)));
    }
    if (!S_ISDIR(st.st_mode)) path_fail(option, p, fmt::format("{} is {}, not a folder", prefix.string(), kind_of(st.st_mode)));
  }
}

void check_writable(const fs::path& dir, const fs::path& shown, std::string_view option) {
  std::string probe = (dir / ".pelton-write-check-XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0)
    path_fail(option, shown, fmt::format("no file can be created in {}: {}", dir.string(), std::strerror(errno)));
  ::close(fd);
  ::unlink(probe.c_str());
}

bool pelton_output_pattern(const std::string& name) {
  return (name.starts_with("profile_") && name.ends_with(".csv")) ||
         (name.starts_with("checkpoint_") && name.ends_with(".ckpt")) || vtk::is_vtk_output(name);
}

}  // namespace

const std::vector<std::string>& run_output_names() {
  static const std::vector<std::string> names{"final.csv", "summary.json", "failed_state.csv", "probes.csv"};
  return names;
}

void check_output_folder(const fs::path& dir, std::string_view option, const std::vector<std::string>& names) {
  check_length(dir, option);
  check_parents(dir, option);
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode))
      path_fail(option, dir, fmt::format("it is {}, not a folder; {} names a folder (created if missing)",
                                         kind_of(st.st_mode), option));
  } else if (errno != ENOENT) {
    path_fail(option, dir, std::strerror(errno));
  } else {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) path_fail(option, dir, fmt::format("the folder cannot be created: {}", ec.message()));
  }
  check_writable(dir, dir, option);
  const auto taken = [&](const std::string& name) {
    struct stat s {};
    if (::lstat((dir / name).c_str(), &s) != 0 || S_ISREG(s.st_mode) || S_ISLNK(s.st_mode)) return;
    path_fail(option, dir,
              fmt::format("{} in it is {}; Pelton writes its results there and would lose them. Remove it, or give "
                          "another folder",
                          name, kind_of(s.st_mode)));
  };
  for (const auto& n : names) taken(n);
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (pelton_output_pattern(name)) taken(name);
  }
}

void check_output_file(const fs::path& file, std::string_view option) {
  check_length(file, option);
  check_parents(file, option);
  struct stat st {};
  if (::lstat(file.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) path_fail(option, file, fmt::format("it is a directory; {} names the file to write", option));
    if (!S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode))
      path_fail(option, file, fmt::format("it is {}; {} names a regular file to write", kind_of(st.st_mode), option));
  }
  const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  if (::stat(dir.c_str(), &st) != 0)
    path_fail(option, file, fmt::format("its folder {}: {}", dir.string(), std::strerror(errno)));
  if (!S_ISDIR(st.st_mode)) path_fail(option, file, fmt::format("{} is {}, not a folder", dir.string(), kind_of(st.st_mode)));
  check_writable(dir, file, option);
}

// ---- provenance -------------------------------------------------------------------------

std::vector<std::string> command_line() {
  std::vector<std::string> out;
  std::string all;
  if (!read_regular_file("/proc/self/cmdline", std::size_t{1} << 20, all).empty()) {
    // /proc files are not regular for stat's purposes on every kernel: read directly.
    std::ifstream in("/proc/self/cmdline", std::ios::binary);
    all.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::size_t start = 0;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (all[i] == '\0') {
      out.emplace_back(all.substr(start, i - start));
      start = i + 1;
    }
  if (start < all.size()) out.emplace_back(all.substr(start));
  return out;
}

namespace detail {

nlohmann::json provenance_json(const Scene& scene, const std::vector<std::pair<std::string, std::string>>& plugins) {
  nlohmann::json p;
  p["command_line"] = command_line();
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  p["working_directory"] = ec ? "" : cwd.string();
  p["scene_file"] = scene.file();
  p["scene_text"] = scene.source_text();
  std::vector<std::string> sets;
  for (const auto& o : scene.overrides()) sets.push_back(o.key + "=" + o.value);
  p["overrides"] = sets;
  nlohmann::json values = nlohmann::json::object();
  for (const auto& [k, v] : scene_values(scene)) values[k] = v;
  p["scene"] = values;
  p["pelton_version"] = PELTON_VERSION_STRING;
  nlohmann::json pl = nlohmann::json::object();
  for (const auto& [k, v] : plugins) pl[k] = v;
  p["plugins"] = pl;
  p["threads"] = max_threads();
  const auto env = [](const char* name) -> nlohmann::json {
    const char* v = std::getenv(name);
    return v ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  p["environment"] = {{"OMP_NUM_THREADS", env("OMP_NUM_THREADS")},
                      {"OMP_WAIT_POLICY", env("OMP_WAIT_POLICY")},
                      {"GOMP_SPINCOUNT", env("GOMP_SPINCOUNT")}};
  return p;
}

nlohmann::json summary_units(int dim) {
  // Mass and momentum are per unit length or area of the directions a scene leaves out.
  const std::string mass = dim == 3 ? "kg" : dim == 2 ? "kg/m" : "kg/m^2";
  const std::string momentum = dim == 3 ? "kg m/s" : dim == 2 ? "kg/s" : "kg/(m s)";
  nlohmann::json units = {{"wall_time_s", "s"},
                          {"wall_time_total_s", "s"},
                          {"end_time", "s"},
                          {"requested_end_time", "s"},
                          {"restarted_from.time", "s"},
                          {"interrupted.time", "s"},
                          {"steps", "1 (count)"},
                          {"points", "1 (count)"},
                          {"cfl", "1"},
                          {"errors.rho", "kg/m^3"},
                          {"errors.u", "m/s"},
                          {"errors.p", "Pa"},
                          {"conservation.mass_drift", "1 (relative)"},
                          {"conservation.momentum_drift", "1 (relative to mass * c0)"},
                          {"conservation.mass_initial", mass},
                          {"conservation.mass_final", mass},
                          {"conservation.momentum_initial", momentum},
                          {"conservation.momentum_final", momentum},
                          {"throughput.point_steps_per_s", "1/s"},
                          {"coupling.seconds", "s"},
                          {"coupling.fraction_of_run", "1"},
                          {"failure.time", "s"},
                          {"failure.last_good_time", "s"},
                          {"failure.x", "m"},
                          {"failure.rho", "kg/m^3"},
                          {"failure.v", "m/s"},
                          {"provenance.scene", "as in the scene file (SI: m, s, kg/m^3, m/s, Pa)"}};
  // 2D/3D: the norms of the other velocity components and of |v - v_ref|.
  if (dim >= 2) units["errors.v"] = units["errors.velocity"] = "m/s";
  if (dim >= 3) units["errors.w"] = "m/s";
  return units;
}

}  // namespace detail

bool is_summary_file(const fs::path& file) { return file.extension() == ".json"; }

RecordedRun read_recorded_run(const fs::path& file) {
  const std::string text = read_input_file(file, "summary", std::size_t{64} << 20);
  const auto fail = [&](const std::string& why) {
    return PathError(escape_user(fmt::format("{}: error: {}", file.string(), why)));
  };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw fail(fmt::format("not a Pelton summary: it is not valid JSON ({})", e.what()));
  }
  if (!j.is_object() || !j.contains("provenance") || !j["provenance"].is_object())
    throw fail("not a Pelton summary with its inputs (no \"provenance\" object; older summaries do not record "
               "their inputs): run the scene file instead");
  const auto& p = j["provenance"];
  RecordedRun r;
  try {
    r.scene_file = p.at("scene_file").get<std::string>();
    r.scene_text = p.at("scene_text").get<std::string>();
    r.overrides = p.at("overrides").get<std::vector<std::string>>();
    for (const auto& [k, v] : p.at("scene").items()) r.scene.emplace_back(k, v.get<std::string>());
    for (const auto& [k, v] : p.at("plugins").items()) r.plugins.emplace_back(k, v.get<std::string>());
    r.pelton_version = p.at("pelton_version").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw fail(fmt::format("its \"provenance\" is incomplete or malformed ({})", e.what()));
  }
  return r;
}

}  // namespace pelton
