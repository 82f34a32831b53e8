#include "sim/simulated_scanner.hpp"

#include <chrono>
#include <cmath>
#include <random>

#include "core/wall_clock.hpp"
#include "sim/world_scene.hpp"

namespace mrnav::sim {
SimulatedScanner::SimulatedScanner(World world, const SimulatedScannerOptions& options)
    : dynamics_(world),
      imager_(world_scene(world, options.b0_T, options.field_grid_mm), options.imaging),
      options_(options) {}

SimulatedScanner::~SimulatedScanner() = default;

mri::GradientWaveform SimulatedScanner::frame_waveform(const PlayedSequence& played, const mri::GradientWaveform& lobe) {
  return lobe_train(played.repetition_s, played.lobe_offset_s, played.duration_s, lobe);
}

mri::GradientWaveform SimulatedScanner::lobe_train(double repetition_s, double lobe_offset_s, double duration_s,
                                                   const mri::GradientWaveform& lobe) {
  mri::GradientWaveform w;
  const std::size_t trs = static_cast<std::size_t>(std::llround(duration_s / repetition_s));
  w.time_s.push_back(0.0);
  w.gradient_T_per_m.push_back(Eigen::Vector3d::Zero());
  for (std::size_t n = 0; n < trs; ++n) {
    const double t0 = static_cast<double>(n) * repetition_s + lobe_offset_s;
    for (std::size_t i = 0; i < lobe.time_s.size(); ++i) {
      const double t = t0 + lobe.time_s[i];
      if (t <= w.time_s.back()) {
        w.gradient_T_per_m.back() = lobe.gradient_T_per_m[i];  // a lobe starting where the last ended
        continue;
      }
      if (i == 0 && !w.gradient_T_per_m.back().isZero()) {  // hold zero up to the lobe's start
        w.time_s.push_back(t);
        w.gradient_T_per_m.push_back(Eigen::Vector3d::Zero());
      }
      w.time_s.push_back(t);
      w.gradient_T_per_m.push_back(lobe.gradient_T_per_m[i]);
    }
  }
  if (w.time_s.back() < duration_s) {
    w.time_s.push_back(duration_s);
    w.gradient_T_per_m.push_back(Eigen::Vector3d::Zero());
  }
  return w;
}

void SimulatedScanner::record_history() {
  for (auto& sample : dynamics_.last_trajectory())
    if (history_.empty() || sample.first >= history_.back().first + history_step_s) history_.push_back(std::move(sample));
  if (history_.empty() || dynamics_.time_s() > history_.back().first) history_.emplace_back(dynamics_.time_s(), dynamics_.positions_m());
}

mri::AcquiredFrame SimulatedScanner::acquire(const mri::ImagingRequest& request) {
  const auto t0 = std::chrono::steady_clock::now();
  const PlayedSequence& played = imager_.prepare(request);
  mri::AcquiredFrame frame;
  frame.index = frames_++;
  frame.start_s = clock_s_;
  frame.repetition_s = played.repetition_s;
  imaging_wall_s_ += seconds_since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  const double start_dynamics_s = dynamics_.time_s();
  if (request.propulsion_per_tr && request.propulsion_per_tr->duration_s() > 0.0)
    dynamics_.advance(frame_waveform(played, *request.propulsion_per_tr));
  else
    dynamics_.advance_zero(played.duration_s);
  record_history();
  truth_at_k_center_ = dynamics_.positions_at(start_dynamics_s + played.k_center_s);
  dynamics_wall_s_ += seconds_since(t1);

  const auto t2 = std::chrono::steady_clock::now();
  frame.image = imager_.image([&](double t_s) { return dynamics_.positions_at(start_dynamics_s + t_s); });
  imaging_wall_s_ += seconds_since(t2);
  clock_s_ += played.duration_s;
  frame.end_s = clock_s_;
  frame.k_center_s = frame.start_s + played.k_center_s;
  clock_s_ += options_.reconstruction_s;
  if (options_.reconstruction_s > 0.0) {
    dynamics_.advance_zero(options_.reconstruction_s);
    record_history();
  }
  frame.arrival_s = clock_s_;
  return frame;
}

void SimulatedScanner::apply(const mri::GradientWaveform& waveform) {
  const auto t0 = std::chrono::steady_clock::now();
  dynamics_.advance(waveform);
  record_history();
  clock_s_ += waveform.duration_s();
  dynamics_wall_s_ += seconds_since(t0);
}

double SimulatedScanner::projection_noise_sigma(const mri::ProjectionProtocol& protocol) const {
  if (options_.imaging.snr <= 0.0) return 0.0;
  const double sigma_frame = imager_.noise_sigma();
  if (sigma_frame <= 0.0) return 0.0;
  const mri::BuiltSequence& b = imager_.played().built;
  const mri::Encoding& e = b.encoding;
  const double depth_m = e.is_3d() ? e.fov_m[2] / static_cast<double>(e.matrix[2]) : e.slice_thickness_m;
  const double voxel_m3 = e.fov_m[0] / static_cast<double>(e.matrix[0]) * e.fov_m[1] / static_cast<double>(e.matrix[1]) * depth_m;
  const double lines = static_cast<double>(e.matrix[1] * e.matrix[2]);
  const double frame_adc_s = lines / b.bandwidth_Hz_per_px;
  const double h = protocol.sample_spacing_m();
  const double sample_m3 = protocol.excitation == mri::ProjectionExcitation::kSlab
                               ? h * h * (e.is_3d() ? e.fov_m[2] : e.slice_thickness_m)
                               : h * h * h;
  return sigma_frame * voxel_m3 / sample_m3 * std::sqrt(frame_adc_s / protocol.readout_s());
}

std::vector<std::complex<double>> SimulatedScanner::project_selective(const mri::ProjectionRequest& request, double& sigma) {
  sigma = projection_noise_sigma(request.protocol);
  if (!projector_ || !(static_cast<const mri::ProjectionProtocol&>(projector_->acquisition()) == request.protocol))
    projector_ = std::make_unique<SelectiveProjector>(imager_.scene(), ProjectionAcquisition(request.protocol));
  projector_->aim(request.axis, request.center_m);
  for (std::size_t i = 0; i < truth_at_projection_.size(); ++i) projector_->set_object_center(i, truth_at_projection_[i]);
  // The pulse's centre; the tissue remembers the pulses of earlier projections (sim/selective_projection.hpp).
  return projector_->acquire(clock_s_ + 0.5 * request.protocol.pulse_s);
}

// The slab projections' spins: 4 x 4 x 6 per voxel on a lattice. At the frames' 2 x 2 x 3 the capsule's
// dent depends on the lattice (a fit on another lattice of its own was 1.15 mm off along B0, median,
// on the parcours at SNR 40); at this density the loop's fit on its jittered 2 x 2 x 3 is within
// 0.23-0.25 mm (median; bench/projection_tracking_table.sh).
const SpinSampling kSlabSampling{4, 6, 2.0, 0.0, 1};

std::vector<std::complex<double>> SimulatedScanner::project_slab(const mri::ProjectionRequest& request, double& sigma) {
  sigma = projection_noise_sigma(request.protocol);
  const mri::Encoding& frame = imager_.played().built.encoding;
  if (!slab_projector_ || !(slab_projector_->protocol() == request.protocol) || slab_projector_->frame().plane != frame.plane ||
      slab_projector_->frame().center_m != frame.center_m || slab_projector_->frame().slice_thickness_m != frame.slice_thickness_m ||
      slab_projector_->frame().fov_m != frame.fov_m)
    slab_projector_ = std::make_unique<SlabProjector>(imager_.scene(), request.protocol, frame, kSlabSampling);
  for (std::size_t i = 0; i < truth_at_projection_.size(); ++i) slab_projector_->set_object_center(i, truth_at_projection_[i]);
  return slab_projector_->project(request.axis, request.center_m);
}

mri::AcquiredProjection SimulatedScanner::acquire_projection(const mri::ProjectionRequest& request) {
  // The TR, then the lobe; the capsules as they are at the echo.
  const auto t1 = std::chrono::steady_clock::now();
  const double tr_s = request.protocol.tr_s;
  const double start_dynamics_s = dynamics_.time_s();
  const mri::GradientWaveform w = request.propulsion && request.propulsion->duration_s() > 0.0
                                      ? lobe_train(tr_s + request.propulsion->duration_s(), tr_s,
                                                   tr_s + request.propulsion->duration_s(), *request.propulsion)
                                      : mri::GradientWaveform::zero(tr_s);
  dynamics_.advance(w);
  record_history();
  truth_at_projection_ = dynamics_.positions_at(start_dynamics_s + request.protocol.te_s);
  dynamics_wall_s_ += seconds_since(t1);

  const auto t2 = std::chrono::steady_clock::now();
  double sigma = 0.0;
  const std::vector<std::complex<double>> p = request.protocol.excitation == mri::ProjectionExcitation::kSlab
                                                  ? project_slab(request, sigma)
                                                  : project_selective(request, sigma);
  mri::AcquiredProjection out;
  out.index = projections_++;
  out.axis = request.axis;
  out.center_m = request.center_m;
  out.start_s = clock_s_;
  out.k_center_s = clock_s_ + request.protocol.te_s;
  out.arrival_s = out.k_center_s + 0.5 * request.protocol.readout_s();
  std::mt19937_64 rng(options_.imaging.seed * 7919u + out.index);
  std::normal_distribution<double> gauss(0.0, sigma > 0.0 ? sigma : 1.0);
  out.profile.reserve(p.size());
  for (const std::complex<double>& v : p)
    out.profile.emplace_back(sigma > 0.0 ? v + std::complex<double>(gauss(rng), gauss(rng)) : v);
  imaging_wall_s_ += seconds_since(t2);
  clock_s_ += w.duration_s();
  out.end_s = clock_s_;
  return out;
}

}  // namespace mrnav::sim
