#pragma once
// Point sets of the core's point layer (docs/adr/0008-core-point-and-mesh-layer.md).
//
// A PointSet holds the points a pair loop sees, as structure-of-arrays fields over one
// index range:
//
//     [ owned | remote halo | walls | boundary images | external ]
//       0 .. owned()          halo: neighbours only, never updated by the pair loop
//
// - owned: the points this rank integrates (SPH particles). Each has a global id, set
//   once and carried with the point: a re-sort or an MPI migration moves the id with the
//   point's data, so anything keyed by id (checkpoints, output order, ordered sums)
//   survives it. The owned count may change between steps: a solver with open-boundary
//   buffers (docs/adr/0011-sph-open-boundaries.md) removes points and appends new ones,
//   whose ids it counts on from a counter of its state (never reused, never a function
//   of the thread count).
// - remote halo: copies of points owned by other ranks, filled by
//   Communicator::exchange() along `remote` (always empty in a serial run).
// - walls: fixed points of the solver's solid obstacles (wall points); their state is the
//   solver's (its wall physics). They come before the images, so the box faces mirror
//   them too: an obstacle on a wall gets its images beyond it, as the fluid does.
// - boundary images: mirror images across non-periodic faces (wall/open-boundary ghost
//   particles), made by MirrorImages from the points before them, so images of images
//   give edges and corners; the solver gives them their state (its boundary physics).
// - external: points of another domain acting as neighbours (the FV cells of an overlap).
//
// Positions and vectors are interleaved per point (x0 y0 x1 y1 ...), every field is its
// own array.
#include <array>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include "pelton/communicator.hpp"
#include "pelton/types.hpp"

namespace pelton::layer {

template <int D>
struct PointSet {
  // Fields, per point of every range.
  std::vector<Real> x;       ///< D per point
  std::vector<Real> volume;  ///< 1
  std::vector<Real> rho;     ///< 1
  std::vector<Real> v;       ///< D: flow velocity
  std::vector<Real> v0;      ///< D: velocity the point moves with (ALE transport field)
  /// Global ids of the owned points.
  std::vector<std::uint64_t> gid;

  // Ranges: [0, owned) | [owned, owned + remote) | walls | images | external.
  std::size_t owned = 0;
  std::size_t remote = 0;
  std::size_t walls = 0;
  std::size_t images = 0;
  std::size_t external = 0;
  /// Where the remote halo comes from (Communicator::exchange).
  HaloPlan remote_plan;

  [[nodiscard]] std::size_t size() const { return owned + remote + walls + images + external; }
  [[nodiscard]] std::size_t walls_begin() const { return owned + remote; }
  [[nodiscard]] std::size_t images_begin() const { return owned + remote + walls; }
  [[nodiscard]] std::size_t external_begin() const { return owned + remote + walls + images; }
  [[nodiscard]] bool is_wall(std::size_t p) const { return p - walls_begin() < walls; }
  /// Points that carry a reconstruction (owned, remote, walls, images); external points do
  /// not.
  [[nodiscard]] std::size_t solid() const { return external_begin(); }
  [[nodiscard]] bool is_owned(std::size_t p) const { return p < owned; }

  /// Global ids first, first + 1, ... for the owned points.
  void number(std::uint64_t first) {
    gid.resize(owned);
    std::iota(gid.begin(), gid.end(), first);
  }

  /// Fills the remote halo of a field with `components` Reals per point (no-op without a
  /// remote halo, i.e. in every serial run).
  void exchange(const Communicator& comm, std::vector<Real>& field, std::size_t components) const {
    if (!remote_plan.empty()) comm.exchange(remote_plan, field, components);
  }

