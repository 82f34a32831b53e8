#include "classify/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <variant>

#include "classify/filters.hpp"
#include "classify/histogram.hpp"
#include "classify/threshold.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

constexpr int kPipelineVersion = 1;

struct InputParams {};
struct GaussianParams {
  double sigma_mm = 1.0;
};
struct MedianParams {
  std::size_t radius_voxels = 1;
};
struct ThresholdParams {
  std::string method = "otsu";
  double value = 0.0;
  std::size_t bins = 256;
  std::string foreground = "above";
};
struct EmParams {
  GmmOptions gmm;
  std::size_t bins = 1024;
  std::string mask = "outliers";
  std::string reference = "heaviest";
  double separation_sigmas = 4.0;
};
struct ComponentParams {
  Connectivity connectivity = Connectivity::k26;
  std::size_t min_voxels = 1;
  double min_volume_mm3 = 0.0;
};
struct FillParams {
  Connectivity connectivity = Connectivity::k26;
};
struct FeatureParams {
  std::vector<std::string> features;
};
struct SvmParams {};

using Params = std::variant<InputParams, GaussianParams, MedianParams, ThresholdParams, EmParams, ComponentParams,
                            FillParams, FeatureParams, SvmParams>;

struct OpSpec {
  std::string name;
  std::vector<std::pair<std::string, PortType>> inputs;
  PortType output;
};

const std::vector<OpSpec>& op_specs() {
  static const std::vector<OpSpec> specs{
      {"input", {}, PortType::kImage},
      {"gaussian", {{"image", PortType::kImage}}, PortType::kImage},
      {"median", {{"image", PortType::kImage}}, PortType::kImage},
      {"threshold", {{"image", PortType::kImage}}, PortType::kMask},
      {"em_segment", {{"image", PortType::kImage}}, PortType::kMask},
      {"fill_holes", {{"mask", PortType::kMask}}, PortType::kMask},
      {"connected_components", {{"mask", PortType::kMask}}, PortType::kObjects},
      {"features", {{"objects", PortType::kObjects}, {"image", PortType::kImage}}, PortType::kFeatures},
      {"svm", {{"features", PortType::kFeatures}}, PortType::kDetections},
  };
  return specs;
}

