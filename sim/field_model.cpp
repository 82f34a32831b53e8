#include "sim/field_model.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>

#include "core/constants.hpp"
#include "core/fft.hpp"
#include "core/log.hpp"
#include "sim/background_field_cache.hpp"
#include "sim/magnet_field.hpp"

namespace mrnav::sim {

Volume<double> susceptibility_dbz_T(const Volume<double>& chi, double b0_T, int pad_factor) {
  const auto& d = chi.dims();
  const std::array<std::size_t, 3> p{d[0] * pad_factor, d[1] * pad_factor, d[2] > 1 ? d[2] * pad_factor : 1};
  std::vector<std::complex<double>> buf(p[0] * p[1] * p[2], 0.0);
  for (std::size_t k = 0; k < d[2]; ++k)
    for (std::size_t j = 0; j < d[1]; ++j)
      for (std::size_t i = 0; i < d[0]; ++i) buf[i + p[0] * (j + p[1] * k)] = chi(i, j, k);
  fft::transform(buf, p, fft::Direction::kForward);
  // The kernel in the grid's own axes: the direction matrix maps voxel axes to the scanner frame,
  // so kz (along B0) is the z-component of k expressed in the scanner frame.
  const Eigen::Matrix3d& dir = chi.geometry().direction;
  const Eigen::Vector3d sp = chi.geometry().spacing_m;
  auto freq = [](std::size_t n, std::size_t size, double spacing) {
    const long s = static_cast<long>(size);
    long m = static_cast<long>(n);
    if (m >= (s + 1) / 2) m -= s;
    return static_cast<double>(m) / (static_cast<double>(s) * spacing);
  };
  for (std::size_t k = 0; k < p[2]; ++k)
    for (std::size_t j = 0; j < p[1]; ++j)
      for (std::size_t i = 0; i < p[0]; ++i) {
        const Eigen::Vector3d k_voxel(freq(i, p[0], sp.x()), freq(j, p[1], sp.y()), freq(k, p[2], sp.z()));
        const Eigen::Vector3d k_scanner = dir * k_voxel;
        const double k2 = k_scanner.squaredNorm();
        const double kernel = k2 == 0.0 ? 0.0 : (1.0 / 3.0 - k_scanner.z() * k_scanner.z() / k2);
        // A Gaussian of 0.6 voxel (0.17 at Nyquist) against the ringing that the sharp edges of a
        // voxelised chi map leave at the Nyquist frequency of the kernel's product: its few-Hz
        // ripples would stripe images through the readout Jacobian.
        const Eigen::Vector3d cycles_per_voxel = k_voxel.cwiseProduct(sp);
        const double taper = std::exp(-2.0 * kPi * kPi * 0.36 * cycles_per_voxel.squaredNorm());
        buf[i + p[0] * (j + p[1] * k)] *= kernel * taper;
      }
  fft::transform(buf, p, fft::Direction::kBackward);
  const double norm = b0_T / static_cast<double>(buf.size());
  Volume<double> out(chi.geometry());
  for (std::size_t k = 0; k < d[2]; ++k)
    for (std::size_t j = 0; j < d[1]; ++j)
      for (std::size_t i = 0; i < d[0]; ++i) out(i, j, k) = buf[i + p[0] * (j + p[1] * k)].real() * norm;
  return out;
}

namespace {

// Sub-element dipole centres filling `shape` (offsets from its centre), about `per_diameter` per diameter.
std::vector<Eigen::Vector3d> dipole_lattice(const Shape& shape, int per_diameter, double& spacing_m) {
  const Eigen::Vector3d lo = shape.min_corner_m(), hi = shape.max_corner_m();
  const double diameter = 2.0 * shape.radius_m > 0.0 ? 2.0 * shape.radius_m : (hi - lo).minCoeff();
  spacing_m = diameter / per_diameter;
  std::vector<Eigen::Vector3d> offsets;
  const Eigen::Vector3i n = ((hi - lo) / spacing_m).array().ceil().cast<int>();
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        const Eigen::Vector3d q = lo + spacing_m * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        if (shape.contains(q)) offsets.push_back(q - shape.center_m);
      }
  return offsets;
}

// First-order shim: the least-squares fit a + b.r of `field` over voxels where `weight` is set.
void remove_linear_part(Volume<double>& field, const std::vector<char>& weight) {
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  const auto& d = field.dims();
  for (std::size_t k = 0; k < d[2]; ++k)
    for (std::size_t j = 0; j < d[1]; ++j)
      for (std::size_t i = 0; i < d[0]; ++i) {
        const std::size_t idx = field.linear_index(i, j, k);
        if (!weight[idx]) continue;
        const Eigen::Vector3d r = field.geometry().index_to_patient(Eigen::Vector3d(i, j, k));
        const Eigen::Vector4d basis(1.0, r.x(), r.y(), r.z());
        normal += basis * basis.transpose();
        rhs += basis * field.voxels()[idx];
      }
  if (normal(0, 0) < 4.0) return;
  const Eigen::Vector4d c = normal.ldlt().solve(rhs);
  for (std::size_t k = 0; k < d[2]; ++k)
    for (std::size_t j = 0; j < d[1]; ++j)
      for (std::size_t i = 0; i < d[0]; ++i) {
        const Eigen::Vector3d r = field.geometry().index_to_patient(Eigen::Vector3d(i, j, k));
        field(i, j, k) -= c[0] + c[1] * r.x() + c[2] * r.y() + c[3] * r.z();
      }
}

double trilinear(const Volume<double>& v, const Eigen::Vector3d& p_m) {
  const Eigen::Vector3d ijk = v.geometry().patient_to_index(p_m);
  const auto& d = v.dims();
  double f[3];
  std::size_t i0[3];
  for (int e = 0; e < 3; ++e) {
    const double x = std::clamp(ijk[e], 0.0, static_cast<double>(d[e] - 1));
    const double fl = std::min(std::floor(x), static_cast<double>(d[e] > 1 ? d[e] - 2 : 0));
    i0[e] = static_cast<std::size_t>(fl);
    f[e] = d[e] > 1 ? x - fl : 0.0;
  }
  double sum = 0.0;
  for (int c = 0; c < 8; ++c) {
    const std::size_t di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
    if ((di && d[0] == 1) || (dj && d[1] == 1) || (dk && d[2] == 1)) continue;
    const double w = (di ? f[0] : 1 - f[0]) * (dj ? f[1] : 1 - f[1]) * (dk ? f[2] : 1 - f[2]);
    sum += w * v(i0[0] + di, i0[1] + dj, i0[2] + dk);
  }
  return sum;
}

}  // namespace

