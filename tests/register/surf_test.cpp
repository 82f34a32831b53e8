// SURF against the definitions of its paper (Bay et al., CVIU 2008): box
// filters and their weights computed by hand, the 0.9 relative weight of
// Dxy, the scale of a blob, and rotation/contrast behaviour of the descriptor.

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "register/matching.hpp"
#include "register/surf.hpp"

namespace mrnav::reg {
namespace {

cv::Mat image_of(double (*f)(double, double), int size = 41) {
  cv::Mat m(size, size, CV_64F);
  const int c = size / 2;
  for (int r = 0; r < size; ++r)
    for (int x = 0; x < size; ++x) m.at<double>(r, x) = f(x - c, r - c);
  return m;
}

TEST(Surf, BoxFiltersOfSizeNineMatchTheirHandComputedSums) {
  // L = 9, lobe l = 3, area 81. On I = x^2 / 2: the Dxx lobes (5 rows each) sum
  // 5 * (sum_{x=-4..4} x^2 / 2) - 3 * 5 * (sum_{x=-1..1} x^2 / 2) = 150 - 15 = 135.
  const IntegralImage xx(image_of([](double x, double) { return x * x / 2; }));
  const BoxHessian a = box_hessian(xx, 20, 20, 9);
  EXPECT_NEAR(a.dxx, 135.0 / 81.0, 1e-12);
  EXPECT_NEAR(a.dyy, 0.0, 1e-12);  // the Dyy lobes see x^2/2 equally: 1 - 2 + 1 = 0
  EXPECT_NEAR(a.dxy, 0.0, 1e-12);
  // On I = x y (y down): quadrant sums +-36 each, all four adding with the sign of d2/dxdy.
  const IntegralImage xy(image_of([](double x, double y) { return x * y; }));
  const BoxHessian b = box_hessian(xy, 20, 20, 9);
  EXPECT_NEAR(b.dxy, 144.0 / 81.0, 1e-12);
  EXPECT_NEAR(b.dxx, 0.0, 1e-12);
  // Dyy on y^2/2 equals Dxx on x^2/2 (the filters are transposes).
  const IntegralImage yy(image_of([](double, double y) { return y * y / 2; }));
  EXPECT_NEAR(box_hessian(yy, 20, 20, 9).dyy, 135.0 / 81.0, 1e-12);
}

TEST(Surf, RelativeWeightOfDxyIsPointNine) {
  // Bay et al. eq. 4: w = |Lxy(1.2)|_F |Dyy(9)|_F / (|Lyy(1.2)|_F |Dxy(9)|_F) = 0.912 ~ 0.9.
  // Box kernels: Dyy(9) has 2 x 15 entries of 1 and 15 of -2, Dxy(9) 36 entries of +-1.
  const double dyy_f = std::sqrt(2 * 15 * 1.0 + 15 * 4.0), dxy_f = 6.0;
  const double s = 1.2;
  double lyy = 0, lxy = 0;
  for (int y = -20; y <= 20; ++y)
    for (int x = -20; x <= 20; ++x) {
      const double g = std::exp(-(x * x + y * y) / (2 * s * s)) / (2 * M_PI * s * s);
      lyy += std::pow((y * y / (s * s * s * s) - 1 / (s * s)) * g, 2);
      lxy += std::pow(x * y / (s * s * s * s) * g, 2);
    }
  const double w = std::sqrt(lxy) * dyy_f / (std::sqrt(lyy) * dxy_f);
  EXPECT_NEAR(w, 0.912, 0.01);  // the paper's value; the determinant uses 0.9^2 = 0.81
  BoxHessian h{1.0, 2.0, 1.0};
  EXPECT_DOUBLE_EQ(h.determinant(), 2.0 - 0.81);
}

TEST(Surf, BlobsAreFoundAtTheirPositionAndAtAScaleProportionalToTheirSize) {
  // A Gaussian blob of standard deviation sb. With these box filters and sigma =
  // 1.2 L / 9 the response peaks at sigma = 0.72-0.78 sb (measured at the blob
  // centre for sb = 4 and 7: L = 21 and 36); what the paper promises is covariance:
  // the detected scale is proportional to the blob size (10 % spread allowed).
  std::vector<double> ratio;
  for (double sb : {2.5, 4.0, 7.0}) {
    SCOPED_TRACE(sb);
    cv::Mat img(200, 200, CV_8U, cv::Scalar(20));
    for (int r = 0; r < 200; ++r)
      for (int c = 0; c < 200; ++c)
        img.at<std::uint8_t>(r, c) = cv::saturate_cast<std::uint8_t>(20 + 200 * std::exp(-((c - 100.3) * (c - 100.3) + (r - 99.6) * (r - 99.6)) / (2 * sb * sb)));
    const Features f = fast_hessian(img);
    ASSERT_FALSE(f.empty());
    const auto best = std::max_element(f.begin(), f.end(), [](const Feature& a, const Feature& b) { return a.response < b.response; });
    EXPECT_NEAR(best->position_px.x(), 100.3, 0.5);
    EXPECT_NEAR(best->position_px.y(), 99.6, 0.5);
    ratio.push_back(best->scale_px / sb);
  }
  const double mean = (ratio[0] + ratio[1] + ratio[2]) / 3;
  EXPECT_NEAR(mean, 0.75, 0.05);
  for (double r : ratio) EXPECT_NEAR(r, mean, 0.1 * mean);
}

TEST(Surf, DescriptorsMatchAcrossRotationAndContrast) {
  // A smooth random texture: the synthetic scene's rectangles are symmetric, and
  // symmetric structures leave the dominant orientation ambiguous (thesis 5.3.2).
  cv::Mat noise(400, 400, CV_32F), img;
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 1);
  cv::GaussianBlur(noise, noise, cv::Size(), 3.0);
  cv::normalize(noise, noise, 0, 1, cv::NORM_MINMAX);
  noise.convertTo(img, CV_8U, 255);
  const cv::Mat r = cv::getRotationMatrix2D(cv::Point2f(199.5f, 199.5f), 40.0, 1.0);
  cv::Mat moved;
  cv::warpAffine(img, moved, r, img.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  moved.convertTo(moved, CV_8U, 0.6, 30.0);
  for (bool extended : {false, true}) {
    SCOPED_TRACE(extended ? "surf128" : "surf64");
    const auto d = make_surf_descriptor(extended);
    Features a = fast_hessian(img), b = fast_hessian(moved);
    const DescriptorMatrix da = d->compute(img, a), db = d->compute(moved, b);
    ASSERT_EQ(da.cols(), extended ? 128 : 64);
    const auto matches = match_descriptors(db, da, {});
    int correct = 0;
    for (const Match& m : matches) {
      const Eigen::Vector2d p = a[static_cast<std::size_t>(m.target)].position_px;
      const Eigen::Vector2d q(r.at<double>(0, 0) * p.x() + r.at<double>(0, 1) * p.y() + r.at<double>(0, 2),
                              r.at<double>(1, 0) * p.x() + r.at<double>(1, 1) * p.y() + r.at<double>(1, 2));
      correct += (b[static_cast<std::size_t>(m.base)].position_px - q).norm() < 2.0 ? 1 : 0;
    }
    // Rotation (40 deg) and contrast (0.6, +30) invariance: most ratio-test matches are
    // correct (measured 96 % of 560 for SURF-64, 97 % of 500 for SURF-128).
    EXPECT_GT(correct, 200);
    EXPECT_GT(static_cast<double>(correct) / static_cast<double>(matches.size()), 0.9);
  }
}

}  // namespace
}  // namespace mrnav::reg
