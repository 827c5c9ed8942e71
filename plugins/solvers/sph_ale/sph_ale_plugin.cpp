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
  pelton::Schema obstacle;
  obstacle.choice("shape", {"block", "cylinder"}, "block: lower, upper; cylinder: center, radius (and axis in 3D)")
      .require();
  obstacle.reals("lower", "block: lower corner (m, one entry per dimension)").length(1, 3);
  obstacle.reals("upper", "block: upper corner (m, one entry per dimension)").length(1, 3);
  obstacle.reals("center", "cylinder: a point on its axis (m, one entry per dimension)").length(1, 3);
  obstacle.real("radius", "cylinder: radius (m)");
  obstacle.choice("axis", {"x", "y", "z"}, "cylinder in 3D: the axis it is parallel to (it spans the box)")
      .def(std::string("z"));
  s.tables("obstacle", std::move(obstacle),
           "solid obstacles inside the box ([[domains.NAME.obstacle]] tables or an inline array; 2D "
           "and 3D): blocks or cylinders. Lattice points inside one hold no particle; those within "
           "a kernel support of its surface are wall points whose state is the fluid's around them "
           "(docs/theory.md §2.9): an impermeable, free-slip wall. Surfaces are resolved to the "
           "lattice (dx/2). An obstacle may extend beyond the box; not within a kernel support of "
           "a periodic face, not in a scene with FV domains")
      .length(1, 64);
  s.real("shifting",
         "particle shifting (transport = \"lagrangian\"): v0 = v - C h c0 sum_j w_j gradW_ij, at "
         "most 0.1 c0, where the particle's support is full (kernel sum >= 0.98). Keeps the "
         "particles from clustering and opening voids, as SPH codes' shifting does; the ALE "
         "fluxes keep mass and momentum exact for any v0 (docs/theory.md §2.4). Not with free "
         "surfaces (fluid blocks) or FV blocks yet. C = 0: off; 0.5 measured on Taylor-Green")
      .def(0.0)
      .range(0.0, 1.0);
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
  for (const pelton::Params& o : p.tables("obstacle")) {
    pelton::sph::Obstacle ob;
    const auto get3 = [&o](const char* key, std::array<Real, 3>& a) {
      if (!o.given(key)) return;
      const auto v = o.reals(key);
      for (std::size_t d = 0; d < v.size() && d < 3; ++d) a[d] = v[d];
    };
    if (o.string("shape") == "cylinder") {
      ob.shape = pelton::sph::Obstacle::Shape::cylinder;
      get3("center", ob.center);
      ob.radius = o.given("radius") ? o.real("radius") : 0.0;
      const std::string a = o.string("axis");
      ob.axis = a == "x" ? 0 : a == "y" ? 1 : 2;
    } else {
      get3("lower", ob.block.lower);
      get3("upper", ob.block.upper);
    }
    s.obstacles.push_back(ob);
  }
  return s;
}

