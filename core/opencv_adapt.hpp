#pragma once
// The adapter between mrnav's types and OpenCV (STYLE.md: OpenCV types appear
// only in .cpp files and in this header). 2D images are cv::Mat with a small
// geometry record where physical size matters.

#include <filesystem>
#include <opencv2/core.hpp>

#include "core/volume.hpp"

namespace mrnav {

struct ImageGeometry2D {
  double pixel_width_m = 0.0;   // along columns (x); 0 when unknown
  double pixel_height_m = 0.0;  // along rows (y); 0 when unknown
};

struct Image2D {
  cv::Mat pixels;
  ImageGeometry2D geometry;
};

// Slice k of a volume as a CV_32F image (a copy), with its pixel size.
Image2D slice_image(const Volume<float>& volume, std::size_t k);

// cv::imread without the decoders' own complaints on stderr (OpenCV 4.6's "imread_('...'): can't
// read header: ...", "libpng error: Read Error"): the caller says what was wrong in mrnav's words
// (issue 25). stderr is closed to everyone while it decodes. An empty Mat when the file cannot be
// decoded, as imread; never throws.
cv::Mat read_image_file(const std::filesystem::path& path, int imread_flags);

// Maps [low, high] linearly to 0..65535 (clamped) as CV_16U, for PNG output.
cv::Mat window_to_u16(const cv::Mat& image_f32, double low, double high);

}  // namespace mrnav

namespace mrnav {
// Writes slice_0001.png ... as 16-bit greyscale PNGs, the volume's [min, max]
// mapped to 0..65535, into `folder` (staged, renamed into place).
void write_png_slices(const Volume<float>& volume, const std::filesystem::path& folder);
}  // namespace mrnav
