#pragma once
// Scan planes over OpenIGTLink (TRANSFORM PLANE_0..2, docs/network.md): a plane
// is a Pose whose rotation columns are the image's read, phase and slice axes
// (LPS, as mri::plane_axes gives them; mrnav's coronal frame read x, phase z,
// slice y is left-handed, so both handednesses are taken) and whose translation
// is the centre of the imaged region. A scanner that images only the Cartesian
// planes (the emulator's fast model) snaps a pose to one of them or refuses it;
// a client that follows the capsule (MR tracking's slice following) re-centres
// the prescribed plane on the estimate.

#include <Eigen/Core>
#include <optional>
#include <string>

#include "control/igtl_types.hpp"
#include "core/units.hpp"
#include "mri/encoding.hpp"

namespace mrnav::control::igtl {

inline constexpr std::size_t kScanPlanes = 3;  // PLANE_0, PLANE_1, PLANE_2
std::string plane_device(std::size_t n);      // "PLANE_n"
// n for "PLANE_0".."PLANE_2"; nullopt for any other device name.
std::optional<std::size_t> plane_index(const std::string& device);

// The pose of an encoding's plane: rotation [read phase slice], translation = centre_m.
Pose plane_pose(const mri::Encoding& encoding);

struct PlaneSnapOptions {
  // Every rotation column within this angle of a scanner axis (either sign). 1 deg tilts the edge
  // of a 320 mm field of view (160 mm out) by 2.8 mm, about half the parcours' 5 mm voxel.
  double max_tilt_rad = units::deg_to_rad(1.0);
  // |R^T R - I| entrywise: float32 on the wire rounds at ~1e-7, a quaternion-derived matrix is
  // orthonormal to ~1e-6; a scaled or sheared matrix (1 % and up) is no plane.
  double orthonormal_tolerance = 1e-3;
  // Centres beyond this distance from the isocentre are outside the imaging volume: a clinical
  // bore's (60-70 cm) gradients are linear over a sphere of about 50 cm diameter.
  double max_center_offset_m = 0.25;
};

struct ScanPlane {
  mri::Plane plane = mri::Plane::kAxial;
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
};

struct PlaneSnap {
  std::optional<ScanPlane> plane;  // set when accepted
  std::string refusal;             // short reason when refused: "not orthonormal", "oblique", "outside the field of view", "not finite"
  std::string detail;              // the numbers behind the refusal, for the log
};
PlaneSnap snap_plane(const Pose& pose, const PlaneSnapOptions& options = {});

// Slice following for `mrnav navigate --follow-plane`: the prescribed plane (orientation, and in
// 2D its position along the slice normal, which a 2D frame does not measure) re-centred on the
// capsule estimate along the encoded axes (read and phase; the slab axis too in 3D) whenever the
// estimate is more than `recentre_m` from the current centre along one of them (hysteresis: a
// capsule on a boundary does not flip the plane, and each new centre means a new model build in
// the emulator). New centres are rounded to the prescribed voxel grid, so every frame's voxels lie
// where the calibration's did. recentre_m < 0: a quarter of the field of view per axis (the
// capsule stays in the central half); 0: re-centred before every frame.
class PlaneFollower {
 public:
  PlaneFollower(const mri::Encoding& prescribed, double recentre_m = -1.0);
  // The plane to image next given the latest estimate; true from recentred() when it moved.
  const Pose& update(const Eigen::Vector3d& estimate_m);
  // Back to the prescribed plane (the whole prescribed field of view: the target is lost).
  void reset();
  const Pose& plane() const { return pose_; }
  bool recentred() const { return recentred_; }
  std::size_t recentres() const { return recentres_; }

 private:
  mri::Encoding prescribed_;
  Eigen::Vector3d threshold_m_;  // per logical axis (read, phase, slab); infinite: not followed
  Eigen::Vector3d voxel_m_;
  Pose pose_;
  bool recentred_ = false;
  std::size_t recentres_ = 0;
};

}  // namespace mrnav::control::igtl
