#include "classify/svm_classifier.hpp"

#include <svm.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <unistd.h>

#include "core/error.hpp"
#include "core/staged_output.hpp"
#include "core/text.hpp"

namespace mrnav::classify {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFormat = "mrnav-svm-model";
constexpr int kFormatVersion = 1;

void silent(const char*) {}  // libsvm prints progress to stdout; a library must not

struct ModelDeleter {
  void operator()(svm_model* m) const { svm_free_and_destroy_model(&m); }
};
using ModelPtr = std::unique_ptr<svm_model, ModelDeleter>;

// libsvm 3.24 saves and loads only through files: a private temporary file.
class TempFile {
 public:
  TempFile() {
    static std::atomic<unsigned> counter{0};
    path_ = fs::temp_directory_path() /
            ("mrnav-svm-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".model");
  }
  ~TempFile() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

ModelPtr model_from_text(const std::string& text, std::string_view where) {
  // libsvm reports a malformed file on stderr itself: refuse the obvious cases first.
  if (text.rfind("svm_type c_svc\n", 0) != 0) {
    throw Error(ErrorCode::kInvalidInput, std::string(where) + ": libsvm_model is not a libsvm C-SVC model text");
  }
  TempFile tmp;
  {
    std::ofstream out(tmp.path(), std::ios::binary);
    out << text;
    if (!out) throw Error(ErrorCode::kUnavailable, std::string(where) + ": cannot write a temporary file for libsvm");
  }
  ModelPtr model(svm_load_model(tmp.path().c_str()));
  if (!model) throw Error(ErrorCode::kInvalidInput, std::string(where) + ": libsvm_model is not a valid libsvm model");
  if (svm_get_svm_type(model.get()) != C_SVC) {
    throw Error(ErrorCode::kInvalidInput, std::string(where) + ": libsvm_model is not a C-SVC model");
  }
  return model;
}

std::string model_to_text(const svm_model* model) {
  TempFile tmp;
  if (svm_save_model(tmp.path().c_str(), model) != 0) {
    throw Error(ErrorCode::kUnavailable, "SVM: libsvm could not save its model to a temporary file");
  }
  std::ifstream in(tmp.path(), std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Scaled samples as libsvm node rows (index 1..n, -1 terminated) that outlive training.
struct Problem {
  std::vector<std::vector<svm_node>> rows;
  std::vector<svm_node*> pointers;
  std::vector<double> y;
  svm_problem problem{};
};

std::vector<svm_node> to_nodes(const std::vector<double>& scaled) {
  std::vector<svm_node> nodes(scaled.size() + 1);
  for (std::size_t f = 0; f < scaled.size(); ++f) nodes[f] = {static_cast<int>(f + 1), scaled[f]};
  nodes.back() = {-1, 0.0};
  return nodes;
}

std::unique_ptr<Problem> make_problem(const std::vector<std::vector<double>>& samples, const std::vector<int>& labels,
                                      const FeatureScaling& scaling, const std::vector<std::size_t>& subset) {
  auto p = std::make_unique<Problem>();
  for (std::size_t i : subset) {
    p->rows.push_back(to_nodes(scaling.apply(samples[i])));
    p->y.push_back(labels[i]);
  }
  for (auto& r : p->rows) p->pointers.push_back(r.data());
  p->problem.l = static_cast<int>(p->rows.size());
  p->problem.y = p->y.data();
  p->problem.x = p->pointers.data();
  return p;
}

struct LibsvmParameter {
  svm_parameter param{};
  std::vector<int> weight_labels;
  std::vector<double> weights;
};

LibsvmParameter to_libsvm(const SvmParameters& p, std::size_t feature_count) {
  LibsvmParameter out;
  svm_parameter& s = out.param;
  s.svm_type = C_SVC;
  s.kernel_type = p.kernel == SvmKernel::kLinear ? LINEAR : p.kernel == SvmKernel::kPolynomial ? POLY : RBF;
  s.degree = p.degree;
  s.gamma = p.gamma > 0.0 ? p.gamma : 1.0 / static_cast<double>(feature_count);
  s.coef0 = p.coef0;
  s.cache_size = 100;
  s.eps = 1e-3;
  s.C = p.C;
  for (const auto& [label, w] : p.class_weights) {
    out.weight_labels.push_back(label);
    out.weights.push_back(w);
  }
  s.nr_weight = static_cast<int>(out.weights.size());
  s.weight_label = out.weight_labels.data();
  s.weight = out.weights.data();
  s.shrinking = 1;
  s.probability = p.probability ? 1 : 0;
  return out;
}

void validate(const TrainingSet& set) {
  if (set.feature_names.empty()) throw Error(ErrorCode::kInvalidInput, "SVM training: no feature names");
  if (set.samples.empty()) throw Error(ErrorCode::kInvalidInput, "SVM training: no samples");
  if (set.samples.size() != set.labels.size()) throw Error(ErrorCode::kInvalidInput, "SVM training: samples and labels differ in count");
  for (std::size_t i = 0; i < set.samples.size(); ++i) {
    if (set.samples[i].size() != set.feature_names.size()) {
      throw Error(ErrorCode::kInvalidInput, "SVM training: sample " + std::to_string(i) + " has " +
                                                std::to_string(set.samples[i].size()) + " values for " +
                                                std::to_string(set.feature_names.size()) + " features");
    }
    for (double v : set.samples[i]) {
      if (!std::isfinite(v)) throw Error(ErrorCode::kInvalidInput, "SVM training: sample " + std::to_string(i) + " holds a non-finite value");
    }
  }
  if (std::set<int>(set.labels.begin(), set.labels.end()).size() < 2) {
    throw Error(ErrorCode::kInvalidInput, "SVM training: the samples hold fewer than two classes");
  }
  if (!set.weights.empty()) {
    if (set.weights.size() != set.samples.size()) throw Error(ErrorCode::kInvalidInput, "SVM training: weights and samples differ in count");
    for (std::size_t i = 0; i < set.weights.size(); ++i) {
      if (!(set.weights[i] >= 0.0 && std::isfinite(set.weights[i]))) {
        throw Error(ErrorCode::kInvalidInput, "SVM training: sample " + std::to_string(i) + " has a negative or non-finite weight");
      }
    }
  }
}

// Replication for per-sample weights (see the header): the sample indices,
// each as often as its copies, and the divisor q of C.
struct Replication {
  std::vector<std::size_t> rows;
  int q = 1;
};

Replication replicate(const TrainingSet& set, int resolution) {
  Replication out;
  if (set.weights.empty()) {
    out.rows.resize(set.samples.size());
    for (std::size_t i = 0; i < out.rows.size(); ++i) out.rows[i] = i;
    return out;
  }
  resolution = std::max(1, resolution);
  out.q = resolution;
  for (int q = 1; q <= resolution; ++q) {
    const bool integral = std::all_of(set.weights.begin(), set.weights.end(), [&](double w) {
      return std::abs(w * q - std::round(w * q)) <= 1e-9 * std::max(1.0, w * q);
    });
    if (integral) {
      out.q = q;
      break;
    }
  }
  constexpr double kMaxRows = 1e6;
  double total = 0.0;
  for (double w : set.weights) total += std::round(w * out.q);
  if (total > kMaxRows) {
    throw Error(ErrorCode::kInvalidInput, "SVM training: the sample weights replicate to " + std::to_string(static_cast<long long>(total)) +
                                              " rows (more than 10^6); lower the weights or sample_weight_resolution");
  }
  for (std::size_t i = 0; i < set.samples.size(); ++i) {
    const auto copies = static_cast<std::size_t>(std::round(set.weights[i] * out.q));
    out.rows.insert(out.rows.end(), copies, i);
  }
  std::set<int> classes;
  for (std::size_t i : out.rows) classes.insert(set.labels[i]);
  if (classes.size() < 2) throw Error(ErrorCode::kInvalidInput, "SVM training: the samples of nonzero weight hold fewer than two classes");
  return out;
}

std::string bracketed(const std::vector<std::string>& v) { return "[" + join(v, ", ") + "]"; }

}  // namespace

struct SvmClassifier::State {
  std::vector<std::string> feature_names;
  FeatureScaling scaling;
  SvmParameters parameters;
  std::vector<int> classes;  // ascending
  std::string libsvm_text;
  ModelPtr model;
  json::Json report = json::Json::object();
};

std::string to_string(SvmKernel kernel) {
  switch (kernel) {
    case SvmKernel::kLinear: return "linear";
    case SvmKernel::kPolynomial: return "polynomial";
    case SvmKernel::kRbf: return "rbf";
  }
  return "rbf";
}

SvmKernel kernel_from_string(std::string_view name) {
  if (name == "linear") return SvmKernel::kLinear;
  if (name == "polynomial") return SvmKernel::kPolynomial;
  if (name == "rbf") return SvmKernel::kRbf;
  throw Error(ErrorCode::kInvalidInput, "SVM kernel \"" + std::string(name) + "\": expected linear, polynomial or rbf");
}

void TrainingSet::add(std::vector<double> sample, int label, double weight) {
  if (weight != 1.0 && weights.size() < samples.size()) weights.resize(samples.size(), 1.0);
  samples.push_back(std::move(sample));
  labels.push_back(label);
  if (!weights.empty()) weights.push_back(weight);
}

FeatureScaling FeatureScaling::learn(const std::vector<std::vector<double>>& samples) {
  FeatureScaling s;
  if (samples.empty()) return s;
  s.lower = samples.front();
  s.upper = samples.front();
  for (const auto& row : samples) {
    for (std::size_t f = 0; f < row.size(); ++f) {
      s.lower[f] = std::min(s.lower[f], row[f]);
      s.upper[f] = std::max(s.upper[f], row[f]);
    }
  }
  return s;
}

FeatureScaling FeatureScaling::identity(std::size_t features) {
  FeatureScaling s;
  s.lower.assign(features, -1.0);
  s.upper.assign(features, 1.0);
  return s;
}

std::vector<double> FeatureScaling::apply(std::span<const double> sample) const {
  std::vector<double> out(sample.size());
  for (std::size_t f = 0; f < sample.size(); ++f) {
    const double range = upper[f] - lower[f];
    out[f] = range > 0.0 ? -1.0 + 2.0 * (sample[f] - lower[f]) / range : 0.0;
  }
  return out;
}

json::Json CrossValidation::to_json() const {
  return {{"accuracy", accuracy}, {"classes", classes}, {"confusion", confusion}};
}

json::Json GridSearchResult::to_json() const {
  json::Json points = json::Json::array();
  for (const auto& g : grid) points.push_back({g.log2_c, g.log2_gamma, g.accuracy});
  return {{"best_C", best.C},
          {"best_gamma", best.gamma},
          {"cross_validation", best_cv.to_json()},
          {"grid_columns", {"log2_C", "log2_gamma", "accuracy"}},
          {"grid", points}};
}

SvmClassifier SvmClassifier::train(const TrainingSet& set, const SvmParameters& parameters) {
  validate(set);
  svm_set_print_string_function(&silent);
  auto state = std::make_shared<State>();
  state->feature_names = set.feature_names;
  state->scaling = parameters.range_scaling ? FeatureScaling::learn(set.samples) : FeatureScaling::identity(set.feature_names.size());
  state->parameters = parameters;
  if (state->parameters.gamma <= 0.0) state->parameters.gamma = 1.0 / static_cast<double>(set.feature_names.size());
  const Replication rep = replicate(set, parameters.sample_weight_resolution);
  const auto problem = make_problem(set.samples, set.labels, state->scaling, rep.rows);
  LibsvmParameter lp = to_libsvm(state->parameters, set.feature_names.size());
  lp.param.C = state->parameters.C / rep.q;
  if (const char* bad = svm_check_parameter(&problem->problem, &lp.param)) {
    throw Error(ErrorCode::kInvalidInput, std::string("SVM training: ") + bad);
  }
  ModelPtr trained(svm_train(&problem->problem, &lp.param));
  // The trained model points into `problem`: keep its saved text and reload
  // it, so the classifier in memory is exactly the one a file gives back.
  state->libsvm_text = model_to_text(trained.get());
  state->model = model_from_text(state->libsvm_text, "SVM training");
  std::set<int> classes(set.labels.begin(), set.labels.end());
  state->classes.assign(classes.begin(), classes.end());
  return SvmClassifier(std::move(state));
}

SvmPrediction SvmClassifier::predict(std::span<const double> sample) const {
  const State& s = *state_;
  if (sample.size() != s.feature_names.size()) {
    throw Error(ErrorCode::kInvalidInput, "SVM predict: " + std::to_string(sample.size()) + " values for the model's " +
                                              std::to_string(s.feature_names.size()) + " features " + bracketed(s.feature_names));
  }
  const std::vector<svm_node> nodes = to_nodes(s.scaling.apply(sample));
  const int nr_class = svm_get_nr_class(s.model.get());
  std::vector<double> dec(static_cast<std::size_t>(nr_class * (nr_class - 1) / 2));
  SvmPrediction p;
  p.label = static_cast<int>(svm_predict_values(s.model.get(), nodes.data(), dec.data()));
  std::vector<int> model_labels(static_cast<std::size_t>(nr_class));
  svm_get_labels(s.model.get(), model_labels.data());
  if (nr_class == 2) {
    // libsvm's value is positive for model_labels[0]: orient it to the larger label.
    p.decision_value = model_labels[0] > model_labels[1] ? dec[0] : -dec[0];
  } else {
    std::vector<int> votes(static_cast<std::size_t>(nr_class), 0);
    std::size_t pair = 0;
    for (int a = 0; a < nr_class; ++a) {
      for (int b = a + 1; b < nr_class; ++b) ++votes[static_cast<std::size_t>(dec[pair++] > 0 ? a : b)];
    }
    const auto winner = std::find(model_labels.begin(), model_labels.end(), p.label) - model_labels.begin();
    p.decision_value = static_cast<double>(votes[static_cast<std::size_t>(winner)]) / (nr_class - 1);
  }
  if (svm_check_probability_model(s.model.get())) {
    std::vector<double> prob(static_cast<std::size_t>(nr_class));
    svm_predict_probability(s.model.get(), nodes.data(), prob.data());
    p.probabilities.assign(s.classes.size(), 0.0);
    for (int c = 0; c < nr_class; ++c) {
      const auto at = std::lower_bound(s.classes.begin(), s.classes.end(), model_labels[static_cast<std::size_t>(c)]) - s.classes.begin();
      p.probabilities[static_cast<std::size_t>(at)] = prob[static_cast<std::size_t>(c)];
    }
  }
  return p;
}

const std::vector<std::string>& SvmClassifier::feature_names() const { return state_->feature_names; }
const SvmParameters& SvmClassifier::parameters() const { return state_->parameters; }
const std::vector<int>& SvmClassifier::classes() const { return state_->classes; }
bool SvmClassifier::has_probabilities() const { return svm_check_probability_model(state_->model.get()) != 0; }
const json::Json& SvmClassifier::training_report() const { return state_->report; }

void SvmClassifier::set_training_report(json::Json report) {
  auto copy = std::make_shared<State>();
  copy->feature_names = state_->feature_names;
  copy->scaling = state_->scaling;
  copy->parameters = state_->parameters;
  copy->classes = state_->classes;
  copy->libsvm_text = state_->libsvm_text;
  copy->model = model_from_text(copy->libsvm_text, "SVM model");
  copy->report = std::move(report);
  state_ = std::move(copy);
}

void SvmClassifier::require_features(const std::vector<std::string>& expected, std::string_view where) const {
  if (expected != state_->feature_names) {
    throw Error(ErrorCode::kInvalidInput, std::string(where) + ": the model was trained on features " +
                                              bracketed(state_->feature_names) + " but the pipeline computes " + bracketed(expected));
  }
}

json::Json SvmClassifier::to_json() const {
  const State& s = *state_;
  json::Json weights = json::Json::array();
  for (const auto& [label, w] : s.parameters.class_weights) weights.push_back({label, w});
  return {{"format", kFormat},
          {"version", kFormatVersion},
          {"features", s.feature_names},
          {"scaling", {{"lower", s.scaling.lower}, {"upper", s.scaling.upper}}},
          {"kernel", to_string(s.parameters.kernel)},
          {"C", s.parameters.C},
          {"gamma", s.parameters.gamma},
          {"degree", s.parameters.degree},
          {"coef0", s.parameters.coef0},
          {"class_weights", weights},
          {"probability", s.parameters.probability},
          {"range_scaling", s.parameters.range_scaling},
          {"classes", s.classes},
          {"training", s.report},
          {"libsvm_model", s.libsvm_text}};
}

SvmClassifier SvmClassifier::from_json(const json::Json& model, std::string_view where) {
  const std::string w(where);
  json::ObjectReader r(model, w);
  if (r.required<std::string>("format") != kFormat) throw Error(ErrorCode::kInvalidInput, w + ": not an mrnav SVM model (format)");
  if (const int v = r.required<int>("version"); v != kFormatVersion) {
    throw Error(ErrorCode::kInvalidInput, w + ": model version " + std::to_string(v) + ", this mrnav reads version " +
                                              std::to_string(kFormatVersion));
  }
  auto state = std::make_shared<State>();
  state->feature_names = r.required<std::vector<std::string>>("features");
  json::ObjectReader scaling(r.child("scaling"), r.child_where("scaling"));
  state->scaling.lower = scaling.required<std::vector<double>>("lower");
  state->scaling.upper = scaling.required<std::vector<double>>("upper");
  scaling.finish();
  if (state->scaling.lower.size() != state->feature_names.size() || state->scaling.upper.size() != state->feature_names.size()) {
    throw Error(ErrorCode::kInvalidInput, w + ": scaling has another length than the feature list");
  }
  state->parameters.kernel = kernel_from_string(r.required<std::string>("kernel"));
  state->parameters.C = r.required<double>("C");
  state->parameters.gamma = r.required<double>("gamma");
  state->parameters.degree = r.required<int>("degree");
  state->parameters.coef0 = r.required<double>("coef0");
  for (const auto& pair : r.required<std::vector<std::pair<int, double>>>("class_weights")) {
    state->parameters.class_weights.push_back(pair);
  }
  r.optional("probability", state->parameters.probability);  // absent in models from before probabilities
  r.optional("range_scaling", state->parameters.range_scaling);  // absent in models from before it (all range-scaled)
  state->classes = r.required<std::vector<int>>("classes");
  r.optional("training", state->report);
  state->libsvm_text = r.required<std::string>("libsvm_model");
  r.finish();
  state->model = model_from_text(state->libsvm_text, w);
  if (state->parameters.probability != (svm_check_probability_model(state->model.get()) != 0)) {
    throw Error(ErrorCode::kInvalidInput, w + ": \"probability\" disagrees with the libsvm model (probA/probB)");
  }
  const int nr_class = svm_get_nr_class(state->model.get());
  std::vector<int> labels(static_cast<std::size_t>(nr_class));
  svm_get_labels(state->model.get(), labels.data());
  std::sort(labels.begin(), labels.end());
  if (labels != state->classes) throw Error(ErrorCode::kInvalidInput, w + ": classes differ from the libsvm model's labels");
  return SvmClassifier(std::move(state));
}

void SvmClassifier::save(const fs::path& path) const {
  StagedPath staged(path, StagedPath::Kind::kFile);
  {
    std::ofstream out(staged.staging(), std::ios::binary);
    out << to_json().dump(1) << "\n";
    if (!out) throw Error(ErrorCode::kUnavailable, path.string() + ": cannot write the model");
  }
  staged.commit();
}

SvmClassifier SvmClassifier::load(const fs::path& path) { return from_json(json::parse_file(path), path.string()); }

CrossValidation cross_validate(const TrainingSet& set, const SvmParameters& parameters, std::size_t folds) {
  validate(set);
  if (folds < 2) throw Error(ErrorCode::kInvalidInput, "cross-validation: need at least 2 folds");
  std::map<int, std::size_t> seen;
  std::vector<std::size_t> fold_of(set.samples.size());
  for (std::size_t i = 0; i < set.samples.size(); ++i) fold_of[i] = seen[set.labels[i]]++ % folds;
  CrossValidation cv;
  for (const auto& [label, count] : seen) cv.classes.push_back(label);
  cv.confusion.assign(cv.classes.size(), std::vector<std::size_t>(cv.classes.size(), 0));
  auto class_index = [&](int label) {
    return static_cast<std::size_t>(std::lower_bound(cv.classes.begin(), cv.classes.end(), label) - cv.classes.begin());
  };
  std::size_t correct = 0;
  for (std::size_t f = 0; f < folds; ++f) {
    TrainingSet train{set.feature_names, {}, {}, {}};
    std::vector<std::size_t> test;
    for (std::size_t i = 0; i < set.samples.size(); ++i) {
      if (fold_of[i] == f) test.push_back(i);
      else train.add(set.samples[i], set.labels[i], set.weights.empty() ? 1.0 : set.weights[i]);
    }
    if (test.empty()) continue;
    if (std::set<int>(train.labels.begin(), train.labels.end()).size() < 2) {  // (zero weights: replicate() refuses)
      throw Error(ErrorCode::kInvalidInput, "cross-validation: a fold leaves fewer than two classes to train on (too few samples)");
    }
    const SvmClassifier model = SvmClassifier::train(train, parameters);
    for (std::size_t i : test) {
      const int predicted = model.predict(set.samples[i]).label;
      if (predicted == set.labels[i]) ++correct;
      ++cv.confusion[class_index(set.labels[i])][class_index(predicted)];
    }
  }
  cv.accuracy = static_cast<double>(correct) / static_cast<double>(set.samples.size());
  return cv;
}

GridSearchResult grid_search(const TrainingSet& set, const SvmParameters& base, const GridSearchOptions& o) {
  GridSearchResult result;
  double best = -1.0;
  const bool uses_gamma = base.kernel != SvmKernel::kLinear;
  for (int lc = o.log2_c_min; lc <= o.log2_c_max; lc += std::max(1, o.log2_c_step)) {
    for (int lg = o.log2_gamma_min; lg <= (uses_gamma ? o.log2_gamma_max : o.log2_gamma_min); lg += std::max(1, o.log2_gamma_step)) {
      SvmParameters p = base;
      p.C = std::ldexp(1.0, lc);
      p.gamma = uses_gamma ? std::ldexp(1.0, lg) : base.gamma;
      const CrossValidation cv = cross_validate(set, p, o.folds);
      result.grid.push_back({static_cast<double>(lc), uses_gamma ? static_cast<double>(lg) : 0.0, cv.accuracy});
      if (cv.accuracy > best) {
        best = cv.accuracy;
        result.best = p;
        result.best_cv = cv;
      }
    }
  }
  return result;
}

}  // namespace mrnav::classify
