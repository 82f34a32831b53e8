#include "register/fusion.hpp"

#include <opencv2/imgproc.hpp>

namespace mrnav::reg {
namespace {

cv::Mat to_u8(const cv::Mat& f32) {
  cv::Mat out;
  f32.convertTo(out, CV_8U, 255.0);
  return out;
}

}  // namespace

cv::Mat warp_to_base(const cv::Mat& target, const Eigen::Matrix3d& T, cv::Size base_size, cv::Mat* coverage) {
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = T(r, c);
  cv::Mat out;
  cv::warpPerspective(target, out, m, base_size, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0.0);
  if (coverage != nullptr) {
    const cv::Mat ones(target.size(), CV_8U, cv::Scalar(255));
    cv::warpPerspective(ones, *coverage, m, base_size, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  }
  return out;
}

cv::Mat colour_fusion(const cv::Mat& base, const cv::Mat& warped, const cv::Mat& coverage) {
  const cv::Mat zero = cv::Mat::zeros(base.size(), CV_8U);
  cv::Mat green = to_u8(warped);
  green.setTo(0, coverage == 0);
  cv::Mat out;
  cv::merge(std::vector<cv::Mat>{zero, green, to_u8(base)}, out);  // B, G, R
  return out;
}

cv::Mat pyramid_fusion(const cv::Mat& base, const cv::Mat& warped, const cv::Mat& coverage, int levels) {
  cv::Mat target = base.clone();
  warped.copyTo(target, coverage);  // outside the coverage both pyramids see the base: no seam
  std::vector<cv::Mat> ga{base}, gb{target};
  for (int k = 1; k < levels && ga.back().cols >= 16 && ga.back().rows >= 16; ++k) {
    cv::Mat a, b;
    cv::pyrDown(ga.back(), a);
    cv::pyrDown(gb.back(), b);
    ga.push_back(a);
    gb.push_back(b);
  }
  cv::Mat fused = 0.5 * (ga.back() + gb.back());
  for (int k = static_cast<int>(ga.size()) - 2; k >= 0; --k) {
    const auto K = static_cast<std::size_t>(k);
    cv::Mat up_a, up_b, up_f;
    cv::pyrUp(ga[K + 1], up_a, ga[K].size());
    cv::pyrUp(gb[K + 1], up_b, gb[K].size());
    cv::pyrUp(fused, up_f, ga[K].size());
    const cv::Mat la = ga[K] - up_a, lb = gb[K] - up_b;
    cv::Mat pick = cv::abs(la) >= cv::abs(lb);
    cv::Mat l = lb.clone();
    la.copyTo(l, pick);
    fused = up_f + l;
  }
  cv::Mat out;
  fused.convertTo(out, CV_8U, 255.0);  // saturating
  return out;
}

cv::Mat checkerboard(const cv::Mat& base, const cv::Mat& warped, const cv::Mat& coverage, int tile_px) {
  cv::Mat out = to_u8(base);
  const cv::Mat w = to_u8(warped);
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.cols; ++c)
      if (((r / tile_px + c / tile_px) % 2 == 1) && coverage.at<std::uint8_t>(r, c)) out.at<std::uint8_t>(r, c) = w.at<std::uint8_t>(r, c);
  return out;
}

}  // namespace mrnav::reg
