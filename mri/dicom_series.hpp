#pragma once
// MR DICOM series in: files (or folders, recursively) -> series -> Volume<float>
// with physical geometry. Frames are grouped by SeriesInstanceUID, then split
// by image type, echo, orientation (on request) and acquisition/time point
// where those repeat slice positions. A series whose frames do not make one
// regular volume is refused: `problems` says why, naming files and positions,
// and read_volume() throws instead of building a wrong volume.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/volume.hpp"
#include "mri/dicom_frame.hpp"

namespace mrnav::mri {

struct DicomReadOptions {
  // Missing slices or uneven gaps: resample onto a regular grid (linear
  // interpolation along the slice normal) instead of refusing the series.
  bool allow_gaps = false;
  // Several orientations in one series (tri-plane localizers, radial
  // series): one series per orientation instead of refusing it.
  bool split_orientations = false;
  // Threads for header and pixel passes; 0 = all hardware threads.
  unsigned threads = 0;
};

struct DicomSeries {
  std::string uid;    // SeriesInstanceUID
  std::string label;  // uid plus what split this part off ("echo 2, TE 40 ms"), empty if nothing
  DicomMetadata meta;
  std::vector<DicomFrame> frames;        // sorted along the slice normal when the geometry allows
  std::vector<double> positions_m;       // of frames along the slice normal (same order)
  VolumeGeometry geometry;               // the grid read_volume() fills
  std::vector<std::string> problems;     // why the series is refused; empty when it is readable
  std::vector<std::string> notes;        // what a user should know (resampled, spacing source, ...)
  std::size_t file_count = 0;
  bool resampled = false;  // --allow-gaps: grid slices are interpolated between the frames

  bool readable() const { return problems.empty(); }
  std::string name() const { return label.empty() ? uid : uid + " [" + label + "]"; }
};

struct DicomScan {
  std::vector<DicomSeries> series;
  std::size_t files_seen = 0;
  std::size_t non_dicom_files = 0;   // ignored (and counted)
  std::vector<std::string> skipped;  // "FILE: reason" for truncated or corrupt DICOM files
};

// Scans files and folders (recursively). Throws mrnav::Error(kNotFound) for a
// path that does not exist; bad files are skipped or make series refused.
DicomScan scan_dicom(std::span<const std::filesystem::path> inputs, const DicomReadOptions& options = {});
DicomScan scan_dicom(const std::filesystem::path& input, const DicomReadOptions& options = {});

// Reads the voxels of a readable series (rescale applied). Throws
// mrnav::Error naming the series and its problems when it is not readable.
Volume<float> read_volume(const DicomSeries& series, const DicomReadOptions& options = {});

// The one readable series of a scan of `path` (with `series_uid`: the one of that UID, or of that
// name, "UID [label]"), or an error naming what was found.
const DicomSeries& single_series(const DicomScan& scan, const std::filesystem::path& path, const std::string& series_uid = {});

// Convenience: the one readable series under `path`, or an error naming what was found.
Volume<float> read_single_volume(const std::filesystem::path& path, const DicomReadOptions& options = {});

}  // namespace mrnav::mri
