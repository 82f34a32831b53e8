#include "tools/classify_input.hpp"

#include <algorithm>
#include <cctype>
#include <opencv2/imgcodecs.hpp>

#include "classify/picture.hpp"
#include "core/error.hpp"
#include "core/opencv_adapt.hpp"
#include "mri/capsule_localizer.hpp"
#include "register/sem_tiff_reader.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

std::string lower_extension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

// A decoded picture (grey or colour, any depth cv::imread gives) on the image plane.
void fill(ClassifyInput& in, const cv::Mat& pixels) {
  classify::Picture p = classify::picture_from_image(Image2D{pixels, {in.pixel_size_m, in.pixel_size_m}}, in.path.string());
  in.grey = std::move(p.grey);
  in.rgb = std::move(p.rgb);
}

}  // namespace

ClassifyInput read_classify_input(const fs::path& path, double pixel_size_m) {
  ClassifyInput in;
  in.path = path;
  if (!fs::exists(path)) throw Error(ErrorCode::kInvalidInput, path.string() + ": no such file or folder");
  const std::string ext = lower_extension(path);
  if (fs::is_directory(path) || ext == ".nrrd" || ext == ".dcm") {
    in.grey = mri::read_localize_input(path);
    in.volume = true;
    if (pixel_size_m > 0) throw Error(ErrorCode::kInvalidInput, path.string() + ": --pixel-size-m is for 2D images; a volume has its voxel size");
    return in;
  }
  if (ext == ".tif" || ext == ".tiff") {
    // SEM TIFFs: the pixel size from the vendor tag and the data bar cropped; colour TIFFs go to OpenCV.
    try {
      const reg::Scan scan = reg::read_sem_tiff(path);
      in.pixel_size_m = pixel_size_m > 0 ? pixel_size_m : scan.image.geometry.pixel_width_m;
      cv::Mat pixels = scan.image.pixels;
      // A Zeiss data bar inside the frame: its frame lines would be objects (long and thin: "tubes").
      if (scan.cropped_rows == 0 && reg::sem_metadata(reg::read_tiff_directory(path), pixels.cols).vendor == reg::SemVendor::kZeiss)
        pixels = pixels.rowRange(0, reg::rows_above_in_frame_data_bar(pixels));
      fill(in, pixels);
      return in;
    } catch (const Error&) {
      // not a grey TIFF the SEM reader takes: read it as a picture below
    }
  }
  in.pixel_size_m = pixel_size_m;
  fill(in, read_image_file(path, cv::IMREAD_UNCHANGED));
  return in;
}

}  // namespace mrnav::tools
