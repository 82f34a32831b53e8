#include "sim/selective_projection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <iterator>
#include <utility>
#include <string>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/fft.hpp"
#include "sim/field_model.hpp"
#include "sim/rf_table.hpp"
#include "sim/rotation.hpp"
#include "sim/sequence_program.hpp"

namespace mrnav::sim {
namespace {

constexpr double kRasterS = 4e-6;  // the sinc's samples

Scene single_object(const Scene& s, std::size_t index) {
  Scene e = s;
  e.susceptibility_field = false;
  e.objects = {s.objects[index]};
  return e;
}

void require(bool ok, const std::string& field, const std::string& why) {
  if (!ok) throw Error(ErrorCode::kInvalidInput, "projection." + field + ": " + why);
}

}  // namespace

mri::RfPulse selective_excitation(const ProjectionAcquisition& a) {
  const std::size_t n = std::max<std::size_t>(16, static_cast<std::size_t>(std::lround(a.pulse_s / kRasterS)));
  mri::RfPulse rf;
  rf.raster_s = a.pulse_s / static_cast<double>(n);
  rf.shape_duration_s = a.pulse_s;
  rf.center_s = 0.5 * a.pulse_s;
  // The exact engine's convention (sim/bloch_engine.cpp): spins precess as exp(-i 2 pi df t) and a pulse's
  // frequency offset f is the phase ramp exp(+i 2 pi f t), which turns with spins at df = -f; so -offset
  // excites the spins at +offset (tested against the engine). Whether scanners read Pulseq's offset with
  // this sign is not checked here (the builders' off-centre slices use +G offset: unverified).
  rf.freq_offset_Hz = -a.offset_Hz;
  rf.use = 'e';
  double area = 0.0, peak = 0.0;
  std::vector<double> shape(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double u = (static_cast<double>(i) + 0.5) / static_cast<double>(n) - 0.5;  // -0.5 .. 0.5
    const double x = kPi * a.time_bandwidth * u;
    shape[i] = (std::abs(x) < 1e-12 ? 1.0 : std::sin(x) / x) * (0.54 + 0.46 * std::cos(2.0 * kPi * u));
    area += shape[i] * rf.raster_s;
    peak = std::max(peak, std::abs(shape[i]));
  }
  for (std::size_t i = 0; i < n; ++i) {
    rf.magnitude.push_back(std::abs(shape[i]) / peak);
    rf.phase_rad.push_back(shape[i] < 0.0 ? kPi : 0.0);
    rf.t_s.push_back((static_cast<double>(i) + 0.5) * rf.raster_s);
  }
  rf.amplitude_Hz = a.flip_rad / (2.0 * kPi * area) * peak;  // flip = 2 pi int B1 dt, B1 in Hz
  return rf;
}

void validate_projection_acquisition(const ProjectionAcquisition& a) {
  mri::validate_projection_protocol(a);
  require(std::abs(a.axis.norm() - 1.0) < 1e-6, "axis", "must be a unit vector");
  require(a.spin_spacing_m >= 1e-4 && a.spin_spacing_m <= 0.01, "spin_spacing_m", "must lie in [1e-4, 0.01] m");
}

SelectiveProjector::SelectiveProjector(const Scene& scene, const ProjectionAcquisition& acq) : scene_(scene), acq_(acq) {
  validate_projection_acquisition(acq);
  background_ = std::make_unique<FieldModel>(without_objects(scene));
  objects_field_ = std::make_unique<FieldModel>([&] {
    Scene e = scene;
    e.susceptibility_field = false;
    return e;
  }());
  // The pulse's rotation about its band's centre (sim/rf_table.hpp; steps as the fast model's slice profiles).
  pulse_ = std::make_shared<const RfTable>(shaped_pulse(selective_excitation(acq), false), -50.0 / acq.pulse_s,
                                           50.0 / acq.pulse_s, 0.1 / acq.pulse_s);
  const double h = acq.spin_spacing_m;
  cell_m3_ = h * h * h;
  // Kept: lattice points whose own object field lies within one band of the offset (half a band
  // beyond either edge: the sinc's transition, and room for the background field's shift).
  const double lo_Hz = std::abs(acq.offset_Hz) - acq.band_Hz(), hi_Hz = std::abs(acq.offset_Hz) + acq.band_Hz();
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const MagneticObject& obj = scene.objects[o];
    const FieldModel own(single_object(scene, o));
    const Eigen::Vector3d c = obj.magnetic_shape().center_m;
    const double mu0_m = kMu0_T_m_per_A * std::abs(obj.moment_A_m2(scene.b0_T));
    const double cut_T = std::max(lo_Hz, 0.1 * acq.band_Hz()) / kGammaBarProton_Hz_per_T;
    const Eigen::Vector3d half = 0.5 * (obj.shape.max_corner_m() - obj.shape.min_corner_m());
    // The dipole's largest |dBz| at r is 2 mu0 m / (4 pi r^3); a factor 2 on the moment covers the near
    // field of elongated cores (as FastScanner::region_radius_m).
    const double reach = half.norm() + std::cbrt(2.0 * 2.0 * mu0_m / (4.0 * kPi * cut_T));
    const long n = static_cast<long>(std::ceil(reach / h));
    if (n > 150)  // 301^3 = 2.7e7 field evaluations, seconds
      throw Error(ErrorCode::kInvalidInput, "projection: object " + std::to_string(o + 1) +
                                                "'s lobes need more than 300 lattice steps across at spin_spacing_m " +
                                                std::to_string(h) + " m (a coarser spacing or a higher offset_Hz)");
    Lattice lat;
    for (long z = -n; z <= n; ++z)
      for (long y = -n; y <= n; ++y)
        for (long x = -n; x <= n; ++x) {
          const Eigen::Vector3d d(static_cast<double>(x) * h, static_cast<double>(y) * h, static_cast<double>(z) * h);
          if (d.norm() > reach) continue;
          const double f = kGammaBarProton_Hz_per_T * own.object_dbz_T(c + d);
          const double signed_f = acq.offset_Hz > 0.0 ? f : -f;
          if (signed_f < lo_Hz || signed_f > hi_Hz) continue;
          lat.offset_m.push_back(d.cast<float>());
          lat.object_Hz.push_back(static_cast<float>(f));
        }
    lattices_.push_back(std::move(lat));
  }
}

