// Scan planes (control/igtl_plane.hpp): PLANE_n device names, the pose of an encoding's plane and
// its TRANSFORM bytes (RAS mm on the wire), snapping to the axial/coronal/sagittal planes within the
// stated tolerance and the refusals (oblique, not orthonormal, outside the field of view, not
// finite), and the client's slice following with its hysteresis and voxel grid.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>

#include "control/igtl_plane.hpp"
#include "control/igtl_types.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace mrnav::control::igtl {
namespace {

mri::Encoding encoding(mri::Plane plane, const Eigen::Vector3d& center_m) {
  mri::Encoding e;
  e.plane = plane;
  e.center_m = center_m;
  return e;
}

Pose through_wire(const Pose& p) { return decode_transform(decode_message(encode_message("TRANSFORM", "PLANE_0", encode_transform(p)))); }

TEST(IgtlPlane, DeviceNames) {
  EXPECT_EQ(plane_device(2), "PLANE_2");
  EXPECT_EQ(plane_index("PLANE_0"), 0u);
  EXPECT_EQ(plane_index("PLANE_2"), 2u);
  for (const char* other : {"PLANE_3", "PLANE_", "plane_0", "PLANE_00", "Tracker", ""}) EXPECT_FALSE(plane_index(other)) << other;
}

TEST(IgtlPlane, EveryCartesianPlaneRoundTripsThroughTheWire) {
  const Eigen::Vector3d c(0.012, -0.034, 0.056);
  for (mri::Plane plane : {mri::Plane::kAxial, mri::Plane::kCoronal, mri::Plane::kSagittal}) {
    const Pose sent = plane_pose(encoding(plane, c));
    const mri::PlaneAxes ax = mri::plane_axes(plane);
    EXPECT_TRUE(sent.rotation.col(0).isApprox(ax.read) && sent.rotation.col(1).isApprox(ax.phase) && sent.rotation.col(2).isApprox(ax.slice));
    const PlaneSnap snap = snap_plane(through_wire(sent));
    ASSERT_TRUE(snap.plane) << mri::plane_name(plane) << ": " << snap.refusal;
    EXPECT_EQ(snap.plane->plane, plane);
    EXPECT_LT((snap.plane->center_m - c).norm(), 1e-8);  // float32 mm: ~1e-8 mm at 56 mm
  }
}

TEST(IgtlPlane, TranslationIsRasMillimetresOnTheWire) {
  std::vector<std::uint8_t> body = encode_transform(plane_pose(encoding(mri::Plane::kAxial, {0.01, -0.02, 0.03})));
  ASSERT_EQ(body.size(), 48u);
  auto f32 = [&](std::size_t at) {
    const std::uint32_t v = (std::uint32_t{body[at]} << 24) | (std::uint32_t{body[at + 1]} << 16) | (std::uint32_t{body[at + 2]} << 8) | body[at + 3];
    float f;
    std::memcpy(&f, &v, 4);
    return f;
  };
  EXPECT_FLOAT_EQ(f32(36), -10.0f);  // LPS x 10 mm -> RAS -10
  EXPECT_FLOAT_EQ(f32(40), 20.0f);
  EXPECT_FLOAT_EQ(f32(44), 30.0f);
  // The rotation goes through every TRANSFORM's F R F: the slice normal (third column) is the
  // plane's normal in RAS -- coronal's LPS +y is RAS -y (R23, the 8th float).
  const std::vector<std::uint8_t> coronal = encode_transform(plane_pose(encoding(mri::Plane::kCoronal, Eigen::Vector3d::Zero())));
  body.assign(coronal.begin(), coronal.end());
  EXPECT_FLOAT_EQ(f32(28), -1.0f);
  EXPECT_FLOAT_EQ(f32(24), 0.0f);
  EXPECT_FLOAT_EQ(f32(32), 0.0f);
}

TEST(IgtlPlane, SignFlipsAndSmallTiltsSnapObliqueIsRefused) {
  Pose coronal = plane_pose(encoding(mri::Plane::kCoronal, Eigen::Vector3d::Zero()));
  Pose flipped = coronal;
  flipped.rotation.col(0) *= -1.0;  // read -x, slice -y: still the coronal plane
  flipped.rotation.col(2) *= -1.0;
  ASSERT_TRUE(snap_plane(flipped).plane);
  EXPECT_EQ(snap_plane(flipped).plane->plane, mri::Plane::kCoronal);
  Pose swapped = coronal;  // read z, phase x: the same plane, axes in another order
  swapped.rotation.col(0).swap(swapped.rotation.col(1));
  EXPECT_EQ(snap_plane(swapped).plane->plane, mri::Plane::kCoronal);
  // Tilts about an in-plane axis and about the normal: 0.9 deg snaps, 1.1 deg is oblique (tolerance 1 deg).
  for (const Eigen::Vector3d& about : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1)}) {
    for (double deg : {0.9, 1.1, 20.0, 45.0}) {
      Pose p = coronal;
      p.rotation = Eigen::AngleAxisd(units::deg_to_rad(deg), about).toRotationMatrix() * p.rotation;
      const PlaneSnap snap = snap_plane(p);
      if (deg < 1.0) {
        ASSERT_TRUE(snap.plane) << deg << " deg: " << snap.refusal;
        EXPECT_EQ(snap.plane->plane, mri::Plane::kCoronal);
      } else {
        EXPECT_FALSE(snap.plane) << deg << " deg";
        EXPECT_EQ(snap.refusal, "oblique") << deg;
        EXPECT_NE(snap.detail.find("deg from the nearest scanner axis"), std::string::npos) << snap.detail;
      }
    }
  }
}

