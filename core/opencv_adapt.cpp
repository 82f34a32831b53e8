#include "core/opencv_adapt.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <opencv2/imgcodecs.hpp>

#include "core/error.hpp"
#include "core/staged_output.hpp"

namespace mrnav {

Image2D slice_image(const Volume<float>& volume, std::size_t k) {
  const auto& g = volume.geometry();
  const cv::Mat view(static_cast<int>(g.dims[1]), static_cast<int>(g.dims[0]), CV_32F,
                     const_cast<float*>(volume.slice_data(k)));
  return Image2D{view.clone(), ImageGeometry2D{g.spacing_m[0], g.spacing_m[1]}};
}

cv::Mat window_to_u16(const cv::Mat& image_f32, double low, double high) {
  const double span = high > low ? high - low : 1.0;
  cv::Mat out;
  image_f32.convertTo(out, CV_16U, 65535.0 / span, -low * 65535.0 / span);  // saturating
  return out;
}

void write_png_slices(const Volume<float>& volume, const std::filesystem::path& folder) {
  const auto& v = volume.voxels();
  if (v.empty()) throw Error(ErrorCode::kInvalidInput, folder.string() + ": cannot write an empty volume");
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  StagedPath staged(folder, StagedPath::Kind::kDirectory);
  for (std::size_t k = 0; k < volume.dims()[2]; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "slice_%04zu.png", k + 1);
    const cv::Mat png = window_to_u16(slice_image(volume, k).pixels, *lo, *hi);
    bool ok = false;
    try {
      ok = cv::imwrite((staged.staging() / name).string(), png);
    } catch (const cv::Exception& e) {
      throw Error(ErrorCode::kInvalidInput, (folder / name).string() + ": cannot write PNG (" + e.what() + ")");
    }
    if (!ok) throw Error(ErrorCode::kInvalidInput, (folder / name).string() + ": cannot write PNG");
  }
  staged.commit();
}

namespace {

// stderr pointed at /dev/null while any thread decodes (the decoders write to it themselves:
// OpenCV to std::cerr, libpng and libtiff with fprintf); the first to enter redirects, the last
// to leave restores, so threads decoding at once cannot leave it closed.
class QuietStderr {
 public:
  QuietStderr() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (users_++ > 0) return;
    std::fflush(stderr);
    saved_ = ::dup(STDERR_FILENO);
    const int sink = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved_ >= 0 && sink >= 0) ::dup2(sink, STDERR_FILENO);
    if (sink >= 0) ::close(sink);
  }
  ~QuietStderr() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (--users_ > 0) return;
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, STDERR_FILENO);
      ::close(saved_);
    }
    saved_ = -1;
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  static inline std::mutex mutex_;
  static inline int users_ = 0;
  static inline int saved_ = -1;
};

}  // namespace

cv::Mat read_image_file(const std::filesystem::path& path, int imread_flags) {
  const QuietStderr quiet;
  try {
    return cv::imread(path.string(), imread_flags);
  } catch (const cv::Exception&) {  // a size over OpenCV's own limits: unreadable, like a bad header
    return cv::Mat();
  }
}

}  // namespace mrnav
