#include "mri/phantom_volume.hpp"

namespace mrnav::mri {

VolumeGeometry centred_geometry(std::array<std::size_t, 3> dims, const Eigen::Vector3d& spacing_m, double tilt_rad) {
  VolumeGeometry g;
  g.dims = dims;
  g.spacing_m = spacing_m;
  g.direction = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d half_extent(static_cast<double>(dims[0] - 1), static_cast<double>(dims[1] - 1),
                                    static_cast<double>(dims[2] - 1));
  g.origin_m = -g.direction * spacing_m.cwiseProduct(half_extent) * 0.5;
  return g;
}

Volume<float> make_phantom_volume(const VolumeGeometry& geometry, const PhantomVolumeOptions& options) {
  Volume<float> volume(geometry, 0.0f);
  const auto& d = geometry.dims;
  const double void_r2 = options.void_radius_m * options.void_radius_m;
  const double tube_r = 0.35 * options.box_half_size_m[1];
  for (std::size_t k = 0; k < d[2]; ++k) {
    for (std::size_t j = 0; j < d[1]; ++j) {
      for (std::size_t i = 0; i < d[0]; ++i) {
        const Eigen::Vector3d p = geometry.index_to_patient(Eigen::Vector3d(double(i), double(j), double(k)));
        if ((p.cwiseAbs() - options.box_half_size_m).maxCoeff() > 0) continue;  // air
        float value = static_cast<float>(options.water_signal);
        // Agarose cylinder along z at x = -half/2: a second tissue.
        const Eigen::Vector2d q(p.x() + 0.5 * options.box_half_size_m.x(), p.y());
        if (q.norm() < tube_r) value = static_cast<float>(options.agarose_signal);
        if ((p - options.void_center_m).squaredNorm() < void_r2) value = 0.0f;
        volume(i, j, k) = value;
      }
    }
  }
  return volume;
}

}  // namespace mrnav::mri