SelectiveProjector::~SelectiveProjector() = default;
SelectiveProjector::SelectiveProjector(SelectiveProjector&&) noexcept = default;
SelectiveProjector& SelectiveProjector::operator=(SelectiveProjector&&) noexcept = default;

void SelectiveProjector::set_object_center(std::size_t index, const Eigen::Vector3d& c) {
  MagneticObject& o = scene_.objects.at(index);
  o.move_magnetic_centre_to(c);
  objects_field_->set_object_center(index, o.magnetic_shape().center_m);
}

void SelectiveProjector::aim(const Eigen::Vector3d& axis, const Eigen::Vector3d& center_m) {
  require(std::abs(axis.norm() - 1.0) < 1e-6, "axis", "must be a unit vector");
  acq_.axis = axis;
  acq_.center_m = center_m;
}

std::size_t SelectiveProjector::spin_count() const {
  std::size_t n = 0;
  for (const Lattice& l : lattices_) n += l.offset_m.size();
  return n;
}

void SelectiveProjector::for_each_candidate(
    const std::function<void(const Eigen::Vector3d& p_m, const Material& tissue, double f_Hz)>& visit) const {
  for (std::size_t o = 0; o < lattices_.size(); ++o) {
    const Lattice& lat = lattices_[o];
    const Eigen::Vector3d c = scene_.objects[o].magnetic_shape().center_m;
    for (std::size_t j = 0; j < lat.offset_m.size(); ++j) {
      const Eigen::Vector3d p = c + lat.offset_m[j].cast<double>();
      // One object: its own field, kept with the lattice; several: all of them where they are now.
      const double objects_Hz =
          lattices_.size() == 1 ? double(lat.object_Hz[j]) : kGammaBarProton_Hz_per_T * objects_field_->object_dbz_T(p);
      const double f = objects_Hz + kGammaBarProton_Hz_per_T * background_->background_dbz_T(p);
      if (std::abs(f - acq_.offset_Hz) > acq_.band_Hz()) continue;  // unexcited (< 1e-3 of the flip)
      const Material& m = scene_.material_at(p);
      if (!m.has_signal() || scene_.inside_object(p)) continue;
      visit(p, m, f);
    }
  }
}

double SelectiveProjector::spin_m0() const { return cell_m3_ / std::pow(acq_.sample_spacing_m(), 3); }

