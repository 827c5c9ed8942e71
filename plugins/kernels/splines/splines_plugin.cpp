// Plugin "splines": kernel/cubic-spline and kernel/quintic-spline.
#include <fmt/format.h>

#include <memory>

#include "pelton/plugin.hpp"
#include "splines.hpp"

namespace {

using pelton::kernels::CubicSpline;
using pelton::kernels::QuinticSpline;

// The kernel object only needs h per call; the solvers read h = h_over_dx * dx from here.
pelton::Schema kernel_schema(pelton::Real default_h_over_dx, const char* m1_doc) {
  pelton::Schema s;
  s.real("h_over_dx",
         fmt::format("smoothing length over initial particle spacing; default gives {}", m1_doc))
      .def(default_h_over_dx)
      .range(1.0, 4.0);
  return s;
}

void register_splines(pelton::Host& host) {
  host.add<pelton::Kernel>(
      "cubic-spline", "M4 cubic B-spline kernel, support 2h",
      kernel_schema(CubicSpline::default_h_over_dx,
                    "lattice first moment M1 = 1.000000 on a uniform 1D lattice "
                    "(M1 = 1.0224 at 1.2, 0.98765 at 1.5)"),
      [](const pelton::Params&, const pelton::Context&) -> std::shared_ptr<pelton::Kernel> {
        return std::make_shared<CubicSpline>();
      });
  host.add<pelton::Kernel>(
      "quintic-spline", "M6 quintic B-spline kernel, support 3h",
      kernel_schema(QuinticSpline::default_h_over_dx,
                    "lattice first moment M1 = 1.000000 on a uniform 1D lattice "
                    "(M1 = 1.00081 at 1.2, 0.99909 at 1.5)"),
      [](const pelton::Params&, const pelton::Context&) -> std::shared_ptr<pelton::Kernel> {
        return std::make_shared<QuinticSpline>();
      });
}

}  // namespace

PELTON_PLUGIN(register_splines)
