#include "tools/classify_input.hpp"

#include <algorithm>
#include <cctype>
#include <opencv2/imgcodecs.hpp>

#include "classify/labelled_image.hpp"
#include "core/error.hpp"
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

Volume<float> plane(int width, int height, double pixel_size_m) {
  return Volume<float>(classify::image_plane_geometry(width, height, pixel_size_m));
}

// A CV_32F grey image (any value range) into a one-slice volume.
void fill_grey(ClassifyInput& in, const cv::Mat& f32) {
  in.grey = plane(f32.cols, f32.rows, in.pixel_size_m);
  for (int y = 0; y < f32.rows; ++y)
    for (int x = 0; x < f32.cols; ++x) in.grey(static_cast<std::size_t>(x), static_cast<std::size_t>(y), 0) = f32.at<float>(y, x);
}

void read_picture(ClassifyInput& in) {
  const cv::Mat m = cv::imread(in.path.string(), cv::IMREAD_UNCHANGED);
  if (m.empty() || m.dims != 2) throw Error(ErrorCode::kInvalidInput, in.path.string() + ": not a readable image");
  const double full = m.depth() == CV_16U ? 65535.0 : m.depth() == CV_8U ? 255.0 : 1.0;
  cv::Mat f;
  m.convertTo(f, CV_32F, 1.0 / full);
  if (f.channels() == 1) {
    fill_grey(in, f);
    return;
  }
  if (f.channels() != 3 && f.channels() != 4)
    throw Error(ErrorCode::kInvalidInput, in.path.string() + ": " + std::to_string(f.channels()) + " channels (grey or RGB only)");
  in.grey = plane(f.cols, f.rows, in.pixel_size_m);
  classify::ColorImage rgb;
  for (auto& p : rgb.planes) p = Volume<float>(in.grey.geometry());
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) {
      const float* px = f.ptr<float>(y) + x * f.channels();
      const auto xi = static_cast<std::size_t>(x), yi = static_cast<std::size_t>(y);
      for (int c = 0; c < 3; ++c) rgb.planes[static_cast<std::size_t>(c)](xi, yi, 0) = px[2 - c];  // BGR
      in.grey(xi, yi, 0) = (px[0] + px[1] + px[2]) / 3.0f;  // as classify/labelled_image reads colour
    }
  in.rgb = std::move(rgb);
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
      fill_grey(in, pixels);
      return in;
    } catch (const Error&) {
      // not a grey TIFF the SEM reader takes: read it as a picture below
    }
  }
  in.pixel_size_m = pixel_size_m;
  read_picture(in);
  return in;
}

}  // namespace mrnav::tools
