#pragma once
// What `mrnav localize` needs to take the readout-direction bias off the capsule
// centroids (CapsuleLocalizer::correct_readout_bias): the image axis the readout
// runs along, the pixel bandwidth and the sequence type. A DICOM series carries
// them in its header; an NRRD volume does not, so there the user names them.
//
// DICOM (the first frame of the series; Enhanced MR functional groups are searched too):
// - InPlanePhaseEncodingDirection (0018,1312): COL = phase encoded down the columns, so the
//   readout runs along the rows (IOP's row cosines); ROW = the other way round. The image axis
//   is the volume's index axis along that direction. DICOM does not record the readout
//   gradient's polarity: it is taken to point towards increasing index, as in mrnav's
//   simulator and `mrnav scan` (a scanner that reads the other way needs `--readout-axis -x`).
// - PixelBandwidth (0018,0095), Hz per pixel.
// - Sequence type: EchoPulseSequence (0018,9008) GRADIENT/SPIN (Enhanced MR), else
//   ScanningSequence (0018,0020) GR -> gre, SE -> se (IR is a preparation: GR\IR is gre; EP,
//   echo planar, shifts along the phase-encoding direction instead: unknown; RM, research
//   mode as mrnav writes it: see SequenceName), else SequenceName (0018,0024) only for names that
//   say it unambiguously: mrnav's own ("gre", "se", with suffixes) and Siemens' "fl" (FLASH) and
//   "se" families ("*fl3d1r", "se2d16"); turbo/fast spin echo, EPI and anything else: unknown.

#include <Eigen/Core>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>

#include "core/json.hpp"
#include "core/volume.hpp"
#include "mri/capsule_localizer.hpp"
#include "mri/dicom_series.hpp"

namespace mrnav::mri {

struct ReadoutInfo {
  int axis = -1;                // index axis (0, 1, 2) the readout runs along; -1: unknown or none
  double sign = 1.0;            // +1: the readout gradient points towards increasing index
  double bandwidth_Hz_per_px = std::numeric_limits<double>::quiet_NaN();
  std::string sequence_type;    // "gre" | "se"; empty: unknown
  // Per value: where it came from ("InPlanePhaseEncodingDirection COL", "--readout-axis"), or why
  // it is unknown ("no InPlanePhaseEncodingDirection (0018,1312); pass --readout-axis").
  std::string axis_note, bandwidth_note, sequence_note;

  bool complete() const { return axis >= 0 && bandwidth_Hz_per_px > 0.0 && !sequence_type.empty(); }
  // The readout gradient's positive direction in patient coordinates (LPS unit vector).
  Eigen::Vector3d direction(const VolumeGeometry& g) const { return sign * g.direction.col(axis); }
};

// The user's values (`--readout-axis`, `--bandwidth-hz-per-px`, `--sequence`), each replacing what
// the file says. axis: "x" | "y" | "z" | "-x" | "-y" | "-z" | "none" (none: no correction).
struct ReadoutOverrides {
  std::optional<std::string> axis;
  std::optional<double> bandwidth_Hz_per_px;
  std::optional<std::string> sequence_type;
};

// Throws mrnav::Error(kInvalidInput) for a value outside the lists above or a bandwidth that is
// not a finite positive number.
void validate(const ReadoutOverrides& overrides);

// From the DICOM header of the series the volume was read from (`path` as for
// read_localize_input); `geometry` is the volume's, to find the index axis of the readout.
ReadoutInfo readout_from_dicom(const std::filesystem::path& path, const VolumeGeometry& geometry);
// The same from a series already scanned (its first frame's tags).
ReadoutInfo readout_from_series(const DicomSeries& series, const VolumeGeometry& geometry);

// Nothing known (an NRRD volume): every note says `why`.
ReadoutInfo readout_unknown(const std::string& why);

ReadoutInfo apply_overrides(ReadoutInfo info, const ReadoutOverrides& overrides);

// The sequence type from the DICOM values described above, or empty when they do not say; `note`
// names the value that decided ("ScanningSequence GR\\IR") or why none did.
std::string sequence_type_from_dicom(const std::string& echo_pulse_sequence, const std::string& scanning_sequence,
                                     const std::string& sequence_name, std::string& note);

// What `mrnav localize` did about the readout bias: the shift added to every raw centroid
// (-position bias; nullopt: none), and a note saying what it rests on or why there is none.
struct ReadoutCorrection {
  std::optional<Eigen::Vector3d> shift_m;
  std::string note;
};

// Sets the localiser's position bias from the model's stored readout bias when `info` is complete
// and the model has a bias for its sequence type; otherwise leaves it and says why.
ReadoutCorrection apply_readout_correction(CapsuleLocalizer& localizer, const ReadoutInfo& info, const VolumeGeometry& geometry);

// detections_json plus, in every object, "readout_correction_mm": [dx, dy, dz] | null and
// "readout_correction_note".
json::Json detections_json(const std::vector<CapsuleDetection>& detections, const ReadoutCorrection& correction);

}  // namespace mrnav::mri
