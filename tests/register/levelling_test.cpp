// Ground-level fit of thesis eq. 7.1 and row-median line correction on
// surfaces whose ground and artifacts are known by construction.

#include <gtest/gtest.h>

#include <random>

#include "register/levelling.hpp"

namespace mrnav::reg {
namespace {

// A tilted, bowed ground (every term of eq. 7.1 present) with raised blocks
// on 30 % of the area, a few pits, and 0.1 nm noise; heights in metres.
struct Surface {
  cv::Mat height;
  GroundPolynomial truth;
};

Surface make_surface() {
  Surface s;
  s.truth.alpha = {2e-9, 3e-9, -1e-9, -4e-9, 1.5e-9, 0.5e-9, 2.5e-9, -0.7e-9, 0.3e-9};
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1e-9);
  s.height.create(200, 240, CV_32F);
  for (int r = 0; r < 200; ++r)
    for (int c = 0; c < 240; ++c) {
      const double x = 2.0 * c / 239 - 1, y = 2.0 * r / 199 - 1;
      double z = s.truth(x, y) + noise(rng);
      if ((r / 25) % 2 == 0 && (c / 40) % 3 == 1) z += 20e-9;  // blocks
      if (r > 150 && r < 160 && c > 10 && c < 30) z -= 15e-9;  // a pit
      s.height.at<float>(r, c) = static_cast<float>(z);
    }
  return s;
}

TEST(Levelling, RobustFitRecoversTheGroundUnderStructures) {
  const Surface s = make_surface();
  const GroundPolynomial fit = fit_ground_polynomial(s.height);
  const cv::Mat levelled = subtract_ground(s.height, fit);
  // The ground residual must fall to the noise level (0.1 nm); 0.05 nm of bias
  // is a tenth of the 20 nm structures' leverage a plain least-squares fit shows.
  double worst = 0.0;
  for (int r = 0; r < 200; r += 7)
    for (int c = 0; c < 240; c += 7) {
      const double x = 2.0 * c / 239 - 1, y = 2.0 * r / 199 - 1;
      worst = std::max(worst, std::abs(fit(x, y) - s.truth(x, y)));
    }
  EXPECT_LT(worst, 0.05e-9);
  EXPECT_GT(fit.ground_fraction, 0.6);
  EXPECT_LT(fit.ground_fraction, 0.85);  // blocks (~30 %) and pit excluded
  // A block stands 20 nm above a zero ground after subtraction.
  EXPECT_NEAR(levelled.at<float>(10, 60), 20e-9, 0.5e-9);
  EXPECT_NEAR(levelled.at<float>(30, 60), 0.0, 0.5e-9);

  // The non-robust fit (one iteration) is measurably biased: the test can fail.
  const GroundPolynomial plain = fit_ground_polynomial(s.height, {.max_iterations = 1});
  EXPECT_GT(std::abs(plain(0, 0) - s.truth(0, 0)), 1e-9);
}

TEST(Levelling, RowMediansRemoveLineSteps) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> step(-5e-9, 5e-9);
  cv::Mat clean(64, 80, CV_32F), striped(64, 80, CV_32F);
  for (int r = 0; r < 64; ++r) {
    const double offset = step(rng);
    for (int c = 0; c < 80; ++c) {
      const float z = static_cast<float>(((c / 10) % 2) * 3e-9);  // the same profile on every line
      clean.at<float>(r, c) = z;
      striped.at<float>(r, c) = static_cast<float>(z + offset);
    }
  }
  const cv::Mat fixed = align_row_medians(striped);
  double max_dev = 0;
  for (int r = 0; r < 64; ++r)
    for (int c = 0; c < 80; ++c)
      max_dev = std::max(max_dev, std::abs(static_cast<double>(fixed.at<float>(r, c) - fixed.at<float>(0, c)) -
                                           (clean.at<float>(r, c) - clean.at<float>(0, c))));
  EXPECT_LT(max_dev, 1e-12);  // float rounding of nm values
  double before = 0;
  for (int r = 1; r < 64; ++r) before = std::max(before, std::abs(static_cast<double>(striped.at<float>(r, 0) - striped.at<float>(0, 0))));
  EXPECT_GT(before, 1e-9);
}

}  // namespace
}  // namespace mrnav::reg
