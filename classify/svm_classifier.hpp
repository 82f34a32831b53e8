#pragma once
// Support vector classification through libsvm (thesis 4.2.4): C-SVC with
// linear, polynomial or RBF kernel, features scaled to [-1, 1] by ranges
// learned on the training set and stored with the model, k-fold
// cross-validation and a grid search over powers of two of C and gamma
// (libsvm's guide: C = 2^-5..2^15, gamma = 2^-15..2^3, 5 folds). A model file
// holds the feature names, scaling, kernel, parameters, the training report
// and libsvm's own model text; loading it against another feature list fails.
//
// Per-sample weights: Debian's libsvm (3.24) has no weighted-instance
// variant, and class weights cannot weight single samples, so a sample of
// weight w is replicated m = round(w q) times and C becomes C / q. For the
// C-SVC primal, m copies of a sample are exactly one sample with penalty m C
// (the copies' slacks are equal at the optimum), so integer weights (q = 1)
// are exact and others are rounded to multiples of 1/q: q is the smallest
// integer up to sample_weight_resolution that makes every w q integral,
// else sample_weight_resolution. Weight 0 (or below 1/2q) drops a sample.
// The cost is the replicated set's size (refused above 10^6 rows).
//
// Probabilities: libsvm's -b 1 (Platt scaling fitted by an internal 5-fold
// cross-validation; pairwise coupling for more classes). The sigmoid is part
// of libsvm's model text, so the model file keeps it.
// libsvm types stay in the .cpp (STYLE.md).

#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/json.hpp"

namespace mrnav::classify {

enum class SvmKernel { kLinear, kPolynomial, kRbf };
std::string to_string(SvmKernel kernel);
SvmKernel kernel_from_string(std::string_view name);  // "linear" | "polynomial" | "rbf"

struct SvmParameters {
  SvmKernel kernel = SvmKernel::kRbf;
  double C = 1.0;
  double gamma = 0.0;  // 0: 1 / number of features
  int degree = 3;      // polynomial kernel
  double coef0 = 0.0;  // polynomial kernel
  std::vector<std::pair<int, double>> class_weights;  // C of class `label` is weight x C
  bool probability = false;  // fit Platt scaling (libsvm -b 1): SvmPrediction::probabilities
  // true: features scaled to [-1, 1] by their training ranges (above); false: given to libsvm as they
  // are (identity scaling), for feature sets already weighted by hand (the oocyte check's roundness x18).
  bool range_scaling = true;
  // Largest q of the per-sample weight rounding (see above); training only, not stored.
  int sample_weight_resolution = 8;
};

struct TrainingSet {
  std::vector<std::string> feature_names;
  std::vector<std::vector<double>> samples;  // one row per object, in feature_names order
  std::vector<int> labels;
  std::vector<double> weights;  // per sample, >= 0; empty: all 1
  void add(std::vector<double> sample, int label, double weight = 1.0);
};

// Min/max of each feature on the training set, mapped to [-1, 1]; a feature
// that is constant in training maps to 0.
struct FeatureScaling {
  std::vector<double> lower, upper;
  static FeatureScaling learn(const std::vector<std::vector<double>>& samples);
  static FeatureScaling identity(std::size_t features);  // lower -1, upper 1: apply() changes nothing
  std::vector<double> apply(std::span<const double> sample) const;
};

struct SvmPrediction {
  int label = 0;
  // Two classes: libsvm's decision value oriented so that > 0 means the
  // larger label. More classes: the share of one-vs-one votes won by `label`.
  double decision_value = 0.0;
  // P(class | sample) in classes() order (sum 1) from a model trained with
  // probability; empty otherwise. libsvm takes `label` from the decision
  // values, so near the boundary the most probable class may differ from it.
  std::vector<double> probabilities;
};

struct CrossValidation {
  double accuracy = 0.0;
  std::vector<int> classes;                          // ascending
  std::vector<std::vector<std::size_t>> confusion;   // [true class][predicted class]
  json::Json to_json() const;
};

struct GridSearchOptions {
  int log2_c_min = -5, log2_c_max = 15, log2_c_step = 2;
  int log2_gamma_min = -15, log2_gamma_max = 3, log2_gamma_step = 2;
  std::size_t folds = 5;
};

struct GridPoint {
  double log2_c = 0.0, log2_gamma = 0.0, accuracy = 0.0;
};

struct GridSearchResult {
  SvmParameters best;
  CrossValidation best_cv;
  std::vector<GridPoint> grid;  // every point tried (gamma ignored for the linear kernel)
  json::Json to_json() const;
};

class SvmClassifier {
 public:
  // Throws mrnav::Error(kInvalidInput) for an empty set, ragged rows, fewer
  // than two classes or non-finite values.
  static SvmClassifier train(const TrainingSet& set, const SvmParameters& parameters);

  // Throws mrnav::Error(kInvalidInput) when the sample length differs from the feature list.
  SvmPrediction predict(std::span<const double> sample) const;

  const std::vector<std::string>& feature_names() const;
  const SvmParameters& parameters() const;
  const std::vector<int>& classes() const;
  bool has_probabilities() const;
  // Throws mrnav::Error(kInvalidInput) naming both lists when the model was trained on other features.
  void require_features(const std::vector<std::string>& expected, std::string_view where) const;

  // A report kept in the model file (cross-validation, grid search, data description).
  void set_training_report(json::Json report);
  const json::Json& training_report() const;

  json::Json to_json() const;
  static SvmClassifier from_json(const json::Json& model, std::string_view where);
  void save(const std::filesystem::path& path) const;  // staged: nothing half-written
  static SvmClassifier load(const std::filesystem::path& path);

 private:
  struct State;
  explicit SvmClassifier(std::shared_ptr<const State> state) : state_(std::move(state)) {}
  std::shared_ptr<const State> state_;
};

// Stratified k-fold cross-validation: the i-th sample of each class (in input
// order) goes to fold i mod k, so the result is deterministic. Sample weights
// act in training only (copies never straddle folds); accuracy counts samples.
CrossValidation cross_validate(const TrainingSet& set, const SvmParameters& parameters, std::size_t folds);

// The (C, gamma) of highest cross-validated accuracy (ties: the smaller C, then
// the smaller gamma); `base` gives the kernel and the rest of the parameters.
GridSearchResult grid_search(const TrainingSet& set, const SvmParameters& base, const GridSearchOptions& options = {});

}  // namespace mrnav::classify
