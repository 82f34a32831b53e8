#pragma once
// The simulated scanner (ARCHITECTURE.md: sim provides it, control drives it
// through mri::Scanner): acquire() images the world with the fast artifact
// model while the capsules move under the propulsion lobes played in every TR;
// apply() advances the dynamics under a gradient waveform. Imaging gradients
// are not applied to the capsules: they change sign many times per TR, so
// their net force is negligible next to a propulsion lobe (thesis 6.3.1).

#include <cstddef>
#include <utility>
#include <vector>

#include "mri/scanner.hpp"
#include "sim/capsule_dynamics.hpp"
#include "sim/frame_imager.hpp"

namespace mrnav::sim {

struct SimulatedScannerOptions {
  FrameImagerOptions imaging;
  double b0_T = 3.0;
  double field_grid_mm = 4.0;     // the phantom's susceptibility field (cost paid once per sequence)
  double reconstruction_s = 0.0;  // delay from the last line to the frame's arrival
};

class SimulatedScanner : public mri::Scanner {
 public:
  SimulatedScanner(World world, const SimulatedScannerOptions& options);

  mri::AcquiredFrame acquire(const mri::ImagingRequest& request) override;
  void apply(const mri::GradientWaveform& waveform) override;
  double time_s() const override { return clock_s_; }

  // Ground truth and the machinery, for recording and tests.
  const CapsuleDynamics& dynamics() const { return dynamics_; }
  CapsuleDynamics& dynamics() { return dynamics_; }
  FrameImager& imager() { return imager_; }
  // The propulsion waveform of a whole frame: the lobe after each TR's imaging block.
  static mri::GradientWaveform frame_waveform(const PlayedSequence& played, const mri::GradientWaveform& lobe);
  // Ground truth: the capsules at the last frame's k-space centre, and their path so far
  // (the dynamics' samples, at least every `history_step_s`).
  const std::vector<Eigen::Vector3d>& truth_at_last_k_center() const { return truth_at_k_center_; }
  using Sample = std::pair<double, std::vector<Eigen::Vector3d>>;
  const std::vector<Sample>& history() const { return history_; }
  // Wall time spent imaging and in the dynamics so far.
  double imaging_wall_s() const { return imaging_wall_s_; }
  double dynamics_wall_s() const { return dynamics_wall_s_; }

 private:
  CapsuleDynamics dynamics_;
  FrameImager imager_;
  SimulatedScannerOptions options_;
  void record_history();

  double clock_s_ = 0.0;  // scanner clock; the dynamics' time runs with it
  std::vector<Eigen::Vector3d> truth_at_k_center_;
  std::vector<Sample> history_;
  static constexpr double history_step_s = 0.02;
  std::size_t frames_ = 0;
  double imaging_wall_s_ = 0.0, dynamics_wall_s_ = 0.0;
};

}  // namespace mrnav::sim
