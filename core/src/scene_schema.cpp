#include "scene_schema.hpp"

#include <string>
#include <vector>

namespace pelton::detail {

namespace {
ParamSpec& per_dimension(ParamSpec& s, int dim) {
  if (dim > 0) return s.length(static_cast<std::size_t>(dim), static_cast<std::size_t>(dim));
  return s.length(1, 3);
}
std::vector<Real> filled(int dim, Real v) { return std::vector<Real>(static_cast<std::size_t>(dim > 0 ? dim : 1), v); }
}  // namespace

Schema run_schema() {
  Schema s;
  s.real("end_time", "simulated end time (s)").require().positive();
  auto& cfl = s.real("cfl", "Courant number of the adaptive time step").def(0.4).range(0.0, 2.0);
  cfl.min_exclusive = true;
  s.choice("integrator", {"euler", "ssp-rk2", "ssp-rk3"}, "time integration, shared by every domain")
      .def(std::string("ssp-rk2"));
  s.integer("dimension", "space dimension").def(std::int64_t{1}).range(1, 3);
  s.integer("max_steps", "safety stop (a run that needs more fails with exit 3)")
      .def(std::int64_t{100000000})
      .at_least(1);
  s.real("output_every", "simulated-time interval of profile_NNNN.csv snapshots (0: final only)")
      .def(0.0)
      .at_least(0.0);
  s.real("checkpoint_every", "simulated-time interval of checkpoint_NNNNNNNNN.ckpt files (0: none)")
      .def(0.0)
      .at_least(0.0);
  s.real("checkpoint_wall_interval", "wall-clock interval (s) of checkpoints, beside checkpoint_every (0: none)")
      .def(0.0)
      .at_least(0.0);
  s.integer("checkpoint_keep", "checkpoints kept in the output folder (older ones are removed)")
      .def(std::int64_t{2})
      .at_least(1);
  s.choice("stop_writes", {"all", "checkpoint", "summary"},
           "what a run stopped by SIGINT/SIGTERM writes: all (checkpoint, final.csv, summary.json), "
           "checkpoint (checkpoint, summary.json) or summary (summary.json only)")
      .def(std::string("all"));
  s.real("abandon_after",
         "wall seconds per step above which a stop abandons the step in progress at its next stage "
         "(the run then keeps each step's start as a checkpoint in memory; docs/checkpoints.md); 0: "
         "always, a large value: never")
      .def(0.25)
      .at_least(0.0);
  return s;
}

Schema fluid_schema(int dim) {
  Schema s;
  s.real("rho0", "Tait reference density (kg/m^3)").def(1000.0).positive();
  s.real("c0", "sound speed at rho0 (m/s)").def(1450.0).positive();
  auto& gamma = s.real("gamma", "Tait exponent; B = rho0 c0^2 / gamma").def(7.0).range(1.0, 20.0);
  gamma.min_exclusive = true;
  per_dimension(s.reals("gravity", "body acceleration (m/s^2), one entry per dimension").def(filled(dim, 0.0)), dim);
  return s;
}

Schema geometry_schema(int dim) {
  Schema s;
  per_dimension(s.reals("lower", "lower corner of the global domain").def(filled(dim, 0.0)), dim);
  per_dimension(s.reals("upper", "upper corner of the global domain; each entry > lower").def(filled(dim, 1.0)), dim);
  return s;
}

Schema boundary_schema() {
  std::vector<std::pair<std::string, Schema>> types;
  types.emplace_back("wall", Schema{});
  types.emplace_back("periodic", Schema{});
  types.emplace_back("transmissive", Schema{});
  Schema inlet;
  inlet.real("u", "mean imposed velocity along +axis (m/s)").def(0.0);
  inlet.real("U0", "amplitude of the sinusoidal part (m/s)").def(0.0);
  inlet.real("frequency", "frequency of the sinusoidal part (Hz)").def(0.0).at_least(0.0);
  types.emplace_back("inlet", std::move(inlet));
  Schema outlet;
  outlet.real("p", "imposed static pressure (gauge, Pa; > -B)").def(0.0);
  types.emplace_back("outlet", std::move(outlet));

  Schema s;
  for (std::string_view face : face_names)
    s.variant(std::string(face), types, "wall", "boundary condition of face " + std::string(face));
  return s;
}

Schema initial_schema(Real rho0, Real length, int dim) {
  Schema state;
  state.real("rho", "density (kg/m^3)").require().positive();
  state.real("u", "velocity along the normal (m/s; along x without initial.normal)").def(0.0);

  Schema riemann;
  riemann.real("x0", "position of the initial discontinuity (inside the domain)").require();
  per_dimension(riemann.reals("normal",
                              "unit normal of the discontinuity, the plane normal . x = x0 (one entry per "
                              "dimension; default: the x axis); left is normal . x < x0"),
                dim);
  riemann.table("left", state, "state for normal . x < x0");
  riemann.table("right", state, "state for normal . x >= x0");

  Schema uniform;
  uniform.real("rho", "density (kg/m^3)").def(rho0).positive();
  per_dimension(uniform.reals("u", "velocity (m/s): a number (along x) or one entry per dimension")
                    .def(0.0)
                    .scalar_or_array(),
                dim);

  Schema wave;
  wave.real("amplitude", "velocity amplitude (m/s)").def(1.0);
  wave.real("wavelength", "wavelength (m); default: the domain length").def(length).positive();
  wave.real("rho", "base density (kg/m^3)").def(rho0).positive();
  wave.real("u", "base velocity along x (m/s)").def(0.0);

  Schema vortex;
  vortex.real("U", "velocity amplitude (m/s)").require();
  vortex.real("rho", "base density (kg/m^3); the pressure is p(rho) + rho U^2/4 (cos 2kx + cos 2ky) in 2D")
      .def(rho0)
      .positive();

  Schema pulse;
  pulse.real("amplitude", "peak pressure perturbation p' (Pa) of the Gaussian pulse").require();
  per_dimension(pulse.reals("center", "centre of the pulse (m), one entry per dimension, inside the box").require(),
                dim);
  pulse.real("width", "Gaussian width w (m): p' = amplitude exp(-|x - center|^2 / w^2)").require().positive();

  Schema hydro;
  hydro.real("surface",
             "height of the free surface (m), measured along -g from the origin: p = p_surface on the plane "
             "-g/|g| . x = surface, which must cut the box")
      .require();
  hydro.real("p_surface", "pressure at the surface (Pa); the fluid is at rest, p grows with depth as dp = rho |g| dh")
      .def(0.0);

  std::vector<std::pair<std::string, Schema>> types;
  types.emplace_back("riemann", std::move(riemann));
  types.emplace_back("uniform", std::move(uniform));
  types.emplace_back("acoustic-wave", std::move(wave));
  types.emplace_back("taylor-green", std::move(vortex));
  types.emplace_back("acoustic-pulse", std::move(pulse));
  types.emplace_back("hydrostatic", std::move(hydro));
  Schema s;
  s.variant("initial", std::move(types), "", "initial condition").require();
  return s;
}

Schema coupling_schema() {
  Schema s;
  s.component("interpolator", Category::interpolator, "mls", "particles -> FV ghost values");
  s.choice("time_stepping", {"global", "subcycle"}, "one global dt, or FV sub-cycles within each SPH step")
      .def(std::string("subcycle"));
  return s;
}

Schema output_schema() {
  Schema s;
  s.boolean("vtk",
            "also write VTK XML snapshots (particles .vtp, FV blocks .vtr, a .pvd collection) at every "
            "run.output_every and at the end, for ParaView (docs/output.md)")
      .def(false);
  s.real("probe_every",
         "simulated-time interval of the probes.csv rows (the first step past each multiple; 0: every step)")
      .def(0.0)
      .at_least(0.0);
  Schema probe;
  probe.string("name", "the probe's column in probes.csv").require();
  probe.choice("type", {"point", "front"},
               "point: a quantity at a fixed point (the FV cell holding it, else the Shepard average of the "
               "particles reaching it; nan where none does); front: the largest coordinate of any particle "
               "along `axis`")
      .def(std::string("point"));
  probe.choice("quantity", {"p", "rho", "u", "v", "w"}, "what a point probe measures: pressure (Pa), density "
                                                          "(kg/m^3) or a velocity component (m/s)")
      .def(std::string("p"));
  probe.reals("at", "a point probe's position (m, one entry per dimension, inside the box; on a wall face for "
                    "the wall pressure)")
      .length(1, 3);
  probe.choice("axis", {"x", "y", "z"}, "a front probe's axis").def(std::string("x"));
  s.tables("probes", std::move(probe),
           "probes written to probes.csv at t = 0 and every probe_every seconds ([[output.probes]] tables; "
           "docs/output.md)");
  return s;
}

}  // namespace pelton::detail
