#include "sim/simulated_scanner.hpp"

#include <chrono>

#include "core/wall_clock.hpp"
#include "sim/world_scene.hpp"

namespace mrnav::sim {
namespace {

}  // namespace

SimulatedScanner::SimulatedScanner(World world, const SimulatedScannerOptions& options)
    : dynamics_(world),
      imager_(world_scene(world, options.b0_T, options.field_grid_mm), options.imaging),
      options_(options) {}

mri::GradientWaveform SimulatedScanner::frame_waveform(const PlayedSequence& played, const mri::GradientWaveform& lobe) {
  mri::GradientWaveform w;
  const std::size_t trs = static_cast<std::size_t>(std::llround(played.duration_s / played.repetition_s));
  w.time_s.push_back(0.0);
  w.gradient_T_per_m.push_back(Eigen::Vector3d::Zero());
  for (std::size_t n = 0; n < trs; ++n) {
    const double t0 = static_cast<double>(n) * played.repetition_s + played.lobe_offset_s;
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
  if (w.time_s.back() < played.duration_s) {
    w.time_s.push_back(played.duration_s);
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

}  // namespace mrnav::sim
