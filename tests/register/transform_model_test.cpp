// Transformation models and their estimators against exactly known transforms.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "core/error.hpp"
#include "register/transfer_error.hpp"
#include "register/transform_model.hpp"

namespace mrnav::reg {
namespace {

Points grid_points() {
  Points p;
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 6; ++x) p.emplace_back(37.0 * x + 3 * y, 29.0 * y - 2 * x);
  return p;
}

Points map(const Eigen::Matrix3d& T, const Points& p) {
  Points out;
  for (const auto& x : p) out.push_back(apply_transform(T, x));
  return out;
}

TEST(TransformModel, EachModelRecoversItsOwnTransformExactly) {
  Eigen::Matrix3d translation = Eigen::Matrix3d::Identity();
  translation.block<2, 1>(0, 2) << 12.5, -7.25;
  const Eigen::Matrix3d similarity = sra_matrix({1.3, 1.3, 0.4, 20, -5});
  const Eigen::Matrix3d sra = sra_matrix({1.2, 0.85, -1.1, 100, 40});
  Eigen::Matrix3d affine;
  affine << 1.1, 0.3, 5, -0.2, 0.9, 7, 0, 0, 1;
  Eigen::Matrix3d homography;
  homography << 0.9, 0.05, 20, -0.1, 1.05, 10, 2e-4, -1e-4, 1;
  const std::pair<ModelKind, Eigen::Matrix3d> cases[] = {{ModelKind::kTranslation, translation},
                                                         {ModelKind::kSimilarity, similarity},
                                                         {ModelKind::kSra, sra},
                                                         {ModelKind::kAffine, affine},
                                                         {ModelKind::kHomography, homography}};
  const Points t = grid_points();
  for (const auto& [model, truth] : cases) {
    SCOPED_TRACE(std::string(to_string(model)));
    const auto fit = fit_model(model, t, map(truth, t));
    ASSERT_TRUE(fit.has_value());
    EXPECT_LT(rms_transfer_error(*fit, truth, {400, 400}, {250, 150}), 1e-6);
    // And from a minimal sample.
    // Grid corners and the centre: no three collinear.
    const Points corners = {t[0], t[5], t[29], t[24], t[14]};
    Points tm(corners.begin(), corners.begin() + minimal_sample_size(model));
    const auto minimal = fit_model(model, tm, map(truth, tm));
    ASSERT_TRUE(minimal.has_value());
    EXPECT_LT(rms_transfer_error(*minimal, truth, {400, 400}, {250, 150}), 1e-6);
  }
}

TEST(TransformModel, SraParametersRoundTripAndProjectAffine) {
  const SraParameters p{1.25, 0.8, 0.5, 100, 20};
  const SraParameters q = sra_parameters(sra_matrix(p));
  EXPECT_NEAR(q.s_x, p.s_x, 1e-12);
  EXPECT_NEAR(q.s_y, p.s_y, 1e-12);
  EXPECT_NEAR(q.theta_rad, p.theta_rad, 1e-12);
  EXPECT_NEAR(q.t_x, p.t_x, 1e-12);
  EXPECT_NEAR(q.t_y, p.t_y, 1e-12);
  // The sra fit of noisy correspondences of an sra transform beats the similarity fit.
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 0.3);
  const Points t = grid_points();
  Points b = map(sra_matrix(p), t);
  for (auto& x : b) x += Eigen::Vector2d(noise(rng), noise(rng));
  const double e_sra = rms_transfer_error(*fit_model(ModelKind::kSra, t, b), sra_matrix(p), {400, 400}, {250, 150});
  const double e_sim = rms_transfer_error(*fit_model(ModelKind::kSimilarity, t, b), sra_matrix(p), {400, 400}, {250, 150});
  EXPECT_LT(e_sra, 0.3);
  EXPECT_GT(e_sim, 5.0);  // 25 % / 20 % anisotropy over ~200 px
}

TEST(TransformModel, DegenerateSamplesAreRefused) {
  const Points line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  EXPECT_FALSE(fit_model(ModelKind::kAffine, line, line).has_value());
  EXPECT_FALSE(fit_model(ModelKind::kHomography, line, line).has_value());
  // Three of four collinear: a minimal homography sample that fixes nothing.
  const Points three_on_a_line = {{0, 0}, {37, -2}, {74, -4}, {10, 90}};
  EXPECT_FALSE(fit_model(ModelKind::kHomography, three_on_a_line, three_on_a_line).has_value());
  const Points same = {{5, 5}, {5, 5}};
  EXPECT_FALSE(fit_model(ModelKind::kSimilarity, same, same).has_value());
  EXPECT_THROW(parse_model("projective"), Error);
}

TEST(TransferError, IsTheDisplacementOfATranslation) {
  Eigen::Matrix3d shifted = Eigen::Matrix3d::Identity();
  shifted(0, 2) = 1.5;
  EXPECT_NEAR(rms_transfer_error(shifted, Eigen::Matrix3d::Identity(), {100, 100}, {100, 100}, 1), 1.5, 1e-12);
  EXPECT_EQ(rms_transfer_error(Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity(), {100, 100}, {100, 100}), 0.0);
}

}  // namespace
}  // namespace mrnav::reg
