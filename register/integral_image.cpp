#include "register/integral_image.hpp"

#include <algorithm>

namespace mrnav::reg {

IntegralImage::IntegralImage(const cv::Mat& image) : rows_(image.rows), cols_(image.cols) {
  cv::Mat f;
  image.convertTo(f, CV_64F);
  sum_.assign(static_cast<std::size_t>(rows_ + 1) * static_cast<std::size_t>(cols_ + 1), 0.0);
  const auto stride = static_cast<std::size_t>(cols_ + 1);
  for (int r = 0; r < rows_; ++r) {
    double row_sum = 0;
    const double* p = f.ptr<double>(r);
    for (int c = 0; c < cols_; ++c) {
      row_sum += p[c];
      sum_[static_cast<std::size_t>(r + 1) * stride + static_cast<std::size_t>(c + 1)] =
          sum_[static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(c + 1)] + row_sum;
    }
  }
}

double IntegralImage::box(int row, int col, int height, int width) const {
  const int r0 = std::clamp(row, 0, rows_), r1 = std::clamp(row + height, 0, rows_);
  const int c0 = std::clamp(col, 0, cols_), c1 = std::clamp(col + width, 0, cols_);
  if (r1 <= r0 || c1 <= c0) return 0.0;
  const auto stride = static_cast<std::size_t>(cols_ + 1);
  auto at = [&](int r, int c) { return sum_[static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(c)]; };
  return at(r1, c1) - at(r0, c1) - at(r1, c0) + at(r0, c0);
}

double IntegralImage::haar_x(int row, int col, int size) const {
  const int h = size / 2;
  return box(row - h, col, size, h) - box(row - h, col - h, size, h);
}

double IntegralImage::haar_y(int row, int col, int size) const {
  const int h = size / 2;
  return box(row, col - h, h, size) - box(row - h, col - h, h, size);
}

}  // namespace mrnav::reg
