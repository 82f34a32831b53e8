// IBR and salient regions against their defining properties: the IBR region of
// an intensity extremum is bounded where the intensity changes suddenly; the
// salient region of a textured disc is the disc (the entropy peaks at its radius);
// both are covariant with rotation and scale and invariant to intensity scaling.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>
#include <random>

#include "register/detectors.hpp"
#include "register/repeatability.hpp"
#include "register/synthetic.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::reg {
namespace {

cv::Mat scene_u8(int size = 400) {
  SceneOptions o;
  o.width_px = o.height_px = size;
  o.objects_per_side = 8;
  cv::Mat f = render_scene(o), u8;
  f.convertTo(u8, CV_8U, 100.0, 128.0);
  // Mild texture so that object interiors are not flat plateaus (real scans never are).
  cv::Mat noise(u8.size(), CV_32F);
  cv::randn(noise, 0, 3);
  cv::GaussianBlur(noise, noise, cv::Size(), 2.0);
  cv::Mat sum;
  u8.convertTo(sum, CV_32F);
  sum += noise;
  sum.convertTo(u8, CV_8U);
  return u8;
}

// 300 features on 400 x 400 px (1900 per megapixel, the thesis' working range): denser
// sets make even random regions overlap by chance.
DetectorOptions sparse() {
  DetectorOptions o;
  o.max_features = 300;
  return o;
}

// Rotation by angle and scaling by s about the centre; T maps the result's pixels back.
cv::Mat transformed(const cv::Mat& img, double angle_deg, double s, Eigen::Matrix3d& T_base_target) {
  const cv::Point2f c((img.cols - 1) / 2.0f, (img.rows - 1) / 2.0f);
  const cv::Mat r = cv::getRotationMatrix2D(c, angle_deg, s);
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r.at<double>(i, j);
  T_base_target = m.inverse();
  cv::Mat out;
  cv::warpAffine(img, out, r, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

double rotated_repeatability(const std::string& name, double angle_deg, double s) {
  const cv::Mat base = scene_u8();
  Eigen::Matrix3d T;
  const cv::Mat target = transformed(base, angle_deg, s, T);
  const auto det = make_detector(name, sparse());
  const Features fb = det->detect(base), ft = det->detect(target);
  EXPECT_GT(fb.size(), 20u) << name;
  const ImageSize size{base.cols, base.rows};
  const double r = repeatability(fb, ft, T, size, size).repeatability;
  std::cout << name << " rotation " << angle_deg << " deg, scale " << s << ": " << fb.size() << "/" << ft.size() << " features, repeatability " << r << "\n";
  return r;
}

double intensity_repeatability(const std::string& name) {
  const cv::Mat base = scene_u8();
  cv::Mat dim;
  base.convertTo(dim, CV_8U, 0.5, 40);  // contrast halved, offset added
  const auto det = make_detector(name, sparse());
  const Features fb = det->detect(base), ft = det->detect(dim);
  const ImageSize size{base.cols, base.rows};
  const double r = repeatability(fb, ft, Eigen::Matrix3d::Identity(), size, size).repeatability;
  std::cout << name << " intensity x0.5 + 40: repeatability " << r << "\n";
  return r;
}

TEST(IbrDetector, RegionOfAnExtremumIsBoundedByTheIntensityStep) {
  // A dome peaking at the centre of an ellipse (semi-axes 36 and 18 px, rotated 30
  // deg) that drops in one step to the background at the ellipse's border.
  const int n = 200;
  const double a = 36, b = 18, phi = 30 * M_PI / 180;
  Eigen::Matrix2d rot;
  rot << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
  const Eigen::Matrix2d shape = rot * Eigen::Vector2d(a * a, b * b).asDiagonal() * rot.transpose();
  const Eigen::Matrix2d inv = shape.inverse();
  const Eigen::Vector2d c(97.3, 104.6);
  cv::Mat img(n, n, CV_8U);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const Eigen::Vector2d d = Eigen::Vector2d(x, y) - c;
      const double q = d.dot(inv * d);
      img.at<uchar>(y, x) = static_cast<uchar>(q <= 1 ? 200 - 40 * q : 60);
    }
  const Features f = make_detector("ibr")->detect(img);
  ASSERT_FALSE(f.empty());
  const auto best = std::min_element(f.begin(), f.end(), [&](const Feature& u, const Feature& v) {
    return (u.position_px - c).norm() < (v.position_px - c).norm();
  });
  EXPECT_LT((best->position_px - c).norm(), 2.0);
  // A filled ellipse's second moment is shape / 4; the region's should be that within a
  // 15 % overlap error (the polygon through 32 border points on the pixel grid).
  EXPECT_LT(ellipse_overlap_error(c, shape, best->position_px, best->shape * 4.0), 0.15);
  EXPECT_FALSE(best->has_orientation());
}

TEST(IbrDetector, BlobOfFineDotsIsFoundAtACoarserScale) {
  // A disc of radius 36 px made of 3 px dots on a 7 px grid, brighter towards the centre, on a
  // flat background. At the finest scale every dot is an extremum whose rays stop at its own
  // edge; in scale space the cluster is one blob, an extremum of the image smoothed at sigma
  // 3-6, and its rays stop at the cluster's edge. (Measured: overlap error 0.025; 0.59 with
  // the finest scale alone.)
  const int n = 240;
  const double radius = 36;
  const Eigen::Vector2d c(120.0, 120.0);
  cv::Mat img(n, n, CV_8U, cv::Scalar(60));
  for (int gy = -42; gy <= 42; gy += 7)
    for (int gx = -42; gx <= 42; gx += 7) {
      const double r = std::hypot(gx, gy);
      if (r > radius - 1.5) continue;
      cv::circle(img, cv::Point(static_cast<int>(c.x()) + gx, static_cast<int>(c.y()) + gy), 1,
                 cv::Scalar(230 - 60 * r / radius), cv::FILLED);
    }
  const Features f = make_detector("ibr")->detect(img);
  double best = 1.0;
  const Eigen::Matrix2d disc = radius * radius * Eigen::Matrix2d::Identity();
  for (const Feature& r : f)
    if ((r.position_px - c).norm() < 6.0) best = std::min(best, ellipse_overlap_error(c, disc, r.position_px, r.shape * 4.0));
  std::cout << "dotted blob: " << f.size() << " regions, best overlap error with the disc " << best << "\n";
  // 30 %: the border lies in the smoothed ramp of the cluster's edge, within a few px of radius.
  EXPECT_LT(best, 0.3);
}

TEST(SalientDetector, TexturedDiscIsFoundAtItsRadius) {
  // Uniform noise inside two discs (radii 10 and 20 px) on a flat background: the
  // entropy of the disc around each centre grows until the disc's border and falls after.
  cv::Mat img(240, 320, CV_8U, cv::Scalar(90));  // min side / 8 = 30 px: the largest radius searched
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> grey(0, 255);
  const std::vector<std::pair<Eigen::Vector2d, double>> discs = {{{80, 120}, 10.0}, {{200, 120}, 20.0}};
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      for (const auto& [c, r] : discs)
        if ((Eigen::Vector2d(x, y) - c).norm() <= r) img.at<uchar>(y, x) = static_cast<uchar>(grey(rng));
  const Features f = make_detector("salient")->detect(img);
  for (const auto& [c, r] : discs) {
    const auto hit = std::find_if(f.begin(), f.end(), [&](const Feature& x) { return (x.position_px - c).norm() <= 3.0; });
    ASSERT_NE(hit, f.end()) << "no salient region at the disc of radius " << r;
    // The scale unit is half the disc radius; within 2 px of radius (grid of integer radii,
    // the border ring half inside).
    EXPECT_NEAR(2.0 * hit->scale_px, r, 2.0);
  }
}

// The thesis (7.3.1) finds both detectors the least repeatable of its eight; the
// bounds are set about 0.15 below the figures measured here (printed; IBR 0.79, 0.71,
// 0.87; salient 0.53, 0.48, 0.66), above the random detector's 0.17 on this scene.
// Salient regions lose most to intensity scaling: halving the contrast of an 8-bit
// image merges grey levels, which moves histogram counts across the 16 bins.
TEST(IbrDetector, CovariantWithRotationAndScaleAndInvariantToIntensityScaling) {
  MRNAV_SKIP_UNDER_ASAN("IBR on rotated and scaled copies runs 22 s; the IBR unit tests above cover the code");
  EXPECT_GT(rotated_repeatability("ibr", 30, 1.0), 0.6);
  EXPECT_GT(rotated_repeatability("ibr", 20, 1.3), 0.5);
  EXPECT_GT(intensity_repeatability("ibr"), 0.7);
}

TEST(SalientDetector, CovariantWithRotationAndScaleAndInvariantToIntensityScaling) {
  EXPECT_GT(rotated_repeatability("salient", 30, 1.0), 0.38);
  EXPECT_GT(rotated_repeatability("salient", 20, 1.3), 0.33);
  EXPECT_GT(intensity_repeatability("salient"), 0.5);
  EXPECT_LT(rotated_repeatability("random", 30, 1.0), 0.3);
}

}  // namespace
}  // namespace mrnav::reg
