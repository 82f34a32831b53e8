#pragma once
// One image frame of a DICOM file, as read from its header: what the series
// builder needs to group, sort and check frames, and where the pixels are.
// Single-frame files give one DicomFrame, Enhanced MR multi-frame files one
// per frame (per-frame functional groups override the shared ones).
// DCMTK stays inside dicom_frame.cpp.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace mrnav::mri {

inline constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();

// Acquisition metadata a navigation user needs; SI units, NaN when absent.
struct DicomMetadata {
  std::string modality;
  std::string study_uid;
  std::string series_uid;
  std::string frame_of_reference_uid;
  std::string sop_class_uid;
  std::string series_description;
  std::string sequence_name;
  std::string manufacturer;
  std::string acquisition_time;  // DICOM TM/DT text as stored
  int series_number = 0;
  double echo_time_s = kUnknown;
  double repetition_time_s = kUnknown;
  double flip_angle_rad = kUnknown;
  double pixel_bandwidth_Hz_per_pixel = kUnknown;
  double field_strength_T = kUnknown;
  // What the readout-bias correction of `mrnav localize` needs (mri/localize_readout.hpp); empty when
  // absent. Enhanced MR keeps them in functional groups (MRFOVGeometrySequence and others): the
  // first occurrence in the dataset is taken, the shared group's or the first frame's.
  std::string phase_encoding_direction;  // InPlanePhaseEncodingDirection (0018,1312): ROW | COL
  std::string scanning_sequence;         // ScanningSequence (0018,0020), e.g. "GR", "SE", "GR\\IR"
  std::string echo_pulse_sequence;       // EchoPulseSequence (0018,9008): SPIN | GRADIENT | BOTH
  std::string acquisition_type;          // MRAcquisitionType (0018,0023): 2D | 3D; empty when absent
  std::string sequence_variant;          // SequenceVariant (0018,0021): SP (spoiled), SS (steady state), SK, NONE
  std::string scan_options;              // ScanOptions (0018,0022), e.g. "PFP"; often empty
  int echo_train_length = 0;             // EchoTrainLength (0018,0091); 0 when absent
};

struct DicomFrame {
  std::filesystem::path file;
  std::size_t frame_index = 0;  // within the file
  std::size_t frames_in_file = 1;

  DicomMetadata meta;  // echo_time_s is this frame's (multi-echo aware)
  std::string sop_instance_uid;
  std::string image_type;
  std::string transfer_syntax;  // name, e.g. "JPEG 2000 (Lossless only)"
  std::string transfer_syntax_uid;
  bool transfer_syntax_supported = true;
  bool mosaic = false;  // Siemens MOSAIC: several slices tiled in one frame
  bool has_pixel_data = true;  // false for an image header whose PixelData was stripped
  int echo_number = 0;
  int acquisition_number = 0;
  int temporal_position = 0;
  int instance_number = 0;

  bool has_geometry = false;  // ImagePositionPatient, ImageOrientationPatient and PixelSpacing present
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // ImagePositionPatient: centre of first pixel, LPS
  Eigen::Vector3d row_direction = Eigen::Vector3d::UnitX();     // along a row (column index grows)
  Eigen::Vector3d column_direction = Eigen::Vector3d::UnitY();  // down a column (row index grows)
  double column_spacing_m = kUnknown;  // PixelSpacing[1]: between columns (along rows)
  double row_spacing_m = kUnknown;     // PixelSpacing[0]: between rows (down columns)
  double slice_thickness_m = kUnknown;
  double spacing_between_slices_m = kUnknown;

  unsigned rows = 0, columns = 0;
  unsigned bits_allocated = 0, bits_stored = 0, pixel_representation = 0, samples_per_pixel = 1;
  std::string photometric;
  double rescale_slope = 1.0, rescale_intercept = 0.0;

  Eigen::Vector3d normal() const { return row_direction.cross(column_direction); }
};

// "axial", "coronal", "sagittal", prefixed "oblique " when the normal is more
// than ~8 deg off the nearest patient axis; "no geometry" without IPP/IOP.
std::string orientation_name(const DicomFrame& frame);

// What reading one file gave: its frames, or why it was skipped.
struct DicomFileResult {
  enum class Status { kFrames, kNotDicom, kUnreadable };
  Status status = Status::kNotDicom;
  std::vector<DicomFrame> frames;
  std::string reason;  // for kUnreadable: truncated, corrupt, ...
};

// Reads the header of one file (gzip-compressed files are inflated in memory).
// Never throws for bad content: the result says what was wrong.
DicomFileResult read_dicom_header(const std::filesystem::path& file);

// Where the pixels of one frame go: rows*columns floats, rescale applied.
struct FrameDestination {
  const DicomFrame* frame;
  float* pixels;
};

// Loads a file once and decodes the listed frames of it. Throws mrnav::Error
// (kDataLoss or kUnavailable) naming the file when pixels cannot be read.
void read_dicom_pixels(const std::filesystem::path& file, std::span<const FrameDestination> frames);

}  // namespace mrnav::mri
