// Plugin "wendland": kernel/wendland-c2 and kernel/wendland-c4.
#include <fmt/format.h>

#include <memory>

#include "pelton/plugin.hpp"
#include "wendland.hpp"

namespace {

using pelton::kernels::WendlandC2;
using pelton::kernels::WendlandC4;

// The kernel object only needs h per call; the solvers read h = h_over_dx * dx from here.
pelton::Schema kernel_schema(pelton::Real default_h_over_dx, const char* m1_doc) {
  pelton::Schema s;
  s.real("h_over_dx",
         fmt::format("smoothing length over initial particle spacing; default gives {}", m1_doc))
      .def(default_h_over_dx)
      .range(1.0, 4.0);
  return s;
}

void register_wendland(pelton::Host& host) {
  host.add<pelton::Kernel>(
      "wendland-c2", "Wendland C2 kernel, support 2h",
      kernel_schema(WendlandC2::default_h_over_dx,
                    "lattice first moment M1 = 1.00004 on a uniform 1D lattice "
                    "(M1 = 0.9796 at 1.2, 1.0100 at 1.3, 0.9961 at 2.0)"),
      [](const pelton::Params&, const pelton::Context&) -> std::shared_ptr<pelton::Kernel> {
        return std::make_shared<WendlandC2>();
      });
  host.add<pelton::Kernel>(
      "wendland-c4", "Wendland C4 kernel, support 2h",
      kernel_schema(WendlandC4::default_h_over_dx,
                    "lattice first moment M1 = 1.00001 on a uniform 1D lattice "
                    "(M1 = 0.9787 at 1.2, 0.9986 at 1.5, 0.9998 at 2.0)"),
      [](const pelton::Params&, const pelton::Context&) -> std::shared_ptr<pelton::Kernel> {
        return std::make_shared<WendlandC4>();
      });
}

}  // namespace

PELTON_PLUGIN(register_wendland)
