#pragma once
// MR DICOM series out: one MR Image Storage file per slice, Explicit VR
// Little Endian, with full patient geometry, fresh UIDs and window tags.
// Floats are stored as 16-bit unsigned with RescaleSlope/Intercept chosen so
// the stored range covers the data. The series is written into a temporary
// folder and renamed into place, so a crash never leaves half a series.
//
// Slices are written in the volume's k order with IPP = origin + k * step.
// A left-handed direction (third axis against row x column) reads back with
// the slices re-ordered along the normal: the same voxels in space.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/volume.hpp"
#include "mri/dicom_frame.hpp"

namespace mrnav::mri {

struct DicomWriteOptions {
  // Description, sequence name, TE/TR/flip/bandwidth/B0, InPlanePhaseEncodingDirection and
  // EchoPulseSequence are written when set, ScanningSequence as set or RM (research mode);
  // empty UIDs are generated (study and frame of reference too).
  DicomMetadata meta;
  std::string patient_name = "MRNAV^PHANTOM";
  std::string patient_id = "MRNAV";
};

struct WrittenSeries {
  std::filesystem::path folder;
  std::vector<std::filesystem::path> files;  // in slice order
  std::string series_uid;
};

WrittenSeries write_dicom_series(const Volume<float>& volume, const std::filesystem::path& folder,
                                 const DicomWriteOptions& options = {});
WrittenSeries write_dicom_series(const Volume<std::uint16_t>& volume, const std::filesystem::path& folder,
                                 const DicomWriteOptions& options = {});

// A dynamic series: frames of equal geometry (2D or 3D) at the given times, one series with
// TemporalPositionIdentifier, NumberOfTemporalPositions and AcquisitionTime (and ContentTime) per
// frame, one 16-bit rescale for all frames. Staged like write_dicom_series.
WrittenSeries write_dicom_time_series(const std::vector<Volume<float>>& frames, const std::vector<double>& times_s,
                                      const std::filesystem::path& folder, const DicomWriteOptions& options = {});

// DS values are at most 16 characters: the most precise text of `value` that fits.
std::string format_decimal_string(double value);

}  // namespace mrnav::mri
