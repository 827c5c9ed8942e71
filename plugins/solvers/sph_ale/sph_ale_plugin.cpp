// Registration of the `sph-ale` solver: schema (the documentation), cross-parameter checks
// and the factory, which dispatches on the scene dimension.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "pelton/plugin.hpp"
#include "sph_ale.hpp"

namespace {

using pelton::Real;
using pelton::sph::Settings;
using pelton::sph::Transport;

pelton::Schema sph_schema() {
  pelton::Schema s;
  s.integer("particles",
            "particles along x on the global domain (spacing dx = length_x / particles); in 2D/3D "
            "the other axes get round(length/dx) particles (at least 1), spaced to fill the box; "
            "particles start at lattice-cell centres with volume = product of the spacings")
      .require()
      .at_least(2);
  s.choice("transport", {"lagrangian", "eulerian", "prescribed"},
           "transport field v0: lagrangian v0 = v, eulerian v0 = 0, prescribed v0 = "
           "transport_velocity. Near inlet/outlet/transmissive faces (lagrangian) and near every "
           "non-periodic face (prescribed) v0 is blended to 0: zero within one kernel support of "
           "the face, full at two supports, so particles never leave the domain")
      .def(std::string("lagrangian"));
  s.choice("open_boundaries", {"ramp", "buffer"},
           "what lagrangian particles do at inlet, outlet and transmissive faces: ramp = v0 blended to 0 "
           "near the face (see transport; mirror images beyond it), buffer = particles cross the face, "
           "a buffer of particles two kernel supports deep beyond it carries the boundary state, and "
           "particles are created and removed there (docs/theory.md §2.10; needs transport = "
           "\"lagrangian\")")
      .def(std::string("ramp"));
  s.real("shifting",
         "lagrangian only: shifting transport velocity -shifting h c grad C added to v0 (grad C: "
         "gradient of the kernel sum sum_j w_j W_ij), which moves particles away from where they "
         "cluster and keeps them ordered in strong tension (two rarefactions); the ALE equations "
         "hold for any v0 (docs/theory.md §2.4). 0 = none; 0.2 was measured to work; not with "
         "fluid blocks (free surfaces)")
      .def(0.0)
      .range(0.0, 1.0);
  s.reals("transport_velocity",
          "constant transport velocity v0 (m/s, one entry per dimension); required with "
          "transport = \"prescribed\" and an error with any other transport")
      .length(1, 3);
  s.component("kernel", pelton::Category::kernel, "wendland-c2",
              "smoothing kernel; h = kernel.h_over_dx * dx (dx: initial spacing along x)");
  s.component("riemann", pelton::Category::riemann, "linearized",
              "Riemann solver of the moving pair problems (interface velocity v0_ij . n)");
  s.choice("limiter", {"none", "minmod", "van-leer", "superbee", "unlimited"},
           "slope limiter of the MUSCL reconstruction of primitive (rho, v) to the pair midpoint; "
           "none = first order, unlimited = central slopes (smooth problems only)")
      .def(std::string("minmod"));
  pelton::Schema region;
  region.reals("lower", "lower corner of the block (m, one entry per dimension)").require().length(1, 3);
  region.reals("upper", "upper corner of the block (m, one entry per dimension)").require().length(1, 3);
  s.tables("fluid", std::move(region),
           "where the fluid is at the start: blocks { lower = [...], upper = [...] } (their union; "
           "[[domains.NAME.fluid]] tables or an inline array). Particles are placed on the lattice "
           "of the whole box (see particles) at the points inside a block; the rest of the box is "
           "empty, and fluid next to empty space has a free surface (p = 0 beyond it). Absent: the "
           "whole box is fluid; an empty list is an error")
      .length(1, 100000);
  s.boolean("renormalise",
            "renormalised kernel gradients (L_i = [sum_j w_j gradW_ij (x) (x_j - x_i)]^-1): exact "
            "gradients of linear fields, removes the kernel-moment error M1 != 1; fluxes use the "
            "antisymmetric (L_i + L_j)/2 gradW_ij, so conservation is kept")
      .def(false);
  return s;
}

Settings settings_of(const pelton::Params& p) {
  Settings s;
  s.particles = p.integer("particles");
  const std::string t = p.string("transport");
  s.transport = t == "eulerian"     ? Transport::eulerian
                : t == "prescribed" ? Transport::prescribed
                                    : Transport::lagrangian;
  if (p.has("transport_velocity")) {
    const auto v = p.reals("transport_velocity");
    for (std::size_t d = 0; d < v.size() && d < 3; ++d) s.transport_velocity[d] = v[d];
  }
  const pelton::Params k = p.sub("kernel");
  // Every kernel plugin of the project declares h_over_dx; 2.0 for one that does not.
  s.h_over_dx = k.has("h_over_dx") ? k.real("h_over_dx") : 2.0;
  s.limiter = pelton::limiter_from_string(p.string("limiter")).value_or(pelton::Limiter::minmod);
  s.renormalise = p.boolean("renormalise");
  s.shifting = p.real("shifting");
  s.open_boundaries =
      p.string("open_boundaries") == "buffer" ? pelton::sph::OpenBoundaries::buffer : pelton::sph::OpenBoundaries::ramp;
  for (const pelton::Params& r : p.tables("fluid")) {
    pelton::Box b;
    const auto lo = r.reals("lower"), hi = r.reals("upper");
    for (std::size_t d = 0; d < 3; ++d) {
      b.lower[d] = d < lo.size() ? lo[d] : 0.0;
      b.upper[d] = d < hi.size() ? hi[d] : 0.0;
    }
    s.fluid.push_back(b);
  }
  return s;
}

/// The fluid regions: one entry per dimension, lower < upper, inside the box, and at least
/// one lattice point in each (else the block would silently be empty).
bool check_fluid(const pelton::Params& p, const pelton::Context& ctx, std::vector<pelton::Diagnostic>& out) {
  static constexpr const char* axes[] = {"x", "y", "z"};
  const std::vector<pelton::Params> regions = p.tables("fluid");
  const pelton::sph::Lattice l = pelton::sph::make_lattice(ctx.dim, ctx.bounds, p.integer("particles"));
  const std::size_t before = out.size();
  for (const pelton::Params& r : regions) {
    const auto lo = r.reals("lower"), hi = r.reals("upper");
    const auto dim = static_cast<std::size_t>(ctx.dim);
    if (lo.size() != dim || hi.size() != dim) {
      out.push_back(r.diag(lo.size() != dim ? "lower" : "upper",
                           fmt::format("{}: needs {} entr{} (run.dimension = {}), got {}", r.path(), dim,
                                       dim == 1 ? "y" : "ies", ctx.dim, lo.size() != dim ? lo.size() : hi.size())));
      continue;
    }
    bool ok = true;
    for (std::size_t d = 0; d < dim && ok; ++d) {
      const Real len = ctx.bounds.upper[d] - ctx.bounds.lower[d];
      const Real tol = 1e-12 * std::max<Real>(1.0, std::abs(len));
      if (!(lo[d] < hi[d])) {
        out.push_back(r.diag("upper", fmt::format("{}: the block is empty along {}: lower = {:g} is not below "
                                                  "upper = {:g}",
                                                  r.path(), axes[d], lo[d], hi[d])));
        ok = false;
      } else if (lo[d] < ctx.bounds.lower[d] - tol || hi[d] > ctx.bounds.upper[d] + tol) {
        out.push_back(r.diag(lo[d] < ctx.bounds.lower[d] - tol ? "lower" : "upper",
                             fmt::format("{}: the block [{:g}, {:g}] along {} is not inside the box [{:g}, {:g}] "
                                         "(geometry.lower/upper)",
                                         r.path(), lo[d], hi[d], axes[d], ctx.bounds.lower[d], ctx.bounds.upper[d])));
        ok = false;
      }
    }
    if (!ok) continue;
    pelton::Box b;
    for (std::size_t d = 0; d < dim; ++d) b.lower[d] = lo[d], b.upper[d] = hi[d];
    if (pelton::sph::lattice_points_in(ctx.dim, ctx.bounds, l, b) == 0)
      out.push_back(r.diag("lower", fmt::format("{}: the block holds no particle: no lattice point (spacing {:.6g} "
                                                "m along x) lies inside it; make it larger or use more particles",
                                                r.path(), l.spacing[0])));
  }
  return out.size() == before;
}

std::size_t velocity_entries(const pelton::Params& p) {
  return p.has("transport_velocity") ? p.reals("transport_velocity").size() : 0;
}

void check_sph(const pelton::Params& p, const pelton::Context& ctx, std::vector<pelton::Diagnostic>& out) {
  // The support radius is only known once the kernel exists; the common value 2 (every
  // kernel but the quintic spline) is assumed here and the factory checks it exactly.
  Real support = 2.0;
  if (ctx.create) {
    try {
      support = ctx.make<pelton::Kernel>(p.sub("kernel"))->support();
    } catch (const std::exception&) {
      // The kernel's own validation reports its problems.
    }
  }
  if (!check_fluid(p, ctx, out)) return;
  if (auto e = pelton::sph::validate(settings_of(p), ctx, support, velocity_entries(p))) {
    out.push_back(p.diag(e->first, e->second));
    return;
  }
  // A spacing the coordinates cannot resolve: below 1e-9 of |x| a position keeps fewer than
  // 23 bits of the spacing (x + dx == x well before dx reaches one ulp), so neighbour
  // distances, volumes and the CFL step lose their meaning.
  constexpr Real kMinRelativeSpacing = 1e-9;
  const pelton::sph::Lattice l = pelton::sph::make_lattice(ctx.dim, ctx.bounds, p.integer("particles"));
  static constexpr const char* axes[] = {"x", "y", "z"};
  for (int d = 0; d < ctx.dim && d < 3; ++d) {
    const auto a = static_cast<std::size_t>(d);
    const Real coord = std::max(std::abs(ctx.bounds.lower[a]), std::abs(ctx.bounds.upper[a]));
    if (l.spacing[a] >= kMinRelativeSpacing * coord) continue;
    out.push_back(p.diag("particles", fmt::format("{}.particles = {} gives a spacing of {:.3g} m along {} at "
                                                  "coordinates up to {:.3g} m: below {:g} of them, positions "
                                                  "cannot resolve it (x + dx rounds to x); use fewer particles "
                                                  "or move the domain nearer the origin",
                                                  p.path(), p.integer("particles"), l.spacing[a], axes[a], coord,
                                                  kMinRelativeSpacing)));
    return;
  }
}

template <int D>
std::shared_ptr<pelton::Domain> make(const Settings& s, const pelton::Context& ctx,
                                     std::shared_ptr<const pelton::Kernel> k,
                                     std::shared_ptr<const pelton::RiemannSolver> r) {
  return std::make_shared<pelton::sph::SphAle<D>>(s, ctx, std::move(k), std::move(r));
}

std::shared_ptr<pelton::Domain> make_sph(const pelton::Params& p, const pelton::Context& ctx) {
  const Settings s = settings_of(p);
  auto kernel = ctx.make<pelton::Kernel>(p.sub("kernel"));
  auto riemann = ctx.make<pelton::RiemannSolver>(p.sub("riemann"));
  if (auto e = pelton::sph::validate(s, ctx, kernel->support(), velocity_entries(p)))
    p.fail(e->first, e->second);
  switch (ctx.dim) {
    case 1:
      return make<1>(s, ctx, kernel, riemann);
    case 2:
      return make<2>(s, ctx, kernel, riemann);
    case 3:
      return make<3>(s, ctx, kernel, riemann);
    default:
      p.fail("particles", "dimension must be 1, 2 or 3");
  }
}

void register_sph(pelton::Host& host) {
  host.add<pelton::Domain>("sph-ale", "SPH-ALE particles (Vila 1999), MUSCL + Riemann pair fluxes, 1D/2D/3D",
                           sph_schema(), make_sph, check_sph);
}

}  // namespace

PELTON_PLUGIN(register_sph)
