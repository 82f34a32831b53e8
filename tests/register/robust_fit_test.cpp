// RANSAC, MSAC and MLESAC on correspondences with known inliers and outliers;
// and the refusal to return a transform when there is no consistent set.

#include <gtest/gtest.h>

#include <random>

#include "register/nelder_mead.hpp"
#include "register/robust_fit.hpp"
#include "register/transfer_error.hpp"

namespace mrnav::reg {
namespace {

struct Correspondences {
  Points target, base;
  int inliers = 0;
};

Correspondences make(const Eigen::Matrix3d& T, int n_in, int n_out, double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 500);
  std::normal_distribution<double> g(0, noise_px);
  Correspondences c;
  for (int i = 0; i < n_in + n_out; ++i) {
    const Eigen::Vector2d t(u(rng), u(rng));
    c.target.push_back(t);
    c.base.push_back(i < n_in ? Eigen::Vector2d(apply_transform(T, t) + Eigen::Vector2d(g(rng), g(rng)))
                              : Eigen::Vector2d(u(rng) * 1.5, u(rng) * 1.5));
  }
  c.inliers = n_in;
  return c;
}

TEST(RobustFit, EveryMethodFindsTheModelAmongEightyPercentOutliers) {
  const Eigen::Matrix3d truth = sra_matrix({1.15, 0.9, 0.7, 60, 30});
  const Correspondences c = make(truth, 40, 160, 0.5, 11);
  for (RobustMethod method : {RobustMethod::kRansac, RobustMethod::kMsac, RobustMethod::kMlesac}) {
    SCOPED_TRACE(std::string(to_string(method)));
    RobustFitOptions o;
    o.method = method;
    o.model = ModelKind::kSra;
    const RobustFitResult r = fit_robust(c.target, c.base, o);
    ASSERT_TRUE(r.found) << r.failure;
    // 40 inliers with 0.5 px noise: the least-squares refit is good to ~0.5/sqrt(40) px
    // per parameter; 0.5 px e_rms over 500 px leaves room for the lever arm of scale.
    EXPECT_LT(rms_transfer_error(r.T_base_target, truth, {750, 750}, {500, 500}), 0.5);
    EXPECT_GE(r.distinct_inliers, 36);
    EXPECT_LE(r.distinct_inliers, 42);
    EXPECT_LT(r.rms_residual_px, 1.0);
  }
}

TEST(RobustFit, RandomCorrespondencesAreAFailureNotATransform) {
  const Correspondences c = make(Eigen::Matrix3d::Identity(), 0, 300, 0.0, 5);
  for (ModelKind model : {ModelKind::kSimilarity, ModelKind::kSra, ModelKind::kAffine, ModelKind::kHomography}) {
    SCOPED_TRACE(std::string(to_string(model)));
    RobustFitOptions o;
    o.model = model;
    const RobustFitResult r = fit_robust(c.target, c.base, o);
    EXPECT_FALSE(r.found);
    EXPECT_FALSE(r.failure.empty());
  }
}

TEST(RobustFit, DuplicatedMatchesDoNotCountTwice) {
  // Eight real matches, each repeated three times (as SIFT's extra orientations do),
  // are not the ten distinct matches a success needs.
  const Eigen::Matrix3d truth = sra_matrix({1.0, 1.0, 0.2, 5, 5});
  Correspondences c = make(truth, 8, 30, 0.1, 2);
  for (int rep = 0; rep < 2; ++rep)
    for (int i = 0; i < 8; ++i) {
      c.target.push_back(c.target[static_cast<std::size_t>(i)]);
      c.base.push_back(c.base[static_cast<std::size_t>(i)]);
    }
  const RobustFitResult r = fit_robust(c.target, c.base, {});
  EXPECT_FALSE(r.found);
  EXPECT_NE(r.failure.find("distinct"), std::string::npos) << r.failure;
}

TEST(NelderMead, MinimisesRosenbrock) {
  const auto rosenbrock = [](const Eigen::VectorXd& x) { return 100 * std::pow(x(1) - x(0) * x(0), 2) + std::pow(1 - x(0), 2); };
  NelderMeadOptions o;
  o.max_evaluations = 2000;
  o.x_tolerance = 1e-8;
  o.f_tolerance = 1e-14;
  const auto r = nelder_mead(rosenbrock, Eigen::Vector2d(-1.2, 1.0), o);
  EXPECT_EQ(r.termination, "converged");
  EXPECT_NEAR(r.x(0), 1.0, 1e-5);
  EXPECT_NEAR(r.x(1), 1.0, 1e-5);
}

}  // namespace
}  // namespace mrnav::reg
