// Connectivity on crafted masks: voxels meeting at a face, an edge or only a
// corner are one object or two depending on 6/18/26 (and 4/8 in 2D).

#include "classify/connected_components.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

Mask empty_mask(std::size_t nx, std::size_t ny, std::size_t nz) {
  VolumeGeometry g;
  g.dims = {nx, ny, nz};
  return Mask(g, 0);
}

std::size_t count(const Mask& m, Connectivity c) { return label_components(m, c).components.size(); }

TEST(ConnectedComponents, FaceEdgeCornerNeighbours) {
  Mask face = empty_mask(4, 4, 4), edge = face, corner = face;
  face(1, 1, 1) = face(2, 1, 1) = 1;
  edge(1, 1, 1) = edge(2, 2, 1) = 1;
  corner(1, 1, 1) = corner(2, 2, 2) = 1;
  EXPECT_EQ(count(face, Connectivity::k6), 1u);
  EXPECT_EQ(count(edge, Connectivity::k6), 2u);
  EXPECT_EQ(count(edge, Connectivity::k18), 1u);
  EXPECT_EQ(count(corner, Connectivity::k18), 2u);
  EXPECT_EQ(count(corner, Connectivity::k26), 1u);
}

TEST(ConnectedComponents, DiagonalChainIsOneObjectOnlyWith26) {
  // A body diagonal of 8 voxels plus a separate face-connected bar.
  Mask m = empty_mask(10, 10, 10);
  for (std::size_t t = 0; t < 8; ++t) m(t, t, t) = 1;
  for (std::size_t i = 0; i < 5; ++i) m(i, 9, 0) = 1;
  const ComponentSet c26 = label_components(m, Connectivity::k26);
  ASSERT_EQ(c26.components.size(), 2u);
  EXPECT_EQ(c26.components[0].voxels.size(), 8u);  // first voxel (0,0,0) comes first in raster order
  EXPECT_EQ(c26.components[1].voxels.size(), 5u);
  EXPECT_EQ(count(m, Connectivity::k6), 9u);
  EXPECT_EQ(count(m, Connectivity::k18), 9u);
  // Labels agree with the voxel lists.
  for (std::size_t c = 0; c < c26.components.size(); ++c) {
    for (std::size_t idx : c26.components[c].voxels) EXPECT_EQ(c26.labels.voxels()[idx], static_cast<int>(c + 1));
  }
}

TEST(ConnectedComponents, UShapeMergesProvisionalLabels) {
  // Two arms that meet only at the bottom row: the raster scan sees two labels first.
  Mask m = empty_mask(5, 5, 1);
  for (std::size_t j = 0; j < 5; ++j) m(0, j, 0) = m(4, j, 0) = 1;
  for (std::size_t i = 0; i < 5; ++i) m(i, 4, 0) = 1;
  EXPECT_EQ(count(m, Connectivity::k4), 1u);
  EXPECT_EQ(label_components(m, Connectivity::k4).components[0].voxels.size(), 13u);
}

TEST(ConnectedComponents, TwoDimensionalFourAndEight) {
  Mask m = empty_mask(6, 6, 1);
  m(1, 1, 0) = m(2, 2, 0) = m(3, 3, 0) = 1;
  EXPECT_EQ(count(m, Connectivity::k4), 3u);
  EXPECT_EQ(count(m, Connectivity::k8), 1u);
  EXPECT_THROW(label_components(empty_mask(3, 3, 2), Connectivity::k8), Error);
}

TEST(ConnectedComponents, DropsSmallComponentsAndRenumbers) {
  Mask m = empty_mask(8, 8, 1);
  m(0, 0, 0) = 1;                                          // 1 voxel
  for (std::size_t i = 3; i < 7; ++i) m(i, 5, 0) = 1;      // 4 voxels
  const ComponentSet c = label_components(m, Connectivity::k8, 2);
  ASSERT_EQ(c.components.size(), 1u);
  EXPECT_EQ(c.labels(0, 0, 0), 0);
  EXPECT_EQ(c.labels(3, 5, 0), 1);
}

TEST(ConnectedComponents, ConnectivityFromInt) {
  EXPECT_EQ(connectivity_from_int(26), Connectivity::k26);
  EXPECT_THROW(connectivity_from_int(10), Error);
}

}  // namespace
}  // namespace mrnav::classify
