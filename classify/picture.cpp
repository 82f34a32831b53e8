#include "classify/picture.hpp"

#include <opencv2/imgproc.hpp>

#include "classify/color_space.hpp"
#include "core/error.hpp"

namespace mrnav::classify {

VolumeGeometry image_plane_geometry(int width, int height, double pixel_size_m) {
  VolumeGeometry g;
  g.dims = {static_cast<std::size_t>(width), static_cast<std::size_t>(height), 1};
  const double s = pixel_size_m > 0 ? pixel_size_m : 1e-3;
  g.spacing_m = Eigen::Vector3d(s, s, s);
  return g;
}

Picture picture_from_image(const Image2D& image, const std::string& where) {
  const cv::Mat& m = image.pixels;
  if (m.empty() || m.dims != 2) throw Error(ErrorCode::kInvalidInput, where + ": not a readable 2D image");
  const int depth = m.depth();
  if (depth != CV_8U && depth != CV_16U && depth != CV_32F && depth != CV_64F)
    throw Error(ErrorCode::kInvalidInput, where + ": 8-bit, 16-bit or float images only");
  const int channels = m.channels();
  if (channels != 1 && channels != 3 && channels != 4)
    throw Error(ErrorCode::kInvalidInput, where + ": " + std::to_string(channels) + " channels (grey or RGB only)");
  Picture out;
  out.grey = Volume<float>(image_plane_geometry(m.cols, m.rows, image.geometry.pixel_width_m));
  if (channels == 1) {
    const double scale = depth == CV_8U ? 1.0 / 255.0 : depth == CV_16U ? 1.0 / 65535.0 : 1.0;
    cv::Mat view(m.rows, m.cols, CV_32F, out.grey.slice_data(0));  // the volume's slice is row-major x fastest
    m.convertTo(view, CV_32F, scale);
    return out;
  }
  cv::Mat bgr = m;
  if (channels == 4) cv::cvtColor(m, bgr, cv::COLOR_BGRA2BGR);
  try {
    out.rgb = color_image_from_mat(Image2D{bgr, image.geometry}, ChannelOrder::kBgr);
  } catch (const Error& e) {
    throw Error(ErrorCode::kInvalidInput, where + ": " + e.what());
  }
  float* g = out.grey.slice_data(0);
  const float *r = out.rgb->planes[0].slice_data(0), *gr = out.rgb->planes[1].slice_data(0), *b = out.rgb->planes[2].slice_data(0);
  for (std::size_t i = 0, n = out.grey.voxels().size(); i < n; ++i) g[i] = (r[i] + gr[i] + b[i]) / 3.0f;
  return out;
}

}  // namespace mrnav::classify
