#pragma once
// How `mrnav dicom info` shows series: a table for people, JSON for scripts.

#include <nlohmann/json.hpp>
#include <ostream>

#include "mri/dicom_series.hpp"

namespace mrnav::tools {

// One object: series_uid, label, dims, spacing_mm, origin_mm, direction
// (3x3 row-major, columns = voxel axes), problems, notes, files, ...
nlohmann::json series_json(const mri::DicomSeries& series);

void print_series_table(const mri::DicomScan& scan, std::ostream& out);

}  // namespace mrnav::tools
