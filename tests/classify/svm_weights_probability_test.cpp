// Per-sample weights (replication) against libsvm's own class weights and
// against exact duplication; Platt probabilities against the Bayes posterior
// of two Gaussians; probability models survive the model file.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "classify/svm_classifier.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

TrainingSet overlapping(std::size_t per_class, unsigned seed) {
  // Means -1 (label 0) and +1 (label 1), sigma 1.
  TrainingSet set;
  set.feature_names = {"x"};
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (std::size_t i = 0; i < per_class; ++i) {
    set.add({-1.0 + n(rng)}, 0);
    set.add({1.0 + n(rng)}, 1);
  }
  return set;
}

double decision(const SvmClassifier& m, double x) { return m.predict(std::vector<double>{x}).decision_value; }

TEST(SvmSampleWeights, WeightingAClassEqualsLibsvmsClassWeight) {
  const TrainingSet base = overlapping(150, 4);
  TrainingSet weighted = base;
  weighted.weights.assign(base.samples.size(), 1.0);
  for (std::size_t i = 0; i < base.labels.size(); ++i) {
    if (base.labels[i] == 1) weighted.weights[i] = 3.0;
  }
  SvmParameters p;
  p.kernel = SvmKernel::kLinear;
  SvmParameters by_class = p;
  by_class.class_weights = {{1, 3.0}};
  const SvmClassifier a = SvmClassifier::train(weighted, p), b = SvmClassifier::train(base, by_class);
  // The same optimum solved to libsvm's tolerance eps = 1e-3 on the dual: the
  // decision values agree to a few 1e-3 over the data range.
  for (double x : {-2.0, -1.0, -0.5, 0.0, 0.5, 1.0}) EXPECT_NEAR(decision(a, x), decision(b, x), 1e-2) << x;
  // Upweighting class 1 moves the boundary towards class 0 (x < 0).
  EXPECT_GT(decision(a, 0.0), decision(SvmClassifier::train(base, p), 0.0) + 0.05);
}

TEST(SvmSampleWeights, FractionalWeightsScaleCAndZeroDrops) {
  const TrainingSet base = overlapping(60, 5);
  SvmParameters p;
  p.kernel = SvmKernel::kLinear;
  p.C = 2.0;
  TrainingSet half = base;
  half.weights.assign(base.samples.size(), 0.5);  // q = 2: one copy each at C / 2
  SvmParameters p1 = p;
  p1.C = 1.0;
  const SvmClassifier a = SvmClassifier::train(half, p), b = SvmClassifier::train(base, p1);
  for (double x : {-1.0, 0.0, 1.0}) EXPECT_DOUBLE_EQ(decision(a, x), decision(b, x));
  // Weight 0 equals leaving the sample out (scaling aside: keep the extremes in).
  TrainingSet dropped = base, removed = base;
  dropped.weights.assign(base.samples.size(), 1.0);
  dropped.weights[10] = 0.0;
  removed.samples.erase(removed.samples.begin() + 10);
  removed.labels.erase(removed.labels.begin() + 10);
  removed.add({-10.0}, 0, 0.0);  // keeps the learned ranges equal: both sets reach -10 and +10
  removed.add({10.0}, 1, 0.0);
  dropped.add({-10.0}, 0, 0.0);
  dropped.add({10.0}, 1, 0.0);
  for (double x : {-1.0, 0.0, 1.0}) {
    EXPECT_DOUBLE_EQ(decision(SvmClassifier::train(dropped, p), x), decision(SvmClassifier::train(removed, p), x));
  }
  TrainingSet bad = base;
  bad.weights.assign(base.samples.size(), 1.0);
  bad.weights[0] = -1.0;
  EXPECT_THROW(SvmClassifier::train(bad, p), Error);
  bad.weights.pop_back();
  EXPECT_THROW(SvmClassifier::train(bad, p), Error);
  TrainingSet one_class = base;
  one_class.weights.assign(base.samples.size(), 1.0);
  for (std::size_t i = 0; i < base.labels.size(); ++i) {
    if (base.labels[i] == 1) one_class.weights[i] = 0.0;
  }
  EXPECT_THROW(SvmClassifier::train(one_class, p), Error);
  // Cross-validation keeps working with weights.
  EXPECT_GT(cross_validate(half, p, 5).accuracy, 0.75);
}

TEST(SvmProbabilities, PlattMatchesTheBayesPosteriorOfTwoGaussians) {
  const TrainingSet set = overlapping(1000, 6);
  SvmParameters p;
  p.kernel = SvmKernel::kLinear;
  p.probability = true;
  const SvmClassifier m = SvmClassifier::train(set, p);
  ASSERT_TRUE(m.has_probabilities());
  for (double x : {-1.5, -0.5, 0.0, 0.5, 1.5}) {
    const SvmPrediction pr = m.predict(std::vector<double>{x});
    ASSERT_EQ(pr.probabilities.size(), 2u);
    EXPECT_NEAR(pr.probabilities[0] + pr.probabilities[1], 1.0, 1e-9);
    // Equal priors, sigma 1, means -+1: P(1 | x) = 1 / (1 + exp(-2 x)). A
    // linear decision value makes Platt's sigmoid logistic in x, so only the
    // fit's sampling error (2000 samples, internal 5-fold CV) remains.
    EXPECT_NEAR(pr.probabilities[1], 1.0 / (1.0 + std::exp(-2.0 * x)), 0.05) << x;
  }
  // Kept in the model file.
  const SvmClassifier back = SvmClassifier::from_json(m.to_json(), "test");
  EXPECT_TRUE(back.has_probabilities());
  EXPECT_DOUBLE_EQ(back.predict(std::vector<double>{0.7}).probabilities[1], m.predict(std::vector<double>{0.7}).probabilities[1]);
  json::Json lying = m.to_json();
  lying["probability"] = false;
  EXPECT_THROW(SvmClassifier::from_json(lying, "test"), Error);
  // Without probability: no probabilities, and old files without the key load.
  SvmParameters plain = p;
  plain.probability = false;
  const SvmClassifier q = SvmClassifier::train(set, plain);
  EXPECT_TRUE(q.predict(std::vector<double>{0.0}).probabilities.empty());
  json::Json old = q.to_json();
  old.erase("probability");
  EXPECT_FALSE(SvmClassifier::from_json(old, "old").has_probabilities());
}

TEST(SvmProbabilities, ThreeClassesSumToOneInClassOrder) {
  TrainingSet set;
  set.feature_names = {"x", "y"};
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 0.3);
  for (int i = 0; i < 60; ++i) {
    set.add({0.0 + n(rng), 0.0 + n(rng)}, 5);
    set.add({3.0 + n(rng), 0.0 + n(rng)}, 2);
    set.add({0.0 + n(rng), 3.0 + n(rng)}, 9);
  }
  SvmParameters p;
  p.probability = true;
  const SvmClassifier m = SvmClassifier::train(set, p);
  const SvmPrediction pr = m.predict(std::vector<double>{3.0, 0.0});
  ASSERT_EQ(pr.probabilities.size(), 3u);  // classes() = 2, 5, 9
  EXPECT_EQ(pr.label, 2);
  EXPECT_GT(pr.probabilities[0], 0.9);
  EXPECT_NEAR(pr.probabilities[0] + pr.probabilities[1] + pr.probabilities[2], 1.0, 1e-9);
}

}  // namespace
}  // namespace mrnav::classify
