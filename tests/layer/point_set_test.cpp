// Point sets of the core's point layer (pelton/layer/point_set.hpp): ranges, global ids,
// boundary images (edges and corners from images of images), and images following their
// parents.
#include "pelton/layer/point_set.hpp"

#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace {

using pelton::Real;
using pelton::layer::MirrorImages;
using pelton::layer::PointSet;

TEST(LayerPointSet, RangesAndGlobalIds) {
  PointSet<2> p;
  p.owned = 4;
  p.remote = 1;
  p.images = 2;
  p.external = 3;
  EXPECT_EQ(p.size(), 10u);
  EXPECT_EQ(p.images_begin(), 5u);
  EXPECT_EQ(p.external_begin(), 7u);
  EXPECT_EQ(p.solid(), 7u);
  EXPECT_TRUE(p.is_owned(3));
  EXPECT_FALSE(p.is_owned(4));
  p.number(100);
  EXPECT_EQ(p.gid, (std::vector<std::uint64_t>{100, 101, 102, 103}));
  // Without a remote halo, exchange leaves every field alone (a serial run).
  std::vector<Real> f(10, 1.0);
  p.exchange(*pelton::serial_communicator(), f, 1);
  EXPECT_EQ(f, std::vector<Real>(10, 1.0));
  p.remote_plan.links = {{4, 0, 1}};
  f[1] = 5.0;
  p.exchange(*pelton::serial_communicator(), f, 1);
  EXPECT_EQ(f[4], 5.0);
}

// The unit square, walls on x, the y axis mirrored too: a point near the corner (0, 0)
// gets an image across x = 0, one across y = 0 and one of the first image across y = 0
// (the corner image); a point near no face gets none.
TEST(LayerMirrorImages, EdgesAndCornersFromImagesOfImages) {
  PointSet<2> p;
  p.owned = 2;
  p.x = {0.1, 0.05, 0.5, 0.5};
  p.volume = {0.01, 0.02};
  MirrorImages<2> m({true, true}, {0.0, 1.0, 0.0, 1.0});
  m.make(p, 0.2);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(p.images, 3u);
  ASSERT_EQ(p.x.size(), 10u);
  // Image 0: across x = 0 from point 0.
  EXPECT_EQ(m.images()[0].parent, 0u);
  EXPECT_EQ(m.images()[0].face, 0);
  EXPECT_EQ(p.x[4], -0.1);
  EXPECT_EQ(p.x[5], 0.05);
  // Image 1: across y = 0 from point 0; image 2: across y = 0 from image 0 (corner).
  EXPECT_EQ(m.images()[1].parent, 0u);
  EXPECT_EQ(m.images()[1].face, 2);
  EXPECT_EQ(p.x[6], 0.1);
  EXPECT_EQ(p.x[7], -0.05);
  EXPECT_EQ(m.images()[2].parent, 2u);
  EXPECT_EQ(m.images()[2].face, 2);
  EXPECT_EQ(p.x[8], -0.1);
  EXPECT_EQ(p.x[9], -0.05);
  EXPECT_EQ(p.volume, (std::vector<Real>{0.01, 0.02, 0.01, 0.01, 0.01}));

  // The parents move: the images follow (same set, new positions).
  p.x.resize(4);
  p.volume.resize(2);
  p.x[0] = 0.15;
  p.volume[0] = 0.03;
  m.follow(p);
  ASSERT_EQ(p.x.size(), 10u);
  EXPECT_EQ(p.x[4], -0.15);
  EXPECT_EQ(p.x[6], 0.15);
  EXPECT_EQ(p.x[8], -0.15);
  EXPECT_EQ(p.volume[4], 0.03);
}

// Periodic axes get no images; a point exactly at reach from the face gets none either.
TEST(LayerMirrorImages, OnlyMirroredAxesAndPointsWithinReach) {
  PointSet<3> p;
  p.owned = 3;
  p.x = {0.05, 0.05, 0.05, 0.2, 0.5, 0.5, 0.5, 0.5, 0.99};
  p.volume = {1, 1, 1};
  MirrorImages<3> m({false, true, true}, {0.0, 1.0, 0.0, 1.0, 0.0, 1.0});
  m.make(p, 0.2);
  // Point 0: y and z faces (and the y image's z image); point 1: x = 0.2 at reach, but x is
  // periodic anyway; point 2: the z = 1 face.
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m.images()[0].face, 2);
  EXPECT_EQ(m.images()[1].face, 4);
  EXPECT_EQ(m.images()[2].face, 4);
  EXPECT_EQ(m.images()[2].parent, 3u);
  EXPECT_EQ(m.images()[3].face, 5);
  EXPECT_EQ(m.images()[3].parent, 2u);
  EXPECT_NEAR(p.x[(3 + 3) * 3 + 2], 1.01, 1e-15);
}

// Face by face (an open face with a particle buffer has no images): only the faces
// flagged get images, their images of images included.
TEST(LayerMirrorImages, PerFaceFlagsLeaveAFaceWithoutImages) {
  PointSet<2> p;
  p.owned = 2;
  p.x = {0.05, 0.05, 0.95, 0.5};
  p.volume = {1, 1};
  // x = 0 open (no images), x = 1 and both y faces mirrored.
  MirrorImages<2> m({false, true, true, true}, {0.0, 1.0, 0.0, 1.0}, true);
  m.make(p, 0.2);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m.images()[0].face, 1);  // point 1 across x = 1
  EXPECT_EQ(m.images()[0].parent, 1u);
  EXPECT_EQ(m.images()[1].face, 2);  // point 0 across y = 0, not across x = 0
  EXPECT_EQ(m.images()[1].parent, 0u);
  EXPECT_NEAR(p.x[(2 + 0) * 2], 1.05, 1e-15);
}

}  // namespace
