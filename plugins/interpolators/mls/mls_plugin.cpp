// Plugin "mls": interpolator/mls.
#include <cstdint>
#include <memory>
#include <utility>

#include "mls.hpp"
#include "pelton/plugin.hpp"

namespace {

void register_mls(pelton::Host& host) {
  pelton::Schema s;
  s.integer("order", "polynomial degree reproduced exactly: 1 linear, 2 quadratic")
      .def(std::int64_t{1})
      .range(1, 2);
  s.real("rcond",
         "smallest over largest eigenvalue of the h-scaled moment matrix M below which a target "
         "falls back to Shepard (counted in SparseWeights::fallbacks)")
      .def(1e-8)
      .range(0.0, 0.5);
  host.add<pelton::Interpolator>(
      "mls", "moving least squares (linear or quadratic), Shepard fallback", std::move(s),
      [](const pelton::Params& p, const pelton::Context&) -> std::shared_ptr<pelton::Interpolator> {
        return std::make_shared<pelton::interpolators::Mls>(static_cast<int>(p.integer("order")),
                                                            p.real("rcond"));
      });
}

}  // namespace

PELTON_PLUGIN(register_mls)
