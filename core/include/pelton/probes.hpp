#pragma once
// Probes: values of the flow at fixed points, and the fluid's front, over time
// (`[[output.probes]]`, `output.probe_every`; docs/output.md "Probes"). The run loop
// evaluates them at t = 0 and after the first step past every probe_every seconds and
// appends a row to probes.csv: `t` and one column per probe, named by the probe.
//
// A point probe takes, where an FV block holds the point, the value of the cell that
// contains it (the refined solution of a coupled scene); elsewhere the Shepard average of
// the particles whose kernel support reaches it,
//     f(x) = sum_j w_j W(|x - x_j|, h_j) f_j / sum_j w_j W(|x - x_j|, h_j),
// over every particle domain at once, with the particles' images across walls near the
// point (so that a probe on a wall reads the wall's pressure, not that of the fluid half a
// support away); where no particle reaches (empty space above a free surface) it is NaN
// ("nan" in the file). A front probe is the largest coordinate along its
// axis of any particle (NaN without particles). Each is exact arithmetic over the points
// in their order, so the values do not depend on the thread count.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "pelton/domain.hpp"
#include "pelton/eos.hpp"
#include "pelton/params.hpp"
#include "pelton/types.hpp"

namespace pelton {

struct ProbeSpec {
  enum class Kind { point, front };
  enum class Quantity { p, rho, u, v, w };
  std::string name;
  Kind kind = Kind::point;
  Quantity quantity = Quantity::p;
  std::array<Real, 3> at{0, 0, 0};  ///< point probes
  int axis = 0;                     ///< front probes
};

/// Name of the probe file in a run folder.
inline constexpr const char* probe_file_name = "probes.csv";

/// The probes of a validated `output` table (empty when it has none).
[[nodiscard]] std::vector<ProbeSpec> probes_of(const Params& output);

/// Checks a schema cannot express, positioned at the probe's keys: a unique, non-empty name
/// other than `t`; a point inside the box with one entry per dimension; a velocity component
/// and a front axis the scene has.
void check_probes(const Params& output, int dim, const Box& box, std::vector<Diagnostic>& out);

/// The probe values at the domains' current state, in the order of `probes`. `ctx` gives
/// the dimension, the EOS, the box, its faces and gravity: the Shepard sums see the
/// particles' mirror images across the walls within reach of the point (the solver's wall
/// images, docs/theory.md §2.8: the column continued, eq. 2.8a, the normal velocity
/// reversed) and the particles across periodic faces at their nearest image.
[[nodiscard]] std::vector<Real> evaluate_probes(const std::vector<ProbeSpec>& probes, const Context& ctx,
                                                const std::vector<Domain*>& domains);

/// probes.csv's header line (with its newline): t, then the probe names (CSV-quoted).
[[nodiscard]] std::string probe_header(const std::vector<ProbeSpec>& probes);
/// One row: t and the values, shortest round-trip decimal text ("nan" for NaN).
[[nodiscard]] std::string probe_row(Real t, const std::vector<Real>& values);

/// Appends `text` to `file` with one write (O_APPEND). Throws std::runtime_error.
void append_to_file(const std::filesystem::path& file, std::string_view text);

/// At a restart from time t: keeps the header and the rows of probes.csv with a time at or
/// before t (what the continued run would not write again); drops the rest, and a last line
/// cut short by a kill. Returns the number of rows dropped; false-y 0 when the file is absent.
std::size_t trim_probe_file(const std::filesystem::path& file, Real t);

}  // namespace pelton
