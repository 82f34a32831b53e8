#pragma once
// The simulated scanner (ARCHITECTURE.md: sim provides it, control drives it
// through mri::Scanner): acquire() images the world with the fast artifact
// model while the capsules move under the propulsion lobes played in every TR;
// apply() advances the dynamics under a gradient waveform. Imaging gradients
// are not applied to the capsules: they change sign many times per TR, so
// their net force is negligible next to a propulsion lobe (thesis 6.3.1).

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include "mri/scanner.hpp"
#include "sim/capsule_dynamics.hpp"
#include "sim/frame_imager.hpp"
#include "sim/selective_projection.hpp"
#include "sim/slab_projection.hpp"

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
  ~SimulatedScanner() override;

  mri::AcquiredFrame acquire(const mri::ImagingRequest& request) override;
  void apply(const mri::GradientWaveform& waveform) override;
  double time_s() const override { return clock_s_; }
  // The projection with the capsules where they are at its echo, moving under its lobe, plus receiver
  // noise of the frames' receiver (projection_noise_sigma()). Off-resonance: imaged by
  // sim::SelectiveProjector from the water's own saturation history (SelectiveProjector::acquire: the
  // earlier projections' pulses, recovered by T1; a new protocol starts from relaxed water). Slab: by
  // sim::SlabProjector over the last frame's slice (its steady state at the protocol's TR and flip).
  bool plays_projections() const override { return true; }
  mri::AcquiredProjection acquire_projection(const mri::ProjectionRequest& request) override;
  // The receiver noise of a projection sample under `protocol` (sigma per real and imaginary part, in
  // the projection's units: a sample-sized cube of PD 1 is 1), from the last prepared frame's: noise
  // grows as 1/sqrt of the acquisition time and the signal with the volume, so
  //   sigma_p = sigma_frame (V_voxel / V_p) sqrt(T_frame / T_projection),
  // T the time the ADC was open (the frame's lines x its readout; one readout), V_p a sample-sized
  // cube h^3 (off-resonance) or the slab projection's voxel (h^2 x the slice: its samples are sums of
  // such voxels' values). 0 when the frames have no noise (snr 0); throws kInvalidInput before any
  // frame was prepared otherwise.
  double projection_noise_sigma(const mri::ProjectionProtocol& protocol) const;

  // Ground truth and the machinery, for recording and tests.
  const CapsuleDynamics& dynamics() const { return dynamics_; }
  CapsuleDynamics& dynamics() { return dynamics_; }
  FrameImager& imager() { return imager_; }
  // The propulsion waveform of a whole frame: the lobe after each TR's imaging block.
  static mri::GradientWaveform frame_waveform(const PlayedSequence& played, const mri::GradientWaveform& lobe);
  // `lobe` `lobe_offset_s` into every `repetition_s` over `duration_s`, zero in between.
  static mri::GradientWaveform lobe_train(double repetition_s, double lobe_offset_s, double duration_s,
                                          const mri::GradientWaveform& lobe);
  // Ground truth: the capsules at the last frame's k-space centre, and their path so far
  // (the dynamics' samples, at least every `history_step_s`).
  const std::vector<Eigen::Vector3d>& truth_at_last_k_center() const { return truth_at_k_center_; }
  // Ground truth: the capsules at the last projection's echo.
  const std::vector<Eigen::Vector3d>& truth_at_last_projection() const { return truth_at_projection_; }
  using Sample = std::pair<double, std::vector<Eigen::Vector3d>>;
  const std::vector<Sample>& history() const { return history_; }
  // Wall time spent imaging and in the dynamics so far.
  double imaging_wall_s() const { return imaging_wall_s_; }
  double dynamics_wall_s() const { return dynamics_wall_s_; }

 private:
  CapsuleDynamics dynamics_;
  FrameImager imager_;
  std::unique_ptr<SelectiveProjector> projector_;  // of the last off-resonance protocol played
  std::unique_ptr<SlabProjector> slab_projector_;  // of the last slab protocol played, over its frame's slice
  // The projection now (the capsules at `truth_at_projection_`) and its noise sigma, by its excitation.
  std::vector<std::complex<double>> project_selective(const mri::ProjectionRequest& request, double& sigma);
  std::vector<std::complex<double>> project_slab(const mri::ProjectionRequest& request, double& sigma);
  SimulatedScannerOptions options_;
  void record_history();

  double clock_s_ = 0.0;  // scanner clock; the dynamics' time runs with it
  std::vector<Eigen::Vector3d> truth_at_k_center_, truth_at_projection_;
  std::vector<Sample> history_;
  static constexpr double history_step_s = 0.02;
  std::size_t frames_ = 0, projections_ = 0;
  double imaging_wall_s_ = 0.0, dynamics_wall_s_ = 0.0;
};

}  // namespace mrnav::sim
