#pragma once
// SEM TIFFs with the pixel size from the vendor's private tag, and the
// instrument's data bar cropped off:
//   FEI/Thermo  34682 (34680 on older systems): INI text, [Scan] PixelWidth/PixelHeight in m,
//               [Image] ResolutionY = image rows above the data bar;
//   Zeiss       34118 (CZ_SEM): "AP_WIDTH" -> "Width = 5.965 um" over the stored width;
//               "DP_IMAGE_STORE" -> "Store resolution = W * H" gives the rows above a data bar;
//   Tescan      50431: blocks {uint32 size; uint16 type; text}, MAIN (type 2) PixelSizeX/Y in m.

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "register/scan.hpp"
#include "register/tiff_tags.hpp"

namespace mrnav::reg {

enum class SemVendor { kNone, kFei, kZeiss, kTescan };

struct SemMetadata {
  SemVendor vendor = SemVendor::kNone;
  double pixel_width_m = 0.0;  // 0: the tag did not say
  double pixel_height_m = 0.0;
  int image_rows = 0;          // rows above the data bar; 0: no bar known
};

// The metadata of a TIFF's vendor tag (vendor kNone when there is none).
// `columns` is the stored image width (Zeiss sizes are per stored frame).
SemMetadata sem_metadata(const TiffDirectory& tags, int columns);

// Reads the image (8/16-bit grey or palette, as grey CV_32F), crops the data
// bar and sets the pixel size from the vendor tag. Throws mrnav::Error naming
// the path for unreadable or truncated files.
Scan read_sem_tiff(const std::filesystem::path& path);

// Zeiss may store the data bar inside the frame (store resolution = image
// size, so read_sem_tiff keeps it): its white background starts at the first
// row of the lower quarter that is >= 80 % white (>= 250 of 8-bit values).
// The rows above it, or image.rows when there is no such row. CV_32F input.
int rows_above_in_frame_data_bar(const cv::Mat& image);

}  // namespace mrnav::reg