FieldModel::FieldModel(const Scene& scene) {
  for (const MagneticObject& o : scene.objects) {
    const Shape& shape = o.magnetic_shape();
    Source s;
    s.center_m = shape.center_m;
    s.mu0_m_T = kMu0_T_m_per_A * o.magnetisation_A_per_m(scene.b0_T);
    s.mu0_moment = s.mu0_m_T * shape.volume_m3();
    s.radius_m = shape.radius_m;
    s.length_m = shape.length_m;
    s.size_m = shape.size_m;
    const bool along_z = std::abs(std::abs(shape.axis.z()) - 1.0) < 1e-9;
    switch (shape.kind) {
      case Shape::Kind::kSphere: s.method = Source::Method::kSphere; break;
      case Shape::Kind::kBox: s.method = Source::Method::kCuboid; break;
      case Shape::Kind::kCylinder: s.method = along_z ? Source::Method::kZCylinder : Source::Method::kDipoles; break;
      default: s.method = Source::Method::kDipoles; break;
    }
    if (s.method == Source::Method::kDipoles) {
      double spacing = 0.0;
      s.dipole_offsets_m = dipole_lattice(shape, 12, spacing);
      s.element_mu0_moment = s.mu0_moment / static_cast<double>(std::max<std::size_t>(1, s.dipole_offsets_m.size()));
      // Beyond 10 half-extents the quadrupole and higher terms are below ~1 % of the dipole term.
      s.far_radius_m = 10.0 * 0.5 * (shape.max_corner_m() - shape.min_corner_m()).maxCoeff();
    }
    sources_.push_back(std::move(s));
  }

  if (!scene.susceptibility_field) return;
  // The chi map of the bodies (relative to air, so the zero padding is air), 2x2x2 supersampled.
  const double margin = 0.1 * (scene.max_corner_m() - scene.min_corner_m()).maxCoeff();
  const Eigen::Vector3d lo = scene.min_corner_m().array() - margin, hi = scene.max_corner_m().array() + margin;
  double h = scene.field_grid_mm * 1e-3;
  const double largest = (hi - lo).maxCoeff();
  if (largest / h > 192.0) {
    h = largest / 192.0;  // caps the padded grid at 384 per axis
    log::info("field map: grid coarsened to " + std::to_string(h * 1e3) + " mm to bound memory");
  }
  VolumeGeometry g;
  for (int e = 0; e < 3; ++e) g.dims[e] = static_cast<std::size_t>(std::ceil((hi[e] - lo[e]) / h)) + 1;
  g.spacing_m = Eigen::Vector3d::Constant(h);
  g.origin_m = lo;
  BackgroundFieldInputs in{Volume<double>(g, 0.0), std::vector<char>(g.voxel_count(), 0), scene.b0_T, scene.linear_shim};
  Volume<double>& chi = in.chi;
  const double chi_air = find_material("air", "scene").chi;
  for (std::size_t k = 0; k < g.dims[2]; ++k)
    for (std::size_t j = 0; j < g.dims[1]; ++j)
      for (std::size_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d c = g.index_to_patient(Eigen::Vector3d(i, j, k));
        double sum = 0.0;
        for (int q = 0; q < 8; ++q) {
          const Eigen::Vector3d off((q & 1) - 0.5, ((q >> 1) & 1) - 0.5, ((q >> 2) & 1) - 0.5);
          sum += scene.material_at(c + 0.5 * h * off).chi - chi_air;
        }
        chi(i, j, k) = sum / 8.0;
        in.has_signal[chi.linear_index(i, j, k)] = scene.material_at(c).has_signal();
      }
  // The FFTs once per distinct chi map in this process (sim/background_field_cache.hpp).
  background_ = background_field(std::move(in), [](const BackgroundFieldInputs& f) {
    Volume<double> field = susceptibility_dbz_T(f.chi, f.b0_T, 2);
    if (f.linear_shim) remove_linear_part(field, f.has_signal);
    return field;
  });
}

