#include "classify/color_space.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "classify/picture.hpp"
#include "core/error.hpp"

namespace mrnav::classify {

ColorImage color_image_from_mat(const Image2D& image, ChannelOrder order) {
  const cv::Mat& m = image.pixels;
  if (m.empty()) throw Error(ErrorCode::kInvalidInput, "colour image: empty image");
  if (m.channels() != 3) {
    throw Error(ErrorCode::kInvalidInput, "colour image: expected 3 channels, got " + std::to_string(m.channels()));
  }
  double scale = 1.0;
  switch (m.depth()) {
    case CV_8U: scale = 1.0 / 255.0; break;
    case CV_16U: scale = 1.0 / 65535.0; break;
    case CV_32F: case CV_64F: break;
    default: throw Error(ErrorCode::kInvalidInput, "colour image: expected 8-bit, 16-bit or float channels");
  }
  cv::Mat f;
  m.convertTo(f, CV_32FC3, scale);
  const VolumeGeometry g = image_plane_geometry(f.cols, f.rows, image.geometry.pixel_width_m);
  ColorImage out{{Volume<float>(g), Volume<float>(g), Volume<float>(g)}};
  const int r = order == ChannelOrder::kRgb ? 0 : 2, b = 2 - r;
  for (int y = 0; y < f.rows; ++y) {
    const cv::Vec3f* row = f.ptr<cv::Vec3f>(y);
    for (int x = 0; x < f.cols; ++x) {
      const cv::Vec3f px = row[x];
      for (int c = 0; c < 3; ++c) {
        if (!(px[c] >= 0.0f && px[c] <= 1.0f)) {
          throw Error(ErrorCode::kInvalidInput, "colour image: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                                    ") has a value outside [0, 1] (or NaN)");
        }
      }
      const std::size_t i = static_cast<std::size_t>(x), j = static_cast<std::size_t>(y);
      out.planes[0](i, j, 0) = px[r];
      out.planes[1](i, j, 0) = px[1];
      out.planes[2](i, j, 0) = px[b];
    }
  }
  return out;
}

Image2D color_image_to_bgr8(const ColorImage& rgb) {
  const auto& d = rgb.planes[0].dims();
  const int rows = static_cast<int>(d[1]), cols = static_cast<int>(d[0]);
  cv::Mat channels[3];
  for (int c = 0; c < 3; ++c) {  // OpenCV's order is B, G, R
    const cv::Mat plane(rows, cols, CV_32F, const_cast<float*>(rgb.planes[static_cast<std::size_t>(2 - c)].slice_data(0)));
    plane.convertTo(channels[c], CV_8U, 255.0);  // rounded, saturated
  }
  Image2D out;
  cv::merge(channels, 3, out.pixels);
  out.geometry = {rgb.planes[0].geometry().spacing_m.x(), rgb.planes[0].geometry().spacing_m.y()};
  return out;
}

ColorImage rgb_to_hsv(const ColorImage& rgb) {
  const auto& d = rgb.planes[0].dims();
  if (rgb.planes[1].dims() != d || rgb.planes[2].dims() != d) {
    throw Error(ErrorCode::kInvalidInput, "RGB -> HSV: the planes differ in size");
  }
  if (d[2] != 1) throw Error(ErrorCode::kInvalidInput, "RGB -> HSV: expected a one-slice (2D) image");
  const int rows = static_cast<int>(d[1]), cols = static_cast<int>(d[0]);
  std::vector<cv::Mat> channels;
  for (const auto& p : rgb.planes) channels.emplace_back(rows, cols, CV_32F, const_cast<float*>(p.voxels().data()));
  cv::Mat merged, hsv;
  cv::merge(channels, merged);
  cv::cvtColor(merged, hsv, cv::COLOR_RGB2HSV);
  ColorImage out{{Volume<float>(rgb.planes[0].geometry()), Volume<float>(rgb.planes[0].geometry()),
                  Volume<float>(rgb.planes[0].geometry())}};
  for (int y = 0; y < rows; ++y) {
    const cv::Vec3f* row = hsv.ptr<cv::Vec3f>(y);
    for (int x = 0; x < cols; ++x) {
      const std::size_t i = static_cast<std::size_t>(x), j = static_cast<std::size_t>(y);
      // OpenCV may return exactly 360 for hues just below it: keep [0, 360).
      out.planes[0](i, j, 0) = row[x][0] >= 360.0f ? row[x][0] - 360.0f : row[x][0];
      out.planes[1](i, j, 0) = row[x][1];
      out.planes[2](i, j, 0) = row[x][2];
    }
  }
  return out;
}

}  // namespace mrnav::classify
