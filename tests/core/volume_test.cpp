#include "core/volume.hpp"

#include <gtest/gtest.h>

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
  const Eigen::Vector3d back = g.patient_to_index(p);
  EXPECT_NEAR((back - Eigen::Vector3d(2, 4, 1)).norm(), 0, 1e-9);
}

}  // namespace
}  // namespace mrnav
