#pragma once
// Labelled simulator volumes for training and testing the capsule localiser:
// random phantoms (a water, agarose or muscle body in air, with fat,
// muscle, water, air-bubble and acrylic-rod structures inside as negatives)
// holding 0-2 magnetic objects (chrome-steel spheres, ferrofluid spheres and
// ferrofluid capsules of several sizes), imaged by the fast artifact model
// (sim/fast_model.hpp) as 3D GRE, multi-slice 2D GRE or multi-slice 2D SE over
// several TEs, flip angles, bandwidths, planes and voxel sizes, with complex
// receiver noise (Rician magnitude). Labels are the objects' centres (LPS).
// Everything is deterministic for (seed, index).
//
// Two more kinds are generated only when asked for (the default set, the one the
// built-in model was trained on, is the first three): multi-slice 2D SSFSE (one
// single-shot CPMG train per slice, by the fast model's echo-train EPG) and 3D
// bSSFP (the balanced steady state per spin). docs/classify.md has their ranges.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/json.hpp"
#include "mri/capsule_localizer.hpp"
#include "mri/scanner.hpp"
#include "sim/scene.hpp"

namespace mrnav::sim {

// How a training volume is acquired.
struct TrainingAcquisition {
  enum class Kind { kGre3d, kGre2dMultislice, kSe2dMultislice, kSsfse2dMultislice, kBssfp3d };
  Kind kind = Kind::kGre3d;
  // The per-slice (2D) or whole-volume (3D) request; for 2D its encoding.center_m is the stack's centre.
  mri::ImagingRequest request;
  std::size_t slices = 1;     // 2D: stacked slices, contiguous, slice_thickness_m apart
  double snr = 30.0;          // magnitude SNR of the brightest tissue (FrameImagerOptions::snr)
  // Spins per voxel in plane and per slice thickness or partition, on the lattice (the model's spoiling
  // is ideal). Few spins leave a speckle of partial phasor sums where a real voxel dephases to ~0 in an
  // object's field gradient: 3 x 3 x 4 keeps it near 1/6 of the tissue level.
  int spins_inplane = 3, spins_per_slice = 4;
};

// "gre3d" | "gre2d" | "se2d" | "ssfse2d" | "bssfp3d"; the sequence type of the localisation tables
// ("gre" | "se" | "ssfse" | "bssfp", also the builder's name).
std::string acquisition_kind_name(TrainingAcquisition::Kind kind);
std::string sequence_type(TrainingAcquisition::Kind kind);
// Every sequence type the kinds have, in table order: gre, se, ssfse, bssfp.
const std::vector<std::string>& sequence_types();
// The kind of a name above; throws kInvalidInput naming the choices.
TrainingAcquisition::Kind acquisition_kind_from_name(const std::string& name);
// A comma-separated list of names ("gre3d,ssfse2d"); throws kInvalidInput on an empty or unknown entry.
std::vector<TrainingAcquisition::Kind> acquisition_kinds_from_list(const std::string& list);
// The whole volume is one acquisition (3D); otherwise slices are stacked.
bool is_3d(TrainingAcquisition::Kind kind);

struct TrainingScene {
  Scene scene;  // objects at their centres
  TrainingAcquisition acquisition;
};

struct SimulatedVolume {
  mri::LabelledVolume labelled;  // volume and object centres (LPS, m)
  TrainingScene source;
  Eigen::Vector3d read_axis = Eigen::Vector3d::UnitX();  // readout direction (LPS unit vector)
  double bandwidth_Hz_per_px = 0.0;  // as built
  double te_s = 0.0, tr_s = 0.0, flip_rad = 0.0;
  // What it is: kind, plane, voxel size, TE/TR/flip/bandwidth, SNR, objects (kind, size, centre), bodies.
  json::Json description() const;
};

struct TrainingSetOptions {
  std::size_t max_objects = 2;  // 0..max_objects objects per volume (cycled)
  int objects = -1;             // >= 0: this many objects in every volume instead
  // Acquisition kinds cycled over the volumes (empty: gre3d, gre2d, se2d; the built-in model also has ssfse2d).
  std::vector<TrainingAcquisition::Kind> kinds;
};

// Volume `index` of the set for `seed`: a random phantom, objects and acquisition, imaged.
TrainingScene random_training_scene(std::uint64_t seed, std::size_t index, const TrainingSetOptions& options = {});
// Images a scene (objects where the scene has them) with its acquisition; `noise_seed` seeds the noise.
SimulatedVolume image_training_scene(const TrainingScene& scene, const std::string& name, std::uint64_t noise_seed);
std::vector<SimulatedVolume> simulated_training_set(std::size_t count, std::uint64_t seed,
                                                    const TrainingSetOptions& options = {});

// Localisation error against the simulator's ground truth, per sequence type ("gre", "se", "ssfse",
// "bssfp") and per acquisition kind ("gre3d", "gre2d", "se2d", "ssfse2d", "bssfp3d"): each object centre is matched to the nearest capsule
// detection within `match_radius_m` (once each); the rest are false detections. Per group: objects,
// detected, false_detections, error_mean_mm, error_max_mm (3D distance), and the bias along the readout
// direction, read_bias_mm (mean of (centroid - centre) . read) and read_bias_px (the same in readout
// pixels, mean over hits of the offset / voxel size along read), with its standard deviation; and the
// same offset as a frequency, offset_px x the volume's pixel bandwidth (the off-resonance shift is
// gamma_bar dB / BW_px, so Hz*px does not depend on the bandwidth): read_bias_hz (median over hits),
// read_bias_hz_mean and read_bandwidths_Hz_per_px (the distinct bandwidths of the hits).
json::Json localization_errors(const mri::CapsuleLocalizer& localizer, const std::vector<SimulatedVolume>& volumes,
                               double match_radius_m = 10e-3);

// The model's training-report "readout_bias" from localization_errors: per sequence type with hits,
// px, sd_px, mm, hits and (when the errors have them) hz, hz_mean and hz_note, the entries
// CapsuleLocalizer::readout_bias_px reads (hz / bandwidth when hz is there, else px).
json::Json readout_bias_from_errors(const json::Json& errors);

// Shapes used by the generator and by tests that build scenes by hand.
MagneticObject steel_sphere(const Eigen::Vector3d& center_m, double radius_m);
MagneticObject ferrofluid_sphere(const Eigen::Vector3d& center_m, double radius_m);
MagneticObject ferrofluid_capsule(const Eigen::Vector3d& center_m, double radius_m, double length_m,
                                  const Eigen::Vector3d& axis);
// A phantom box of `material` in air, with the body-susceptibility field on.
Scene phantom_box(const Eigen::Vector3d& size_m, const std::string& material);
// An acquisition of `kind` with a square in-plane matrix (te_s / tr_s 0: the builder's minimum; for
// SSFSE te_s is the effective TE and tr_s the shot, for bSSFP te_s must be 0 or TR/2).
TrainingAcquisition training_acquisition(TrainingAcquisition::Kind kind, mri::Plane plane, std::size_t matrix,
                                         double voxel_m, std::size_t partitions_or_slices, double slice_m, double te_s,
                                         double tr_s, double flip_rad, double bandwidth_Hz_per_px);

}  // namespace mrnav::sim
