// Registration of the `fv` solver: schema (the documentation), cross-parameter checks and
// the factory.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "fv_domain.hpp"
#include "pelton/plugin.hpp"

namespace {

using pelton::Real;

pelton::Schema fv_schema() {
  pelton::Schema s;
  s.integer("cells", "number of cells in the region").require().at_least(1);
  s.reals("region",
          "[lower, upper] of the FV region along x; default: the whole global domain. Must lie "
          "inside [geometry] with lower < upper. A face on the global boundary uses the scene's "
          "boundary condition, a face inside the domain takes its ghost values from the coupling "
          "(transmissive while the region is not coupled)")
      .length(2, 2);
  s.real("stretching",
         "geometric ratio of consecutive cell sizes, 1 = uniform; the grading is symmetric about "
         "the centre of the region: sizes grow by this factor per cell from the middle outwards "
         "(> 1 refines the centre, < 1 refines both ends)")
      .def(1.0)
      .positive();
  s.component("riemann", pelton::Category::riemann, "linearized", "Riemann solver at the cell faces");
  s.choice("limiter", {"none", "minmod", "van-leer", "superbee"},
           "slope limiter of the MUSCL reconstruction of the primitive (rho, u) cell averages "
           "(slopes from divided differences, two ghost layers); none = first order")
      .def(std::string("minmod"));
  return s;
}

/// Ratio of the largest to the smallest cell size of the graded mesh.
Real size_ratio(std::int64_t cells, Real stretching) {
  const std::int64_t kmax = (cells - 1) / 2;  // cells from the middle to the outermost one
  return std::exp(std::abs(std::log(stretching)) * static_cast<Real>(kmax));
}

void check_fv(const pelton::Params& p, const pelton::Context& ctx, std::vector<pelton::Diagnostic>& out) {
  if (ctx.dim != 1) {
    out.push_back(p.diag("solver", fmt::format("{}.solver: fv supports dimension 1 only", p.path())));
    return;
  }
  const Real glo = ctx.bounds.lower[0], ghi = ctx.bounds.upper[0];
  const Real tol = 1e-12 * std::abs(ghi - glo);
  Real lo = glo, hi = ghi;
  if (p.has("region")) {
    const auto r = p.reals("region");
    if (r.size() == 2) {
      lo = r[0];
      hi = r[1];
      if (!(lo < hi)) {
        out.push_back(p.diag("region", fmt::format("{}.region = [{:g}, {:g}] must have lower < upper", p.path(), lo, hi)));
        return;
      }
      if (lo < glo - tol || hi > ghi + tol) {
        out.push_back(p.diag("region", fmt::format("{}.region = [{:g}, {:g}] must lie inside the global domain "
                                                   "[{:g}, {:g}]",
                                                   p.path(), lo, hi, glo, ghi)));
        return;
      }
    }
  }
  const bool periodic = ctx.boundaries[0].type == pelton::BoundaryType::periodic ||
                        ctx.boundaries[1].type == pelton::BoundaryType::periodic;
  if (periodic && (std::abs(lo - glo) > tol || std::abs(hi - ghi) > tol))
    out.push_back(p.diag("region", fmt::format("{}.region: the x axis is periodic, so the FV region must "
                                               "span the whole axis [{:g}, {:g}]",
                                               p.path(), glo, ghi)));
  const std::int64_t cells = p.integer("cells");
  const Real st = p.real("stretching");
  constexpr Real kMaxRatio = 1e8;
  if (cells >= 1 && st > 0 && size_ratio(cells, st) > kMaxRatio)
    out.push_back(p.diag("stretching", fmt::format("{}.stretching = {:g} over {} cells gives a largest/smallest "
                                                   "cell size ratio of {:.3g} (at most {:g} allowed)",
                                                   p.path(), st, cells, size_ratio(cells, st), kMaxRatio)));
}

std::shared_ptr<pelton::Domain> make_fv(const pelton::Params& p, const pelton::Context& ctx) {
  std::vector<pelton::Diagnostic> diags;
  check_fv(p, ctx, diags);
  if (!diags.empty()) throw pelton::SceneError(std::move(diags));
  pelton::fv::FvConfig cfg;
  cfg.cells = static_cast<std::size_t>(p.integer("cells"));
  cfg.lower = ctx.bounds.lower[0];
  cfg.upper = ctx.bounds.upper[0];
  if (p.has("region")) {
    const auto r = p.reals("region");
    cfg.lower = r[0];
    cfg.upper = r[1];
  }
  cfg.stretching = p.real("stretching");
  const auto lim = pelton::limiter_from_string(p.string("limiter"));
  if (!lim) p.fail("limiter", "unknown limiter '" + p.string("limiter") + "'");
  cfg.limiter = *lim;
  auto riemann = ctx.make<pelton::RiemannSolver>(p.sub("riemann"));
  if (!riemann) p.fail("riemann", "could not create the Riemann solver");
  return std::make_shared<pelton::fv::FvDomain>(cfg, ctx, std::move(riemann));
}

void register_fv(pelton::Host& host) {
  host.add<pelton::Domain>("fv",
                           "1D finite volumes: MUSCL on (rho, u), batched Riemann fluxes, "
                           "boundary/periodic/coupled ghost cells",
                           fv_schema(), &make_fv, &check_fv);
}

}  // namespace

PELTON_PLUGIN(register_fv)
