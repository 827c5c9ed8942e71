#include "pelton/layer/cartesian_block.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

namespace pelton::layer {

namespace {

std::size_t wrap(std::ptrdiff_t i, std::size_t n) {
  const auto m = static_cast<std::ptrdiff_t>(n);
  return static_cast<std::size_t>(((i % m) + m) % m);
}

}  // namespace

// docs/theory.md §3.2.
std::vector<Real> graded_faces(std::size_t cells, Real lower, Real upper, Real stretching) {
  if (cells == 0) throw std::invalid_argument("graded_faces: cells must be >= 1");
  if (!(upper > lower)) throw std::invalid_argument("graded_faces: lower must be < upper");
  if (!(stretching > 0)) throw std::invalid_argument("graded_faces: stretching must be > 0");
  // Exponent of cell l: its distance in cells from the middle (0 for the middle cell, or
  // for both middle cells when the count is even).
  std::vector<Real> size(cells);
  const auto n = static_cast<std::ptrdiff_t>(cells);
  const Real log_r = std::log(stretching);
  std::ptrdiff_t kmax = 0;
  for (std::ptrdiff_t l = 0; l < n; ++l) kmax = std::max(kmax, std::abs(2 * l - (n - 1)) / 2);
  // Normalise by the largest exponent before exponentiating so that nothing overflows.
  const std::ptrdiff_t kref = log_r > 0 ? kmax : 0;
  Real total = 0;
  for (std::ptrdiff_t l = 0; l < n; ++l) {
    const std::ptrdiff_t k = std::abs(2 * l - (n - 1)) / 2;
    size[static_cast<std::size_t>(l)] = std::exp(static_cast<Real>(k - kref) * log_r);
    total += size[static_cast<std::size_t>(l)];
  }
  // Accumulate outwards from the centre so that the faces are mirror images of each other
  // about it (up to the rounding of mid +- offset): symmetric data stay symmetric.
  std::vector<Real> faces(cells + 1);
  const Real scale = (upper - lower) / total;
  const Real mid = 0.5 * (lower + upper);
  const std::size_t half = cells / 2;
  Real acc = (cells % 2 == 1) ? 0.5 * size[half] : 0.0;
  const std::size_t first = (cells % 2 == 1) ? half + 1 : half;  // first face above the centre
  for (std::size_t f = first; f <= cells; ++f) {
    faces[f] = mid + acc * scale;
    faces[cells - f] = mid - acc * scale;
    if (f < cells) acc += size[f];
  }
  faces[0] = lower;  // exact ends, whatever the rounding of the sums
  faces[cells] = upper;
  return faces;
}

CartesianBlock::CartesianBlock(const BlockSpec& spec) : dim_(spec.dim), region_(spec.region) {
  if (dim_ < 1 || dim_ > 3) throw std::invalid_argument("cartesian block: dimension must be 1, 2 or 3");
  for (int d = 0; d < dim_; ++d) {
    const std::size_t a = ax(d);
    if (spec.cells[a] == 0) throw std::invalid_argument("cartesian block: every axis needs at least one cell");
    global_cells_[a] = spec.cells[a];
    periodic_[a] = spec.periodic[a];
    first_[a] = spec.count[a] == 0 ? 0 : spec.first[a];
    cells_[a] = spec.count[a] == 0 ? spec.cells[a] : spec.count[a];
    if (first_[a] > global_cells_[a] || cells_[a] > global_cells_[a] - first_[a])
      throw std::invalid_argument("cartesian block: a piece reaches beyond the block's cells");
    if (cells_[a] != global_cells_[a]) piece_ = true;
  }
  n_ = 1;
  for (int d = 0; d < dim_; ++d) {
    const std::size_t a = ax(d);
    stride_[a] = n_;
    if (n_ > std::numeric_limits<std::size_t>::max() / cells_[a])
      throw std::invalid_argument("cartesian block: too many cells");
    n_ *= cells_[a];
  }
  for (int d = dim_; d < 3; ++d) {
    cells_[ax(d)] = global_cells_[ax(d)] = 1;
    stride_[ax(d)] = n_;
    region_.lower[ax(d)] = region_.upper[ax(d)] = 0;
  }
  whole_region_ = region_;

  for (int d = 0; d < dim_; ++d) {
    // The whole axis first (faces, centres, widths, ghost images at its ends), then the
    // piece's window of it: at a cut its extended arrays hold the neighbouring cells.
    Axis g;
    const std::size_t n = global_cells_[ax(d)];
    const Real lower = region_.lower[ax(d)], upper = region_.upper[ax(d)];
    g.faces = graded_faces(n, lower, upper, spec.stretching[ax(d)]);
    g.centres.resize(n);
    g.widths.resize(n);
    g.inverse_widths.resize(n);
    g.min_width = std::numeric_limits<Real>::max();
    for (std::size_t l = 0; l < n; ++l) {
      g.centres[l] = 0.5 * (g.faces[l] + g.faces[l + 1]);
      g.widths[l] = g.faces[l + 1] - g.faces[l];
      if (!(g.widths[l] > 0)) throw std::invalid_argument("cartesian block: the stretching gives a cell of zero size");
      g.inverse_widths[l] = 1.0 / g.widths[l];
      g.min_width = std::min(g.min_width, g.widths[l]);
    }

    // Ghost geometry: periodic images, or mirror images across the face.
    g.ext_centres.assign(n + 4, 0.0);
    g.ext_widths.assign(n + 4, 0.0);
    for (std::size_t l = 0; l < n; ++l) {
      g.ext_centres[l + 2] = g.centres[l];
      g.ext_widths[l + 2] = g.widths[l];
    }
    const Real length = upper - lower;
    // Distance from the near face to the centre of interior cell i counted from that face
    // (i = 0 adjacent), and its width; a virtual copy of the far cell when n = 1.
    auto from_lower = [&](std::size_t i, Real& dist, Real& width) {
      if (i < n) {
        dist = g.centres[i] - lower;
        width = g.widths[i];
      } else {
        width = g.widths[n - 1];
        dist = length + 0.5 * width;
      }
    };
    auto from_upper = [&](std::size_t i, Real& dist, Real& width) {
      if (i < n) {
        dist = upper - g.centres[n - 1 - i];
        width = g.widths[n - 1 - i];
      } else {
        width = g.widths[0];
        dist = length + 0.5 * width;
      }
    };
    for (std::size_t k = 0; k < ghost_layers; ++k) {
      const std::size_t jl = 1 - k;      // lower layer k: extended index 1, 0
      const std::size_t ju = n + 2 + k;  // upper layer k: n + 2, n + 3
      if (periodic_[ax(d)]) {
        const auto c = -static_cast<std::ptrdiff_t>(k) - 1;
        const std::size_t m = wrap(c, n);
        const Real shift = std::floor(static_cast<Real>(c) / static_cast<Real>(n)) * length;
        g.ext_centres[jl] = g.centres[m] + shift;
        g.ext_widths[jl] = g.widths[m];
        const auto cu = static_cast<std::ptrdiff_t>(n + k);
        const std::size_t mu = wrap(cu, n);
        const Real shift_u = std::floor(static_cast<Real>(cu) / static_cast<Real>(n)) * length;
        g.ext_centres[ju] = g.centres[mu] + shift_u;
        g.ext_widths[ju] = g.widths[mu];
      } else {
        Real dist = 0, width = 0;
        from_lower(k, dist, width);
        g.ext_centres[jl] = lower - dist;
        g.ext_widths[jl] = width;
        from_upper(k, dist, width);
        g.ext_centres[ju] = upper + dist;
        g.ext_widths[ju] = width;
      }
    }

    Axis& a = axis_[ax(d)];
    const std::size_t f0 = first_[ax(d)], m = cells_[ax(d)];
    if (m == n) {
      a = std::move(g);
      a.global_min_width = a.min_width;
      continue;
    }
    const auto window = [](const std::vector<Real>& v, std::size_t b, std::size_t len) {
      return std::vector<Real>(v.begin() + static_cast<std::ptrdiff_t>(b), v.begin() + static_cast<std::ptrdiff_t>(b + len));
    };
    a.faces = window(g.faces, f0, m + 1);
    a.centres = window(g.centres, f0, m);
    a.widths = window(g.widths, f0, m);
    a.inverse_widths = window(g.inverse_widths, f0, m);
    a.ext_centres = window(g.ext_centres, f0, m + 4);
    a.ext_widths = window(g.ext_widths, f0, m + 4);
    a.min_width = *std::min_element(a.widths.begin(), a.widths.end());
    a.global_min_width = g.min_width;
    region_.lower[ax(d)] = a.faces.front();
    region_.upper[ax(d)] = a.faces.back();
  }

  // Volumes: products of the widths, x fastest.
  volumes_.resize(n_);
  const std::size_t nx = cells_[0], ny = cells_[1], nz = cells_[2];
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        Real v = axis_[0].widths[i];
        if (dim_ > 1) v *= axis_[1].widths[j];
        if (dim_ > 2) v *= axis_[2].widths[k];
        volumes_[index(i, j, k)] = v;
      }
}

