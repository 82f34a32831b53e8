#pragma once
// dBz(r) of a scene: the magnetic objects' fields (closed forms or dipole
// sums, magnet_field.hpp) plus the field of the bodies' weak susceptibility
// (tissue/air interfaces) from the FFT dipole kernel on a zero-padded grid,
// optionally with a first-order shim removed as the scanner would.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "core/volume.hpp"
#include "sim/scene.hpp"

namespace mrnav::sim {

// dBz = B0 IFFT[ chi(k) (1/3 - kz^2/|k|^2) ] on the grid of `chi` (k = 0 set to 0), zero-padded
// by `pad_factor` per axis so periodic images do not interact. Valid for |chi| << 1.
Volume<double> susceptibility_dbz_T(const Volume<double>& chi, double b0_T, int pad_factor = 2);

class FieldModel {
 public:
  explicit FieldModel(const Scene& scene);

  double dbz_T(const Eigen::Vector3d& p_m) const { return object_dbz_T(p_m) + background_dbz_T(p_m); }
  double object_dbz_T(const Eigen::Vector3d& p_m) const;
  double background_dbz_T(const Eigen::Vector3d& p_m) const;  // 0 when the susceptibility field is off

  // Rigidly moves object `index` (the navigation loop moves capsules every cycle).
  void set_object_center(std::size_t index, const Eigen::Vector3d& center_m);
  const std::optional<Volume<double>>& background_map() const { return background_; }

 private:
  struct Source {
    enum class Method { kSphere, kCuboid, kZCylinder, kDipoles };
    Method method = Method::kDipoles;
    Eigen::Vector3d center_m;
    double mu0_m_T = 0.0;
    double radius_m = 0.0, length_m = 0.0;
    Eigen::Vector3d size_m;
    std::vector<Eigen::Vector3d> dipole_offsets_m;  // kDipoles: sub-element centres about center_m
    double element_mu0_moment = 0.0;                // mu0 m of one sub-element [T m^3]
    double far_radius_m = 0.0;                      // beyond it one dipole of the whole moment suffices
    double mu0_moment = 0.0;
  };
  static double source_dbz_T(const Source& s, const Eigen::Vector3d& p_m);

  std::vector<Source> sources_;
  std::optional<Volume<double>> background_;
};

}  // namespace mrnav::sim
