#include "pelton/output.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace pelton {

void write_file_atomic(const std::filesystem::path& path, std::string_view content) {
  const auto tmp = path.parent_path() / (".tmp." + path.filename().string() + "." + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string() + " (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string());
  }
}

std::string samples_csv(const std::vector<std::pair<std::string, Samples>>& samples, const Tait& eos) {
  (void)eos;
  const int dim = samples.empty() ? 1 : samples.front().second.dim;
  static constexpr const char* xn[] = {"x", "y", "z"};
  static constexpr const char* vn[] = {"u", "v", "w"};
  std::string out;
  for (int d = 0; d < dim; ++d) out += fmt::format("{},", xn[d]);
  out += "rho,";
  for (int d = 0; d < dim; ++d) out += fmt::format("{},", vn[d]);
  out += "p,domain,weight\n";
  for (const auto& [name, s] : samples) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      for (int d = 0; d < dim; ++d) out += fmt::format("{:.17g},", s.x[i * static_cast<std::size_t>(dim) + static_cast<std::size_t>(d)]);
      out += fmt::format("{:.17g},", s.rho[i]);
      for (int d = 0; d < dim; ++d) out += fmt::format("{:.17g},", s.v[i * static_cast<std::size_t>(dim) + static_cast<std::size_t>(d)]);
      out += fmt::format("{:.17g},{},{:.17g}\n", s.p[i], name, s.weight[i]);
    }
  }
  return out;
}

}  // namespace pelton