  [[nodiscard]] std::size_t bytes() const {
    return (x.capacity() + volume.capacity() + rho.capacity() + v.capacity() + v0.capacity()) * sizeof(Real) +
           gid.capacity() * sizeof(std::uint64_t) + remote_plan.links.capacity() * sizeof(HaloLink);
  }
};

/// Mirror images across faces (face 2d: lower face of axis d, 2d + 1: upper), axis by
/// axis: every point before them (owned, remote, walls, and the images of earlier axes, which
/// gives edge and corner images) within `reach` of a mirrored face gets one. An image
/// takes its parent's position mirrored and its parent's volume; the rest of its state is
/// the solver's boundary rule, applied in image order (a parent always comes first).
template <int D>
class MirrorImages {
 public:
  struct Image {
    std::uint32_t parent;  ///< point index (owned, remote, or an earlier image)
    int face;
  };

  /// mirrored[d]: axis d has images (non-periodic); planes: the faces' coordinates.
  MirrorImages(std::array<bool, D> mirrored, std::array<Real, 2 * D> planes) : planes_(planes) {
    for (int f = 0; f < 2 * D; ++f) faces_[static_cast<std::size_t>(f)] = mirrored[static_cast<std::size_t>(f / 2)];
  }
  /// Face by face: faces[f] false leaves face f without images (an open face whose
  /// neighbours beyond it are particles of the solver's own, e.g. an open-boundary buffer).
  MirrorImages(std::array<bool, 2 * D> faces, std::array<Real, 2 * D> planes, bool /*by_face*/)
      : faces_(faces), planes_(planes) {}

  /// New images of the points [0, pts.images_begin()) into pts (x and volume are appended;
  /// pts.images counts them; the external range must be empty).
  void make(PointSet<D>& pts, Real reach) {
    images_.clear();
    const std::size_t first = pts.images_begin();
    for (int d = 0; d < D; ++d) {
      const std::size_t candidates = first + images_.size();
      for (int side = 0; side < 2; ++side) {
        const int face = 2 * d + side;
        if (!faces_[static_cast<std::size_t>(face)]) continue;
        const Real plane = planes_[static_cast<std::size_t>(face)];
        for (std::size_t p = 0; p < candidates; ++p) {
          const Real xd = pts.x[p * D + d];
          const Real dist = side ? plane - xd : xd - plane;
          if (dist < 0 || dist >= reach) continue;
          images_.push_back({static_cast<std::uint32_t>(p), face});
          pts.x.resize(pts.x.size() + D);
          pts.volume.push_back(0.0);
          place(pts, images_.size() - 1);
        }
      }
    }
    pts.images = images_.size();
  }

  /// The same images as at the last make(), following their parents (x, volume resized to
  /// the points before the external range).
  void follow(PointSet<D>& pts) const {
    pts.images = images_.size();
    pts.x.resize(pts.external_begin() * D);
    pts.volume.resize(pts.external_begin());
    for (std::size_t g = 0; g < images_.size(); ++g) place(pts, g);
  }

  [[nodiscard]] const std::vector<Image>& images() const { return images_; }
  [[nodiscard]] std::size_t size() const { return images_.size(); }
  [[nodiscard]] Real plane(int face) const { return planes_[static_cast<std::size_t>(face)]; }
  [[nodiscard]] std::size_t bytes() const { return images_.capacity() * sizeof(Image); }

 private:
  /// Position and volume of image g from its parent (which comes before it).
  void place(PointSet<D>& pts, std::size_t g) const {
    const Image& im = images_[g];
    const std::size_t p = im.parent, q = pts.images_begin() + g;
    const int d = im.face / 2;
    const Real plane = planes_[static_cast<std::size_t>(im.face)];
    for (int e = 0; e < D; ++e) pts.x[q * D + e] = pts.x[p * D + e];
    pts.x[q * D + d] = 2.0 * plane - pts.x[p * D + d];
    pts.volume[q] = pts.volume[p];
  }

  std::array<bool, 2 * D> faces_{};
  std::array<Real, 2 * D> planes_;
  std::vector<Image> images_;
};

}  // namespace pelton::layer
