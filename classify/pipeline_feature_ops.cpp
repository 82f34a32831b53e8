// The pipeline's features and svm ops: object features by name (object_features.hpp), then the
// classifier given to run().

#include <algorithm>
#include <cmath>

#include "classify/feature_kind.hpp"
#include "classify/internal/pipeline_graph.hpp"
#include "core/error.hpp"

// The kinds below are written with designated initializers that name only what each needs.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace mrnav::classify::detail {
namespace {

Params parse_features(ParamReader& r, const std::vector<std::string>& ports) {
  FeatureParams p;
  p.features = r.get<std::vector<std::string>>("features");
  check_feature_names(p.features, r.where() + ".features");
  const bool has_hsv = std::find(ports.begin(), ports.end(), "hsv") != ports.end();
  for (const auto& f : p.features) {
    if (is_color_feature(f) && !has_hsv) {
      throw Error(ErrorCode::kInvalidInput, r.node_where() + ": feature \"" + f + "\" needs the \"hsv\" input (an hsv node)");
    }
  }
  p.magnification = r.get<double>("magnification");
  p.bending_smoothing = r.get<double>("bending_smoothing");
  p.glcm.levels = r.get<std::size_t>("glcm_levels");
  if (r.given("glcm_offsets")) {
    p.glcm.offsets.clear();
    for (const auto& o : r.get<std::vector<std::vector<int>>>("glcm_offsets")) {
      if ((o.size() != 2 && o.size() != 3) || std::all_of(o.begin(), o.end(), [](int v) { return v == 0; })) {
        throw Error(ErrorCode::kInvalidInput, r.where() + ".glcm_offsets: each offset is a nonzero [dx, dy] or [dx, dy, dz]");
      }
      p.glcm.offsets.push_back({o[0], o[1], o.size() == 3 ? o[2] : 0});
    }
    if (p.glcm.offsets.empty()) throw Error(ErrorCode::kInvalidInput, r.where() + ".glcm_offsets: no offsets");
  }
  p.scales.assign(p.features.size(), 1.0);
  for (const auto& [name, factor] : r.get<std::map<std::string, double>>("scales")) {
    const auto at = std::find(p.features.begin(), p.features.end(), name);
    if (at == p.features.end()) throw Error(ErrorCode::kInvalidInput, r.where() + ".scales: \"" + name + "\" is not in the feature list");
    if (!(std::isfinite(factor) && factor != 0.0))
      throw Error(ErrorCode::kInvalidInput, r.where() + ".scales." + name + ": must be finite and nonzero");
    p.scales[static_cast<std::size_t>(at - p.features.begin())] = factor;
  }
  return p;
}

std::optional<Value> run_features(const FeatureParams& fp, NodeRun& run) {
  // The only features node is the only consumer of its objects: take them.
  ObjectsValue& o = std::get<ObjectsValue>(run.input("objects"));
  const Volume<float>& img = run.image("image");
  if (img.dims() != o.components.geometry.dims) throw Error(ErrorCode::kInvalidInput, run.where + ": objects and image grids differ");
  FeaturesValue fv;
  fv.result.segmentation = o.summary;
  FeatureOptions options = feature_options_for(fp.features, fp.glcm);
  options.bending_smoothing = fp.bending_smoothing;
  options.magnification = fp.magnification;
  if (run.connected("hsv")) {
    options.hsv = std::get<ColorValue>(run.input("hsv")).planes.get();
    if (options.hsv->planes[0].dims() != o.components.geometry.dims) {
      throw Error(ErrorCode::kInvalidInput, run.where + ": objects and hsv grids differ");
    }
  }
  fv.result.objects = compute_object_features(o.components, img, options);
  fv.result.components = std::move(o.components);
  fv.result.feature_names = fp.features;
  for (auto& f : fv.result.objects) {
    f.reference_intensity = o.summary.reference_intensity;
    f.roi_voxels = o.summary.roi_voxels ? o.summary.roi_voxels : img.voxels().size();
    std::vector<double> row;
    for (std::size_t i = 0; i < fv.result.feature_names.size(); ++i) {
      row.push_back(feature_value(f, fv.result.feature_names[i]) * fp.scales[i]);
    }
    fv.result.feature_rows.push_back(std::move(row));
  }
  return fv;
}

Params parse_svm(ParamReader& r, const std::vector<std::string>&) {
  SvmParams p;
  if (!r.given("classes")) return p;
  const json::Json& c = r.raw("classes");
  const std::string where = r.where() + ".classes";
  if (!c.is_object() || c.empty()) throw Error(ErrorCode::kInvalidInput, where + ": expected an object {name: label}");
  for (auto it = c.begin(); it != c.end(); ++it) {
    if (!it.value().is_number_integer()) throw Error(ErrorCode::kInvalidInput, where + "." + it.key() + ": expected an integer label");
    const int label = it.value().get<int>();
    for (const auto& [other, l] : p.classes)
      if (l == label)
        throw Error(ErrorCode::kInvalidInput, where + ": \"" + other + "\" and \"" + it.key() + "\" share label " + std::to_string(label));
    p.classes.emplace_back(it.key(), label);
  }
  return p;
}

}  // namespace

NodeOp features_op() {
  return make_op<FeatureParams>(
      {.name = "features", .inputs = {{"objects", PortType::kObjects}, {"image", PortType::kImage}, {"hsv", PortType::kHsv, true}},
       .output = PortType::kFeatures,
       .params = {{.name = "features", .type = ParamType::kStringList, .required = true,
                   .doc = "feature names (object_features.hpp); hue_/saturation_/value_ features need the hsv input"},
                  {.name = "magnification", .type = ParamType::kNumber, .default_value = 1.0, .range = {.min = 0.0, .min_open = true},
                   .doc = "M of projected_size_mm"},
                  {.name = "bending_smoothing", .type = ParamType::kNumber, .default_value = 0.8, .range = {.min = 0.0, .min_open = true},
                   .doc = "contour.hpp"},
                  {.name = "glcm_levels", .type = ParamType::kInteger, .default_value = 8, .range = {.min = 2.0, .max = 256.0},
                   .doc = "grey levels of the co-occurrence matrix"},
                  {.name = "glcm_offsets", .type = ParamType::kIntegerLists, .unit = "voxels",
                   .doc = "[dx, dy] or [dx, dy, dz] (default [[1,0],[0,1],[1,1],[-1,1]])"},
                  {.name = "scales", .type = ParamType::kNumberMap, .default_value = json::Json::object(),
                   .doc = "{name: factor}: a feature's value in the rows (and to the SVM) times its factor (1 for features not named)"}},
       .role = NodeRole::kFeatures,
       .doc = "one row of named features per object"},
      parse_features, run_features);
}

NodeOp svm_op() {
  return make_op<SvmParams>(
      {.name = "svm", .inputs = {{"features", PortType::kFeatures}}, .output = PortType::kDetections,
       .params = {{.name = "classes", .type = ParamType::kLabelMap, .doc = "{name: label} ({}: the labels are the names)"}},
       .role = NodeRole::kClassifier,
       .doc = "the SVM given to run() (the model must be trained on the features node's list); skipped without a model"},
      parse_svm, [](const SvmParams&, NodeRun& run) -> std::optional<Value> {
        if (!run.model) return std::nullopt;
        FeaturesValue fv = std::move(std::get<FeaturesValue>(run.input("features")));  // the svm node is its only consumer
        for (const auto& row : fv.result.feature_rows) fv.result.predictions.push_back(run.model->predict(row));
        return fv;
      });
}

}  // namespace mrnav::classify::detail