TEST(IgtlPlane, NotOrthonormalNotFiniteAndOutsideTheFieldOfViewAreRefused) {
  const Pose axial = plane_pose(encoding(mri::Plane::kAxial, Eigen::Vector3d::Zero()));
  Pose scaled = axial;
  scaled.rotation *= 1.01;
  EXPECT_EQ(snap_plane(scaled).refusal, "not orthonormal");
  Pose sheared = axial;
  sheared.rotation(0, 1) = 0.01;
  EXPECT_EQ(snap_plane(sheared).refusal, "not orthonormal");
  Pose degenerate = axial;
  degenerate.rotation.col(1) = degenerate.rotation.col(0);
  EXPECT_EQ(snap_plane(degenerate).refusal, "not orthonormal");
  Pose nan = axial;
  nan.rotation(2, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(snap_plane(nan).refusal, "not finite");
  Pose far = axial;
  far.translation_m = {0.0, 0.0, 0.26};
  EXPECT_EQ(snap_plane(far).refusal, "outside the field of view");
  far.translation_m = {0.0, 0.0, 0.24};
  EXPECT_TRUE(snap_plane(far).plane);
  // On the wire a NaN never reaches the snapping: the decoder refuses it.
  std::vector<std::uint8_t> body = encode_transform(axial);
  body[0] = 0x7f, body[1] = 0xc0, body[2] = 0, body[3] = 0;  // float32 NaN in R11
  EXPECT_THROW(decode_transform(decode_message(encode_message("TRANSFORM", "PLANE_0", body))), Error);
}

// The parcours' prescription: coronal, 320 mm and 64 voxels (5 mm), centre (0, -8, 0) mm.
mri::Encoding parcours() {
  mri::Encoding e = encoding(mri::Plane::kCoronal, {0.0, -0.008, 0.0});
  e.matrix = {64, 64, 1};
  e.fov_m = {0.32, 0.32, 0.01};
  return e;
}

TEST(IgtlPlane, FollowerRecentresWithHysteresisOnTheVoxelGrid) {
  PlaneFollower f(parcours());  // re-centres beyond a quarter field of view: 80 mm
  EXPECT_TRUE(f.plane().translation_m.isApprox(Eigen::Vector3d(0.0, -0.008, 0.0)));
  f.update({0.079, -0.020, -0.079});  // within 80 mm along read (x) and phase (z)
  EXPECT_FALSE(f.recentred());
  f.update({0.0912, -0.020, 0.0});  // beyond along x: the centre moves to the estimate on the 5 mm grid
  ASSERT_TRUE(f.recentred());
  // y stays the prescribed -8 mm: a 2D frame does not measure the through-plane position.
  EXPECT_LT((f.plane().translation_m - Eigen::Vector3d(0.090, -0.008, 0.0)).norm(), 1e-12);
  EXPECT_TRUE(f.plane().rotation.isApprox(plane_pose(parcours()).rotation)) << "the orientation is the prescription's";
  f.update({0.150, -0.020, 0.060});  // 60 mm from the new centre on both axes: stays
  EXPECT_FALSE(f.recentred());
  f.update({std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0});
  EXPECT_FALSE(f.recentred());
  f.update({0.090, 0.5, 0.0});  // far along the normal only: not followed in 2D
  EXPECT_FALSE(f.recentred());
  EXPECT_EQ(f.recentres(), 1u);
  f.reset();
  EXPECT_TRUE(f.recentred());
  EXPECT_TRUE(f.plane().translation_m.isApprox(Eigen::Vector3d(0.0, -0.008, 0.0)));

  PlaneFollower every(parcours(), 0.0);  // before every frame
  every.update({0.0123, -0.02, -0.0076});
  EXPECT_LT((every.plane().translation_m - Eigen::Vector3d(0.010, -0.008, -0.010)).norm(), 1e-12);
  every.update({0.0113, -0.02, -0.0076});
  EXPECT_FALSE(every.recentred()) << "the same voxel: the same centre";
}

TEST(IgtlPlane, FollowerFollowsTheSlabIn3D) {
  mri::Encoding e = encoding(mri::Plane::kAxial, Eigen::Vector3d::Zero());
  e.matrix = {32, 32, 16};
  e.fov_m = {0.16, 0.16, 0.08};  // 5 mm voxels; the slab re-centres beyond 20 mm along z
  PlaneFollower f(e);
  f.update({0.0, 0.0, 0.019});
  EXPECT_FALSE(f.recentred());
  f.update({0.0, 0.0, 0.031});
  ASSERT_TRUE(f.recentred());
  EXPECT_LT((f.plane().translation_m - Eigen::Vector3d(0.0, 0.0, 0.030)).norm(), 1e-12);
}

}  // namespace
}  // namespace mrnav::control::igtl
