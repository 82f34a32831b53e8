#pragma once
// AFM height levelling before registration (thesis 7.1.2): the order-2
// polynomial ground level of eq. 7.1 fitted robustly on the ground and
// subtracted, and line artifacts removed by aligning row medians.

#include <array>
#include "core/opencv_adapt.hpp"

namespace mrnav::reg {

struct GroundFitOptions {
  int max_iterations = 10;
  // Pixels with |residual| > inlier_sigmas * (1.4826 * MAD) are not ground.
  double inlier_sigmas = 2.5;
  // At most this many pixels enter the fit (a regular subsample beyond that).
  int max_samples = 65536;
};

// P(x, y) = sum_{i,j=0..2} alpha_ij x^i y^j over normalised coordinates
// x = 2 c / (cols - 1) - 1, y = 2 r / (rows - 1) - 1 (both in [-1, 1]).
struct GroundPolynomial {
  std::array<double, 9> alpha{};  // alpha[3 * i + j] multiplies x^i y^j
  double ground_fraction = 0.0;   // share of pixels taken as ground in the final fit
  int iterations = 0;
  double operator()(double x, double y) const;
};

// Fits eq. 7.1 by iteratively reweighted least squares: the first fit uses
// every pixel, each next one only the pixels within the MAD band of the last
// residuals (ground: neither the structures on it nor the pits in it).
GroundPolynomial fit_ground_polynomial(const cv::Mat& height_f32, const GroundFitOptions& options = {});
// height - P, as CV_32F.
cv::Mat subtract_ground(const cv::Mat& height_f32, const GroundPolynomial& ground);

// Line-artifact correction: each row shifted so that its median equals the
// median of all rows' medians (a height step between scan lines is removed,
// the overall level kept).
cv::Mat align_row_medians(const cv::Mat& height_f32);

}  // namespace mrnav::reg
