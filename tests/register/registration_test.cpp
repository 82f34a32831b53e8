// The whole pipeline on synthetic pairs of thesis 7.2.3 with known
// transforms (each modality effect of fig. 7.11 alone and together), and on
// the Oxford graf sequence with its ground-truth homographies.

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "register/pipeline.hpp"
#include "register/synthetic.hpp"
#include "register/transfer_error.hpp"
#include "tests/register/oxford_homography.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::reg {
namespace {

// A 384 x 384 target inside a 512 x 512 base: anisotropic scale, rotation, shift.
Eigen::Matrix3d pair_transform() {
  SraParameters p{1.08, 0.94, 0.35, 0, 0};
  Eigen::Matrix3d T = sra_matrix(p);
  const Eigen::Vector2d c_t(191.5, 191.5), c_b(262.0, 250.0);
  T.block<2, 1>(0, 2) = c_b - T.block<2, 2>(0, 0) * c_t;
  return T;
}

struct Case {
  const char* name;
  ModalityEffects effects;
};

double e_rms(const RegistrationResult& r, const SyntheticPair& p, bool refined) {
  return rms_transfer_error(refined ? r.T_base_target : r.T_feature, p.T_base_target, {p.base.cols, p.base.rows},
                            {p.target.cols, p.target.rows});
}

class SyntheticRegistration : public ::testing::TestWithParam<Case> {};

TEST_P(SyntheticRegistration, RecoversTheKnownTransformWithinHalfAPixel) {
  const cv::Mat scene = render_scene({});
  const SyntheticPair pair = make_synthetic_pair(scene, pair_transform(), 384, 384, GetParam().effects);
  RegistrationOptions o;
  o.fit.model = ModelKind::kSra;
  const RegistrationResult r = register_images(pair.base, pair.target, o);
  ASSERT_TRUE(r.found) << r.failure;
  const double before = e_rms(r, pair, false), after = e_rms(r, pair, true);
  RecordProperty("e_rms_feature_px", std::to_string(before));
  RecordProperty("e_rms_refined_px", std::to_string(after));
  std::cerr << GetParam().name << ": " << r.inliers.size() << " inliers, e_rms feature " << before << " px, refined " << after
            << " px (" << r.refinement.termination << ", " << r.refinement.evaluations << " evaluations)\n";
  // Issue 8: within 0.5 px e_rms after refinement.
  EXPECT_LT(after, 0.5);
  EXPECT_LE(after, before + 0.05);  // refinement never makes it worse (beyond sampling noise)
}

INSTANTIATE_TEST_SUITE_P(
    ModalityEffects, SyntheticRegistration,
    ::testing::Values(Case{"identical", {}}, Case{"ramp", {.ramp_intensity = 0.8}},
                      Case{"dilation", {.dilation_x_px = 2, .dilation_y_px = 1}}, // Contrast scaling alone is undone by the mapping to [0, 1]; against noise it is not.
                      Case{"low_contrast_noisy", {.contrast = 0.3, .noise_sigma = 0.05}},
                      Case{"noise", {.noise_sigma = 0.08}},
                      Case{"all", {.contrast = 0.6, .dilation_x_px = 1, .dilation_y_px = 1, .ramp_intensity = 0.5, .noise_sigma = 0.05}}),
    [](const ::testing::TestParamInfo<Case>& param) { return std::string(param.param.name); });

// The other feature packages of the thesis on the pair with every effect: SURF
// (detector and SURF-64), the Hessian-Laplace + SURF union (thesis 7.3.2's
// "Hes-Surf") with SIFT descriptors, MSER with NCC patches.
TEST(SyntheticRegistration, OtherFeaturePackagesAlsoReachHalfAPixel) {
  const cv::Mat scene = render_scene({});
  const SyntheticPair pair = make_synthetic_pair(scene, pair_transform(), 384, 384,
                                                 {.contrast = 0.6, .dilation_x_px = 1, .dilation_y_px = 1, .ramp_intensity = 0.5, .noise_sigma = 0.05});
  const std::pair<std::vector<std::string>, std::string> packages[] = {
      {{"surf"}, "surf64"}, {{"hessian-laplace", "surf"}, "sift"}, {{"mser"}, "ncc"}};
  for (const auto& [detectors, descriptor] : packages) {
    SCOPED_TRACE(detectors.front() + " / " + descriptor);
    RegistrationOptions o;
    o.detector_profiles = {detectors};
    o.descriptor = descriptor;
    const RegistrationResult r = register_images(pair.base, pair.target, o);
    ASSERT_TRUE(r.found) << r.failure;
    std::cerr << r.profile << " / " << descriptor << ": " << r.distinct_inliers << " inliers, e_rms feature " << e_rms(r, pair, false)
              << " px, refined " << e_rms(r, pair, true) << " px\n";
    EXPECT_LT(e_rms(r, pair, true), 0.5);
  }
}

// Thesis 7.3.1, fig. 7.13: with inverted contrast the detector still fires on the
// same structures but gradient-orientation descriptors (SIFT) no longer match,
// because every dominant orientation turns by 180 degrees.
TEST(SyntheticRegistration, ContrastInversionBreaksGradientOrientationDescriptors) {
  const cv::Mat scene = render_scene({});
  RegistrationOptions o;
  o.refine = false;
  const SyntheticPair same = make_synthetic_pair(scene, pair_transform(), 384, 384, {});
  const SyntheticPair inverted = make_synthetic_pair(scene, pair_transform(), 384, 384, {.contrast = -1.0});
  const RegistrationResult a = register_images(same.base, same.target, o);
  const RegistrationResult b = register_images(inverted.base, inverted.target, o);
  ASSERT_TRUE(a.found) << a.failure;
  // Detection is tolerant to the inversion: the feature counts stay comparable ...
  EXPECT_GT(b.target_features, a.target_features / 2);
  // ... but the consistent matches collapse, and what is left is never a wrong transform.
  EXPECT_LT(b.inliers.size(), a.inliers.size() / 4);
  if (b.found) {
    EXPECT_LT(rms_transfer_error(b.T_base_target, inverted.T_base_target, {512, 512}, {384, 384}), 2.0);
  }
  std::cerr << "inverted: " << (b.found ? "found" : b.failure) << "; inliers " << b.inliers.size() << " vs " << a.inliers.size()
            << " with the same contrast\n";
}

// Automatic profile selection (5.2.2): profiles are tried in ranked order until
// one reaches n_min consistent matches.
TEST(SyntheticRegistration, ProfilesAreTriedInOrderUntilOneSucceeds) {
  const SyntheticPair pair = make_synthetic_pair(render_scene({}), pair_transform(), 384, 384, {.noise_sigma = 0.03});
  RegistrationOptions o;
  o.refine = false;
  o.detection.max_features = 300;
  o.detector_profiles = {{"random"}, {"sift"}, {"mser"}};  // random regions rarely match
  const RegistrationResult r = register_images(pair.base, pair.target, o);
  ASSERT_TRUE(r.found) << r.failure;
  EXPECT_EQ(r.profiles_tried, 2);
  EXPECT_EQ(r.profile, "sift");
}

TEST(SyntheticRegistration, PairsWithoutOverlapAreAReportedFailure) {
  SceneOptions other;
  other.seed = 99;
  const cv::Mat a = render_scene({}), b = render_scene(other);
  const RegistrationResult r = register_images(a, b, {});
  EXPECT_FALSE(r.found);
  EXPECT_FALSE(r.failure.empty());
}

TEST(SyntheticRegistration, PriorWindowKeepsTheTrueMatches) {
  const cv::Mat scene = render_scene({});
  const SyntheticPair pair = make_synthetic_pair(scene, pair_transform(), 384, 384, {.noise_sigma = 0.05});
  RegistrationOptions o;
  o.refine = false;
  const RegistrationResult free = register_images(pair.base, pair.target, o);
  o.prior.scale = 1.0;          // sqrt(1.08 * 0.94) = 1.008
  o.prior.rotation_rad = 0.35;  // the true rotation
  const RegistrationResult windowed = register_images(pair.base, pair.target, o);
  ASSERT_TRUE(free.found && windowed.found);
  EXPECT_LT(windowed.matches_after_prior, free.matches_after_prior);  // outliers removed ...
  EXPECT_GE(windowed.inliers.size(), free.inliers.size() * 8 / 10);   // ... most true matches kept
  // A window around a wrong rotation removes the true matches: no registration.
  o.prior.rotation_rad = 0.35 + M_PI / 2;
  EXPECT_FALSE(register_images(pair.base, pair.target, o).found);
}

TEST(SyntheticRegistration, RefinementByEveryMeasureAndRegularisation) {
  const cv::Mat scene = render_scene({});
  const SyntheticPair pair = make_synthetic_pair(scene, pair_transform(), 384, 384, {.dilation_x_px = 1, .noise_sigma = 0.05});
  // Start 2 px and 0.5 % off the truth: the refinement must come back.
  SraParameters p = sra_parameters(pair.T_base_target);
  p.t_x += 2.0;
  p.t_y -= 1.5;
  p.s_x *= 1.005;
  const Eigen::Matrix3d start = sra_matrix(p);
  const double e0 = rms_transfer_error(start, pair.T_base_target, {512, 512}, {384, 384});
  ASSERT_GT(e0, 2.0);
  for (SimilarityMeasure m : {SimilarityMeasure::kMi, SimilarityMeasure::kNmi, SimilarityMeasure::kCc})
    for (Regularisation reg : {Regularisation::kNone, Regularisation::kR1, Regularisation::kR2}) {
      SCOPED_TRACE(std::string(to_string(m)) + " " + std::string(to_string(reg)));
      AreaRefineOptions o;
      o.measure = m;
      o.regularisation = reg;
      const AreaRefineResult r = refine_area(pair.base, pair.target, ModelKind::kSra, start, o);
      EXPECT_TRUE(r.improved) << r.termination;
      EXPECT_GT(r.final_measure, r.initial_measure);
      // The regularised optimum is pulled towards the start: looser bound for R1/R2.
      EXPECT_LT(rms_transfer_error(r.T_base_target, pair.T_base_target, {512, 512}, {384, 384}),
                reg == Regularisation::kNone ? 0.5 : 1.0);
    }
}

// Oxford graf: x_2 ~ H1to2p x_1, so with img2 as base and img1 as target the
// transform to find is H1to2p itself.

class GrafRegistration : public ::testing::TestWithParam<int> {};

TEST_P(GrafRegistration, HomographyWithinTwoPixelsOfTheGroundTruth) {
  const int k = GetParam();
  MRNAV_REQUIRE_SHARED(img1, "oxford/graf/img1.ppm");
  MRNAV_REQUIRE_SHARED(imgk, "oxford/graf/img" + std::to_string(k) + ".ppm");
  MRNAV_REQUIRE_SHARED(h, "oxford/graf/H1to" + std::to_string(k) + "p");
  cv::Mat a = cv::imread(imgk.string(), cv::IMREAD_GRAYSCALE), b = cv::imread(img1.string(), cv::IMREAD_GRAYSCALE);
  cv::Mat base, target;
  a.convertTo(base, CV_32F);
  b.convertTo(target, CV_32F);
  RegistrationOptions o;
  o.fit.model = ModelKind::kHomography;
  o.refine = false;
  const RegistrationResult r = register_images(base, target, o);
  ASSERT_TRUE(r.found) << r.failure;
  const double e = rms_transfer_error(r.T_base_target, testing_support::read_oxford_homography(h), {base.cols, base.rows}, {target.cols, target.rows});
  std::cerr << "graf 1-" << k << ": " << r.inliers.size() << " inliers, e_rms " << e << " px\n";
  // Issue 8: within 2 px of the given homography (README: MAGSAC reaches 0.64 px on 1-2).
  EXPECT_LT(e, 2.0);
}

INSTANTIATE_TEST_SUITE_P(Oxford, GrafRegistration, ::testing::Values(2, 3));

}  // namespace
}  // namespace mrnav::reg