std::vector<BlockPiece> bisect_cells(const std::array<std::size_t, 3>& cells, int dim, int parts) {
  if (parts < 1) throw std::invalid_argument("bisect_cells: at least one part");
  std::vector<BlockPiece> out;
  BlockPiece whole;
  for (int d = 0; d < 3; ++d) whole.count[static_cast<std::size_t>(d)] = d < dim ? cells[static_cast<std::size_t>(d)] : 1;
  // Depth first, the lower part before the upper one: part r is rank r.
  const auto split = [&](auto&& self, const BlockPiece& b, int p) -> void {
    if (p == 1) {
      out.push_back(b);
      return;
    }
    const int p1 = (p + 1) / 2, p2 = p - p1;
    int axis = -1;
    for (int d = 0; d < dim; ++d) {
      const std::size_t n = b.count[static_cast<std::size_t>(d)];
      if (n >= 4 && (axis < 0 || n > b.count[static_cast<std::size_t>(axis)])) axis = d;
    }
    if (axis < 0) throw std::invalid_argument("too few cells for " + std::to_string(parts) + " pieces");
    const auto a = static_cast<std::size_t>(axis);
    const std::size_t n = b.count[a];
    const auto c1 = std::clamp<std::size_t>(
        static_cast<std::size_t>(std::llround(static_cast<double>(n) * p1 / static_cast<double>(p))), 2, n - 2);
    BlockPiece lo = b, hi = b;
    lo.count[a] = c1;
    hi.first[a] = b.first[a] + c1;
    hi.count[a] = n - c1;
    self(self, lo, p1);
    self(self, hi, p2);
  };
  split(split, whole, parts);
  return out;
}

