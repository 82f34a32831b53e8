#pragma once
// The inputs of `mrnav classify`: still images (PNG, JPEG, BMP, PGM/PPM,
// TIFF; SEM TIFFs with their pixel size from the vendor tag and the data bar
// cropped) and MR volumes (NRRD, DICOM series) for capsule-mri.

#include <filesystem>
#include <optional>
#include <string>

#include "classify/color_image.hpp"
#include "core/volume.hpp"

namespace mrnav::tools {

struct ClassifyInput {
  std::filesystem::path path;
  Volume<float> grey;                      // one slice for a 2D image; spacing = pixel size (1 mm when unknown)
  std::optional<classify::ColorImage> rgb; // planes in [0, 1] for a colour image
  double pixel_size_m = 0.0;               // 0: unknown (2D); the voxel size is in `grey` for volumes
  bool volume = false;                     // an MR volume, not a 2D image
};

// `pixel_size_m` > 0 overrides what the file says. Throws mrnav::Error(kInvalidInput)
// naming the path for an unreadable or unknown file.
ClassifyInput read_classify_input(const std::filesystem::path& path, double pixel_size_m = 0.0);

}  // namespace mrnav::tools