std::vector<std::complex<double>> SelectiveProjector::samples(
    const std::function<double(const Eigen::Vector3d&, const Material&, double)>& mz) const {
  const std::size_t n = acq_.samples;
  std::vector<std::complex<double>> k(n, 0.0);
  const double g_Hz_per_m = acq_.bandwidth_Hz_per_px * static_cast<double>(n) / acq_.fov_m;
  // +i at the band's centre (the excitation's +z -> +y), whatever phase the table's pulse has there.
  const Rotation r0 = pulse_->tilde(0.0);
  const std::complex<double> t0(r0[2], r0[5]);
  const std::complex<double> norm = std::complex<double>(0.0, 1.0) * std::conj(t0) / std::abs(t0);
  const double unit = spin_m0();
  for_each_candidate([&](const Eigen::Vector3d& p, const Material& m, double f) {
    const Rotation r = pulse_->tilde(f - acq_.offset_Hz);
    const std::complex<double> t_e(r[2], r[5]);
    const std::complex<double> v = unit * m.pd * norm * t_e * (mz(p, m, r[8]) * std::exp(-acq_.te_s / m.t2_s)) *
                                   std::polar(1.0, -2.0 * kPi * f * acq_.te_s);
    const double x = (p - acq_.center_m).dot(acq_.axis) + f / g_Hz_per_m;
    // Sample i at k = (i - N/2) / FOV: a phasor stepped by exp(-i 2 pi x / FOV).
    const std::complex<double> step = std::polar(1.0, -2.0 * kPi * x / acq_.fov_m);
    std::complex<double> e = std::polar(1.0, 2.0 * kPi * static_cast<double>(n / 2) * x / acq_.fov_m);
    for (std::size_t i = 0; i < n; ++i, e *= step) k[i] += v * e;
  });
  return k;
}

std::vector<std::complex<double>> SelectiveProjector::kspace() const {
  return samples([&](const Eigen::Vector3d&, const Material& m, double r_zz) {
    const double e1 = std::exp(-acq_.tr_s / m.t1_s);
    return (1.0 - e1) / (1.0 - r_zz * e1);
  });
}

std::vector<std::complex<double>> SelectiveProjector::acquire(double t_s) {
  if (t_s < last_acquire_s_)
    throw Error(ErrorCode::kInvalidInput, "projection: excited at " + std::to_string(t_s) + " s, before the last one at " +
                                              std::to_string(last_acquire_s_) + " s");
  // The water's cell: the lattice's step on a grid fixed in the scanner, 21 bits per axis (+-1 km at 1 mm).
  const double h = acq_.spin_spacing_m;
  const auto cell = [h](const Eigen::Vector3d& p) {
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) key = (key << 21) | (static_cast<std::uint64_t>(std::llround(p[a] / h) + (1 << 20)) & 0x1FFFFF);
    return key;
  };
  std::vector<std::pair<std::uint64_t, Saturation>> tipped;
  std::vector<std::complex<double>> k = samples([&](const Eigen::Vector3d& p, const Material& m, double r_zz) {
    const std::uint64_t key = cell(p);
    double mz = 1.0;
    if (const auto it = saturation_.find(key); it != saturation_.end())
      mz = 1.0 - (1.0 - it->second.mz) * std::exp(-(t_s - it->second.t_s) / m.t1_s);
    tipped.emplace_back(key, Saturation{static_cast<float>(mz * r_zz), t_s});
    return mz;
  });
  for (const auto& [key, s] : tipped) saturation_[key] = s;  // after the sum: one pulse for every spin of a cell
  // Water relaxed within 1e-3 of M0 is forgotten (bounded memory along a long path).
  if (saturation_.size() > 4 * tipped.size() + 100000) {
    double longest_t1_s = 0.0;
    for (const Body& b : scene_.bodies) longest_t1_s = std::max(longest_t1_s, b.material.t1_s);
    for (auto it = saturation_.begin(); it != saturation_.end();)
      it = t_s - it->second.t_s > 7.0 * longest_t1_s ? saturation_.erase(it) : std::next(it);
  }
  last_acquire_s_ = t_s;
  return projection_from_kspace(k);
}

SpinSet SelectiveProjector::spins() const {
  SpinSet s;
  const double unit = spin_m0();
  for_each_candidate([&](const Eigen::Vector3d& p, const Material& m, double f) {
    s.x_m.push_back(p.x());
    s.y_m.push_back(p.y());
    s.z_m.push_back(p.z());
    s.m0.push_back(unit * m.pd);
    s.r1_per_s.push_back(1.0 / m.t1_s);
    s.r2_per_s.push_back(1.0 / m.t2_s);
    s.off_resonance_Hz.push_back(f);
    s.t2star_s.push_back(m.t2_s);
    s.db_T.push_back(f / kGammaBarProton_Hz_per_T);
  });
  return s;
}

std::vector<std::complex<double>> SelectiveProjector::project() const { return projection_from_kspace(kspace()); }

std::vector<std::complex<double>> projection_from_kspace(const std::vector<std::complex<double>>& k) {
  // Sample i holds k = (i - N/2) / FOV and output m the position (m - N/2) FOV / N: ifftshift, the
  // backward transform, fftshift, and 1 / N.
  std::vector<std::complex<double>> p = k;
  const std::array<std::size_t, 3> dims{p.size(), 1, 1};
  fft::unshift(p, dims);
  fft::transform(p, dims, fft::Direction::kBackward);
  fft::shift(p, dims);
  for (auto& v : p) v /= static_cast<double>(p.size());
  return p;
}

}  // namespace mrnav::sim
