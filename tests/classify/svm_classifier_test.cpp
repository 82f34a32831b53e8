// SVM on synthetic sets with known answers: separable blobs, overlapping
// Gaussians at a known Bayes accuracy, XOR that needs the RBF kernel, three
// classes; model files round-trip and refuse other features.

#include "classify/svm_classifier.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "core/error.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::classify {
namespace {

TrainingSet blobs(const std::vector<std::pair<int, std::array<double, 2>>>& centres, double sigma, std::size_t per_class,
                  unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  TrainingSet set;
  set.feature_names = {"x", "y"};
  for (std::size_t i = 0; i < per_class; ++i) {
    for (const auto& [label, c] : centres) set.add({c[0] + n(rng), 1000.0 * (c[1] + n(rng))}, label);  // y on another scale
  }
  return set;
}

TEST(Svm, SeparableBlobsAreClassifiedExactly) {
  const TrainingSet set = blobs({{-1, {0.0, 0.0}}, {1, {5.0, 5.0}}}, 0.5, 100, 1);
  SvmParameters p;
  p.kernel = SvmKernel::kLinear;
  const CrossValidation cv = cross_validate(set, p, 5);
  EXPECT_DOUBLE_EQ(cv.accuracy, 1.0);
  EXPECT_EQ(cv.confusion[0][1] + cv.confusion[1][0], 0u);
  const SvmClassifier m = SvmClassifier::train(set, p);
  const std::vector<double> pos{5.0, 5000.0}, neg{0.0, 0.0};
  EXPECT_EQ(m.predict(pos).label, 1);
  EXPECT_GT(m.predict(pos).decision_value, 0.0);  // > 0 means the larger label
  EXPECT_EQ(m.predict(neg).label, -1);
  EXPECT_LT(m.predict(neg).decision_value, 0.0);
}

TEST(Svm, OverlappingGaussiansReachTheBayesAccuracy) {
  // Means +-1 on x, sigma 1: the Bayes rule x > 0 is right with probability Phi(1) = 0.8413.
  TrainingSet set;
  set.feature_names = {"x"};
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 300; ++i) {
    set.add({-1.0 + n(rng)}, 0);
    set.add({1.0 + n(rng)}, 1);
  }
  SvmParameters p;
  p.kernel = SvmKernel::kLinear;
  const CrossValidation cv = cross_validate(set, p, 5);
  // 600 samples: the standard error of an accuracy near 0.84 is 0.015; 3.5 SE either side.
  EXPECT_NEAR(cv.accuracy, 0.8413, 0.055);
}

TEST(Svm, GridSearchFindsAnRbfForXor) {
  TrainingSet set;
  set.feature_names = {"x", "y"};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const double x = u(rng), y = u(rng);
    if (std::abs(x) < 0.1 || std::abs(y) < 0.1) continue;  // a margin around the axes
    set.add({x, y}, (x > 0) == (y > 0) ? 1 : 2);
  }
  const GridSearchResult r = grid_search(set, SvmParameters{});
  EXPECT_EQ(r.grid.size(), 11u * 10u);  // C 2^-5..2^15, gamma 2^-15..2^3 in steps of 2^2
  EXPECT_GT(r.best_cv.accuracy, 0.95);
  SvmParameters linear;
  linear.kernel = SvmKernel::kLinear;
  EXPECT_LT(cross_validate(set, linear, 5).accuracy, 0.75);  // a line cannot split XOR
  const json::Json report = r.to_json();
  EXPECT_EQ(report["grid"].size(), r.grid.size());
}

TEST(Svm, ThreeClasses) {
  const TrainingSet set = blobs({{1, {0.0, 0.0}}, {2, {4.0, 0.0}}, {3, {0.0, 4.0}}}, 0.4, 60, 4);
  const SvmClassifier m = SvmClassifier::train(set, SvmParameters{});
  EXPECT_EQ(m.classes(), (std::vector<int>{1, 2, 3}));
  const std::vector<double> s3{0.0, 4000.0};
  EXPECT_EQ(m.predict(s3).label, 3);
  EXPECT_DOUBLE_EQ(m.predict(s3).decision_value, 1.0);  // won both of its one-vs-one votes
  EXPECT_GT(cross_validate(set, SvmParameters{}, 5).accuracy, 0.98);
}

TEST(Svm, ClassWeightsShiftTheBoundary) {
  TrainingSet set;
  set.feature_names = {"x"};
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    set.add({-1.0 + n(rng)}, 0);
    set.add({1.0 + n(rng)}, 1);
  }
  SvmParameters plain, weighted;
  plain.kernel = weighted.kernel = SvmKernel::kLinear;
  weighted.class_weights = {{1, 10.0}};
  const std::vector<double> x{-0.3};
  // Errors on class 1 cost ten times more: the boundary moves toward class 0.
  EXPECT_GT(SvmClassifier::train(set, weighted).predict(x).decision_value, SvmClassifier::train(set, plain).predict(x).decision_value);
}

TEST(Svm, ModelFileRoundTripAndFeatureMismatch) {
  const TrainingSet set = blobs({{-1, {0.0, 0.0}}, {1, {2.0, 2.0}}}, 1.0, 80, 6);
  SvmClassifier m = SvmClassifier::train(set, SvmParameters{});
  m.set_training_report({{"note", "test"}});
  const auto path = testing::scratch_dir() / "model.json";
  m.save(path);
  const SvmClassifier back = SvmClassifier::load(path);
  EXPECT_EQ(back.feature_names(), set.feature_names);
  EXPECT_EQ(back.training_report()["note"], "test");
  for (const auto& s : set.samples) {
    EXPECT_EQ(back.predict(s).label, m.predict(s).label);
    EXPECT_DOUBLE_EQ(back.predict(s).decision_value, m.predict(s).decision_value);
  }
  EXPECT_NO_THROW(back.require_features({"x", "y"}, "pipeline"));
  try {
    back.require_features({"volume_mm3", "mean_intensity"}, "pipeline");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("volume_mm3"), std::string::npos);
  }
  const std::vector<double> three{1.0, 2.0, 3.0};
  EXPECT_THROW(back.predict(three), Error);
  // A damaged file is refused, naming the file.
  json::Json j = m.to_json();
  j["libsvm_model"] = "garbage";
  std::ofstream(path) << j.dump();
  EXPECT_THROW(SvmClassifier::load(path), Error);
  j = m.to_json();
  j["unexpected"] = 1;
  std::ofstream(path, std::ios::trunc) << j.dump();
  EXPECT_THROW(SvmClassifier::load(path), Error);
}

TEST(Svm, RefusesBadTrainingSets) {
  TrainingSet one_class;
  one_class.feature_names = {"x"};
  one_class.add({1.0}, 1);
  one_class.add({2.0}, 1);
  EXPECT_THROW(SvmClassifier::train(one_class, {}), Error);
  TrainingSet ragged = one_class;
  ragged.add({1.0, 2.0}, 2);
  EXPECT_THROW(SvmClassifier::train(ragged, {}), Error);
  EXPECT_THROW(kernel_from_string("sigmoid"), Error);
}

}  // namespace
}  // namespace mrnav::classify
