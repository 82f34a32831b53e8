// The Mikolajczyk evaluation protocol: overlap errors of ellipses with a closed
// form, and repeatability / matching score / recall-precision on Oxford graf.

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "register/descriptors.hpp"
#include "register/detectors.hpp"
#include "register/patch_sampler.hpp"
#include "register/repeatability.hpp"
#include "tests/register/oxford_homography.hpp"
#include "tests/testing/test_paths.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::reg {
namespace {

TEST(OverlapError, ClosedFormsOfCirclesAndEllipses) {
  const Eigen::Vector2d c(10, 20);
  const Eigen::Matrix2d unit = Eigen::Matrix2d::Identity();
  // Identical: 0. Concentric circles r and 2r: 1 - r^2 / (2r)^2 = 0.75 (the 100 x 100
  // grid resolves the areas to ~1 %).
  EXPECT_NEAR(ellipse_overlap_error(c, unit * 25, c, unit * 25), 0.0, 1e-12);
  EXPECT_NEAR(ellipse_overlap_error(c, unit * 25, c, unit * 100), 0.75, 0.01);
  // The normalisation makes the error independent of the absolute size.
  EXPECT_NEAR(ellipse_overlap_error(c, unit * 4, c, unit * 16), 0.75, 0.01);
  // An ellipse with semi-axes 2r, r/2 against the circle r (same area): intersection
  // 4 r^2 atan(1/2) (two lens sectors), union 2 pi r^2 - that.
  Eigen::Matrix2d e;
  e << 4 * 9.0, 0, 0, 0.25 * 9.0;
  const double inter = 4 * std::atan(0.5) * 9.0, uni = 2 * M_PI * 9.0 - inter;
  EXPECT_NEAR(ellipse_overlap_error(c, unit * 9, c, e), 1 - inter / uni, 0.01);
  // Disjoint: 1.
  EXPECT_NEAR(ellipse_overlap_error(c, unit, c + Eigen::Vector2d(5, 0), unit), 1.0, 1e-12);
}

TEST(Repeatability, IdenticalFeatureSetsRepeatFully) {
  Features f;
  for (int i = 0; i < 30; ++i) f.push_back(Feature::circle(10 + 13 * (i % 6), 10 + 17 * (i / 6), 2.0 + 0.1 * i));
  const auto r = repeatability(f, f, Eigen::Matrix3d::Identity(), {100, 100}, {100, 100});
  EXPECT_EQ(r.correspondences, 30);
  EXPECT_DOUBLE_EQ(r.repeatability, 1.0);
}


// Oxford graf with its homographies (img k is the base, img 1 the target: T = H1tok).
TEST(Repeatability, GrafFollowsTheKnownProtocol) {
  MRNAV_SKIP_UNDER_ASAN("Hessian-affine on the 800x640 graf images runs 100 s; the small synthetic repeatability tests cover the code");
  MRNAV_REQUIRE_SHARED(img1, "oxford/graf/img1.ppm");
  MRNAV_REQUIRE_SHARED(img2, "oxford/graf/img2.ppm");
  MRNAV_REQUIRE_SHARED(img4, "oxford/graf/img4.ppm");
  MRNAV_REQUIRE_SHARED(h2, "oxford/graf/H1to2p");
  MRNAV_REQUIRE_SHARED(h4, "oxford/graf/H1to4p");
  const cv::Mat a = cv::imread(img1.string(), cv::IMREAD_GRAYSCALE);
  DetectorOptions d;
  d.max_features = 1500;
  const auto det = make_detector("hesaff", d);
  const auto desc = make_descriptor("sift");
  Features t = det->detect(a);
  t = assign_orientations(PatchSampler(a), t);
  const DescriptorMatrix dt = desc->compute(a, t);
  std::vector<double> rep, score;
  for (const auto& [img, h] : {std::pair{img2, h2}, std::pair{img4, h4}}) {
    const cv::Mat b = cv::imread(img.string(), cv::IMREAD_GRAYSCALE);
    const Eigen::Matrix3d T = testing_support::read_oxford_homography(h);
    Features f = assign_orientations(PatchSampler(b), det->detect(b));
    const DescriptorMatrix db = desc->compute(b, f);
    const auto r = repeatability(f, t, T, {b.cols, b.rows}, {a.cols, a.rows});
    const auto all = match_descriptors(db, dt, {.method = MatchMethod::kExact, .ratio = 1.0, .mutual = false});
    const auto ms = matching_score(all, f, t, T, {b.cols, b.rows}, {a.cols, a.rows});
    const auto curve = recall_precision(all, f, t, T, r.correspondences, {0.6, 0.7, 0.8, 0.9, 1.01});
    std::cerr << "graf 1-" << (img == img2 ? 2 : 4) << ": repeatability " << r.repeatability << " (" << r.correspondences << " of "
              << std::min(r.base_in_common, r.target_in_common) << "), matching score " << ms.score << "; recall/1-precision:";
    for (const auto& p : curve) std::cerr << " " << p.ratio_threshold << ":" << p.recall << "/" << p.one_minus_precision;
    std::cerr << "\n";
    rep.push_back(r.repeatability);
    score.push_back(ms.score);
    // Recall grows as the ratio threshold loosens (eq. 7.4) and stays a fraction;
    // without the ratio test most matches are false at 40 deg.
    for (std::size_t i = 1; i < curve.size(); ++i) EXPECT_GE(curve[i].recall, curve[i - 1].recall);
    EXPECT_LE(curve.back().recall, 1.0);
    EXPECT_GT(curve.back().one_minus_precision, curve.front().one_minus_precision);
    EXPECT_LT(ms.score, r.repeatability);  // a correct match needs a correspondence first
  }
  // Mikolajczyk et al. 2005 (fig. 13, graf): Hessian-Affine repeats ~60 % at 20 deg of
  // viewpoint change and ~35 % at 40 deg; a wide band for a different implementation (VLFeat).
  EXPECT_GT(rep[0], 0.4);
  EXPECT_LT(rep[0], 0.8);
  EXPECT_LT(rep[1], rep[0]);
  EXPECT_GT(rep[1], 0.15);
  EXPECT_LT(score[1], score[0]);
}

}  // namespace
}  // namespace mrnav::reg
