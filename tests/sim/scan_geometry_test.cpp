// Images land where the spins are, in patient coordinates, for every plane,
// in 2D and 3D, with and without zero-filling.

#include <gtest/gtest.h>

#include <algorithm>

#include "mri/cartesian_recon.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/bloch_engine.hpp"

namespace mrnav::sim {
namespace {

Eigen::Vector3d peak_position(const Volume<float>& v) {
  const auto it = std::max_element(v.voxels().begin(), v.voxels().end());
  const std::size_t idx = static_cast<std::size_t>(it - v.voxels().begin());
  const auto& d = v.dims();
  return v.geometry().index_to_patient(Eigen::Vector3d(idx % d[0], (idx / d[0]) % d[1], idx / (d[0] * d[1])));
}

SpinSet cluster(const Eigen::Vector3d& c) {
  SpinSet s;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int e = -1; e <= 1; ++e) s.push_back(c.x() + a * 1e-4, c.y() + b * 1e-4, c.z() + e * 1e-4, 1, 1, 0.1, 0.1, 0);
  return s;
}

TEST(ScanGeometry, EveryPlaneIn2DAnd3D) {
  for (mri::Plane plane : {mri::Plane::kAxial, mri::Plane::kCoronal, mri::Plane::kSagittal})
    for (std::size_t partitions : {std::size_t{1}, std::size_t{8}}) {
      mri::SequenceParams p;
      p.encoding.plane = plane;
      p.encoding.matrix = {32, 24, partitions};
      p.encoding.fov_m = {0.064, 0.048, partitions > 1 ? 0.032 : 0.004};
      p.encoding.slice_thickness_m = 0.004;
      p.rf_shape = mri::RfShape::kHard;
      p.rf_duration_s = 1e-4;
      const mri::BuiltSequence seq = mri::build_gre(p);
      const mri::PlaneAxes ax = mri::plane_axes(plane);
      // In the slice for 2D; 3D also off-centre along the partition axis.
      const Eigen::Vector3d where = 0.012 * ax.read - 0.008 * ax.phase + (partitions > 1 ? 0.008 : 0.0) * ax.slice;
      const mri::RawData raw = simulate(seq.sequence, cluster(where));
      const mri::KSpaceTrajectory k = mri::kspace_trajectory(seq.sequence);
      for (std::size_t fill : {std::size_t{0}, std::size_t{64}}) {
        mri::ReconOptions o;
        o.matrix = {fill, fill, partitions > 1 ? fill / 4 : 0};  // zero-filling doubles the matrix
        const Volume<float> img = mri::reconstruct_cartesian(raw, k, seq.encoding, o).magnitude();
        const Eigen::Vector3d found = peak_position(img);
        const double px = (img.geometry().spacing_m.head<2>()).maxCoeff();
        EXPECT_LT((found - where).norm(), 0.75 * px) << mri::plane_name(plane) << " partitions " << partitions
                                                     << " fill " << fill << ": " << found.transpose() * 1e3 << " mm";
        if (fill) {
          EXPECT_EQ(img.dims()[0], 64u);
        }
      }
    }
}

}  // namespace
}  // namespace mrnav::sim
