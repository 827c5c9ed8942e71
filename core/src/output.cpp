#include "pelton/output.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <stdexcept>
#include <system_error>

#include "pelton/vtk.hpp"

namespace pelton {

void write_file_atomic(const std::filesystem::path& path, std::string_view content) {
  AtomicFile out(path);
  out.write(content);
  out.commit();
}

namespace {

constexpr std::size_t kBufferBytes = std::size_t{1} << 20;

template <class Out>
void csv_header(Out& out, int dim) {
  static constexpr const char* xn[] = {"x", "y", "z"};
  static constexpr const char* vn[] = {"u", "v", "w"};
  for (int d = 0; d < dim; ++d) fmt::format_to(std::back_inserter(out), "{},", xn[d]);
  fmt::format_to(std::back_inserter(out), "rho,");
  for (int d = 0; d < dim; ++d) fmt::format_to(std::back_inserter(out), "{},", vn[d]);
  fmt::format_to(std::back_inserter(out), "p,domain,weight\n");
}

// The characters of fmt's "{:.17g}" (printf %.17g), written by std::to_chars, which
// gives the same bytes for every finite double about 2.5 times faster. Returns the end.
char* put_real(char* p, Real v) {
  if (std::isfinite(v)) return std::to_chars(p, p + 32, v, std::chars_format::general, 17).ptr;
  return fmt::format_to(p, "{:.17g}", v);
}

template <class Out>
void csv_row(Out& out, int dim, const std::string& name, const Samples& s, std::size_t i) {
  const auto ud = static_cast<std::size_t>(dim);
  std::array<char, 9 * 32> b;  // at most 9 reals (3D) of at most 24 characters and commas
  char* p = b.data();
  for (std::size_t d = 0; d < ud; ++d) *(p = put_real(p, s.x[i * ud + d]))++ = ',';
  *(p = put_real(p, s.rho[i]))++ = ',';
  for (std::size_t d = 0; d < ud; ++d) *(p = put_real(p, s.v[i * ud + d]))++ = ',';
  *(p = put_real(p, s.p[i]))++ = ',';
  out.append(b.data(), p);
  out.append(name.data(), name.data() + name.size());
  p = b.data();
  *p++ = ',';
  p = put_real(p, s.weight[i]);
  *p++ = '\n';
  out.append(b.data(), p);
}

}  // namespace

std::string csv_quote(std::string_view field) {
  if (field.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(field);
  std::string out = "\"";
  for (const char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::vector<std::string> csv_split(std::string_view line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') out.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else if (c != '\r') {
      out.back() += c;
    }
  }
  return out;
}

std::string samples_csv(const std::vector<std::pair<std::string, Samples>>& samples, const Tait& eos) {
  (void)eos;
  const int dim = samples.empty() ? 1 : samples.front().second.dim;
  std::string out;
  csv_header(out, dim);
  for (const auto& [name, s] : samples)
    for (std::size_t i = 0; i < s.size(); ++i) csv_row(out, dim, name, s, i);
  return out;
}

AtomicFile::AtomicFile(std::filesystem::path path, std::function<bool()> stop)
    : path_(std::move(path)), stop_(std::move(stop)) {
  tmp_ = path_.parent_path() / (".tmp." + path_.filename().string() + "." + std::to_string(::getpid()));
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(fmt::format("cannot write {} ({})", tmp_.string(), std::strerror(errno)));
  buf_.reserve(kBufferBytes);
}

AtomicFile::~AtomicFile() { abandon(); }

void AtomicFile::abandon() noexcept {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  std::filesystem::remove(tmp_, ec);
}

void AtomicFile::write(std::string_view bytes) {
  if (fd_ < 0) throw std::logic_error("AtomicFile::write after commit");
  while (!bytes.empty()) {
    const std::size_t n = std::min(bytes.size(), kBufferBytes - buf_.size());
    buf_.append(bytes.data(), n);
    bytes.remove_prefix(n);
    if (buf_.size() >= kBufferBytes) flush();
  }
}

void AtomicFile::flush() {
  if (stop_ && stop_()) {
    abandon();
    throw WriteInterrupted(fmt::format("{} was not written: stopped while writing it", path_.string()));
  }
  std::size_t done = 0;
  while (done < buf_.size()) {
    const ::ssize_t w = ::write(fd_, buf_.data() + done, buf_.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int e = errno;
      abandon();
      throw std::runtime_error(fmt::format("cannot write {} ({})", tmp_.string(), std::strerror(e)));
    }
    done += static_cast<std::size_t>(w);
  }
  buf_.clear();
}

void AtomicFile::commit() {
  flush();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
    throw std::runtime_error("cannot write " + tmp_.string() + " (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::filesystem::remove(tmp_, ec);
    throw std::runtime_error("cannot rename " + tmp_.string() + " to " + path_.string());
  }
}

SamplesCsvWriter::SamplesCsvWriter(const std::filesystem::path& path, std::function<bool()> stop)
    : file_(path, std::move(stop)) {}

void SamplesCsvWriter::add(const std::string& domain, const Samples& s) {
  fmt::memory_buffer out;
  if (!header_) {
    csv_header(out, s.dim);
    header_ = true;
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    csv_row(out, s.dim, domain, s, i);
    if (out.size() >= kBufferBytes / 2) {
      file_.write({out.data(), out.size()});
      out.clear();
    }
  }
  file_.write({out.data(), out.size()});
}

void SamplesCsvWriter::commit() {
  if (!header_) {
    fmt::memory_buffer out;
    csv_header(out, 1);
    file_.write({out.data(), out.size()});
    header_ = true;
  }
  file_.commit();
}

std::size_t samples_csv_row_bytes(int dim) {
  // (2 dim + 3) numbers of about 22 characters with their commas, the domain name, a newline
  return static_cast<std::size_t>(2 * dim + 3) * 22 + 8;
}

std::optional<std::size_t> profile_number(std::string_view name) {
  constexpr std::string_view pre = "profile_", suf = ".csv";
  if (name.size() <= pre.size() + suf.size() || !name.starts_with(pre) || !name.ends_with(suf)) return std::nullopt;
  const std::string_view digits = name.substr(pre.size(), name.size() - pre.size() - suf.size());
  std::size_t n = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  if (ec != std::errc{} || end != digits.data() + digits.size()) return std::nullopt;
  return n;
}

bool is_pelton_output(std::string_view name) {
  if (name.starts_with(".tmp.")) {
    // .tmp.NAME.PID
    name.remove_prefix(5);
    const auto dot = name.rfind('.');
    if (dot == std::string_view::npos || dot + 1 == name.size()) return false;
    for (const char c : name.substr(dot + 1))
      if (c < '0' || c > '9') return false;
    name = name.substr(0, dot);
  }
  if (name == "final.csv" || name == "summary.json" || name == "failed_state.csv" || name == profile_index_name ||
      name == "probes.csv")
    return true;
  if (profile_number(name)) return true;
  if (vtk::is_vtk_output(name)) return true;
  constexpr std::string_view pre = "checkpoint_", suf = ".ckpt";
  if (name.size() > pre.size() + suf.size() && name.starts_with(pre) && name.ends_with(suf)) {
    for (const char c : name.substr(pre.size(), name.size() - pre.size() - suf.size()))
      if (c < '0' || c > '9') return false;
    return true;
  }
  return false;
}

}  // namespace pelton
