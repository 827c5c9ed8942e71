#pragma once
// Private to the core: the schemas of the scene's own tables (docs/scenes.md is their
// documentation; keep the two in step).
#include <array>
#include <string_view>

#include "pelton/params.hpp"

namespace pelton::detail {

inline constexpr std::array<std::string_view, 6> face_names{"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
inline constexpr std::array<std::string_view, 8> scene_tables{"boundary", "coupling", "domains", "fluid",
                                                               "geometry", "initial", "output", "run"};

Schema run_schema();
/// `dim` = 0: the dimension itself is invalid; arrays then take 1 to 3 entries.
Schema fluid_schema(int dim);
Schema geometry_schema(int dim);
/// All six faces (faces the dimension lacks are rejected by the scene loader, which can
/// say why).
Schema boundary_schema();
/// One variant spec named "initial"; its defaults depend on the fluid and the domain, its
/// arrays' lengths on `dim` (0: the dimension itself is invalid; arrays then take 1 to 3).
Schema initial_schema(Real rho0, Real length, int dim);
Schema coupling_schema();
/// [output]: which files a run writes besides final.csv and summary.json.
Schema output_schema();

}  // namespace pelton::detail
