// The serial communicator and the exact sum behind every reduction over ranks
// (core/include/pelton/communicator.hpp, docs/adr/0008-core-point-and-mesh-layer.md).
#include "pelton/communicator.hpp"

#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pelton {

namespace {
constexpr int kUnitExponent = -1074;  // the fixed point's unit: 2^-1074
constexpr std::int64_t kDigit = std::int64_t{1} << 32;
// Each addition puts less than 2^32 into a limb: 2^30 of them cannot overflow 63 bits.
constexpr std::uint32_t kNormaliseEvery = 1U << 30U;
__extension__ using u128 = unsigned __int128;  // GCC/Clang: exact shifts of the 53-bit mantissa
}  // namespace

void ExactSum::add(Real v) {
  ++count_;
  if (std::isnan(v)) {
    nan_ = true;
    return;
  }
  if (std::isinf(v)) {
    (v > 0 ? pos_inf_ : neg_inf_) = true;
    only_negative_zeros_ = false;
    return;
  }
  if (!(v == 0 && std::signbit(v))) only_negative_zeros_ = false;
  if (v == 0) return;
  // |v| = m 2^e with m in [0.5, 1): the 53-bit integer M = m 2^53 at bit e - 53 - (-1074).
  int e = 0;
  const Real m = std::frexp(std::abs(v), &e);
  auto M = static_cast<std::uint64_t>(std::ldexp(m, 53));
  int shift = e - 53 - kUnitExponent;
  if (shift < 0) {  // subnormal: M has that many trailing zeros
    M >>= static_cast<unsigned>(-shift);
    shift = 0;
  }
  const auto s = static_cast<unsigned>(shift);
  const u128 t = static_cast<u128>(M) << (s % 32U);
  const std::size_t k = s / 32U;
  const std::int64_t sign = v < 0 ? -1 : 1;
  limbs_[k] += sign * static_cast<std::int64_t>(static_cast<std::uint64_t>(t) & 0xffffffffULL);
  limbs_[k + 1] += sign * static_cast<std::int64_t>(static_cast<std::uint64_t>(t >> 32U) & 0xffffffffULL);
  limbs_[k + 2] += sign * static_cast<std::int64_t>(static_cast<std::uint64_t>(t >> 64U));
  if (++pending_ >= kNormaliseEvery) normalise();
}

void ExactSum::normalise() {
  // Digits 0 .. kLimbs-2 into [0, 2^32), the carries (floor division) upwards; the top
  // limb keeps the sign of the whole number.
  for (std::size_t k = 0; k + 1 < kLimbs; ++k) {
    const std::int64_t carry = limbs_[k] >> 32;  // arithmetic shift: floor(limb / 2^32)
    limbs_[k] -= carry * kDigit;
    limbs_[k + 1] += carry;
  }
  pending_ = 0;
}

ExactSum& ExactSum::operator+=(const ExactSum& o) {
  normalise();
  ExactSum b = o;
  b.normalise();
  for (std::size_t k = 0; k < kLimbs; ++k) limbs_[k] += b.limbs_[k];
  normalise();
  nan_ = nan_ || o.nan_;
  pos_inf_ = pos_inf_ || o.pos_inf_;
  neg_inf_ = neg_inf_ || o.neg_inf_;
  only_negative_zeros_ = only_negative_zeros_ && o.only_negative_zeros_;
  count_ += o.count_;
  return *this;
}

