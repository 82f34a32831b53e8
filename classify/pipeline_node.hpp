#pragma once
// The kinds of pipeline node, as data: for each op its input ports, its
// output, and its parameters with type, unit, default, range and choices.
// One table (pipeline_node.cpp) from which loading, validation and running
// all follow; `node_kinds_json()` is the schema a pipeline composer shows.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/json.hpp"

namespace mrnav::classify {

enum class PortType { kImage, kMask, kObjects, kFeatures, kDetections, kRgb, kHsv };
std::string to_string(PortType type);

struct PortSpec {
  std::string name;
  PortType type;
  bool optional = false;
};

enum class ParamType { kNumber, kInteger, kBoolean, kString, kStringList, kIntegerLists, kNumberMap, kLabelMap };
std::string to_string(ParamType type);

// A closed or open bound on a number; the message of a value outside says which.
struct ParamRange {
  std::optional<double> min, max;
  bool min_open = false, max_open = false;
};

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::kNumber;
  json::Json default_value;  // null: required when `required`, else absent means "off" (see doc)
  bool required = false;
  std::string unit;                  // "mm", "voxels", "px", ""
  ParamRange range;                  // numbers and integers
  std::vector<std::string> choices;  // strings (or integers written as text): the allowed values
  std::string doc;
};

// What a node does in the graph beyond its ports: the graph has one source,
// at most one features node and one classifier.
enum class NodeRole { kStep, kGreyInput, kColorInput, kFeatures, kClassifier };

struct NodeKind {
  std::string name;
  std::vector<PortSpec> inputs;
  PortType output;
  std::vector<ParamSpec> params;
  NodeRole role = NodeRole::kStep;
  std::string doc;
};

// Every kind, in the order the documentation lists them.
const std::vector<NodeKind>& node_kinds();
// nullptr when no kind has that name.
const NodeKind* find_node_kind(std::string_view name);
// The names, comma-separated (for "unknown op" messages).
std::string node_kind_names();
// {"ops": [{name, doc, inputs: [{name, type, optional}], output, params: [{name, type, unit, default,
// required, min, max, min_open, max_open, choices, doc}]}], "port_types": [...], "features": [{name, unit,
// doc}] (what a features node may name, feature_kind.hpp)}.
json::Json node_kinds_json();

}  // namespace mrnav::classify
