// Registration of the `fv` solver: schema (the documentation), cross-parameter checks and
// the factory.
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fv_domain.hpp"
#include "pelton/plugin.hpp"

namespace {

using pelton::Real;

constexpr const char* kAxis[3] = {"x", "y", "z"};
/// Largest allowed ratio of the largest to the smallest cell of a graded axis.
constexpr Real kMaxRatio = 1e8;

pelton::Schema region_table() {
  pelton::Schema t;
  t.reals("lower", "lower corner of the FV block, one entry per axis").require();
  t.reals("upper", "upper corner of the FV block, one entry per axis").require();
  return t;
}

pelton::Schema fv_schema() {
  pelton::Schema s;
  s.reals("cells",
          "cells of the Cartesian block: an integer (cells along x; every other axis d gets "
          "round(L_d / dx) cells, at least 1, with dx = L_x / cells, spaced L_d / count) or one "
          "integer per axis, e.g. [200, 50]")
      .require()
      .at_least(1)
      .scalar_or_array()
      .integers();
  s.reals("region",
          "the FV block; default: the whole global domain. 1D: [lower, upper] along x; 2D and 3D: "
          "{ lower = [...], upper = [...] } with one entry per axis. Must lie inside [geometry] "
          "with lower < upper on every axis; a block that reaches a face of a periodic axis must "
          "span it. A face on the global boundary uses the scene's boundary condition, a face "
          "inside the domain takes its ghost values from the coupling (transmissive while the "
          "region is not coupled)")
      .length(2, 2)
      .or_table(region_table());
  s.reals("stretching",
          "geometric ratio of consecutive cell sizes, one number for every axis or one per axis; "
          "default 1 = uniform. The grading is symmetric about the centre of the block along each "
          "axis: sizes grow by this factor per cell from the middle outwards (> 1 refines the "
          "centre, < 1 refines both ends)")
      .positive()
      .scalar_or_array();
  s.component("riemann", pelton::Category::riemann, "linearized",
              "Riemann solver at the cell faces (normal velocities; the tangential velocity is "
              "upwinded with the sign of the mass flux)");
  s.choice("limiter", {"none", "minmod", "van-leer", "superbee"},
           "slope limiter of the MUSCL reconstruction of the primitive (rho, v) cell averages, "
           "axis by axis (slopes from divided differences, two ghost layers per face); none = "
           "first order")
      .def(std::string("minmod"));
  return s;
}

/// Ratio of the largest to the smallest cell size of a graded axis.
Real size_ratio(std::int64_t cells, Real stretching) {
  const std::int64_t kmax = (cells - 1) / 2;  // cells from the middle to the outermost one
  return std::exp(std::abs(std::log(stretching)) * static_cast<Real>(kmax));
}

std::string list(const std::vector<Real>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{:g}", i ? ", " : "", v[i]);
  return s + "]";
}

std::string axes(int dim) {
  std::string s;
  for (int d = 0; d < dim; ++d) s += fmt::format("{}{}", d ? ", " : "", kAxis[d]);
  return s;
}

/// The block the parameters describe.
struct Layout {
  pelton::Box region;
  std::array<std::size_t, 3> cells{1, 1, 1};
  std::array<Real, 3> stretching{1.0, 1.0, 1.0};
};

/// An array key with one entry per axis: a diagnostic when it has too many or too few.
bool per_axis(const pelton::Params& p, std::string_view key, const std::vector<Real>& v, int dim, bool scalar_ok,
              std::vector<pelton::Diagnostic>& out) {
  const auto n = static_cast<int>(v.size());
  if (n == dim) return true;
  const std::string what = n > dim ? fmt::format("has {} entries, but the scene is {}D: there is no axis after {}", n,
                                                 dim, kAxis[dim - 1])
                                   : fmt::format("has {} entr{}, so axis {} is missing (the scene is {}D)", n,
                                                 n == 1 ? "y" : "ies", kAxis[n], dim);
  out.push_back(p.diag(key, fmt::format("{}.{} = {} {}; give one entry per axis ({}){}", p.path(), key, list(v), what,
                                        axes(dim), scalar_ok ? " or a single number" : "")));
  return false;
}

std::optional<Layout> read_layout(const pelton::Params& p, const pelton::Context& ctx,
                                  std::vector<pelton::Diagnostic>& out) {
  const int dim = ctx.dim;
  if (dim < 1 || dim > 3) {
    out.push_back(p.diag("solver", fmt::format("{}.solver: fv supports dimensions 1, 2 and 3", p.path())));
    return std::nullopt;
  }
  Layout l;
  l.region = ctx.bounds;
  bool ok = true;
  const pelton::Box& g = ctx.bounds;

  // Region: inside the domain, of non-zero size on every axis.
  if (p.has("region")) {
    if (p.is_table("region")) {
      const pelton::Params r = p.sub("region");
      const auto lo = r.reals("lower"), hi = r.reals("upper");
      const bool lo_ok = per_axis(r, "lower", lo, dim, false, out), hi_ok = per_axis(r, "upper", hi, dim, false, out);
      if (lo_ok && hi_ok) {
        for (int d = 0; d < dim; ++d) {
          const auto a = static_cast<std::size_t>(d);
          const Real tol = 1e-12 * std::abs(g.upper[a] - g.lower[a]);
          if (!(lo[a] < hi[a])) {
            out.push_back(r.diag("upper", fmt::format("{}.upper = {} must be above lower = {} along {} (the block "
                                                      "would have zero size)",
                                                      r.path(), list(hi), list(lo), kAxis[d])));
            ok = false;
          } else if (lo[a] < g.lower[a] - tol || hi[a] > g.upper[a] + tol) {
            const bool low = lo[a] < g.lower[a] - tol;
            out.push_back(r.diag(low ? "lower" : "upper",
                                 fmt::format("{}.{} = {} lies outside the global domain along {}: it must be within "
                                             "[{:g}, {:g}]",
                                             r.path(), low ? "lower" : "upper", list(low ? lo : hi), kAxis[d],
                                             g.lower[a], g.upper[a])));
            ok = false;
          }
          l.region.lower[a] = lo[a];
          l.region.upper[a] = hi[a];
        }
      } else {
        ok = false;
      }
    } else {
      const auto r = p.reals("region");
      if (dim > 1) {
        out.push_back(p.diag("region", fmt::format("{}.region = {} is the 1D form; in {}D give the block as a table "
                                                   "region = {{ lower = [...], upper = [...] }} with {} entries each",
                                                   p.path(), list(r), dim, dim)));
        return std::nullopt;
      }
      if (r.size() != 2) {
        out.push_back(p.diag("region", fmt::format("{}.region = {} must be [lower, upper] (2 entries)", p.path(),
                                                   list(r))));
        return std::nullopt;
      }
      const Real tol = 1e-12 * std::abs(g.upper[0] - g.lower[0]);
      if (!(r[0] < r[1])) {
        out.push_back(p.diag("region", fmt::format("{}.region = [{:g}, {:g}] must have lower < upper", p.path(), r[0], r[1])));
        return std::nullopt;
      }
      if (r[0] < g.lower[0] - tol || r[1] > g.upper[0] + tol) {
        out.push_back(p.diag("region", fmt::format("{}.region = [{:g}, {:g}] must lie inside the global domain "
                                                   "[{:g}, {:g}]",
                                                   p.path(), r[0], r[1], g.lower[0], g.upper[0])));
        return std::nullopt;
      }
      l.region.lower[0] = r[0];
      l.region.upper[0] = r[1];
    }
  }
  if (!ok) return std::nullopt;

  // Periodic axes: a block that reaches a face of one must span it (its ghosts wrap around
  // to the other end); a block inside it, touching neither face, is coupled on both sides.
  for (int d = 0; d < dim; ++d) {
    const auto a = static_cast<std::size_t>(d);
    const bool periodic = ctx.boundaries[2 * a].type == pelton::BoundaryType::periodic ||
                          ctx.boundaries[2 * a + 1].type == pelton::BoundaryType::periodic;
    const Real tol = 1e-12 * std::abs(g.upper[a] - g.lower[a]);
    const bool at_lower = std::abs(l.region.lower[a] - g.lower[a]) <= tol;
    const bool at_upper = std::abs(l.region.upper[a] - g.upper[a]) <= tol;
    if (periodic && at_lower != at_upper) {
      const std::string msg = fmt::format(
          "{}.region: the {} axis is periodic and the FV region reaches its {} face, so it must span the whole axis "
          "[{:g}, {:g}] (it covers [{:g}, {:g}]); a region touching neither face is coupled on both sides",
          p.path(), kAxis[d], at_lower ? "lower" : "upper", g.lower[a], g.upper[a], l.region.lower[a],
          l.region.upper[a]);
      out.push_back(p.is_table("region") ? p.sub("region").diag(at_lower ? "upper" : "lower", msg)
                                         : p.diag("region", msg));
      ok = false;
    }
  }

  // Cells: one integer (x; the other axes follow the spacing) or one per axis.
  if (p.is_array("cells")) {
    const auto c = p.reals("cells");
    if (!per_axis(p, "cells", c, dim, true, out)) return std::nullopt;
    for (int d = 0; d < dim; ++d) l.cells[static_cast<std::size_t>(d)] = static_cast<std::size_t>(c[static_cast<std::size_t>(d)]);
  } else {
    l.cells = pelton::fv::block_cells(dim, l.region, static_cast<std::size_t>(p.integer("cells")));
  }

  // Stretching: one number or one per axis, with a sane grading ratio.
  if (p.has("stretching")) {
    const auto s = p.reals("stretching");
    if (p.is_array("stretching")) {
      if (!per_axis(p, "stretching", s, dim, true, out)) return std::nullopt;
      for (int d = 0; d < dim; ++d) l.stretching[static_cast<std::size_t>(d)] = s[static_cast<std::size_t>(d)];
    } else {
      l.stretching.fill(s.at(0));
    }
  }
  for (int d = 0; d < dim; ++d) {
    const auto a = static_cast<std::size_t>(d);
    const auto cells = static_cast<std::int64_t>(l.cells[a]);
    const Real st = l.stretching[a];
    if (st > 0 && size_ratio(cells, st) > kMaxRatio) {
      const std::string along = dim > 1 ? fmt::format(" along {}", kAxis[d]) : std::string();
      out.push_back(p.diag("stretching", fmt::format("{}.stretching = {:g} over {} cells{} gives a largest/smallest "
                                                     "cell size ratio of {:.3g} (at most {:g} allowed)",
                                                     p.path(), st, cells, along, size_ratio(cells, st), kMaxRatio)));
      ok = false;
    }
  }
  // A distributed run (docs/adr/0012-distributed-runs.md) cuts the block into one piece
  // per rank, at least 2 cells thick along each cut axis.
  if (ok && ctx.comm && ctx.comm->size() > 1) {
    try {
      (void)pelton::layer::bisect_cells(l.cells, dim, ctx.comm->size());
    } catch (const std::invalid_argument&) {
      std::string cells = std::to_string(l.cells[0]);
      for (int d = 1; d < dim; ++d) cells += " x " + std::to_string(l.cells[static_cast<std::size_t>(d)]);
      out.push_back(p.diag("cells", fmt::format("{}.cells: {} cells cannot be cut into {} pieces (one per rank) of at "
                                                "least 2 cells along each cut axis; use fewer ranks or more cells",
                                                p.path(), cells, ctx.comm->size())));
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return l;
}

void check_fv(const pelton::Params& p, const pelton::Context& ctx, std::vector<pelton::Diagnostic>& out) {
  (void)read_layout(p, ctx, out);
}

std::shared_ptr<pelton::Domain> make_fv(const pelton::Params& p, const pelton::Context& ctx) {
  std::vector<pelton::Diagnostic> diags;
  const auto layout = read_layout(p, ctx, diags);
  if (!layout || !diags.empty()) throw pelton::SceneError(std::move(diags));
  pelton::fv::FvConfig cfg;
  cfg.cells = layout->cells;
  cfg.region = layout->region;
  cfg.stretching = layout->stretching;
  const auto lim = pelton::limiter_from_string(p.string("limiter"));
  if (!lim) p.fail("limiter", "unknown limiter '" + p.string("limiter") + "'");
  cfg.limiter = *lim;
  auto riemann = ctx.make<pelton::RiemannSolver>(p.sub("riemann"));
  if (!riemann) p.fail("riemann", "could not create the Riemann solver");
  return std::make_shared<pelton::fv::FvDomain>(cfg, ctx, std::move(riemann));
}

void register_fv(pelton::Host& host) {
  host.add<pelton::Domain>("fv",
                           "finite volumes on a Cartesian block (1D, 2D, 3D): MUSCL on (rho, v) axis by "
                           "axis, batched Riemann fluxes, boundary/periodic/coupled ghost cells",
                           fv_schema(), &make_fv, &check_fv);
}

}  // namespace

PELTON_PLUGIN(register_fv)
