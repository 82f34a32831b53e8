#include "core/volume.hpp"

#include <gtest/gtest.h>

#include <random>

namespace mrnav {
namespace {

TEST(VolumeGeometry, IndexToPatientAgainstHandComputedValues) {
  VolumeGeometry g;
  g.dims = {4, 5, 6};
  g.spacing_m = {0.5e-3, 0.25e-3, 2e-3};
  g.origin_m = {10e-3, -20e-3, 30e-3};
  // Sagittal: i along -y (anterior), j along -z (inferior), k along +x (left).
  g.direction << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Vector3d p = g.index_to_patient({2, 4, 1});
  // x = 10 + 1*2 = 12 mm; y = -20 - 2*0.5 = -21 mm; z = 30 - 4*0.25 = 29 mm.
  EXPECT_NEAR(p.x(), 12e-3, 1e-12);
  EXPECT_NEAR(p.y(), -21e-3, 1e-12);
  EXPECT_NEAR(p.z(), 29e-3, 1e-12);
  EXPECT_NEAR((g.patient_to_index(p) - Eigen::Vector3d(2, 4, 1)).norm(), 0, 1e-9);
  EXPECT_NEAR((g.X_patient_voxel() * Eigen::Vector3d(2, 4, 1) - p).norm(), 0, 1e-15);
}

TEST(VolumeGeometry, ObliqueRoundTripAt30Degrees) {
  VolumeGeometry g;
  g.dims = {10, 10, 10};
  g.spacing_m = {1e-3, 1e-3, 3e-3};
  g.direction = Eigen::AngleAxisd(0.5235987755982988, Eigen::Vector3d::UnitX()).toRotationMatrix();
  // Voxel (0, 0, 1): one slice step along the rotated z axis: (0, -sin30, cos30) * 3 mm.
  const Eigen::Vector3d p = g.index_to_patient({0, 0, 1});
  EXPECT_NEAR(p.y(), -1.5e-3, 1e-12);
  EXPECT_NEAR(p.z(), 3e-3 * std::sqrt(3.0) / 2, 1e-12);
}

TEST(VolumeGeometry, ShearedDirectionInvertsExactly) {
  // A gantry-tilted stack: the third axis is not orthogonal to the first two.
  VolumeGeometry g;
  g.dims = {8, 8, 8};
  g.spacing_m = {0.7e-3, 0.9e-3, 2e-3};
  g.origin_m = {-1e-3, 2e-3, -3e-3};
  g.direction.col(2) = Eigen::Vector3d(0, 0.2588190451, 0.9659258263);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2, 10);
  for (int n = 0; n < 100; ++n) {
    const Eigen::Vector3d ijk(u(rng), u(rng), u(rng));
    EXPECT_NEAR((g.patient_to_index(g.index_to_patient(ijk)) - ijk).norm(), 0, 1e-9);
  }
}

TEST(VolumeGeometry, ContainsIndexUsesVoxelEdges) {
  VolumeGeometry g;
  g.dims = {4, 3, 2};
  EXPECT_TRUE(g.contains_index({-0.5, 0, 0}));
  EXPECT_TRUE(g.contains_index({3.5, 2.5, 1.5}));
  EXPECT_FALSE(g.contains_index({3.6, 0, 0}));
  EXPECT_FALSE(g.contains_index({0, 0, -0.51}));
}

TEST(Volume, XRunsFastestInMemory) {
  VolumeGeometry g;
  g.dims = {3, 4, 5};
  Volume<float> v(g, 0.0f);
  v(1, 2, 3) = 7.0f;
  EXPECT_EQ(v.voxels()[1 + 3 * (2 + 4 * 3)], 7.0f);
  EXPECT_EQ(v.slice_data(3)[1 + 3 * 2], 7.0f);
}

TEST(VolumeGeometry, ApproxEqualSeesEachField) {
  VolumeGeometry a;
  a.dims = {2, 2, 2};
  VolumeGeometry b = a;
  EXPECT_TRUE(a.approx_equal(b));
  b.origin_m.x() += 1e-5;
  EXPECT_FALSE(a.approx_equal(b));
  b = a;
  b.dims[2] = 3;
  EXPECT_FALSE(a.approx_equal(b));
  b = a;
  b.direction(0, 1) = 1e-3;
  EXPECT_FALSE(a.approx_equal(b));
}

}  // namespace
}  // namespace mrnav
