#pragma once
// The one place where a distributed run (MPI, a later issue) plugs into Pelton: rank and
// size, the reductions of the run loop, halo exchange for the point and cell layers, and
// ownership. Today there is one implementation, the serial one (one rank, everything
// owned, no remote halo). docs/adr/0008-core-point-and-mesh-layer.md.
//
// Reductions and rank-count independence
// - min, max and logical or are exact, so any order of combining ranks gives the same bits.
// - Sums are reduced through ExactSum: each rank accumulates its values (or its partial) in
//   an exact fixed-point accumulator, the communicator adds the accumulators limb by limb
//   (integer addition: associative, so the order of ranks does not matter) and rounds
//   once, to nearest. The result is the correctly rounded sum of every value summed, for
//   any partition of those values over any number of ranks. A sum of one value is that
//   value, so the serial communicator returns today's per-domain partials unchanged.
//   A domain whose items are split over ranks gives rank-count independent totals when it
//   accumulates its items (not a rounded partial) into the ExactSum it hands over; see the
//   ADR for what that changes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pelton/types.hpp"

namespace pelton {

/// Exact sum of doubles: a two's-complement fixed-point number with 2^-1074 (the
/// smallest subnormal) as its unit, wide enough for any finite double and 2^63 of them,
/// kept in 32-bit digits held by 64-bit limbs so that additions need no carry until
/// normalise(). Non-finite values are counted apart (NaN wins, +inf + -inf is NaN); a
/// sum of nothing but negative zeros is -0, as in IEEE arithmetic.
class ExactSum {
 public:
  ExactSum() { limbs_.fill(0); }
  explicit ExactSum(Real v) : ExactSum() { add(v); }

  void add(Real v);
  ExactSum& operator+=(Real v) {
    add(v);
    return *this;
  }
  /// Adds another accumulator exactly (what a reduction over ranks does).
  ExactSum& operator+=(const ExactSum& o);
  /// The exact sum rounded to the nearest double (ties to even); +-inf beyond the range.
  [[nodiscard]] Real value() const;

  /// Digits of 32 bits, least significant first, for sending (size() limbs).
  static constexpr std::size_t size() { return kLimbs; }
  [[nodiscard]] const std::array<std::int64_t, 68>& limbs() const { return limbs_; }
  [[nodiscard]] std::uint64_t count() const { return count_; }
  [[nodiscard]] bool nan() const { return nan_; }
  [[nodiscard]] int infinities() const { return (pos_inf_ ? 1 : 0) | (neg_inf_ ? 2 : 0); }

  /// The accumulator as wire_size 64-bit integers (the limbs, the count, the flags), for a
  /// reduction over ranks; from_wire() gives it back exactly.
  static constexpr std::size_t wire_size = 68 + 2;
  void to_wire(std::int64_t* out) const;
  [[nodiscard]] static ExactSum from_wire(const std::int64_t* in);

 private:
  static constexpr std::size_t kLimbs = 68;  // 68 * 32 = 2176 bits >= 1074 + 1024 + 64
  void normalise();

  std::array<std::int64_t, kLimbs> limbs_{};
  std::uint32_t pending_ = 0;  ///< additions since the last normalise()
  bool nan_ = false, pos_inf_ = false, neg_inf_ = false;
  bool only_negative_zeros_ = true;  ///< every value added so far was -0 (or none was)
  std::uint64_t count_ = 0;          ///< values added
};

/// One halo entry: point (or cell) `halo` of this rank takes the values of point `source`
/// of rank `rank` (the local index there). Entries are applied in order.
struct HaloLink {
  std::uint32_t halo = 0;
  int rank = 0;
  std::uint32_t source = 0;
};

/// The remote part of a layer's halo: which halo points are copies of which owned points.
/// Serial runs have none (their ghosts are boundary images and external points, which the
/// solver makes itself), except what a test or a periodic image builds with this rank as
/// the source.
struct HaloPlan {
  std::vector<HaloLink> links;
  [[nodiscard]] bool empty() const { return links.empty(); }

  /// What Communicator::prepare() derives from the links of every rank: per other rank
  /// (ascending), the local points this rank sends it and the halo points its values go
  /// to, both in link order. Empty for a serial run.
  struct Peer {
    int rank = 0;
    std::vector<std::uint32_t> send;  ///< owned points whose values that rank's links ask for
    std::vector<std::uint32_t> recv;  ///< halo points of this rank that take that rank's values
    /// The messages' memory, kept between exchanges (an exchange allocates nothing).
    mutable std::vector<Real> send_values, recv_values;
  };
  std::vector<Peer> peers;
  bool prepared = false;
};

class Communicator {
 public:
  virtual ~Communicator() = default;
  [[nodiscard]] virtual std::string name() const = 0;  ///< "serial", "mpi", ...
  [[nodiscard]] virtual int rank() const = 0;
  [[nodiscard]] virtual int size() const = 0;

