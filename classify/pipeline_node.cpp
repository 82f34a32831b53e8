#include "classify/pipeline_node.hpp"

#include <cmath>
#include <cstdio>

#include "classify/feature_kind.hpp"
#include "classify/internal/pipeline_graph.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "core/unknown_keys.hpp"

namespace mrnav::classify {

std::string to_string(PortType type) {
  switch (type) {
    case PortType::kImage: return "image";
    case PortType::kMask: return "mask";
    case PortType::kObjects: return "objects";
    case PortType::kFeatures: return "features";
    case PortType::kDetections: return "detections";
    case PortType::kRgb: return "rgb";
    case PortType::kHsv: return "hsv";
  }
  return "?";
}

std::string to_string(ParamType type) {
  switch (type) {
    case ParamType::kNumber: return "number";
    case ParamType::kInteger: return "integer";
    case ParamType::kBoolean: return "boolean";
    case ParamType::kString: return "string";
    case ParamType::kStringList: return "string list";
    case ParamType::kIntegerLists: return "integer lists";
    case ParamType::kNumberMap: return "number map";
    case ParamType::kLabelMap: return "label map";
  }
  return "?";
}

namespace detail {

// The one table of node kinds.
const std::vector<NodeOp>& node_ops() {
  static const std::vector<NodeOp> ops{
      input_op(),     gaussian_op(),  median_op(),      threshold_op(),      em_segment_op(),      fill_holes_op(),
      connected_components_op(),      features_op(),    svm_op(),            rgb_input_op(),       hsv_op(),
      hsv_channel_op(),               ground_plane_op(), running_background_op(), canny_op(),      calibrated_threshold_op(),
  };
  return ops;
}

const NodeOp* find_node_op(std::string_view name) {
  for (const NodeOp& op : node_ops())
    if (op.kind.name == name) return &op;
  return nullptr;
}

namespace {

std::string number_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

// "must be >= 0", "must be > 0", "must be 0..8" (integers), "must be in (0.5, 1]".
std::string range_rule(const ParamSpec& spec) {
  const ParamRange& r = spec.range;
  if (r.min && !r.max) return std::string("must be ") + (r.min_open ? "> " : ">= ") + number_text(*r.min);
  if (r.max && !r.min) return std::string("must be ") + (r.max_open ? "< " : "<= ") + number_text(*r.max);
  if (spec.type == ParamType::kInteger && !r.min_open && !r.max_open) return "must be " + number_text(*r.min) + ".." + number_text(*r.max);
  return std::string("must be in ") + (r.min_open ? "(" : "[") + number_text(*r.min) + ", " + number_text(*r.max) + (r.max_open ? ")" : "]");
}

bool in_range(double v, const ParamRange& r) {
  if (r.min && (r.min_open ? !(v > *r.min) : !(v >= *r.min))) return false;
  if (r.max && (r.max_open ? !(v < *r.max) : !(v <= *r.max))) return false;
  return true;
}

std::string choice_text(const json::Json& value) { return value.is_string() ? value.get<std::string>() : value.dump(); }

void check_value(const json::Json& value, const ParamSpec& spec, const std::string& where) {
  if ((spec.type == ParamType::kNumber || spec.type == ParamType::kInteger) && value.is_number()) {
    if (spec.type == ParamType::kInteger && !value.is_number_integer())
      throw Error(ErrorCode::kInvalidInput, where + ": expected an integer, got " + json::describe_found(value));
    if ((spec.range.min || spec.range.max) && !in_range(value.get<double>(), spec.range))
      throw Error(ErrorCode::kInvalidInput, where + ": " + range_rule(spec));
  }
  if (!spec.choices.empty() && (value.is_string() || value.is_number_integer())) {
    const std::string given = choice_text(value);
    if (std::find(spec.choices.begin(), spec.choices.end(), given) != spec.choices.end()) return;
    const std::string list = join(spec.choices, ", ");
    throw Error(ErrorCode::kInvalidInput, where + ": \"" + given + "\" is not one of " + list);
  }
}

}  // namespace

ParamReader::ParamReader(const json::Json& params, const NodeKind& kind, const std::string& node_where)
    : params_(params), kind_(kind), node_where_(node_where), where_(node_where + ".params"), reader_(params, where_) {
  std::vector<std::string> unknown;
  for (auto it = params_.begin(); it != params_.end(); ++it) {
    const std::string& key = it.key();
    const auto spec = std::find_if(kind_.params.begin(), kind_.params.end(), [&](const ParamSpec& s) { return s.name == key; });
    if (spec == kind_.params.end()) {
      unknown.push_back(key);
      continue;
    }
    check_value(it.value(), *spec, where_ + "." + key);
  }
  if (!unknown.empty()) throw Error(ErrorCode::kInvalidInput, where_ + ": unknown key(s) " + json::unknown_keys(unknown));
  for (const ParamSpec& s : kind_.params) {
    if (s.required && !given(s.name)) throw Error(ErrorCode::kInvalidInput, where_ + ": missing key \"" + s.name + "\"");
  }
}

const ParamSpec& ParamReader::spec_of(std::string_view name) const {
  for (const ParamSpec& s : kind_.params)
    if (s.name == name) return s;
  throw Error(ErrorCode::kInternal, "pipeline op " + kind_.name + " reads an undeclared parameter " + std::string(name));
}

bool NodeRun::connected(std::string_view port) const {
  for (const auto& in : node.inputs)
    if (in.first == port) return true;
  return false;
}

Value& NodeRun::input(std::string_view port) const {
  for (const auto& in : node.inputs)
    if (in.first == port) return values.at(in.second);
  throw Error(ErrorCode::kInternal, where + ": input \"" + std::string(port) + "\" is not connected");
}

}  // namespace detail

const std::vector<NodeKind>& node_kinds() {
  static const std::vector<NodeKind> kinds = [] {
    std::vector<NodeKind> k;
    for (const detail::NodeOp& op : detail::node_ops()) k.push_back(op.kind);
    return k;
  }();
  return kinds;
}

const NodeKind* find_node_kind(std::string_view name) {
  const detail::NodeOp* op = detail::find_node_op(name);
  return op ? &op->kind : nullptr;
}

std::string node_kind_names() {
  const std::string known = join(node_kinds(), ", ", [](const auto& k) { return k.name; });
  return known;
}

json::Json node_kinds_json() {
  json::Json ops = json::Json::array();
  for (const NodeKind& k : node_kinds()) {
    json::Json inputs = json::Json::array();
    for (const PortSpec& p : k.inputs) inputs.push_back({{"name", p.name}, {"type", to_string(p.type)}, {"optional", p.optional}});
    json::Json params = json::Json::array();
    for (const ParamSpec& s : k.params) {
      json::Json j{{"name", s.name}, {"type", to_string(s.type)}, {"unit", s.unit}, {"default", s.default_value},
                   {"required", s.required}, {"doc", s.doc}};
      if (s.range.min) j["min"] = *s.range.min, j["min_open"] = s.range.min_open;
      if (s.range.max) j["max"] = *s.range.max, j["max_open"] = s.range.max_open;
      if (!s.choices.empty()) j["choices"] = s.choices;
      params.push_back(std::move(j));
    }
    ops.push_back({{"name", k.name}, {"doc", k.doc}, {"inputs", inputs}, {"output", to_string(k.output)}, {"params", params}});
  }
  json::Json ports = json::Json::array();
  for (PortType t : {PortType::kImage, PortType::kMask, PortType::kObjects, PortType::kFeatures, PortType::kDetections, PortType::kRgb,
                     PortType::kHsv})
    ports.push_back(to_string(t));
  json::Json features = json::Json::array();  // what a features node's "features" may name
  for (const FeatureKind& f : feature_kinds()) features.push_back({{"name", f.name}, {"unit", f.unit}, {"doc", f.doc}});
  return {{"ops", ops}, {"port_types", ports}, {"features", features}};
}

}  // namespace mrnav::classify