const OpSpec* find_op(const std::string& name) {
  for (const auto& s : op_specs()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

template <typename T>
void one_of(const T& value, std::initializer_list<T> allowed, const std::string& where) {
  if (std::find(allowed.begin(), allowed.end(), value) != allowed.end()) return;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
  throw Error(ErrorCode::kInvalidInput, where + ": \"" + std::string(value) + "\" is not one of " + list);
}

Params parse_params(const std::string& op, const json::Json& params, const std::string& where) {
  json::ObjectReader r(params, where);
  Params out;
  if (op == "input") {
    out = InputParams{};
  } else if (op == "gaussian") {
    GaussianParams p;
    r.optional("sigma_mm", p.sigma_mm);
    if (!(p.sigma_mm >= 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".sigma_mm: must be >= 0");
    out = p;
  } else if (op == "median") {
    MedianParams p;
    r.optional("radius_voxels", p.radius_voxels);
    out = p;
  } else if (op == "threshold") {
    ThresholdParams p;
    r.optional("method", p.method);
    r.optional("value", p.value);
    r.optional("bins", p.bins);
    r.optional("foreground", p.foreground);
    one_of<std::string>(p.method, {"fixed", "otsu", "kapur"}, where + ".method");
    one_of<std::string>(p.foreground, {"above", "below"}, where + ".foreground");
    if (p.method == "fixed" && !r.has("value")) throw Error(ErrorCode::kInvalidInput, where + ": method fixed needs \"value\"");
    out = p;
  } else if (op == "em_segment") {
    EmParams p;
    std::string init = "uniform";
    r.optional("classes", p.gmm.classes);
    r.optional("bins", p.bins);
    r.optional("init", init);
    r.optional("max_iterations", p.gmm.max_iterations);
    r.optional("mask", p.mask);
    r.optional("reference", p.reference);
    r.optional("separation_sigmas", p.separation_sigmas);
    one_of<std::string>(init, {"uniform", "quantiles"}, where + ".init");
    one_of<std::string>(p.mask, {"outliers", "below", "above"}, where + ".mask");
    one_of<std::string>(p.reference, {"heaviest", "heaviest_signal"}, where + ".reference");
    p.gmm.init = init == "uniform" ? GmmInit::kUniform : GmmInit::kQuantiles;
    if (p.gmm.classes < 2) throw Error(ErrorCode::kInvalidInput, where + ".classes: need >= 2 classes");
    if (!(p.separation_sigmas >= 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".separation_sigmas: must be >= 0");
    out = p;
  } else if (op == "connected_components") {
    ComponentParams p;
    int neighbours = 26;
    r.optional("connectivity", neighbours);
    r.optional("min_voxels", p.min_voxels);
    r.optional("min_volume_mm3", p.min_volume_mm3);
    p.connectivity = connectivity_from_int(neighbours);
    out = p;
  } else if (op == "fill_holes") {
    FillParams p;
    int neighbours = 26;
    r.optional("connectivity", neighbours);
    p.connectivity = connectivity_from_int(neighbours);
    out = p;
  } else if (op == "features") {
    FeatureParams p;
    p.features = r.required<std::vector<std::string>>("features");
    check_feature_names(p.features, where + ".features");
    out = p;
  } else {
    out = SvmParams{};
  }
  r.finish();
  return out;
}

struct Node {
  std::string name;
  std::string op;
  std::vector<std::pair<std::string, std::string>> inputs;  // port -> producing node, in the op's port order
  json::Json params_json;                                   // as given (for saving)
  Params params;
};

// Values flowing along the edges.
struct MaskValue {
  Mask mask;
  SegmentationSummary summary;
};
struct ObjectsValue {
  ComponentSet components;
  SegmentationSummary summary;
};
struct FeaturesValue {
  PipelineResult result;
};
// Images are shared, not copied: the input is borrowed from the caller. The
// input's range is known once checked, which saves segmentation a pass.
struct ImageValue {
  std::shared_ptr<const Volume<float>> image;
  std::optional<std::pair<float, float>> range;
};

IntensityHistogram histogram_of(const ImageValue& in, std::size_t bins, const std::string& where) {
  if (!in.range) return make_histogram(in.image->voxels(), bins, where);
  if (bins < 2) throw Error(ErrorCode::kInvalidInput, where + ": histogram needs at least 2 bins, got " + std::to_string(bins));
  return make_histogram_in_range(in.image->voxels(), bins, in.range->first, in.range->second);
}
using Value = std::variant<ImageValue, MaskValue, ObjectsValue, FeaturesValue>;

// Sets mask voxel i to masked_bin[bin of voxel i]; the summary gets the
// count and the mean of the unmasked voxels (the reference intensity).
void apply_bin_mask(const Volume<float>& image, const IntensityHistogram& h, const std::vector<std::uint8_t>& masked_bin,
                    Mask& mask, SegmentationSummary& summary) {
  const IntensityHistogram::Binner bin(h);
  const float* v = image.voxels().data();
  std::uint8_t* m = mask.voxels().data();
  double outside_sum = 0.0;
  std::size_t masked = 0;
  for (std::size_t i = 0, n = image.voxels().size(); i < n; ++i) {
    const std::uint8_t flag = masked_bin[bin(v[i])];
    m[i] = flag;
    masked += flag;
    outside_sum += flag ? 0.0 : v[i];
  }
  summary.masked_voxels = masked;
  const std::size_t outside = image.voxels().size() - masked;
  summary.reference_intensity = outside ? outside_sum / static_cast<double>(outside) : 0.0;
}

MaskValue run_threshold(const ImageValue& in, const ThresholdParams& p, const std::string& where) {
  const Volume<float>& image = *in.image;
  const IntensityHistogram h = histogram_of(in, p.bins, where);
  const ThresholdResult t = p.method == "fixed"   ? fixed_threshold(h, p.value)
                            : p.method == "otsu" ? otsu_threshold(h)
                                                 : kapur_threshold(h);
  MaskValue out{Mask(image.geometry(), 0), {}};
  out.summary.method = p.method;
  out.summary.threshold = t.threshold;
  const bool above = p.foreground == "above";
  double outside_sum = 0.0;
  for (std::size_t i = 0; i < image.voxels().size(); ++i) {
    const bool fg = above ? image.voxels()[i] > t.threshold : image.voxels()[i] <= t.threshold;
    out.mask.voxels()[i] = fg ? 1 : 0;
    out.summary.masked_voxels += fg ? 1 : 0;
    outside_sum += fg ? 0.0 : image.voxels()[i];
  }
  const std::size_t outside = image.voxels().size() - out.summary.masked_voxels;
  out.summary.reference_intensity = outside ? outside_sum / static_cast<double>(outside) : 0.0;
  return out;
}

MaskValue run_em(const ImageValue& in, const EmParams& p, const std::string& where) {
  const Volume<float>& image = *in.image;
  const IntensityHistogram h = histogram_of(in, p.bins, where);
  const GmmFit fit = fit_gaussian_mixture(h, p.gmm);
  const std::size_t k = fit.classes.size();
  // The reference class: the heaviest, or the heaviest above the lowest
  // (MRI: air and voids form the lowest class and may outweigh the tissue).
  const std::size_t first = p.reference == "heaviest_signal" ? 1 : 0;
  std::size_t reference = first;
  for (std::size_t c = first; c < k; ++c) {
    if (fit.classes[c].weight > fit.classes[reference].weight) reference = c;
  }
  const GaussianClass& ref = fit.classes[reference];
  const double reach = p.separation_sigmas * ref.sigma;
  MaskValue out{Mask(image.geometry(), 0), {}};
  out.summary.method = "em";
  out.summary.reference_class = reference;
  // Per bin: beyond separation_sigmas of the reference class on the chosen
  // side. The other classes keep the reference fit clean of the outliers;
  // which of them explains a masked voxel does not matter (EM may spend a
  // class on a dark structure and leave the bright rim to a tail).
  std::vector<std::uint8_t> bin_masked(h.bins(), 0);
  for (std::size_t b = 0; b < h.bins(); ++b) {
    const double offset = h.bin_center(b) - ref.mean;
    bin_masked[b] = p.mask == "outliers" ? std::abs(offset) > reach : p.mask == "below" ? offset < -reach : offset > reach;
  }
  apply_bin_mask(image, h, bin_masked, out.mask, out.summary);
  out.summary.gmm = fit;
  return out;
}

}  // namespace

std::string to_string(PortType type) {
  switch (type) {
    case PortType::kImage: return "image";
    case PortType::kMask: return "mask";
    case PortType::kObjects: return "objects";
    case PortType::kFeatures: return "features";
    case PortType::kDetections: return "detections";
  }
  return "?";
}

struct Pipeline::Graph {
  std::string name;
  std::vector<Node> nodes;  // topological order
  std::vector<std::string> feature_names;
  bool has_svm = false;
};

Pipeline Pipeline::from_json(const json::Json& graph, std::string_view where_view) {
  const std::string where(where_view);
  json::ObjectReader r(graph, where);
  auto g = std::make_shared<Graph>();
  g->name = r.required<std::string>("pipeline");
  if (const int v = r.required<int>("version"); v != kPipelineVersion) {
    throw Error(ErrorCode::kInvalidInput, where + ": pipeline version " + std::to_string(v) + ", this mrnav reads " +
                                              std::to_string(kPipelineVersion));
  }
  const json::Json& nodes_json = r.child("nodes");
  r.finish();
  if (!nodes_json.is_array() || nodes_json.empty()) throw Error(ErrorCode::kInvalidInput, where + ".nodes: expected a non-empty array");

  std::vector<Node> nodes;
  std::map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < nodes_json.size(); ++i) {
    const std::string nw = where + ".nodes[" + std::to_string(i) + "]";
    json::ObjectReader nr(nodes_json[i], nw);
    Node n;
    n.name = nr.required<std::string>("name");
    n.op = nr.required<std::string>("op");
    const std::string node_where = where + ": node \"" + n.name + "\"";
    const OpSpec* spec = find_op(n.op);
    if (!spec) {
      std::string known;
      for (const auto& s : op_specs()) known += (known.empty() ? "" : ", ") + s.name;
      throw Error(ErrorCode::kInvalidInput, node_where + ": unknown op \"" + n.op + "\" (known: " + known + ")");
    }
    std::map<std::string, std::string> given;
    nr.optional("inputs", given);
    n.params_json = json::Json::object();
    nr.optional("params", n.params_json);
    nr.finish();
    for (const auto& [port, type] : spec->inputs) {
      auto it = given.find(port);
      if (it == given.end()) throw Error(ErrorCode::kInvalidInput, node_where + ": missing input \"" + port + "\" (" + to_string(type) + ")");
      n.inputs.emplace_back(port, it->second);
      given.erase(it);
    }
    if (!given.empty()) {
      throw Error(ErrorCode::kInvalidInput, node_where + ": op " + n.op + " has no input \"" + given.begin()->first + "\"");
    }
    n.params = parse_params(n.op, n.params_json, node_where + ".params");
    if (!by_name.emplace(n.name, nodes.size()).second) throw Error(ErrorCode::kInvalidInput, node_where + ": duplicate node name");
    nodes.push_back(std::move(n));
  }
  // Edges: every input names a known node of the right output type.
  std::size_t inputs = 0, features = 0, svms = 0;
  for (const Node& n : nodes) {
    const OpSpec& spec = *find_op(n.op);
    inputs += n.op == "input";
    features += n.op == "features";
    svms += n.op == "svm";
    for (std::size_t p = 0; p < n.inputs.size(); ++p) {
      const auto& [port, source] = n.inputs[p];
      auto it = by_name.find(source);
      if (it == by_name.end()) {
        throw Error(ErrorCode::kInvalidInput, where + ": node \"" + n.name + "\" input \"" + port + "\" names unknown node \"" + source + "\"");
      }
      const PortType produced = find_op(nodes[it->second].op)->output;
      if (produced != spec.inputs[p].second) {
        throw Error(ErrorCode::kInvalidInput, where + ": node \"" + n.name + "\" input \"" + port + "\" wants " +
                                                  to_string(spec.inputs[p].second) + " but node \"" + source + "\" gives " +
                                                  to_string(produced));
      }
    }
  }
  if (inputs != 1) throw Error(ErrorCode::kInvalidInput, where + ": a pipeline has exactly one input node, this one has " + std::to_string(inputs));
  if (features > 1 || svms > 1) throw Error(ErrorCode::kInvalidInput, where + ": at most one features node and one svm node");
  if (svms == 1 && features == 0) throw Error(ErrorCode::kInvalidInput, where + ": a svm node needs a features node");
  // Kahn's algorithm: a node whose inputs are all placed comes next; what is left is a cycle.
  std::vector<bool> placed(nodes.size(), false);
  std::set<std::string> done;
  while (g->nodes.size() < nodes.size()) {
    bool progress = false;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (placed[i]) continue;
      const bool ready = std::all_of(nodes[i].inputs.begin(), nodes[i].inputs.end(), [&](const auto& in) { return done.count(in.second) > 0; });
      if (!ready) continue;
      placed[i] = true;
      done.insert(nodes[i].name);
      g->nodes.push_back(nodes[i]);
      progress = true;
    }
    if (!progress) {
      std::string cycle;
      for (std::size_t i = 0; i < nodes.size(); ++i) {
        if (!placed[i]) cycle += (cycle.empty() ? "" : ", ") + nodes[i].name;
      }
      throw Error(ErrorCode::kInvalidInput, where + ": the graph has a cycle through nodes " + cycle);
    }
  }
  for (const Node& n : g->nodes) {
    if (n.op == "features") g->feature_names = std::get<FeatureParams>(n.params).features;
    if (n.op == "svm") g->has_svm = true;
  }
  return Pipeline(std::move(g));
}

Pipeline Pipeline::load(const std::filesystem::path& path) { return from_json(json::parse_file(path), path.string()); }

json::Json Pipeline::to_json() const {
  json::Json nodes = json::Json::array();
  for (const Node& n : graph_->nodes) {
    json::Json j{{"name", n.name}, {"op", n.op}};
    if (!n.inputs.empty()) {
      json::Json in = json::Json::object();
      for (const auto& [port, source] : n.inputs) in[port] = source;
      j["inputs"] = in;
    }
    if (!n.params_json.empty()) j["params"] = n.params_json;
    nodes.push_back(j);
  }
  return {{"pipeline", graph_->name}, {"version", kPipelineVersion}, {"nodes", nodes}};
}

const std::string& Pipeline::name() const { return graph_->name; }
const std::vector<std::string>& Pipeline::feature_names() const { return graph_->feature_names; }
bool Pipeline::has_classifier() const { return graph_->has_svm; }

PipelineResult Pipeline::run(const Volume<float>& image, const SvmClassifier* model) const {
  const std::string where = "pipeline " + graph_->name;
  if (image.voxels().empty()) throw Error(ErrorCode::kInvalidInput, where + ": empty image (no voxels)");
  if (model && graph_->has_svm) model->require_features(graph_->feature_names, where);
  std::map<std::string, Value> values;
  PipelineResult result;
  auto input = [&](const Node& n, std::size_t port) -> Value& { return values.at(n.inputs[port].second); };
  auto image_in = [&](const Node& n, std::size_t port) -> const Volume<float>& { return *std::get<ImageValue>(input(n, port)).image; };
  for (const Node& n : graph_->nodes) {
    const std::string node_where = where + ": node \"" + n.name + "\"";
    if (n.op == "input") {
      // Refuses empty, constant and non-finite images.
      const auto range = require_segmentable(image.voxels(), node_where);
      values.emplace(n.name, ImageValue{std::shared_ptr<const Volume<float>>(&image, [](const Volume<float>*) {}), range});
    } else if (n.op == "gaussian") {
      values.emplace(n.name, ImageValue{std::make_shared<const Volume<float>>(
                                            gaussian_filter(image_in(n, 0), std::get<GaussianParams>(n.params).sigma_mm * 1e-3)),
                                        std::nullopt});
    } else if (n.op == "median") {
      values.emplace(n.name, ImageValue{std::make_shared<const Volume<float>>(
                                            median_filter(image_in(n, 0), std::get<MedianParams>(n.params).radius_voxels)),
                                        std::nullopt});
    } else if (n.op == "threshold") {
      values.emplace(n.name, run_threshold(std::get<ImageValue>(input(n, 0)), std::get<ThresholdParams>(n.params), node_where));
    } else if (n.op == "em_segment") {
      values.emplace(n.name, run_em(std::get<ImageValue>(input(n, 0)), std::get<EmParams>(n.params), node_where));
    } else if (n.op == "fill_holes") {
      const MaskValue& m = std::get<MaskValue>(input(n, 0));
      MaskValue filled{fill_holes(m.mask, std::get<FillParams>(n.params).connectivity), m.summary};
      filled.summary.masked_voxels = static_cast<std::size_t>(std::count(filled.mask.voxels().begin(), filled.mask.voxels().end(), 1));
      values.emplace(n.name, std::move(filled));
    } else if (n.op == "connected_components") {
      const auto& p = std::get<ComponentParams>(n.params);
      const MaskValue& m = std::get<MaskValue>(input(n, 0));
      const VolumeGeometry& g = m.mask.geometry();
      const double cell_mm = g.dims[2] == 1 ? g.spacing_m[0] * g.spacing_m[1] * 1e6 : g.spacing_m.prod() * 1e9;
      const auto by_volume = static_cast<std::size_t>(std::ceil(p.min_volume_mm3 / cell_mm - 1e-9));
      values.emplace(n.name, ObjectsValue{label_components(m.mask, p.connectivity, std::max(p.min_voxels, by_volume)), m.summary});
    } else if (n.op == "features") {
      // The only features node is the only consumer of its objects: take them.
      ObjectsValue& o = std::get<ObjectsValue>(input(n, 0));
      const Volume<float>& img = image_in(n, 1);
      if (img.dims() != o.components.geometry.dims) throw Error(ErrorCode::kInvalidInput, node_where + ": objects and image grids differ");
      FeaturesValue fv;
      fv.result.segmentation = o.summary;
      const auto& wanted = std::get<FeatureParams>(n.params).features;
      const bool entropy = std::find(wanted.begin(), wanted.end(), "entropy_bits") != wanted.end();
      fv.result.objects = compute_object_features(o.components, img, entropy);
      fv.result.components = std::move(o.components);
      fv.result.feature_names = std::get<FeatureParams>(n.params).features;
      for (auto& f : fv.result.objects) {
        f.reference_intensity = o.summary.reference_intensity;
        std::vector<double> row;
        for (const auto& name : fv.result.feature_names) row.push_back(feature_value(f, name));
        fv.result.feature_rows.push_back(std::move(row));
      }
      values.emplace(n.name, std::move(fv));
    } else if (n.op == "svm") {
      if (!model) continue;
      FeaturesValue fv = std::move(std::get<FeaturesValue>(input(n, 0)));  // the svm node is its only consumer
      for (const auto& row : fv.result.feature_rows) fv.result.predictions.push_back(model->predict(row));
      values.emplace(n.name, std::move(fv));
    }
  }
  for (auto it = graph_->nodes.rbegin(); it != graph_->nodes.rend(); ++it) {
    auto v = values.find(it->name);
    if (v != values.end() && std::holds_alternative<FeaturesValue>(v->second)) return std::get<FeaturesValue>(std::move(v->second)).result;
  }
  return result;
}

std::vector<std::string> preset_names() { return {"capsule-mri"}; }

json::Json preset_pipeline_json(std::string_view name) {
  if (name == "capsule-mri") {
    // Thesis 6.3.3: EM on the raw values (3 classes: air and signal voids,
    // tissue, bright misregistration peaks), 26-connected objects, artifact
    // volume and mean intensity (relative to the tissue level) into an SVM.
    return json::parse_text(R"({
      "pipeline": "capsule-mri", "version": 1,
      "nodes": [
        {"name": "volume", "op": "input"},
        {"name": "segment", "op": "em_segment", "inputs": {"image": "volume"},
         "params": {"classes": 3, "bins": 1024, "init": "uniform", "mask": "outliers", "reference": "heaviest_signal",
                    "separation_sigmas": 4.0}},
        {"name": "objects", "op": "connected_components", "inputs": {"mask": "segment"},
         "params": {"connectivity": 26, "min_volume_mm3": 4.0}},
        {"name": "features", "op": "features", "inputs": {"objects": "objects", "image": "volume"},
         "params": {"features": ["log10_volume_mm3", "mean_intensity_rel"]}},
        {"name": "classify", "op": "svm", "inputs": {"features": "features"}}
      ]})",
                            "preset capsule-mri");
  }
  std::string known;
  for (const auto& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error(ErrorCode::kInvalidInput, "pipeline \"" + std::string(name) + "\": not a preset (" + known + ") nor a .json file");
}

Pipeline pipeline_from_name_or_file(const std::string& name_or_path) {
  const auto presets = preset_names();
  if (std::find(presets.begin(), presets.end(), name_or_path) != presets.end()) {
    return Pipeline::from_json(preset_pipeline_json(name_or_path), "preset " + name_or_path);
  }
  if (std::filesystem::path(name_or_path).extension() == ".json") return Pipeline::load(name_or_path);
  preset_pipeline_json(name_or_path);  // throws, listing the presets
  return Pipeline::from_json(json::Json{}, name_or_path);
}

}  // namespace mrnav::classify
