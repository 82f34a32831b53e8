#pragma once
// The scanner contract the navigation loop drives (ARCHITECTURE.md, "The closed
// loop, as data"): acquire a frame with a sequence, and play a propulsion
// gradient. sim::SimulatedScanner implements it with the fast artifact model and
// the capsule dynamics; network adapters (OpenIGTLink, DICOM) implement it for
// real scanners. Gradients are on the scanner's physical axes (x, y, z of the
// patient LPS frame at the isocentre, B0 along +z), G = dBz/dr in T/m.

#include <Eigen/Core>
#include <complex>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/volume.hpp"
#include "mri/projection.hpp"
#include "mri/sequence_builders.hpp"

namespace mrnav::mri {

// Piecewise linear between breakpoints; time_s starts at 0 and increases.
struct GradientWaveform {
  std::vector<double> time_s;
  std::vector<Eigen::Vector3d> gradient_T_per_m;

  double duration_s() const { return time_s.empty() ? 0.0 : time_s.back(); }
  Eigen::Vector3d at(double t_s) const;  // zero outside [0, duration]
  // Integral of |G|^2 dt over the waveform [T^2/m^2 s]: what heats the coils.
  double energy_T2_per_m2_s() const;
  Eigen::Vector3d peak_T_per_m() const;  // the breakpoint of largest |G|
  double max_slew_T_per_m_per_s() const;  // largest |dG/dt| over the segments (per axis)

  static GradientWaveform zero(double duration_s);
  // Ramps of `ramp_s` up to `flat` and back down, `flat_s` in between.
  static GradientWaveform trapezoid(const Eigen::Vector3d& flat_T_per_m, double ramp_s, double flat_s);
};

// What to image: a builder's name ("gre", "se", ...) and its parameters. With
// `propulsion_per_tr`, the modified FLASH of the thesis (6.3.4): after each TR's
// imaging block the scanner plays this lobe, so the capsule is pushed while it is
// imaged; the repetition time grows by the lobe's duration.
struct ImagingRequest {
  std::string sequence = "gre";
  SequenceParams params;
  std::optional<GradientWaveform> propulsion_per_tr;
};

struct AcquiredFrame {
  Volume<float> image;         // magnitude, with its patient geometry
  std::size_t index = 0;       // 0, 1, ... in acquisition order
  double start_s = 0.0;        // scanner clock at the first excitation
  double end_s = 0.0;          // scanner clock when the last line is acquired
  double k_center_s = 0.0;     // when the k-space centre was acquired: the time the image shows
  double arrival_s = 0.0;      // scanner clock when the frame reached the caller
  double repetition_s = 0.0;   // TR as played (imaging block plus propulsion lobe)
};

// One projection to play now (mri/projection.hpp): along `axis` (unit, patient), sample N/2 at
// `center_m`; with `propulsion`, the lobe played after the projection's TR, as the frames' are.
struct ProjectionRequest {
  ProjectionProtocol protocol;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  std::optional<GradientWaveform> propulsion;
};

struct AcquiredProjection {
  std::vector<std::complex<float>> profile;  // sample n at center_m + (n - N/2) (fov / N) axis
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  std::size_t index = 0;     // 0, 1, ... in acquisition order
  double start_s = 0.0;      // scanner clock at the excitation
  double k_center_s = 0.0;   // the time the projection shows (the echo)
  double end_s = 0.0;        // after the TR and its lobe
  double arrival_s = 0.0;    // when it reached the caller
};

class Scanner {
 public:
  virtual ~Scanner() = default;
  // Acquires one frame starting now; the scanner clock advances by its duration.
  virtual AcquiredFrame acquire(const ImagingRequest& request) = 0;
  // Plays a gradient waveform starting now (propulsion without imaging).
  virtual void apply(const GradientWaveform& waveform) = 0;
  virtual double time_s() const = 0;
  // Whether acquire_projection() is played (a scanner without it refuses a loop that tracks by
  // projections before the loop starts).
  virtual bool plays_projections() const { return false; }
  // Plays one projection and its lobe starting now; the clock advances by TR and lobe. Throws
  // mrnav::Error(kUnavailable) where plays_projections() is false.
  virtual AcquiredProjection acquire_projection(const ProjectionRequest& request);
  // Why the scanner can no longer be used (a network scanner gone past its reconnect budget, an
  // interrupted run); empty while it can. The navigation loop ends when it is not empty.
  virtual std::string gone() const { return {}; }
};

}  // namespace mrnav::mri
