#pragma once
// Inside the pipeline: each op's typed parameters, the values flowing along
// the edges, and the table binding a NodeKind to its parser and run
// function. Only classify/pipeline*.cpp include this.

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "classify/edges.hpp"
#include "classify/pipeline.hpp"
#include "classify/pipeline_node.hpp"
#include "classify/texture.hpp"

namespace mrnav::classify::detail {

struct InputParams {};
struct GaussianParams {
  double sigma_mm = 1.0;
  double sigma_voxels = 0.0;  // > 0: sigma in voxels instead of sigma_mm
};
struct MedianParams {
  std::size_t radius_voxels = 1;
};
struct ThresholdParams {
  std::string method;
  double value = 0.0;
  std::size_t bins = 256;
  std::string foreground;
  double min_contrast_sigmas = 0.0;  // > 0: the threshold at least this many robust sigmas from the median
  double max_contrast_sigmas = 0.0;  // > 0: the threshold at most this many robust sigmas from the median
};
struct EmParams {
  GmmOptions gmm;
  std::size_t bins = 1024;
  std::string mask;
  std::string reference;
  double separation_sigmas = 4.0;
  // < 1: a uniform-init fit whose heaviest class holds more than this fraction of the voxels is
  // refitted from quantiles (run_em says why); 1: never.
  double degenerate_weight = 1.0;
  // When separation_sigmas below the reference mean reach the darkest class's mean, and that class lies
  // more than separation_sigmas of its own sigma below the reference, also mask the bins below the
  // reference mean that a darker class (air, voids) explains best: a reference class as wide as its
  // distance from the air (thick-slice SSFSE, bSSFP) otherwise keeps the voids (run_em says why).
  bool darker_classes_masked = false;
};
struct ComponentParams {
  Connectivity connectivity = Connectivity::k26;
  std::size_t min_voxels = 1;
  double min_volume_mm3 = 0.0;
  int detach_border_voxels = 0;  // classify/border_detach.hpp; 0: plain labelling
};
struct FillParams {
  Connectivity connectivity = Connectivity::k26;
};
struct FeatureParams {
  std::vector<std::string> features;
  double magnification = 1.0;
  double bending_smoothing = 0.8;
  GlcmOptions glcm;
  std::vector<double> scales;  // per feature (features order), 1 when not named
};
struct SvmParams {
  std::vector<std::pair<std::string, int>> classes;  // name -> model label; empty: labels are their own names
};
struct HsvChannelParams {
  std::size_t channel = 2;  // h, s, v
};
struct GroundPlaneParams {
  int order = 2;
  bool fit_outside_mask = true;
};
struct RunningBackgroundParams {
  double alpha = 0.05;
  double level = 0.0;
};
struct CannyParams {
  CannyOptions options;
};
struct CalibratedThresholdParams {
  double value = 0.0;
  std::string roi;
  std::array<std::size_t, 4> roi_px{0, 0, 0, 0};
  std::size_t margin_px = 8;
};

using Params = std::variant<InputParams, GaussianParams, MedianParams, ThresholdParams, EmParams, ComponentParams,
                            FillParams, FeatureParams, SvmParams, HsvChannelParams, GroundPlaneParams,
                            RunningBackgroundParams, CannyParams, CalibratedThresholdParams>;

// A node's "params" object checked against its kind's ParamSpecs (unknown keys, missing required ones,
// ranges, choices); the getters give the value or the spec's default, with ObjectReader's type messages.
// `node_where` names the node ("pipeline P: node \"N\""), where() its params.
class ParamReader {
 public:
  ParamReader(const json::Json& params, const NodeKind& kind, const std::string& node_where);
  bool given(std::string_view name) const { return params_.contains(std::string(name)); }
  template <typename T>
  T get(std::string_view name) {
    T value{};
    const ParamSpec& spec = spec_of(name);
    if (!spec.default_value.is_null()) value = spec.default_value.get<T>();
    reader_.optional(name, value);
    return value;
  }
  const json::Json& raw(std::string_view name) const { return params_.at(std::string(name)); }
  const std::string& where() const { return where_; }
  const std::string& node_where() const { return node_where_; }

 private:
  const ParamSpec& spec_of(std::string_view name) const;
  const json::Json& params_;
  const NodeKind& kind_;
  std::string node_where_, where_;
  json::ObjectReader reader_;
};

struct Node;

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
// Colour planes: RGB from the caller (borrowed) or HSV made by a node.
struct ColorValue {
  std::shared_ptr<const ColorImage> planes;
};
using Value = std::variant<ImageValue, MaskValue, ObjectsValue, FeaturesValue, ColorValue>;

// What a node's run function sees: its inputs by port, the caller's image, model and state.
struct NodeRun {
  const Node& node;
  std::string where;  // "pipeline NAME: node \"N\""
  std::map<std::string, Value>& values;
  const Volume<float>* grey;
  const ColorImage* rgb;
  const SvmClassifier* model;
  PipelineState* state;

  bool connected(std::string_view port) const;
  Value& input(std::string_view port) const;
  const Volume<float>& image(std::string_view port) const { return *std::get<ImageValue>(input(port)).image; }
};

struct NodeOp {
  NodeKind kind;
  // The typed parameters from the checked "params"; what involves several parameters or the node's
  // connected ports (given in the kind's port order) is checked here, naming reader.where().
  std::function<Params(ParamReader& reader, const std::vector<std::string>& ports)> parse;
  // nullopt: the node yields nothing this run (svm without a model).
  std::function<std::optional<Value>(const Params& params, NodeRun& run)> run;
};

struct Node {
  std::string name;
  const NodeOp* op = nullptr;
  std::vector<std::pair<std::string, std::string>> inputs;  // port -> producing node, in the op's port order
  json::Json params_json;                                   // as given (for saving)
  Params params;
};

// Binds parse and run functions typed on one Params alternative.
template <typename P, typename Parse, typename Run>
NodeOp make_op(NodeKind kind, Parse parse, Run run) {
  return {std::move(kind),
          [parse](ParamReader& r, const std::vector<std::string>& ports) -> Params { return parse(r, ports); },
          [run](const Params& p, NodeRun& ctx) -> std::optional<Value> { return run(std::get<P>(p), ctx); }};
}

// Each op, by family: pipeline_image_ops.cpp, pipeline_segment_ops.cpp, pipeline_feature_ops.cpp.
NodeOp input_op();
NodeOp rgb_input_op();
NodeOp hsv_op();
NodeOp hsv_channel_op();
NodeOp gaussian_op();
NodeOp median_op();
NodeOp ground_plane_op();
NodeOp running_background_op();
NodeOp threshold_op();
NodeOp em_segment_op();
NodeOp canny_op();
NodeOp calibrated_threshold_op();
NodeOp fill_holes_op();
NodeOp connected_components_op();
NodeOp features_op();
NodeOp svm_op();
// Every op, in node_kinds() order (pipeline_node.cpp: the one table).
const std::vector<NodeOp>& node_ops();
const NodeOp* find_node_op(std::string_view name);

}  // namespace mrnav::classify::detail
