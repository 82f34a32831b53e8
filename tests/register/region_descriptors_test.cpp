// The region descriptors against their defining properties on synthetic
// patches: a region rotated (with its orientation turned alike, or for the
// rotation-invariant ones without) or with its intensities scaled keeps its
// descriptor, measured as how often the nearest descriptor in the transformed
// image is the region's own. Also the GLOH PCA basis and the inverted copies.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "register/descriptors.hpp"
#include "register/detectors.hpp"
#include "register/gloh_pca.hpp"
#include "register/matching.hpp"
#include "register/patch_sampler.hpp"
#include "register/repeatability.hpp"
#include "register/synthetic.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::reg {
namespace {

cv::Mat scene_u8() {
  SceneOptions o;
  o.width_px = o.height_px = 400;
  o.objects_per_side = 10;
  cv::Mat f = render_scene(o), u8;
  f.convertTo(u8, CV_8U, 100.0, 128.0);
  cv::Mat noise(u8.size(), CV_32F), sum;
  cv::randn(noise, 0, 6);
  cv::GaussianBlur(noise, noise, cv::Size(), 1.5);  // texture, so that object interiors differ
  u8.convertTo(sum, CV_32F);
  sum += noise;
  sum.convertTo(u8, CV_8U);
  return u8;
}

// SIFT regions away from the border, each tagged with its index (Feature::detector).
Features regions(const cv::Mat& img) {
  DetectorOptions o;
  o.max_features = 150;
  Features all = make_detector("sift", o)->detect(img), out;
  for (const Feature& f : all) {
    const double m = 7.5 * f.scale_px;  // the patch's +-5 sigma, rotated, stays inside
    if (f.position_px.x() > m && f.position_px.y() > m && f.position_px.x() < img.cols - 1 - m && f.position_px.y() < img.rows - 1 - m &&
        f.scale_px > 2.0) {
      out.push_back(f);
      out.back().detector = static_cast<int>(out.size()) - 1;
    }
  }
  return out;
}

// The image rotated by angle_deg (counter-clockwise on the screen) and scaled by s about
// its centre, with the regions mapped exactly (position, shape and orientation).
cv::Mat rotate(const cv::Mat& img, double angle_deg, double s, const Features& in, Features& out) {
  const cv::Point2f c((img.cols - 1) / 2.0f, (img.rows - 1) / 2.0f);
  const cv::Mat r = cv::getRotationMatrix2D(c, angle_deg, s);
  Eigen::Matrix2d a;
  a << r.at<double>(0, 0), r.at<double>(0, 1), r.at<double>(1, 0), r.at<double>(1, 1);
  const Eigen::Vector2d t(r.at<double>(0, 2), r.at<double>(1, 2));
  out = in;
  for (Feature& f : out) {
    f.position_px = a * f.position_px + t;
    f.shape = a * f.shape * a.transpose();
    f.scale_px *= s;
    f.orientation_rad -= angle_deg * M_PI / 180.0;  // y down: counter-clockwise on the screen is negative
  }
  cv::Mat dst;
  cv::warpAffine(img, dst, r, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return dst;
}

// Fraction of the transformed regions whose nearest base descriptor is their own region.
double identified(const std::string& descriptor, const cv::Mat& base, Features fb, const cv::Mat& target, Features ft) {
  const auto d = make_descriptor(descriptor);
  const DescriptorMatrix db = d->compute(base, fb), dt = d->compute(target, ft);
  EXPECT_GT(fb.size(), 40u) << descriptor;
  MatchOptions mo;
  mo.ratio = 1.0;
  int hits = 0, direct = 0;
  const std::size_t half = ft.size() / (descriptor.find("+inverted") != std::string::npos ? 2 : 1);
  for (const Match& m : match_descriptors(db, dt, mo)) {
    if (static_cast<std::size_t>(m.target) >= half) continue;  // an inverted copy of the target: its twin is counted
    ++direct;
    hits += fb[static_cast<std::size_t>(m.base)].detector == ft[static_cast<std::size_t>(m.target)].detector;
  }
  return direct > 0 ? static_cast<double>(hits) / direct : 0.0;
}

struct Case {
  std::string name;
  double min_rotation, min_intensity;
};

// Bounds about 0.1 below the rates measured here (printed), far above chance (1 / ~70 regions).
// Spin images lose to intensity scaling through the 8-bit rounding of 0.6 I: textured
// regions have similar intensity distributions, and small shifts swap their nearest neighbours.
// The thesis (7.3.2) ranks moment invariants, steerable and complex filters and spin images
// far below the histogram descriptors; their low-dimensional vectors confuse more regions.
// The generalised moments (0.87 / 1.0 here) describe the oriented patch, Hu's (0.38 / 0.66)
// only its rotation-invariant combinations.
class DescriptorInvariance : public ::testing::TestWithParam<Case> {};

TEST_P(DescriptorInvariance, RotationAndIntensityScaling) {
  const Case& c = GetParam();
  const cv::Mat base = scene_u8();
  const Features fb = regions(base);
  Features ft;
  const cv::Mat rotated = rotate(base, 37.0, 1.0, fb, ft);
  const double rot = identified(c.name, base, fb, rotated, ft);
  cv::Mat scaled;
  base.convertTo(scaled, CV_8U, 0.6, 30.0);
  const double inten = identified(c.name, base, fb, scaled, fb);
  std::cout << c.name << ": identified after rotation by 37 deg " << rot << ", after I -> 0.6 I + 30 " << inten << "\n";
  EXPECT_GT(rot, c.min_rotation);
  EXPECT_GT(inten, c.min_intensity);
}

INSTANTIATE_TEST_SUITE_P(Thesis, DescriptorInvariance,
                         ::testing::Values(Case{"gloh272", 0.8, 0.9}, Case{"gloh", 0.8, 0.9}, Case{"shape-context", 0.6, 0.8},
                                           Case{"shape-context4", 0.6, 0.8}, Case{"spin", 0.5, 0.5}, Case{"steerable", 0.85, 0.9},
                                           Case{"complex", 0.5, 0.55}, Case{"moments", 0.2, 0.5},
                                           Case{"generalized-moments", 0.75, 0.9}),
                         [](const auto& param_info) {
                           std::string n = param_info.param.name;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(InvertedCopies, ContrastInvertedRegionsMatchOnlyWithTheCopies) {
  const cv::Mat base = scene_u8();
  const Features fb = regions(base);
  cv::Mat inverted;
  cv::bitwise_not(base, inverted);
  Features ft = fb;  // the orientation an inverted modality gives: gradients turned by pi
  for (Feature& f : ft) f.orientation_rad += M_PI;
  const double plain = identified("gloh272", base, fb, inverted, ft);
  const double copies = identified("gloh272+inverted", base, fb, inverted, ft);
  std::cout << "contrast inverted: identified " << plain << " without, " << copies << " with the inverted copies\n";
  EXPECT_LT(plain, 0.3);
  EXPECT_GT(copies, 0.8);
  EXPECT_EQ(make_descriptor("sift+inverted")->name(), "sift+inverted");
}

struct RecallCost {
  double recall = 0, one_minus_precision = 0;
};

// Recall and 1-precision at the ratio threshold 0.8 (eq. 7.4/7.5) on a synthetic pair.
RecallCost at_ratio_08(const std::string& descriptor, double contrast) {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  const double a = 0.3;
  T.topLeftCorner<2, 2>() << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  T.topRightCorner<2, 1>() = Eigen::Vector2d(200, 200) - T.topLeftCorner<2, 2>() * Eigen::Vector2d(200, 200);
  SceneOptions so;
  so.width_px = so.height_px = 400;
  const auto pair = make_synthetic_pair(render_scene(so), T, 400, 400, {.contrast = contrast, .noise_sigma = 0.03});
  cv::Mat b, t;
  pair.base.convertTo(b, CV_8U, 255.0);
  pair.target.convertTo(t, CV_8U, 255.0);
  const auto det = make_detector("sift");
  Features fb = assign_orientations(PatchSampler(b), det->detect(b)), ft = assign_orientations(PatchSampler(t), det->detect(t));
  const ImageSize size{400, 400};
  const int corr = repeatability(fb, ft, T, size, size).correspondences;
  const auto d = make_descriptor(descriptor);
  const DescriptorMatrix db = d->compute(b, fb), dt = d->compute(t, ft);
  MatchOptions mo;
  mo.ratio = 1.0;
  const auto p = recall_precision(match_descriptors(db, dt, mo), fb, ft, T, corr, {0.8}).front();
  return {p.recall, p.one_minus_precision};
}

// The copies' cost (docs/register.md): on a pair of equal contrast they add rows that
// can only be false matches (or repeats), and they crowd the ratio test; on an inverted
// pair they are what matches at all.
TEST(InvertedCopies, RecallOnInvertedPairsAndTheirCostInOneMinusPrecision) {
  MRNAV_SKIP_UNDER_ASAN("every descriptor on inverted pairs runs 17 s; the descriptor unit tests cover the code");
  const RecallCost plain_same = at_ratio_08("sift", 1.0), copies_same = at_ratio_08("sift+inverted", 1.0);
  const RecallCost plain_inv = at_ratio_08("sift", -1.0), copies_inv = at_ratio_08("sift+inverted", -1.0);
  std::cout << "same contrast: recall " << plain_same.recall << " -> " << copies_same.recall << ", 1-precision " << plain_same.one_minus_precision
            << " -> " << copies_same.one_minus_precision << "\ninverted contrast: recall " << plain_inv.recall << " -> " << copies_inv.recall
            << ", 1-precision " << plain_inv.one_minus_precision << " -> " << copies_inv.one_minus_precision << "\n";
  EXPECT_GT(copies_inv.recall, 3 * plain_inv.recall + 0.05);
  EXPECT_GE(copies_same.one_minus_precision, plain_same.one_minus_precision - 0.02);  // a cost, not a gain
  EXPECT_GT(copies_same.recall, 0.5 * plain_same.recall);
}

TEST(GlohPca, CompiledInBasisIsOrthonormalAndKeepsTheDescriptorsApart) {
  const GlohPca& p = gloh_pca();
  ASSERT_TRUE(p.valid()) << p.provenance;
  const Eigen::MatrixXf gram = p.basis.transpose() * p.basis;
  EXPECT_LT((gram - Eigen::MatrixXf::Identity(kGlohLength, kGlohLength)).cwiseAbs().maxCoeff(), 1e-4);  // float storage
  EXPECT_NE(p.provenance.find("vectors"), std::string::npos);
}

TEST(Descriptors, UnknownNameListsTheKnownOnes) {
  try {
    make_descriptor("nope+inverted");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shape-context4"), std::string::npos);
  }
}

}  // namespace
}  // namespace mrnav::reg