  // --- reductions over ranks: every rank passes its values, every rank gets the result ----
  /// Element-wise minimum / maximum (exact). NaN entries propagate.
  virtual void min(std::span<Real> values) const = 0;
  virtual void max(std::span<Real> values) const = 0;
  /// Element-wise exact sum of the accumulators (see ExactSum), left in `partials`.
  virtual void sum(std::span<ExactSum> partials) const = 0;
  /// True on every rank if it is true on any.
  [[nodiscard]] virtual bool any(bool value) const = 0;

  [[nodiscard]] Real min(Real v) const {
    min(std::span<Real>(&v, 1));
    return v;
  }
  [[nodiscard]] Real max(Real v) const {
    max(std::span<Real>(&v, 1));
    return v;
  }
  /// Each entry is this rank's partial; replaced by the correctly rounded sum over ranks.
  void sum(std::span<Real> partials) const;
  [[nodiscard]] Real sum(Real partial) const {
    sum(std::span<Real>(&partial, 1));
    return partial;
  }

  // --- collective data movement (root: rank 0) ------------------------------------------------
  /// Rank 0 receives every rank's values in rank order (`all`, with `counts` per rank);
  /// the others pass theirs and get nothing. Collective.
  virtual void gather(std::span<const Real> local, std::vector<Real>& all, std::vector<std::size_t>& counts) const = 0;
  virtual void gather(std::span<const std::uint64_t> local, std::vector<std::uint64_t>& all,
                      std::vector<std::size_t>& counts) const = 0;
  /// Every rank gets `root`'s text / values (sizes included). Collective.
  virtual void broadcast(std::string& text, int root) const = 0;
  virtual void broadcast(std::vector<Real>& values, int root) const = 0;

  // --- halo exchange ------------------------------------------------------------------------
  /// Collective, once per plan before its first exchange (and again after its links
  /// change): every rank learns which of its points the others' links ask for.
  virtual void prepare(HaloPlan& plan) const = 0;
  /// For every link of `plan`, field[halo] = (rank's) field[source], `components` Reals per
  /// point (positions: dim; a scalar: 1). The serial communicator copies links whose rank
  /// is its own and refuses others.
  virtual void exchange(const HaloPlan& plan, std::span<Real> field, std::size_t components) const = 0;

  // --- ownership -----------------------------------------------------------------------------
  /// The rank that owns the point at x (dim coordinates): where a particle migrates to.
  [[nodiscard]] virtual int owner(const Real* x, int dim) const = 0;
  /// The first global id of the points this rank creates (global ids are numbered rank
  /// after rank when a domain is set up; they are carried, not renumbered, afterwards).
  [[nodiscard]] virtual std::uint64_t first_global_id(std::uint64_t local_count) const = 0;
};

/// One rank holding everything. Reductions return their input (a sum of one partial is
/// that partial, to the bit), no remote halo, every point owned by rank 0.
class SerialCommunicator final : public Communicator {
 public:
  using Communicator::max;
  using Communicator::min;
  using Communicator::sum;
  [[nodiscard]] std::string name() const override { return "serial"; }
  [[nodiscard]] int rank() const override { return 0; }
  [[nodiscard]] int size() const override { return 1; }
  void min(std::span<Real>) const override {}
  void max(std::span<Real>) const override {}
  void sum(std::span<ExactSum>) const override {}
  [[nodiscard]] bool any(bool value) const override { return value; }
  void gather(std::span<const Real> local, std::vector<Real>& all, std::vector<std::size_t>& counts) const override {
    all.assign(local.begin(), local.end());
    counts.assign(1, local.size());
  }
  void gather(std::span<const std::uint64_t> local, std::vector<std::uint64_t>& all,
              std::vector<std::size_t>& counts) const override {
    all.assign(local.begin(), local.end());
    counts.assign(1, local.size());
  }
  void broadcast(std::string&, int) const override {}
  void broadcast(std::vector<Real>&, int) const override {}
  void prepare(HaloPlan& plan) const override { plan.prepared = true; }
  void exchange(const HaloPlan& plan, std::span<Real> field, std::size_t components) const override;
  [[nodiscard]] int owner(const Real*, int) const override { return 0; }
  [[nodiscard]] std::uint64_t first_global_id(std::uint64_t) const override { return 0; }
};

/// The process-wide serial communicator.
[[nodiscard]] std::shared_ptr<Communicator> serial_communicator();

/// The communicator of the whole run (the default of Context::comm): the serial one,
/// unless the driver started MPI (pelton/mpi.hpp) and installed its communicator.
[[nodiscard]] std::shared_ptr<Communicator> world_communicator();
void set_world_communicator(std::shared_ptr<Communicator> comm);

}  // namespace pelton
