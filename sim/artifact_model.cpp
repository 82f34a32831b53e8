#include "sim/artifact_model.hpp"

#include <algorithm>
#include <cmath>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/fft.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/fast_model.hpp"

namespace mrnav::sim {
namespace {

[[noreturn]] void unmodelled(const std::string& why) { throw Error(ErrorCode::kInvalidInput, "artifact model: " + why); }

// Axes within this (cosine, ~11 deg) of a plane's are that plane's: B0's angle to them changes the
// dipole pattern by less than the cosine's 2 %.
constexpr double kAligned = 0.98;

// The plane whose slice axis is the volume's third axis; oblique series are not modelled.
mri::Plane plane_of(const VolumeGeometry& g) {
  const Eigen::Vector3d n = g.slice_normal();
  for (mri::Plane p : {mri::Plane::kAxial, mri::Plane::kCoronal, mri::Plane::kSagittal})
    if (std::abs(mri::plane_axes(p).slice.dot(n)) > kAligned) return p;
  unmodelled("the slices are oblique (normal " + std::to_string(n.x()) + ", " + std::to_string(n.y()) + ", " +
             std::to_string(n.z()) + "); only axial, coronal and sagittal series are modelled");
}

// How far from the object its artifact is visible: where the dipole field moves a spin by 0.2 of a
// pixel along the readout, or (gradient echoes) turns its phase across a voxel by 0.2 of a cycle at TE
// (|grad phi| ~ 3 phi / r for a dipole). Beyond it the image is the medium's within noise.
double visible_radius_m(const MagneticObject& o, const ArtifactAcquisition& a, double voxel_m) {
  const double mu0_m = kMu0_T_m_per_A * std::abs(o.moment_A_m2(a.b0_T));
  const double peak = 2.0 * mu0_m / (4.0 * kPi);  // |dBz| r^3 on the dipole's axis
  const double shift_r = std::cbrt(peak * kGammaBarProton_Hz_per_T / (0.2 * a.bandwidth_Hz_per_px));
  double phase_r = 0.0;
  if (a.sequence == "gre" || a.sequence == "bssfp")
    phase_r = std::pow(3.0 * kGammaBarProton_Hz_per_T * a.te_s * voxel_m * peak / 0.2, 0.25);
  const Eigen::Vector3d half = 0.5 * (o.shape.max_corner_m() - o.shape.min_corner_m());
  return half.maxCoeff() + std::max(shift_r, phase_r);
}

std::size_t even_size(double half_width_vox, std::size_t lo, std::size_t hi) {
  const auto n = static_cast<std::size_t>(2.0 * std::ceil(half_width_vox));
  return std::clamp(n, lo, hi);
}

// Tabulated offsets of the object from a 2D slice's centre, at most: a quarter slice apart, or this
// many over the artifact's reach (bench/model_localize_bench, 1 mm steel at 3 T, before the fit
// scanned the slice axis: 40 and 120 gave 0.33 and 0.34 voxel, the slice axis' ripple, not the
// table; the documented figures are at 120, whose multi-slice models take ~3 s to build).
constexpr double kMaxOffsets = 120.0;

// DFT index m of N as a signed frequency in [-N/2, N/2): the acquired sample n = m + N/2 (mod N).
double signed_frequency(std::size_t m, std::size_t n) {
  return m < (n + 1) / 2 ? static_cast<double>(m) : static_cast<double>(m) - static_cast<double>(n);
}

}  // namespace

ArtifactAcquisition artifact_acquisition(const std::string& sequence, const mri::SequenceParams& p, double b0_T) {
  ArtifactAcquisition a;
  a.sequence = sequence;
  a.b0_T = b0_T;
  a.te_s = p.te_s;
  a.tr_s = p.tr_s;
  a.flip_rad = p.flip_rad;
  a.bandwidth_Hz_per_px = p.bandwidth_Hz_per_px;
  a.is_3d = p.encoding.is_3d();
  a.slice_thickness_m = p.encoding.slice_thickness_m;
  return a;
}

ArtifactModel::ArtifactModel(const MagneticObject& object, const Material& medium, const ArtifactAcquisition& acq,
                             const VolumeGeometry& volume, const std::optional<MediumSurface>& surface)
    : acq_(acq), spacing_m_(volume.spacing_m), acquired_partitions_(std::max<std::size_t>(1, volume.dims[2])) {
  if (acq.read_axis != 0 && acq.read_axis != 1) unmodelled("the readout must run along a row or a column of the slices");
  if (!(acq.bandwidth_Hz_per_px > 0.0) || !(acq.b0_T > 0.0)) unmodelled("the pixel bandwidth and B0 must be positive");
  if (!medium.has_signal()) unmodelled("the medium \"" + medium.name + "\" gives no signal");
  const mri::Plane plane = plane_of(volume);
  const mri::PlaneAxes ax = mri::plane_axes(plane);
  const int r = acq.read_axis, q = 1 - r;
  const Eigen::Vector3d read_dir = volume.direction.col(r), phase_dir = volume.direction.col(q);
  // The fast model reads along its plane's read axis; an axial series read along the other in-plane
  // axis is the same physics turned a quarter about B0 (objects symmetric about B0).
  const bool turned = std::abs(ax.read.dot(read_dir)) < kAligned;
  if (turned && plane != mri::Plane::kAxial)
    unmodelled("a " + mri::plane_name(plane) + " series read along " + (std::abs(read_dir.z()) > kAligned ? "z" : "its phase axis") +
               " is not modelled (the fast model reads " + mri::plane_name(plane) + " planes along " +
               (plane == mri::Plane::kSagittal ? "y" : "x") + ")");
  const double slice_spacing_m = volume.spacing_m[2];
  const double thickness_m = acq.slice_thickness_m > 0.0 ? acq.slice_thickness_m : slice_spacing_m;
  const double voxel_m = std::min(volume.spacing_m[0], volume.spacing_m[1]);
  const double reach_m = visible_radius_m(object, acq, voxel_m);

  dims_[static_cast<std::size_t>(r)] = even_size(reach_m / volume.spacing_m[r] + 2.0, 8, 64);
  dims_[static_cast<std::size_t>(q)] = even_size(reach_m / volume.spacing_m[q] + 2.0, 8, 64);
  std::vector<double> offsets_m;  // 2D: the tabulated offsets of the object from the slice centre
  if (acq.is_3d) {
    dims_[2] = volume.dims[2] == 1 ? 1 : even_size(reach_m / slice_spacing_m + 1.0, 4, 48);
    observable_ = volume.dims[2] == 1 ? 2 : 3;
  } else if (volume.dims[2] == 1) {
    offsets_m = {acq.slice_offset_m};
    observable_ = 2;
  } else {
    const double span_m = reach_m + 0.5 * thickness_m;
    dims_[2] = 2 * std::min<std::size_t>(15, static_cast<std::size_t>(std::ceil(span_m / slice_spacing_m))) + 1;
    table_step_m_ = std::max(0.25 * thickness_m, 2.0 * span_m / kMaxOffsets);
    const auto steps = static_cast<long>(std::ceil(span_m / table_step_m_));
    table_first_m_ = -static_cast<double>(steps) * table_step_m_;
    for (long j = -steps; j <= steps; ++j) offsets_m.push_back(static_cast<double>(j) * table_step_m_);
    observable_ = 3;
  }

  // The fast model's encoding of the patch: logical read/phase along the patch's read/phase axes.
  mri::SequenceParams params;
  mri::Encoding& e = params.encoding;
  e.plane = plane;
  const std::size_t n_read = dims_[static_cast<std::size_t>(r)], n_phase = dims_[static_cast<std::size_t>(q)];
  e.matrix = {n_read, n_phase, acq.is_3d ? dims_[2] : 1};
  e.fov_m = {static_cast<double>(n_read) * volume.spacing_m[r], static_cast<double>(n_phase) * volume.spacing_m[q],
             acq.is_3d ? static_cast<double>(dims_[2]) * slice_spacing_m : thickness_m};
  e.slice_thickness_m = acq.is_3d ? slice_spacing_m : thickness_m;
  e.center_m = Eigen::Vector3d::Zero();
  params.te_s = acq.te_s;
  params.tr_s = acq.tr_s;
  params.flip_rad = acq.flip_rad;
  params.bandwidth_Hz_per_px = acq.bandwidth_Hz_per_px;
  // The series was acquired: the builder's scanner limits (which a thin slice's 2 ms sinc exceeds)
  // are not the model's to enforce; only its timing and slice gradient are used.
  params.limits.max_amplitude_T_per_m = 10.0;
  params.limits.max_slew_T_per_m_per_s = 1e6;
  FastSequence fast;
  try {
    fast = fast_sequence(acq.sequence, mri::build_sequence(acq.sequence, params));
  } catch (const Error& err) {
    unmodelled(std::string("the acquisition cannot be rebuilt: ") + err.what());
  }

  // A uniform medium around the object (no body susceptibility: its field is shimmed away), the
  // object at the patch centre.
  Scene scene;
  scene.b0_T = acq.b0_T;
  scene.susceptibility_field = false;
  Body body;
  body.shape.kind = Shape::Kind::kBox;
  body.shape.size_m = Eigen::Vector3d::Constant(4.0 * std::max({e.fov_m[0], e.fov_m[1], e.fov_m[2], 6.0 * thickness_m}));
  body.material = medium;
  scene.bodies.push_back(body);
  if (surface) {  // air beyond the surface: a box as large as the medium's, beyond the plane
    const Eigen::Vector3d n = surface->normal.normalized();
    if (n.cwiseAbs().maxCoeff() < 0.999) unmodelled("a medium surface must be normal to a scanner axis");
    if (!acq.is_3d && offsets_m.size() > 1) unmodelled("a medium surface is modelled for one 2D slice or a 3D volume");
    Body air = body;
    air.material = find_material("air", "artifact model surface");
    const Eigen::Vector3d object_at = acq.is_3d ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(offsets_m.front() * volume.slice_normal());
    air.shape.center_m = object_at + (surface->offset_m + 0.5 * body.shape.size_m.x()) * n;
    scene.bodies.push_back(air);
  }
  MagneticObject o = object;
  o.move_magnetic_centre_to(Eigen::Vector3d::Zero());
  scene.objects.push_back(o);
  moment_A_m2_ = o.moment_A_m2(acq.b0_T);
  const SpinSampling sampling{3, acq.is_3d ? 3 : 4, 3.0, 0.0, 1};
  FastOptions options;
  options.region_cutoff_px = 0.0;
  FastScanner model(scene, fast, sampling, options);
  const mri::Image tissue = model.tissue_image();
  const std::array<std::size_t, 3>& tn = tissue.complex.dims();
  const std::size_t centre = tissue.complex.linear_index(tn[0] / 2, tn[1] / 2, tn[2] / 2);
  medium_level_ = std::complex<double>(tissue.complex.voxels()[centre]);
  if (!(std::abs(medium_level_) > 0.0)) unmodelled("the medium gives no signal under this acquisition");
  const std::complex<double> unit = 1.0 / std::abs(medium_level_);
  medium_level_ *= unit;

  // Logical axis (read, phase, partition) -> patch axis and direction.
  const std::size_t to_axis[3] = {static_cast<std::size_t>(r), static_cast<std::size_t>(q), 2};
  const double sign[3] = {acq.read_sign < 0 ? -1.0 : 1.0,
                          std::abs(ax.phase.dot(phase_dir)) > kAligned && ax.phase.dot(phase_dir) < 0 ? -1.0 : 1.0,
                          ax.slice.dot(volume.slice_normal()) < 0 ? -1.0 : 1.0};
  auto to_patch = [&](const Volume<std::complex<float>>& img) {
    std::vector<std::complex<double>> k(dims_[0] * dims_[1] * (acq.is_3d ? dims_[2] : 1));
    const std::array<std::size_t, 3>& n = img.dims();
    for (std::size_t c = 0; c < n[2]; ++c)
      for (std::size_t b = 0; b < n[1]; ++b)
        for (std::size_t a = 0; a < n[0]; ++a) {
          const std::size_t logical[3] = {a, b, c};
          std::size_t p[3] = {0, 0, 0};
          for (int l = 0; l < (acq.is_3d ? 3 : 2); ++l) {
            const std::size_t np = dims_[to_axis[l]];
            const long off = static_cast<long>(logical[l]) - static_cast<long>(n[static_cast<std::size_t>(l)] / 2);
            const long idx = static_cast<long>(np / 2) + (sign[l] < 0 ? -off : off);
            p[to_axis[l]] = static_cast<std::size_t>(((idx % static_cast<long>(np)) + static_cast<long>(np)) % static_cast<long>(np));
          }
          const std::size_t i = a + n[0] * (b + n[1] * c);
          k[p[0] + dims_[0] * (p[1] + dims_[1] * p[2])] =
              (std::complex<double>(img.voxels()[i]) - std::complex<double>(tissue.complex.voxels()[i])) * unit;
        }
    const std::array<std::size_t, 3> fdims{dims_[0], dims_[1], acq.is_3d ? dims_[2] : 1};
    fft::transform(k, fdims, fft::Direction::kForward);
    return k;
  };
  if (acq.is_3d) {
    kernels_.push_back(to_patch(model.full_image().complex));
  } else {
    for (double s : offsets_m) {
      model.set_object_center(0, s * volume.slice_normal());
      kernels_.push_back(to_patch(model.full_image().complex));
    }
  }
}

void ArtifactModel::predict(const Eigen::Vector3d& delta, std::vector<double>& magnitude, const Eigen::Vector3d& motion) const {
  const bool planes = !acq_.is_3d;
  const std::array<std::size_t, 3> fdims{dims_[0], dims_[1], planes ? 1 : dims_[2]};
  std::array<std::vector<std::complex<double>>, 3> ramp;
  for (int a = 0; a < 3; ++a) {
    const std::size_t n = fdims[static_cast<std::size_t>(a)];
    ramp[a].resize(n);
    for (std::size_t m = 0; m < n; ++m)
      ramp[a][m] = n == 1 ? 1.0 : std::polar(1.0, -2.0 * kPi * signed_frequency(m, n) * delta[a] / static_cast<double>(n));
  }
  // A moving object: the k-space line of phase frequency fq (and partition fz) is read a fraction of
  // the acquisition from its centre, fq / Nq in 2D, fz / Nz + fq / (Nq nz) in 3D (partitions outer,
  // lines inner, as the builders play them; nz the series' partitions), with the object moved by that
  // fraction of `motion` further on: each line its own shift.
  const Eigen::Vector3d move = planes ? Eigen::Vector3d(motion.x(), motion.y(), 0.0) : motion;
  const bool moving = move != Eigen::Vector3d::Zero();
  const std::size_t q = static_cast<std::size_t>(phase_axis()), r = static_cast<std::size_t>(acq_.read_axis);
  const std::size_t stride[3] = {1, fdims[0], fdims[0] * fdims[1]};
  // Along one readout line (the other axes' indices fixed) the moved phase is linear in the read
  // frequency: the line's ramp is a geometric sequence, one sincos per line and not per sample.
  auto apply_moved_ramps = [&](std::vector<std::complex<double>>& k) {
    const std::size_t o1 = r == 0 ? 1 : 0, o2 = 2, nr = fdims[r];
    for (std::size_t i2 = 0; i2 < fdims[o2]; ++i2)
      for (std::size_t i1 = 0; i1 < fdims[o1]; ++i1) {
        double f[3] = {0.0, 0.0, 0.0};
        f[o1] = fdims[o1] == 1 ? 0.0 : signed_frequency(i1, fdims[o1]) / static_cast<double>(fdims[o1]);
        f[o2] = fdims[o2] == 1 ? 0.0 : signed_frequency(i2, fdims[o2]) / static_cast<double>(fdims[o2]);
        const double along = planes ? f[q] : f[2] + f[q] / static_cast<double>(acquired_partitions_);
        auto shift = [&](std::size_t a) { return delta[static_cast<int>(a)] + along * move[static_cast<int>(a)]; };
        const std::complex<double> base = std::polar(1.0, -2.0 * kPi * (f[o1] * shift(o1) + f[o2] * shift(o2)));
        const std::complex<double> step = std::polar(1.0, -2.0 * kPi * shift(r) / static_cast<double>(nr));
        std::complex<double>* line = &k[i1 * stride[o1] + i2 * stride[o2]];
        std::complex<double> up = base, down = base;
        const std::size_t positive = (nr + 1) / 2;  // read frequencies 0 .. positive - 1, then the negative ones
        for (std::size_t m = 0; m < positive; ++m, up *= step) line[m * stride[r]] *= up;
        for (std::size_t m = nr; m-- > positive;) line[m * stride[r]] *= (down *= std::conj(step));
      }
  };
  const std::size_t plane_size = fdims[0] * fdims[1] * fdims[2];
  const double norm = 1.0 / static_cast<double>(plane_size);
  magnitude.assign(dims_[0] * dims_[1] * dims_[2], 0.0);
  std::vector<std::complex<double>> k(plane_size);
  auto finish = [&](std::size_t out_offset) {
    if (moving) {
      apply_moved_ramps(k);
    } else {
      for (std::size_t c = 0; c < fdims[2]; ++c)
        for (std::size_t b = 0; b < fdims[1]; ++b) {
          const std::complex<double> line = ramp[1][b] * ramp[2][c];
          for (std::size_t a = 0; a < fdims[0]; ++a) k[a + fdims[0] * (b + fdims[1] * c)] *= ramp[0][a] * line;
        }
    }
    fft::transform(k, fdims, fft::Direction::kBackward);
    // sqrt of the squared modulus: std::abs's hypot guards an overflow these values never reach, at 3x the cost.
    for (std::size_t i = 0; i < plane_size; ++i) magnitude[out_offset + i] = std::sqrt(std::norm(medium_level_ + k[i] * norm));
  };
  if (!planes) {
    k = kernels_.front();
    return finish(0);
  }
  for (std::size_t z = 0; z < dims_[2]; ++z) {
    if (kernels_.size() == 1) {
      k = kernels_.front();
    } else {
      // The object's offset from slice z's centre, between two tabulated offsets.
      const double s = (delta.z() - (static_cast<double>(z) - static_cast<double>(dims_[2] / 2))) * spacing_m_.z();
      const double t = (s - table_first_m_) / table_step_m_;
      if (!(t >= 0.0 && t <= static_cast<double>(kernels_.size() - 1))) {
        std::fill(magnitude.begin() + static_cast<std::ptrdiff_t>(z * plane_size),
                  magnitude.begin() + static_cast<std::ptrdiff_t>((z + 1) * plane_size), std::abs(medium_level_));
        continue;
      }
      const std::size_t j = std::min(kernels_.size() - 2, static_cast<std::size_t>(t));
      const double w = t - static_cast<double>(j);
      for (std::size_t i = 0; i < plane_size; ++i) k[i] = (1.0 - w) * kernels_[j][i] + w * kernels_[j + 1][i];
    }
    finish(z * plane_size);
  }
}

}  // namespace mrnav::sim
