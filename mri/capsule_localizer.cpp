#include "mri/capsule_localizer.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>

#include "classify/synthetic_capsule_scene.hpp"
#include "core/error.hpp"
#include "core/nrrd.hpp"
#include "core/staged_output.hpp"
#include "mri/dicom_series.hpp"

namespace mrnav::mri {
namespace fs = std::filesystem;
namespace {

constexpr double kMmPerM = 1e3;
constexpr double kVolumeGuardFactor = 1.5;

// The component holding the voxel nearest to a patient point, or -1. In a one-slice frame the
// point is projected onto the slice (a capsule above or below a 2D slice labels its artifact there).
// When that voxel is not in an object (a simulated artifact's core is speckled: spins of every phase
// sum to tissue-like values in some voxels), the object voxel nearest to the point within
// `search_m` counts.
int component_at(const classify::PipelineResult& r, const Eigen::Vector3d& p_patient_m, double search_m) {
  const VolumeGeometry& g = r.components.geometry;
  const Eigen::Vector3d centre = g.patient_to_index(p_patient_m);
  Eigen::Vector3d ijk = centre.array().round();
  if (g.dims[2] == 1) ijk.z() = 0.0;
  if (g.contains_index(ijk)) {
    const int c = r.components.component_at(static_cast<std::size_t>(ijk.x()), static_cast<std::size_t>(ijk.y()),
                                            static_cast<std::size_t>(ijk.z()));
    if (c >= 0) return c;
  }
  int best = -1;
  double best_m = search_m;
  long reach[3];
  for (int a = 0; a < 3; ++a) reach[a] = g.dims[a] == 1 ? 0 : static_cast<long>(std::ceil(search_m / g.spacing_m[a]));
  for (long dk = -reach[2]; dk <= reach[2]; ++dk)
    for (long dj = -reach[1]; dj <= reach[1]; ++dj)
      for (long di = -reach[0]; di <= reach[0]; ++di) {
        const Eigen::Vector3d q = ijk + Eigen::Vector3d(double(di), double(dj), double(dk));
        if (!g.contains_index(q)) continue;
        const int c = r.components.component_at(static_cast<std::size_t>(q.x()), static_cast<std::size_t>(q.y()),
                                                static_cast<std::size_t>(q.z()));
        if (c < 0) continue;
        Eigen::Vector3d d = (g.index_to_patient(q) - p_patient_m);
        if (g.dims[2] == 1) d -= d.dot(g.slice_normal()) * g.slice_normal();
        if (d.norm() <= best_m) best = c, best_m = d.norm();
      }
  return best;
}

}  // namespace

Volume<float> read_localize_input(const fs::path& path) {
  if (!fs::exists(path)) throw Error(ErrorCode::kNotFound, path.string() + ": no such file or folder");
  if (path.extension() == ".nrrd" || path.extension() == ".nhdr") return read_nrrd(path);
  return read_single_volume(path);
}

CapsuleLocalizer::CapsuleLocalizer(classify::Pipeline pipeline, classify::SvmClassifier model)
    : pipeline_(std::move(pipeline)), model_(std::move(model)) {
  if (!pipeline_.has_classifier()) {
    throw Error(ErrorCode::kInvalidInput, "pipeline " + pipeline_.name() + ": has no svm node to classify objects");
  }
  model_.require_features(pipeline_.feature_names(), "pipeline " + pipeline_.name());
}

CapsuleLocalizer CapsuleLocalizer::with_default_model() {
  const std::string_view text = default_capsule_model_text();
  if (text.empty()) {
    throw Error(ErrorCode::kNotFound, "no default capsule model was built into mrnav: train one (docs/classify.md) and pass --model");
  }
  return CapsuleLocalizer(classify::pipeline_from_name_or_file("capsule-mri"),
                          classify::SvmClassifier::from_json(json::parse_text(text, "built-in capsule model"), "built-in capsule model"));
}

std::optional<double> CapsuleLocalizer::readout_bias_px(const std::string& sequence_type, double bandwidth_Hz_per_px) const {
  const json::Json& report = model_.training_report();
  if (!report.is_object() || !report.contains("readout_bias") || !report["readout_bias"].contains(sequence_type)) return std::nullopt;
  const json::Json& bias = report["readout_bias"][sequence_type];
  if (bias.contains("hz") && std::isfinite(bandwidth_Hz_per_px) && bandwidth_Hz_per_px > 0.0)
    return bias["hz"].get<double>() / bandwidth_Hz_per_px;
  return bias.at("px").get<double>();
}

bool CapsuleLocalizer::correct_readout_bias(const std::string& sequence_type, const Eigen::Vector3d& read_axis,
                                             double read_voxel_m, double bandwidth_Hz_per_px) {
  const std::optional<double> px = readout_bias_px(sequence_type, bandwidth_Hz_per_px);
  if (!px) return false;
  position_bias_m_ = *px * read_voxel_m * read_axis.normalized();
  return true;
}

CapsuleClass capsule_class(const classify::ObjectFeatures& f, const classify::SvmPrediction& p, const classify::SvmClassifier& model) {
  // An RBF model extrapolates badly: an object far outside the volumes of the capsule artifacts it
  // was trained on (a factor 1.5 beyond either end) is not called a capsule, whatever its score.
  double lo_m3 = 0.0, hi_m3 = std::numeric_limits<double>::infinity();
  const json::Json& report = model.training_report();
  if (report.is_object() && report.contains("capsule_volume_mm3") && report["capsule_volume_mm3"].at(1).get<double>() > 0.0) {
    lo_m3 = report["capsule_volume_mm3"].at(0).get<double>() * 1e-9 / kVolumeGuardFactor;
    hi_m3 = report["capsule_volume_mm3"].at(1).get<double>() * 1e-9 * kVolumeGuardFactor;
  }
  CapsuleClass c;
  c.score = p.decision_value;
  const bool capsule = p.label == kCapsuleLabel && f.volume_m3 >= lo_m3 && f.volume_m3 <= hi_m3;
  c.name = capsule ? "capsule" : f.touches_border ? "background" : "anatomy";
  // The score says the class: an object the volume guard refuses scores by how far its volume lies
  // outside the guard's range (log_1.5 of the ratio, negative), not by the SVM's extrapolation.
  if (!capsule && c.score > 0.0)
    c.score = -std::log(std::max(lo_m3 / f.volume_m3, f.volume_m3 / hi_m3)) / std::log(kVolumeGuardFactor) - 1e-9;
  return c;
}

std::vector<CapsuleDetection> CapsuleLocalizer::localize(const Volume<float>& volume) const {
  const classify::PipelineResult r = pipeline_.run(volume, &model_);
  std::vector<CapsuleDetection> out;
  for (std::size_t i = 0; i < r.objects.size(); ++i) {
    const classify::ObjectFeatures& f = r.objects[i];
    CapsuleDetection d;
    d.centroid_patient_m = f.centroid_patient_m - position_bias_m_;
    d.volume_m3 = f.volume_m3;
    d.mean_intensity = f.intensity.mean;
    d.touches_border = f.touches_border;
    const CapsuleClass c = capsule_class(f, r.predictions.at(i), model_);
    d.object_class = c.name;
    d.score = c.score;
    out.push_back(std::move(d));
  }
  return out;
}

json::Json detections_json(const std::vector<CapsuleDetection>& detections) {
  json::Json out = json::Json::array();
  for (const auto& d : detections) {
    const Eigen::Vector3d c = d.centroid_patient_m * kMmPerM;
    json::Json o = {{"centroid_mm", {c.x(), c.y(), c.z()}},
                    {"volume_mm3", d.volume_m3 * 1e9},
                    {"mean_intensity", d.mean_intensity},
                    {"class", d.object_class},
                    {"score", d.score},
                    {"method", d.method}};
    if (d.fit) {
      const Eigen::Vector3d u = d.fit->uncertainty_m * kMmPerM;
      o["uncertainty_mm"] = {u.x(), u.y(), u.z()};
      o["fit"] = {{"residual", d.fit->residual},
                  {"explained", d.fit->explained},
                  {"iterations", d.fit->iterations},
                  {"moment_A_m2", d.fit->moment_A_m2}};
    } else {
      o["uncertainty_mm"] = nullptr;
      o["fit"] = nullptr;
    }
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<LabelledVolume> read_training_folder(const fs::path& folder) {
  if (!fs::is_directory(folder)) throw Error(ErrorCode::kNotFound, folder.string() + ": not a folder");
  std::vector<fs::path> volumes;
  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".nrrd") volumes.push_back(e.path());
  }
  std::sort(volumes.begin(), volumes.end());
  if (volumes.empty()) throw Error(ErrorCode::kInvalidInput, folder.string() + ": no .nrrd training volumes");
  std::vector<LabelledVolume> out;
  for (const auto& path : volumes) {
    fs::path labels = path;
    labels.replace_extension(".json");
    if (!fs::exists(labels)) throw Error(ErrorCode::kInvalidInput, labels.string() + ": missing label file for " + path.filename().string());
    const json::Json label_json = json::parse_file(labels);  // the reader keeps a reference
    json::ObjectReader r(label_json, labels.string());
    LabelledVolume v;
    v.name = path.stem().string();
    for (const auto& c : r.required<std::vector<std::array<double, 3>>>("capsules_mm")) {
      v.capsule_centers_patient_m.emplace_back(c[0] / kMmPerM, c[1] / kMmPerM, c[2] / kMmPerM);
    }
    r.finish();
    v.volume = read_nrrd(path);
    out.push_back(std::move(v));
  }
  return out;
}

void write_training_volume(const LabelledVolume& v, const fs::path& folder) {
  fs::create_directories(folder);
  write_nrrd(v.volume, folder / (v.name + ".nrrd"));
  json::Json centres = json::Json::array();
  for (const auto& c : v.capsule_centers_patient_m) centres.push_back({c.x() * kMmPerM, c.y() * kMmPerM, c.z() * kMmPerM});
  StagedPath staged(folder / (v.name + ".json"), StagedPath::Kind::kFile);
  std::ofstream(staged.staging()) << json::Json{{"capsules_mm", centres}}.dump(1) << "\n";
  staged.commit();
}

std::vector<LabelledVolume> synthetic_training_set(std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<LabelledVolume> out;
  for (std::size_t n = 0; n < count; ++n) {
    const classify::SyntheticScene scene = classify::random_scene(classify::default_scene_geometry(), n % 3, 2 + n % 3, rng);
    LabelledVolume v;
    v.name = "synthetic_" + std::to_string(n);
    v.volume = classify::render_scene(scene, seed * 1000u + static_cast<unsigned>(n));
    for (const auto& c : scene.capsules) v.capsule_centers_patient_m.push_back(c.center_m);
    out.push_back(std::move(v));
  }
  return out;
}

classify::SvmClassifier train_capsule_model(const classify::Pipeline& pipeline, const std::vector<LabelledVolume>& data,
                                            const CapsuleTrainingOptions& options) {
  classify::TrainingSet set;
  set.feature_names = pipeline.feature_names();
  if (set.feature_names.empty()) throw Error(ErrorCode::kInvalidInput, "pipeline " + pipeline.name() + ": has no features node to train on");
  std::size_t capsules_listed = 0, capsules_missed = 0, capsules_merged = 0;
  json::Json missed = json::Json::array(), merged = json::Json::array();
  for (const LabelledVolume& v : data) {
    const classify::PipelineResult r = pipeline.run(v.volume);
    std::vector<int> labels(r.objects.size(), kNonCapsuleLabel);
    for (const auto& c : v.capsule_centers_patient_m) {
      ++capsules_listed;
      const int component = component_at(r, c, options.label_search_m);
      if (component < 0) {
        ++capsules_missed;
        missed.push_back({{"volume", v.name}, {"centre_mm", {c.x() * kMmPerM, c.y() * kMmPerM, c.z() * kMmPerM}}});
        continue;
      }
      if (options.max_capsule_volume_m3 > 0.0 && r.objects[static_cast<std::size_t>(component)].volume_m3 > options.max_capsule_volume_m3) {
        ++capsules_merged;
        merged.push_back({{"volume", v.name}, {"centre_mm", {c.x() * kMmPerM, c.y() * kMmPerM, c.z() * kMmPerM}},
                          {"object_volume_mm3", r.objects[static_cast<std::size_t>(component)].volume_m3 * 1e9}});
        labels[static_cast<std::size_t>(component)] = 0;  // left out
        continue;
      }
      if (labels[static_cast<std::size_t>(component)] != 0) labels[static_cast<std::size_t>(component)] = kCapsuleLabel;
    }
    for (std::size_t i = 0; i < r.objects.size(); ++i)
      if (labels[i] != 0) set.add(r.feature_rows[i], labels[i]);
  }
  classify::SvmParameters base;
  base.kernel = options.kernel;
  base.class_weights = options.class_weights;
  const classify::GridSearchResult grid = classify::grid_search(set, base, options.grid);
  classify::SvmClassifier model = classify::SvmClassifier::train(set, grid.best);
  const auto positives = static_cast<std::size_t>(std::count(set.labels.begin(), set.labels.end(), kCapsuleLabel));
  // The capsule artifacts' volume range, for the localiser's guard against extrapolation.
  double smallest_mm3 = 0.0, largest_mm3 = 0.0;
  const auto volume_column = std::find(set.feature_names.begin(), set.feature_names.end(), "log10_volume_mm3");
  if (options.store_volume_range && volume_column != set.feature_names.end()) {
    const auto col = static_cast<std::size_t>(volume_column - set.feature_names.begin());
    bool first = true;
    for (std::size_t i = 0; i < set.samples.size(); ++i) {
      if (set.labels[i] != kCapsuleLabel) continue;
      const double v = std::pow(10.0, set.samples[i][col]);
      smallest_mm3 = first ? v : std::min(smallest_mm3, v);
      largest_mm3 = first ? v : std::max(largest_mm3, v);
      first = false;
    }
  }
  json::Json report{{"pipeline", pipeline.name()},
                             {"volumes", data.size()},
                             {"objects", set.samples.size()},
                             {"capsule_objects", positives},
                             {"other_objects", set.samples.size() - positives},
                             {"capsules_listed", capsules_listed},
                             {"capsules_not_segmented", capsules_missed},
                             {"missed", missed},
                             {"capsules_merged", capsules_merged},
                             {"merged", merged},
                             {"folds", options.grid.folds},
                             {"grid_search", grid.to_json()}};
  if (options.store_volume_range) report["capsule_volume_mm3"] = {smallest_mm3, largest_mm3};
  model.set_training_report(report);
  return model;
}

}  // namespace mrnav::mri
