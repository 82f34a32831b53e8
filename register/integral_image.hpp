#pragma once
// Integral image (summed-area table): the sum over any axis-aligned box in
// four lookups, the basis of SURF's box filters and Haar wavelets (thesis 5.1.3).

#include <vector>

#include "core/opencv_adapt.hpp"

namespace mrnav::reg {

class IntegralImage {
 public:
  // image: one channel, any depth; values taken as they are.
  explicit IntegralImage(const cv::Mat& image);
  int rows() const { return rows_; }
  int cols() const { return cols_; }
  // Sum of the pixels in rows [row, row + height) and columns [col, col + width),
  // clipped to the image (pixels outside count as 0).
  double box(int row, int col, int height, int width) const;
  // Haar wavelet responses of side `size` centred at (row, col): right half minus
  // left half (x), bottom half minus top half (y), y pointing down.
  double haar_x(int row, int col, int size) const;
  double haar_y(int row, int col, int size) const;

 private:
  int rows_ = 0, cols_ = 0;
  std::vector<double> sum_;  // (rows + 1) x (cols + 1), sum_[(r) * (cols + 1) + c] = sum of [0, r) x [0, c)
};

}  // namespace mrnav::reg
