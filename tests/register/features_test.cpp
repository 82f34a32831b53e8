// Detectors, orientation assignment, descriptors, matching and prior windows
// on images whose geometry is known by construction.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "register/descriptors.hpp"
#include "register/detectors.hpp"
#include "register/fusion.hpp"
#include "register/matching.hpp"
#include "register/patch_sampler.hpp"
#include "register/prior_window.hpp"
#include "register/synthetic.hpp"

namespace mrnav::reg {
namespace {

cv::Mat scene_u8(int size = 400) {
  SceneOptions o;
  o.width_px = o.height_px = size;
  o.objects_per_side = 10;
  cv::Mat f = render_scene(o), u8;
  f.convertTo(u8, CV_8U, 127.0, 128.0);
  return u8;
}

// The scene rotated by angle and scaled by s about the centre: p' = M p.
cv::Mat transformed(const cv::Mat& img, double angle_rad, double s, Eigen::Matrix<double, 2, 3>& m) {
  const cv::Point2f c((img.cols - 1) / 2.0f, (img.rows - 1) / 2.0f);
  // OpenCV's angle is counter-clockwise on the screen (y up); ours is atan2 with y down.
  const cv::Mat r = cv::getRotationMatrix2D(c, -angle_rad * 180.0 / M_PI, s);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = r.at<double>(i, j);
  cv::Mat out;
  cv::warpAffine(img, out, r, img.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  return out;
}

struct Pairing {
  std::vector<double> angle_diff, scale_ratio;
};

// For each feature of `a`, the features of `b` at its image (within 1.5 px, similar
// scale); of several (one per orientation peak) the one closest in orientation.
Pairing pair_features(const Features& a, const Features& b, const Eigen::Matrix<double, 2, 3>& m, double s, double angle) {
  Pairing p;
  for (const auto& fa : a) {
    const Eigen::Vector2d q = m.leftCols<2>() * fa.position_px + m.col(2);
    double best_ratio = 0, best_diff = 10;
    for (const auto& fb : b) {
      if ((fb.position_px - q).norm() > 1.5) continue;
      const double ratio = fb.scale_px / fa.scale_px;
      if (std::abs(std::log(ratio / s)) > 0.3) continue;
      const double diff = wrap_angle(fb.orientation_rad - fa.orientation_rad);
      if (best_ratio == 0 || std::abs(wrap_angle(diff - angle)) < std::abs(wrap_angle(best_diff - angle))) {
        best_ratio = ratio;
        best_diff = diff;
      }
    }
    if (best_ratio == 0) continue;
    p.scale_ratio.push_back(best_ratio);
    p.angle_diff.push_back(best_diff);
  }
  return p;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double fraction_within(const std::vector<double>& v, double centre, double tol) {
  return static_cast<double>(std::count_if(v.begin(), v.end(), [&](double x) { return std::abs(wrap_angle(x - centre)) < tol; })) /
         static_cast<double>(v.size());
}

TEST(Detectors, EveryDetectorReturnsConsistentOrientedEllipses) {
  const cv::Mat img = scene_u8();
  for (const auto& name : detector_names()) {
    SCOPED_TRACE(name);
    const auto d = make_detector(name);
    EXPECT_EQ(d->name(), name);
    const Features f = d->detect(img);
    ASSERT_GT(f.size(), 50u);
    for (const auto& x : f) {
      ASSERT_NEAR(std::sqrt(std::sqrt(x.shape.determinant())), x.scale_px, 1e-6 * x.scale_px);
      ASSERT_GE(x.position_px.x(), -1.0);
      ASSERT_LE(x.position_px.x(), img.cols);
    }
  }
  std::vector<std::unique_ptr<Detector>> both;
  both.push_back(make_detector("sift"));
  both.push_back(make_detector("mser"));
  const Features u = detect_union(both, img);
  EXPECT_EQ(u.size(), both[0]->detect(img).size() + both[1]->detect(img).size());  // eq. 5.15
  EXPECT_TRUE(std::any_of(u.begin(), u.end(), [](const Feature& x) { return x.detector == 1; }));
  EXPECT_THROW(make_detector("no-such-detector"), Error);
}

TEST(Detectors, MserEllipseIsTheRegionsSecondMoment) {
  cv::Mat img(200, 200, CV_8U, cv::Scalar(30));
  cv::ellipse(img, cv::Point(100, 100), cv::Size(40, 20), 30.0, 0, 360, cv::Scalar(220), cv::FILLED);
  const Features f = make_detector("mser")->detect(img);
  ASSERT_FALSE(f.empty());
  const auto it = std::max_element(f.begin(), f.end(), [](const Feature& a, const Feature& b) { return a.response < b.response; });
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(it->shape);
  // A filled ellipse with semi-axes a, b has second moments a^2/4 and b^2/4 (400 and 100 px^2);
  // the pixel raster shifts them by a few per cent.
  EXPECT_NEAR(es.eigenvalues()(1), 400.0, 25.0);
  EXPECT_NEAR(es.eigenvalues()(0), 100.0, 10.0);
  EXPECT_NEAR(it->position_px.x(), 100.0, 0.5);
  // Major axis at 30 deg on the screen (OpenCV's ellipse angle is clockwise with y down: +30 in atan2).
  const Eigen::Vector2d major = es.eigenvectors().col(1);
  EXPECT_NEAR(std::abs(std::atan(major.y() / major.x())), 30.0 * M_PI / 180.0, 0.03);
}

TEST(Detectors, OrientationAndScaleFollowARotatedScaledImage) {
  const cv::Mat img = scene_u8();
  Eigen::Matrix<double, 2, 3> m;
  const double angle = 0.5, s = 1.4;
  const cv::Mat moved = transformed(img, angle, s, m);
  for (const char* name : {"sift", "hessian-laplace", "mser"}) {
    SCOPED_TRACE(name);
    const auto d = make_detector(name);
    const PatchSampler sa(img), sb(moved);
    const Features a = assign_orientations(sa, d->detect(img));
    const Features b = assign_orientations(sb, d->detect(moved));
    const Pairing p = pair_features(a, b, m, s, angle);
    ASSERT_GT(p.scale_ratio.size(), 20u);
    // Covariant detectors: the scale ratio clusters at s (thesis fig. 5.19), within 10 %.
    EXPECT_NEAR(median(p.scale_ratio), s, 0.1 * s);
    // Orientations: most pairs turn by the image rotation (within the pi/16 window of 5.3.2).
    std::cerr << name << ": " << p.scale_ratio.size() << " pairs, scale ratio " << median(p.scale_ratio) << ", "
              << fraction_within(p.angle_diff, angle, M_PI / 16) << " within pi/16\n";
    EXPECT_GT(fraction_within(p.angle_diff, angle, M_PI / 16), 0.6);
  }
}

TEST(Descriptors, NormalisedPerRegionAndInvariantToContrast) {
  const cv::Mat img = scene_u8();
  cv::Mat dim;
  img.convertTo(dim, CV_8U, 0.5, 40.0);  // contrast halved, offset
  Features f = make_detector("sift")->detect(img);
  f.resize(200);
  for (const char* name : {"sift", "ncc", "surf64", "surf128"}) {
    SCOPED_TRACE(name);
    const auto d = make_descriptor(name);
    Features fa = f, fb = f;
    const DescriptorMatrix a = d->compute(img, fa);
    const DescriptorMatrix b = d->compute(dim, fb);
    ASSERT_EQ(a.rows(), static_cast<Eigen::Index>(fa.size()));
    ASSERT_GT(a.rows(), 150);
    for (Eigen::Index r = 0; r < a.rows(); ++r) EXPECT_NEAR(a.row(r).norm(), 1.0, 1e-4);
    // Same features, contrast changed: the descriptors agree up to 8-bit rounding of the dimmed image.
    const auto matches = match_descriptors(a, b, {.method = MatchMethod::kExact, .ratio = 1.0, .mutual = false});
    const auto same = std::count_if(matches.begin(), matches.end(), [&](const Match& x) {
      return (fa[static_cast<std::size_t>(x.base)].position_px - fb[static_cast<std::size_t>(x.target)].position_px).norm() < 0.5;
    });
    EXPECT_GT(static_cast<double>(same) / static_cast<double>(matches.size()), 0.95);
  }
  EXPECT_THROW(make_descriptor("no-such-descriptor"), Error);
}

TEST(Matching, FlannAgreesWithExactAndFiltersHold) {
  const cv::Mat img = scene_u8();
  Eigen::Matrix<double, 2, 3> m;
  const cv::Mat moved = transformed(img, 0.3, 1.1, m);
  const auto d = make_descriptor("sift");
  Features fa = make_detector("sift")->detect(img), fb = make_detector("sift")->detect(moved);
  const DescriptorMatrix a = d->compute(img, fa), b = d->compute(moved, fb);
  const auto exact = match_descriptors(a, b, {.method = MatchMethod::kExact, .ratio = 0.8, .mutual = false});
  const auto flann = match_descriptors(a, b, {.method = MatchMethod::kFlann, .ratio = 0.8, .mutual = false});
  const auto all = match_descriptors(a, b, {.method = MatchMethod::kExact, .ratio = 1.0, .mutual = false});
  const auto mutual = match_descriptors(a, b, {.method = MatchMethod::kExact, .ratio = 0.8, .mutual = true});
  EXPECT_EQ(all.size(), static_cast<std::size_t>(b.rows()));  // one match per target descriptor
  EXPECT_LT(exact.size(), all.size());
  EXPECT_LE(mutual.size(), exact.size());
  std::size_t agree = 0;
  for (const auto& e : exact)
    agree += static_cast<std::size_t>(std::count_if(flann.begin(), flann.end(), [&](const Match& f) { return f.target == e.target && f.base == e.base; }));
  // FLANN's kd-trees (4 trees, 64 checks) are approximate: most but not all nearest neighbours.
  EXPECT_GT(static_cast<double>(agree) / static_cast<double>(exact.size()), 0.9);
  for (const auto& x : exact) EXPECT_LT(x.ratio, 0.8f);
}

TEST(PriorWindow, KeepsScaleRatiosAndOrientationDifferencesInTheWindow) {
  Features base, target;
  auto add = [&](double sb, double ab, double st, double at) {
    Feature b = Feature::circle(0, 0, sb), t = Feature::circle(0, 0, st);
    b.orientation_rad = ab;
    t.orientation_rad = at;
    base.push_back(b);
    target.push_back(t);
  };
  add(2.0, 0.1, 2.0, 0.0);           // s = 1, theta = 0.1: in
  add(3.0, 0.0, 2.0, 0.0);           // s = 1.5: out by scale
  add(2.0, 3.1, 2.0, -3.1);          // theta = 6.2 = -0.083 mod 2 pi: in (wraps)
  add(2.0, M_PI / 2, 2.0, 0.0);      // theta = pi/2: out by rotation
  std::vector<Match> m;
  for (int i = 0; i < 4; ++i) m.push_back({i, i, 0.f, 0.f});
  PriorWindow w;
  w.scale = 1.0;
  w.rotation_rad = 0.0;
  const auto kept = apply_prior_window(m, base, target, w);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[0].base, 0);
  EXPECT_EQ(kept[1].base, 2);
  EXPECT_EQ(apply_prior_window(m, base, target, {}).size(), 4u);  // no prior: nothing removed
}

TEST(Fusion, ColourChannelsAndCheckerboardShowBothImages) {
  cv::Mat base(64, 64, CV_32F, cv::Scalar(0.2f)), target(32, 32, CV_32F, cv::Scalar(0.8f));
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 2) = 10;  // the target covers columns 10..41, rows 0..31 of the base
  cv::Mat coverage;
  const cv::Mat warped = warp_to_base(target, T, base.size(), &coverage);
  EXPECT_EQ(coverage.at<std::uint8_t>(5, 20), 255);
  EXPECT_EQ(coverage.at<std::uint8_t>(5, 5), 0);
  const cv::Mat c = colour_fusion(base, warped, coverage);
  EXPECT_EQ(c.at<cv::Vec3b>(5, 20)[1], 204);  // green: target 0.8
  EXPECT_EQ(c.at<cv::Vec3b>(5, 20)[2], 51);   // red: base 0.2
  EXPECT_EQ(c.at<cv::Vec3b>(5, 5)[1], 0);
  const cv::Mat k = checkerboard(base, warped, coverage, 8);
  EXPECT_EQ(k.at<std::uint8_t>(2, 12), 204);  // tile (0, 1): the target
  EXPECT_EQ(k.at<std::uint8_t>(2, 18), 51);   // tile (0, 2): the base
  EXPECT_EQ(k.at<std::uint8_t>(40, 12), 51);  // outside the target: the base everywhere
}

TEST(Fusion, PyramidFusionKeepsTheDetailOfEither) {
  // Base: vertical stripes on the left half; target: horizontal stripes on the right
  // half; the fused scan shows both patterns (the larger Laplacian coefficient wins).
  cv::Mat base(64, 64, CV_32F, cv::Scalar(0.5f)), target(64, 64, CV_32F, cv::Scalar(0.5f));
  for (int r = 0; r < 64; ++r)
    for (int c = 0; c < 64; ++c) {
      if (c < 32) base.at<float>(r, c) = (c / 2) % 2 ? 0.9f : 0.1f;
      if (c >= 32) target.at<float>(r, c) = (r / 2) % 2 ? 0.9f : 0.1f;
    }
  const cv::Mat coverage(64, 64, CV_8U, cv::Scalar(255));
  const cv::Mat f = pyramid_fusion(base, target, coverage);
  auto contrast_along = [&](int r0, int c0, bool rows) {
    double lo = 255, hi = 0;
    for (int k = 0; k < 8; ++k) {
      const double v = f.at<std::uint8_t>(rows ? r0 + k : r0, rows ? c0 : c0 + k);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    return hi - lo;
  };
  EXPECT_GT(contrast_along(30, 10, false), 150);  // base stripes across columns, left
  EXPECT_GT(contrast_along(28, 48, true), 150);   // target stripes across rows, right
}

}  // namespace
}  // namespace mrnav::reg
