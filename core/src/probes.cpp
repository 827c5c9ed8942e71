// Probes (pelton/probes.hpp; docs/output.md "Probes").
#include "pelton/probes.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <stdexcept>

#include "pelton/boundary.hpp"
#include "pelton/kernel.hpp"
#include "pelton/output.hpp"

namespace pelton {

namespace {

constexpr const char* axis_names[] = {"x", "y", "z"};

ProbeSpec::Quantity quantity_of(const std::string& q) {
  if (q == "rho") return ProbeSpec::Quantity::rho;
  if (q == "u") return ProbeSpec::Quantity::u;
  if (q == "v") return ProbeSpec::Quantity::v;
  if (q == "w") return ProbeSpec::Quantity::w;
  return ProbeSpec::Quantity::p;
}

int axis_of(const std::string& a) { return a == "y" ? 1 : a == "z" ? 2 : 0; }

/// The probed quantity of a state (rho, v).
Real quantity(ProbeSpec::Quantity q, const Tait& eos, Real rho, const Real* v, int dim) {
  switch (q) {
    case ProbeSpec::Quantity::p: return eos.pressure(rho);
    case ProbeSpec::Quantity::rho: return rho;
    case ProbeSpec::Quantity::u: return v[0];
    case ProbeSpec::Quantity::v: return dim > 1 ? v[1] : 0.0;
    case ProbeSpec::Quantity::w: return dim > 2 ? v[2] : 0.0;
  }
  return 0.0;
}

}  // namespace

std::vector<ProbeSpec> probes_of(const Params& output) {
  std::vector<ProbeSpec> out;
  if (!output.has("probes")) return out;
  for (const Params& p : output.tables("probes")) {
    ProbeSpec s;
    s.name = p.string("name");
    s.kind = p.string("type") == "front" ? ProbeSpec::Kind::front : ProbeSpec::Kind::point;
    s.quantity = quantity_of(p.string("quantity"));
    s.axis = axis_of(p.string("axis"));
    if (p.has("at")) {
      const auto at = p.reals("at");
      for (std::size_t d = 0; d < at.size() && d < 3; ++d) s.at[d] = at[d];
    }
    out.push_back(std::move(s));
  }
  return out;
}

void check_probes(const Params& output, int dim, const Box& box, std::vector<Diagnostic>& out) {
  if (!output.has("probes")) return;
  std::set<std::string> names;
  for (const Params& p : output.tables("probes")) {
    const std::string name = p.string("name");
    if (name.empty()) {
      out.push_back(p.diag("name", fmt::format("{}.name is empty: it names the probe's column in {}", p.path(),
                                               probe_file_name)));
    } else if (name == "t") {
      out.push_back(p.diag("name", fmt::format("{}.name = \"t\" is the time column of {}; choose another name",
                                               p.path(), probe_file_name)));
    } else if (!names.insert(name).second) {
      out.push_back(p.diag("name", fmt::format("{}.name = \"{}\" is used by an earlier probe; each probe needs its "
                                               "own column name",
                                               p.path(), name)));
    }
    const bool front = p.string("type") == "front";
    if (front) {
      if (p.has("at"))
        out.push_back(p.diag("at", fmt::format("{}.at is for point probes; a front probe has an axis", p.path())));
      if (p.given("quantity"))
        out.push_back(p.diag("quantity", fmt::format("{}.quantity is for point probes; a front probe measures the "
                                                     "largest particle coordinate along its axis",
                                                     p.path())));
      const int axis = axis_of(p.string("axis"));
      if (axis >= dim)
        out.push_back(p.diag("axis", fmt::format("{}.axis = \"{}\": the scene has no {} axis (run.dimension = {}); "
                                                 "valid: {}",
                                                 p.path(), axis_names[axis], axis_names[axis], dim,
                                                 dim == 1 ? "\"x\"" : dim == 2 ? "\"x\", \"y\"" : "\"x\", \"y\", \"z\"")));
      continue;
    }
    if (p.given("axis"))
      out.push_back(p.diag("axis", fmt::format("{}.axis is for front probes (type = \"front\"); a point probe has "
                                               "a position, `at`",
                                               p.path())));
    const ProbeSpec::Quantity q = quantity_of(p.string("quantity"));
    if ((q == ProbeSpec::Quantity::v && dim < 2) || (q == ProbeSpec::Quantity::w && dim < 3))
      out.push_back(p.diag("quantity", fmt::format("{}.quantity = \"{}\": that velocity component does not exist "
                                                   "in {}D; valid: p, rho, u{}",
                                                   p.path(), p.string("quantity"), dim, dim > 1 ? ", v" : "")));
    if (!p.has("at")) {
      out.push_back(p.diag({}, fmt::format("{}: a point probe needs `at` (its position, {} entr{})", p.path(), dim,
                                           dim == 1 ? "y" : "ies")));
      continue;
    }
    const auto at = p.reals("at");
    if (at.size() != static_cast<std::size_t>(dim)) {
      out.push_back(p.diag("at", fmt::format("{}.at needs {} entr{} (run.dimension = {}), got {}", p.path(), dim,
                                             dim == 1 ? "y" : "ies", dim, at.size())));
      continue;
    }
    for (int d = 0; d < dim; ++d) {
      const auto a = static_cast<std::size_t>(d);
      const Real tol = 1e-12 * std::max<Real>(1.0, box.upper[a] - box.lower[a]);
      if (at[a] < box.lower[a] - tol || at[a] > box.upper[a] + tol) {
        out.push_back(p.diag("at", fmt::format("{}.at = {} m along {} is outside the box [{}, {}] "
                                               "(geometry.lower/upper)",
                                               p.path(), at[a], axis_names[d], box.lower[a], box.upper[a])));
        break;
      }
    }
  }
}

namespace {

/// docs/theory.md §2.8, eq. 2.8a: the density of a wall image, the parent's Tait column
/// continued by g . (x_image - x_parent) = g_dx (the solver's own image state).
Real image_density(const Tait& eos, Real rho, Real g_dx) {
  if (g_dx == 0) return rho;
  const Real e = eos.gamma - 1.0;
  const Real q = Tait::power(rho / eos.rho0, e) + e * g_dx / (eos.c0 * eos.c0);
  return q > 0 ? eos.rho0 * std::pow(q, 1.0 / e) : 0.0;
}

}  // namespace

std::vector<Real> evaluate_probes(const std::vector<ProbeSpec>& probes, const Context& ctx,
                                  const std::vector<Domain*>& domains) {
  const int dim = ctx.dim;
  const Tait& eos = ctx.eos;
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const auto D = static_cast<std::size_t>(dim);
  std::vector<Real> out(probes.size(), nan);
  // Point probes: the FV cell holding the point (the first block that does), else Shepard.
  std::vector<Real> num(probes.size(), 0.0), den(probes.size(), 0.0);
  std::vector<char> in_cell(probes.size(), 0);
  std::vector<Real> r, wk;
  std::vector<std::size_t> idx;
  for (Domain* dom : domains) {
    if (MeshCoupling* m = dom->mesh_coupling()) {
      const auto lo = m->lower_faces(), hi = m->upper_faces(), rho = m->densities(), v = m->velocities();
      const Box region = m->whole_region();
      for (std::size_t k = 0; k < probes.size(); ++k) {
        if (probes[k].kind != ProbeSpec::Kind::point || in_cell[k]) continue;
        for (std::size_t c = 0; c < m->count(); ++c) {
          bool inside = true;
          for (std::size_t e = 0; e < D && inside; ++e) {
            const Real x = probes[k].at[e];
            // Half-open cells, closed at the block's own upper faces (a probe on its face).
            const Real top = hi[c * D + e];
            inside = x >= lo[c * D + e] && (x < top || (x == top && top == region.upper[e]));
          }
          if (!inside) continue;
          out[k] = quantity(probes[k].quantity, eos, rho[c], &v[c * D], dim);
          in_cell[k] = 1;
          break;
        }
      }
    }
  }
  for (Domain* dom : domains) {
    ParticleCoupling* pc = dom->particle_coupling();
    if (!pc) continue;
    const std::size_t n = pc->count();
    const auto x = pc->positions(), vol = pc->volumes(), h = pc->smoothing_lengths(), rho = pc->densities(),
               v = pc->velocities();
    const Kernel& kernel = pc->kernel();
    Real hmax = 0;  // the largest support any point probe of this domain can see
    for (std::size_t i = 0; i < n; ++i) hmax = std::max(hmax, h[i]);
    for (std::size_t k = 0; k < probes.size(); ++k) {
      const ProbeSpec& s = probes[k];
      if (s.kind == ProbeSpec::Kind::front) {
        for (std::size_t i = 0; i < n; ++i) {
          const Real xi = x[i * D + static_cast<std::size_t>(s.axis)];
          if (std::isnan(out[k]) || xi > out[k]) out[k] = xi;
        }
        continue;
      }
      if (in_cell[k]) continue;
      // The mirror sets the point sees: the particles themselves (mask 0), and their images
      // across every wall within the largest support of the point and across pairs of them
      // (edges, corners): mask bit d set = reflected across the wall `face[d]` of axis d.
      const Real far = kernel.support() * hmax;
      std::array<int, 3> face{-1, -1, -1};
      for (int d = 0; d < dim; ++d) {
        const auto a = static_cast<std::size_t>(d);
        if (ctx.boundaries[2 * a].type == BoundaryType::wall && s.at[a] - ctx.bounds.lower[a] < far) face[a] = 2 * d;
        else if (ctx.boundaries[2 * a + 1].type == BoundaryType::wall && ctx.bounds.upper[a] - s.at[a] < far)
          face[a] = 2 * d + 1;
      }
      for (unsigned mask = 0; mask < (1u << dim); ++mask) {
        bool usable = true;
        for (int d = 0; d < dim; ++d)
          if ((mask & (1u << d)) && face[static_cast<std::size_t>(d)] < 0) usable = false;
        if (!usable) continue;
        // The particles whose support reaches the point (as images: mirrored), then their
        // kernel weights.
        r.clear();
        idx.clear();
        for (std::size_t i = 0; i < n; ++i) {
          Real r2 = 0;
          for (std::size_t e = 0; e < D; ++e) {
            Real xe = x[i * D + e];
            if (mask & (1u << e)) {
              const int f = face[e];
              const Real plane = f % 2 ? ctx.bounds.upper[e] : ctx.bounds.lower[e];
              xe = 2.0 * plane - xe;
            }
            Real dx = xe - s.at[e];
            if (ctx.boundaries[2 * e].type == BoundaryType::periodic) {  // nearest image
              const Real len = ctx.bounds.upper[e] - ctx.bounds.lower[e];
              dx -= len * std::round(dx / len);
            }
            r2 += dx * dx;
          }
          const Real reach = kernel.support() * h[i];
          if (r2 < reach * reach) {
            r.push_back(std::sqrt(r2));
            idx.push_back(i);
          }
        }
        wk.resize(r.size());
        for (std::size_t a = 0; a < r.size(); ++a) wk[a] = kernel.value(dim, h[idx[a]], r[a]);
        for (std::size_t a = 0; a < r.size(); ++a) {
          const std::size_t i = idx[a];
          const Real wt = vol[i] * wk[a];
          Real rho_i = rho[i];
          std::array<Real, 3> vi{0, 0, 0};
          Real g_dx = 0;
          for (std::size_t e = 0; e < D; ++e) {
            vi[e] = v[i * D + e];
            if (!(mask & (1u << e))) continue;
            const Real plane = face[e] % 2 ? ctx.bounds.upper[e] : ctx.bounds.lower[e];
            vi[e] = -vi[e];
            g_dx += ctx.gravity[e] * 2.0 * (plane - x[i * D + e]);
          }
          if (mask) rho_i = image_density(eos, rho_i, g_dx);
          num[k] += wt * quantity(s.quantity, eos, rho_i, vi.data(), dim);
          den[k] += wt;
        }
      }
    }
  }
  for (std::size_t k = 0; k < probes.size(); ++k)
    if (probes[k].kind == ProbeSpec::Kind::point && !in_cell[k]) out[k] = den[k] > 0 ? num[k] / den[k] : nan;
  return out;
}

std::string probe_header(const std::vector<ProbeSpec>& probes) {
  std::string h = "t";
  for (const auto& p : probes) h += "," + csv_quote(p.name);
  return h + "\n";
}

std::string probe_row(Real t, const std::vector<Real>& values) {
  std::string row = fmt::format("{}", t);
  for (Real v : values) row += std::isnan(v) ? std::string(",nan") : fmt::format(",{}", v);
  return row + "\n";
}

void append_to_file(const std::filesystem::path& file, std::string_view text) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(fmt::format("cannot open {}: {}", file.string(), std::strerror(errno)));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t w = ::write(fd, text.data() + done, text.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int e = errno;
      ::close(fd);
      throw std::runtime_error(fmt::format("cannot write {}: {}", file.string(), std::strerror(e)));
    }
    done += static_cast<std::size_t>(w);
  }
  if (::close(fd) != 0) throw std::runtime_error(fmt::format("cannot write {}: {}", file.string(), std::strerror(errno)));
}

std::size_t trim_probe_file(const std::filesystem::path& file, Real t) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return 0;
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  std::string kept;
  std::size_t dropped = 0, fields = 0;
  std::size_t pos = 0;
  for (bool header = true; pos < all.size(); header = false) {
    const std::size_t eol = all.find('\n', pos);
    const bool complete = eol != std::string::npos;
    const std::string line = all.substr(pos, complete ? eol - pos : std::string::npos);
    pos = complete ? eol + 1 : all.size();
    if (header) {
      fields = csv_split(line).size();
      kept += line + "\n";
      continue;
    }
    Real tr = 0;
    const auto [end, err] = std::from_chars(line.data(), line.data() + line.size(), tr);
    const bool keep = complete && err == std::errc{} && end != line.data() + line.size() && *end == ',' &&
                      csv_split(line).size() == fields && tr <= t;
    if (keep) kept += line + "\n";
    else ++dropped;
  }
  if (dropped > 0) write_file_atomic(file, kept);
  return dropped;
}

}  // namespace pelton