/// The obstacles: the keys of their shape (and no other), one entry per dimension, a
/// lattice point inside, inside the box in part, away from periodic faces, and fluid left
/// outside them.
bool check_obstacles(const pelton::Params& p, const pelton::Context& ctx, Real support,
                     std::vector<pelton::Diagnostic>& out) {
  static constexpr const char* axes[] = {"x", "y", "z"};
  const std::vector<pelton::Params> list = p.tables("obstacle");
  if (list.empty()) return true;
  const auto dim = static_cast<std::size_t>(ctx.dim);
  const std::size_t before = out.size();
  if (ctx.dim == 1) {
    out.push_back(p.diag("obstacle", fmt::format("{}.obstacle: obstacles need run.dimension = 2 or 3 (in 1D a wall "
                                                 "inside the tube splits it into two tubes: use two scenes)",
                                                 p.path())));
    return false;
  }
  const Settings s = settings_of(p);
  const pelton::sph::Lattice l = pelton::sph::make_lattice(ctx.dim, ctx.bounds, p.integer("particles"));
  const Real radius = support * s.h_over_dx * l.spacing[0];
  for (std::size_t k = 0; k < list.size(); ++k) {
    const pelton::Params& o = list[k];
    const bool cyl = o.string("shape") == "cylinder";
    const std::vector<const char*> mine = cyl ? std::vector<const char*>{"center", "radius"}
                                              : std::vector<const char*>{"lower", "upper"};
    const std::vector<const char*> other = cyl ? std::vector<const char*>{"lower", "upper"}
                                               : std::vector<const char*>{"center", "radius", "axis"};
    bool ok = true;
    for (const char* key : other)
      if (o.given(key)) {
        out.push_back(o.diag(key, fmt::format("{}: '{}' is not a key of a {} (its keys: {})", o.path(), key,
                                              cyl ? "cylinder" : "block",
                                              cyl ? "center, radius, axis in 3D" : "lower, upper")));
        ok = false;
      }
    if (cyl && ctx.dim == 2 && o.given("axis")) {
      out.push_back(o.diag("axis", fmt::format("{}: axis is for 3D cylinders only (in 2D a cylinder is a disc)",
                                               o.path())));
      ok = false;
    }
    for (const char* key : mine) {
      if (!o.given(key)) {
        out.push_back(o.diag("shape", fmt::format("{}: a {} needs '{}'", o.path(), cyl ? "cylinder" : "block", key)));
        ok = false;
      } else if (std::string(key) != "radius" && o.reals(key).size() != dim) {
        out.push_back(o.diag(key, fmt::format("{}: {} needs {} entries (run.dimension = {}), got {}", o.path(), key,
                                              dim, ctx.dim, o.reals(key).size())));
        ok = false;
      }
    }
    if (!ok) continue;
    const pelton::sph::Obstacle& ob = s.obstacles[k];
    if (cyl && !(ob.radius > 0)) {
      out.push_back(o.diag("radius", fmt::format("{}: radius = {:g} must be positive", o.path(), ob.radius)));
      continue;
    }
    if (!cyl)
      for (std::size_t d = 0; d < dim && ok; ++d)
        if (!(ob.block.lower[d] < ob.block.upper[d])) {
          out.push_back(o.diag("upper", fmt::format("{}: the block is empty along {}: lower = {:g} is not below upper "
                                                    "= {:g}",
                                                    o.path(), axes[d], ob.block.lower[d], ob.block.upper[d])));
          ok = false;
        }
    if (!ok) continue;
    // Its extent per axis (a cylinder's along its axis: the box).
    std::array<Real, 3> lo{}, hi{};
    for (std::size_t d = 0; d < dim; ++d) {
      const bool along = cyl && ctx.dim == 3 && static_cast<int>(d) == ob.axis;
      lo[d] = !cyl ? ob.block.lower[d] : along ? ctx.bounds.lower[d] : ob.center[d] - ob.radius;
      hi[d] = !cyl ? ob.block.upper[d] : along ? ctx.bounds.upper[d] : ob.center[d] + ob.radius;
    }
    const char* where = cyl ? "center" : "lower";
    for (std::size_t d = 0; d < dim && ok; ++d) {
      if (hi[d] <= ctx.bounds.lower[d] || lo[d] >= ctx.bounds.upper[d]) {
        out.push_back(o.diag(where, fmt::format("{}: the obstacle [{:g}, {:g}] along {} lies outside the box [{:g}, "
                                                "{:g}] (geometry.lower/upper)",
                                                o.path(), lo[d], hi[d], axes[d], ctx.bounds.lower[d],
                                                ctx.bounds.upper[d])));
        ok = false;
      } else if (ctx.boundaries[2 * d].type == pelton::BoundaryType::periodic &&
                 (lo[d] < ctx.bounds.lower[d] + radius || hi[d] > ctx.bounds.upper[d] - radius)) {
        out.push_back(o.diag(where, fmt::format("{}: the obstacle [{:g}, {:g}] comes within a kernel support ({:g} m) "
                                                "of the periodic {} faces; keep it at least that far from them",
                                                o.path(), lo[d], hi[d], radius, axes[d])));
        ok = false;
      }
    }
    if (!ok) continue;
    // A lattice point inside (else it would silently be no obstacle at all): the lattice
    // indices of its bounding box clipped to the box, scanned until one is inside.
    pelton::Box bbox;
    for (std::size_t d = 0; d < dim; ++d) bbox.lower[d] = lo[d], bbox.upper[d] = hi[d];
    const pelton::sph::LatticeRange range = pelton::sph::lattice_range(ctx.dim, ctx.bounds, l, bbox);
    std::size_t total = 1;
    for (std::size_t d = 0; d < dim; ++d) total *= range.count[d];
    bool inside = false;
    for (std::size_t q = 0; q < total && !inside; ++q) {
      std::array<std::size_t, 3> cell{};
      std::size_t index = q;
      for (std::size_t d = 0; d < dim; ++d) {
        cell[d] = range.first[d] + index % range.count[d];
        index /= range.count[d];
      }
      inside = ob.contains(l.centre(ctx.bounds, cell, ctx.dim).data(), ctx.dim);
    }
    if (!inside)
      out.push_back(o.diag(where, fmt::format("{}: the obstacle holds no lattice point (spacing {:.6g} m along x): it "
                                              "would not be there; make it larger or use more particles",
                                              o.path(), l.spacing[0])));
  }
  if (out.size() != before) return false;
  // Fluid left outside the obstacles (the first lattice point found ends the scan).
  const auto n = static_cast<std::size_t>(l.total(ctx.dim));
  bool fluid_left = false;
  for (std::size_t q = 0; q < n && !fluid_left; ++q) {
    const std::array<Real, 3> x = l.point(ctx.bounds, q, ctx.dim);
    fluid_left = pelton::sph::in_fluid(s.fluid, x.data(), ctx.dim) &&
                 pelton::sph::obstacle_at(s.obstacles, x.data(), ctx.dim) < 0;
  }
  if (!fluid_left)
    out.push_back(p.diag("obstacle", fmt::format("{}.obstacle: the obstacles cover every lattice point of the fluid: "
                                                 "no particle would be left",
                                                 p.path())));
  return out.size() == before;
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
  if (!check_obstacles(p, ctx, support, out)) return;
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