void FieldModel::set_object_center(std::size_t index, const Eigen::Vector3d& center_m) {
  sources_.at(index).center_m = center_m;
}

double FieldModel::source_dbz_T(const Source& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - s.center_m;
  switch (s.method) {
    case Source::Method::kSphere: return sphere_dbz_T(s.mu0_m_T, s.radius_m, d);
    case Source::Method::kCuboid: return cuboid_dbz_T(s.mu0_m_T, s.size_m, d);
    case Source::Method::kZCylinder: return z_cylinder_dbz_T(s.mu0_m_T, s.radius_m, s.length_m, d);
    case Source::Method::kDipoles: {
      if (d.norm() > s.far_radius_m) return dipole_dbz_T(s.mu0_moment, d);
      double sum = 0.0;
      for (const Eigen::Vector3d& o : s.dipole_offsets_m) sum += dipole_dbz_T(s.element_mu0_moment, d - o);
      return sum;
    }
  }
  return 0.0;
}

double FieldModel::object_dbz_T(const Eigen::Vector3d& p) const {
  double sum = 0.0;
  for (const Source& s : sources_) sum += source_dbz_T(s, p);
  return sum;
}

double FieldModel::background_dbz_T(const Eigen::Vector3d& p) const {
  return background_ ? trilinear(*background_, p) : 0.0;
}

}  // namespace mrnav::sim