Real CartesianBlock::min_width() const {
  Real m = std::numeric_limits<Real>::max();
  for (int d = 0; d < dim_; ++d) m = std::min(m, axis_[ax(d)].min_width);
  return m;
}

std::size_t CartesianBlock::ghost_source(int d, int side, std::size_t k) const {
  const std::size_t n = cells_[ax(d)];
  if (periodic_[ax(d)]) {
    const std::ptrdiff_t c = side == 0 ? -static_cast<std::ptrdiff_t>(k) - 1 : static_cast<std::ptrdiff_t>(n + k);
    return wrap(c, n);
  }
  const std::size_t mirror = std::min(k, n - 1);
  return side == 0 ? mirror : n - 1 - mirror;
}

std::vector<Real> CartesianBlock::interleaved_centres() const {
  const auto D = static_cast<std::size_t>(dim_);
  std::vector<Real> x(n_ * D);
  for (std::size_t l = 0; l < n_; ++l) {
    const auto i = multi_index(l);
    for (std::size_t d = 0; d < D; ++d) x[l * D + d] = axis_[d].centres[i[d]];
  }
  return x;
}

void CartesianBlock::interleaved_extents(std::vector<Real>& lower, std::vector<Real>& upper) const {
  const auto D = static_cast<std::size_t>(dim_);
  lower.resize(n_ * D);
  upper.resize(n_ * D);
  for (std::size_t l = 0; l < n_; ++l) {
    const auto i = multi_index(l);
    for (std::size_t d = 0; d < D; ++d) {
      lower[l * D + d] = axis_[d].faces[i[d]];
      upper[l * D + d] = axis_[d].faces[i[d] + 1];
    }
  }
}

void CartesianBlock::ghost_centre(int d, int side, std::size_t k, std::size_t t, Real* x) const {
  const auto i = multi_index(transverse_base(d, t));
  for (int e = 0; e < dim_; ++e) x[e] = axis_[ax(e)].centres.empty() ? 0.0 : axis_[ax(e)].centres[i[ax(e)]];
  const std::size_t n = cells_[ax(d)];
  x[d] = axis_[ax(d)].ext_centres[side == 0 ? 1 - k : n + 2 + k];
}

std::size_t CartesianBlock::bytes() const {
  std::size_t b = volumes_.capacity() * sizeof(Real);
  for (const Axis& a : axis_)
    b += (a.faces.capacity() + a.centres.capacity() + a.widths.capacity() + a.inverse_widths.capacity() +
          a.ext_centres.capacity() + a.ext_widths.capacity()) *
         sizeof(Real);
  return b;
}

}  // namespace pelton::layer