Real ExactSum::value() const {
  if (nan_ || (pos_inf_ && neg_inf_)) return std::numeric_limits<Real>::quiet_NaN();
  if (pos_inf_) return std::numeric_limits<Real>::infinity();
  if (neg_inf_) return -std::numeric_limits<Real>::infinity();
  ExactSum a = *this;
  a.normalise();
  const bool negative = a.limbs_[kLimbs - 1] < 0;
  if (negative) {
    for (auto& l : a.limbs_) l = -l;
    a.normalise();
  }
  // Digits now all in [0, 2^32): the magnitude, in units of 2^-1074.
  std::size_t top = kLimbs;
  while (top > 0 && a.limbs_[top - 1] == 0) --top;
  if (top == 0) return count_ > 0 && only_negative_zeros_ ? -0.0 : 0.0;
  const auto digit = [&](std::size_t k) -> std::uint64_t {
    return k < kLimbs ? static_cast<std::uint64_t>(a.limbs_[k]) : 0;
  };
  const std::size_t t = top - 1;
  const std::size_t bits =
      32 * t + static_cast<std::size_t>(std::bit_width(static_cast<std::uint32_t>(digit(t))));
  Real r = 0;
  if (bits <= 64) {
    // An integer below 2^64: the conversion rounds it to nearest; scaling is then exact
    // (a result below 2^53 units is a subnormal or the smallest normals, representable).
    const std::uint64_t u = digit(0) | (digit(1) << 32U);
    r = std::ldexp(static_cast<Real>(u), kUnitExponent);
  } else {
    // The top 64 bits, with every lower bit folded into the last one (sticky): rounding
    // that 64-bit integer to 53 bits rounds the whole number correctly.
    const std::size_t low = bits - 64;
    const std::size_t idx = low / 32, off = low % 32;
    const u128 v = static_cast<u128>(digit(idx)) |
                                (static_cast<u128>(digit(idx + 1)) << 32U) |
                                (static_cast<u128>(digit(idx + 2)) << 64U);
    auto u = static_cast<std::uint64_t>(v >> off);
    bool sticky = (digit(idx) & ((std::uint64_t{1} << off) - 1)) != 0;
    for (std::size_t k = 0; k < idx && !sticky; ++k) sticky = digit(k) != 0;
    if (sticky) u |= 1U;
    r = std::ldexp(static_cast<Real>(u), static_cast<int>(low) + kUnitExponent);
  }
  return negative ? -r : r;
}

void ExactSum::to_wire(std::int64_t* out) const {
  for (std::size_t k = 0; k < kLimbs; ++k) out[k] = limbs_[k];
  out[kLimbs] = static_cast<std::int64_t>(count_);
  out[kLimbs + 1] = (nan_ ? 1 : 0) | (pos_inf_ ? 2 : 0) | (neg_inf_ ? 4 : 0) | (only_negative_zeros_ ? 8 : 0);
}

ExactSum ExactSum::from_wire(const std::int64_t* in) {
  ExactSum s;
  for (std::size_t k = 0; k < kLimbs; ++k) s.limbs_[k] = in[k];
  s.count_ = static_cast<std::uint64_t>(in[kLimbs]);
  const std::int64_t f = in[kLimbs + 1];
  s.nan_ = (f & 1) != 0;
  s.pos_inf_ = (f & 2) != 0;
  s.neg_inf_ = (f & 4) != 0;
  s.only_negative_zeros_ = (f & 8) != 0;
  s.pending_ = 1;  // limbs as sent: not necessarily normalised
  return s;
}

void Communicator::sum(std::span<Real> partials) const {
  std::vector<ExactSum> acc;
  acc.reserve(partials.size());
  for (Real p : partials) acc.emplace_back(p);
  sum(std::span<ExactSum>(acc));
  for (std::size_t k = 0; k < partials.size(); ++k) partials[k] = acc[k].value();
}

void SerialCommunicator::exchange(const HaloPlan& plan, std::span<Real> field, std::size_t components) const {
  const std::size_t points = components == 0 ? 0 : field.size() / components;
  for (const HaloLink& l : plan.links) {
    if (l.rank != 0)
      throw std::logic_error("serial communicator: halo link to rank " + std::to_string(l.rank) +
                             " (there is only rank 0)");
    if (l.halo >= points || l.source >= points)
      throw std::out_of_range("serial communicator: halo link " + std::to_string(l.source) + " -> " +
                              std::to_string(l.halo) + " outside a field of " + std::to_string(points) +
                              " points");
    for (std::size_t c = 0; c < components; ++c)
      field[std::size_t{l.halo} * components + c] = field[std::size_t{l.source} * components + c];
  }
}

std::shared_ptr<Communicator> serial_communicator() {
  static const std::shared_ptr<Communicator> comm = std::make_shared<SerialCommunicator>();
  return comm;
}

namespace {
std::shared_ptr<Communicator>& world_slot() {
  static std::shared_ptr<Communicator> world;
  return world;
}
}  // namespace

std::shared_ptr<Communicator> world_communicator() {
  const auto& w = world_slot();
  return w ? w : serial_communicator();
}

void set_world_communicator(std::shared_ptr<Communicator> comm) { world_slot() = std::move(comm); }

}  // namespace pelton
