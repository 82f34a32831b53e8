// The table of pipeline node kinds, walked: every kind parses with its defaults, refuses each
// value outside a declared range or choice list, an unknown key and a missing required one, and
// the schema the composer shows lists every kind with its ports and parameters.

#include <gtest/gtest.h>

#include <set>

#include "classify/internal/pipeline_graph.hpp"
#include "classify/feature_kind.hpp"
#include "classify/pipeline_node.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

// A valid value for each required parameter (those have no default).
json::Json required_sample(const ParamSpec& s) {
  if (s.name == "features") return json::Json::array({"area_mm2"});
  if (s.name == "low") return 1.0;
  if (s.name == "high") return 2.0;
  if (s.name == "value") return 0.5;
  ADD_FAILURE() << "no sample for required parameter " << s.name;
  return {};
}

json::Json minimal_params(const NodeKind& k) {
  json::Json p = json::Json::object();
  for (const ParamSpec& s : k.params)
    if (s.required) p[s.name] = required_sample(s);
  return p;
}

std::vector<std::string> all_ports(const NodeKind& k) {
  std::vector<std::string> ports;
  for (const PortSpec& p : k.inputs) ports.push_back(p.name);
  return ports;
}

std::string refusal(const detail::NodeOp& op, const json::Json& params) {
  try {
    detail::ParamReader r(params, op.kind, "node");
    op.parse(r, all_ports(op.kind));
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    return e.what();
  }
  return "";
}

TEST(PipelineNodeKinds, NamesAreUniqueAndEveryParameterIsDocumented) {
  std::set<std::string> names;
  for (const NodeKind& k : node_kinds()) {
    EXPECT_TRUE(names.insert(k.name).second) << k.name;
    EXPECT_FALSE(k.doc.empty()) << k.name;
    EXPECT_EQ(find_node_kind(k.name), &detail::find_node_op(k.name)->kind);
    for (const ParamSpec& s : k.params) {
      EXPECT_FALSE(s.doc.empty()) << k.name << "." << s.name;
      EXPECT_FALSE(s.required && !s.default_value.is_null()) << k.name << "." << s.name << ": required with a default";
    }
  }
  EXPECT_EQ(find_node_kind("no-such-op"), nullptr);
}

TEST(PipelineNodeKinds, EveryKindParsesItsDefaultsGivenOrNot) {
  for (const detail::NodeOp& op : detail::node_ops()) {
    EXPECT_EQ(refusal(op, minimal_params(op.kind)), "") << op.kind.name;
    json::Json explicit_defaults = minimal_params(op.kind);
    for (const ParamSpec& s : op.kind.params)
      if (!s.default_value.is_null()) explicit_defaults[s.name] = s.default_value;
    EXPECT_EQ(refusal(op, explicit_defaults), "") << op.kind.name << " " << explicit_defaults.dump();
  }
}

TEST(PipelineNodeKinds, ValuesOutsideRangesAndChoicesAreRefusedNamingTheParameter) {
  int checked = 0;
  for (const detail::NodeOp& op : detail::node_ops()) {
    for (const ParamSpec& s : op.kind.params) {
      json::Json p = minimal_params(op.kind);
      if (s.range.min) {
        p[s.name] = s.range.min_open ? *s.range.min : *s.range.min - 1.0;
        if (s.type == ParamType::kInteger) p[s.name] = static_cast<long>(p[s.name].get<double>());
        const std::string why = refusal(op, p);
        EXPECT_NE(why.find("node.params." + s.name + ": must be"), std::string::npos) << op.kind.name << ": " << why;
        ++checked;
      }
      if (s.range.max) {
        p[s.name] = *s.range.max + 1.0;
        if (s.type == ParamType::kInteger) p[s.name] = static_cast<long>(p[s.name].get<double>());
        const std::string why = refusal(op, p);
        EXPECT_NE(why.find("node.params." + s.name + ": must be"), std::string::npos) << op.kind.name << ": " << why;
        ++checked;
      }
      if (!s.choices.empty()) {
        p[s.name] = s.type == ParamType::kInteger ? json::Json(5) : json::Json("no-such-choice");
        const std::string why = refusal(op, p);
        EXPECT_NE(why.find("is not one of " + s.choices.front()), std::string::npos) << op.kind.name << ": " << why;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 20);
}

TEST(PipelineNodeKinds, UnknownAndMissingKeysAreRefused) {
  for (const detail::NodeOp& op : detail::node_ops()) {
    json::Json p = minimal_params(op.kind);
    p["no_such_param"] = 1;
    EXPECT_NE(refusal(op, p).find("unknown key(s) \"no_such_param\""), std::string::npos) << op.kind.name;
    for (const ParamSpec& s : op.kind.params) {
      if (!s.required) continue;
      json::Json missing = minimal_params(op.kind);
      missing.erase(s.name);
      EXPECT_NE(refusal(op, missing).find("missing key \"" + s.name + "\""), std::string::npos) << op.kind.name;
    }
  }
}

TEST(PipelineNodeKinds, IntegersMustBeWhole) {
  const detail::NodeOp& median = *detail::find_node_op("median");
  EXPECT_NE(refusal(median, {{"radius_voxels", 1.5}}).find("radius_voxels: expected an integer"), std::string::npos);
}

TEST(PipelineNodeKinds, TheSchemaListsEveryKindWithPortsAndParameters) {
  const json::Json schema = node_kinds_json();
  ASSERT_EQ(schema["ops"].size(), node_kinds().size());
  const json::Json& gaussian = schema["ops"][1];
  EXPECT_EQ(gaussian["name"], "gaussian");
  EXPECT_EQ(gaussian["inputs"][0]["type"], "image");
  EXPECT_EQ(gaussian["output"], "image");
  EXPECT_EQ(gaussian["params"][0]["name"], "sigma_mm");
  EXPECT_EQ(gaussian["params"][0]["unit"], "mm");
  EXPECT_EQ(gaussian["params"][0]["default"], 1.0);
  EXPECT_EQ(gaussian["params"][0]["min"], 0.0);
  EXPECT_EQ(schema["port_types"].size(), 7u);
  EXPECT_EQ(schema["features"].size(), feature_names().size());
  EXPECT_EQ(schema["features"][1]["name"], "volume_mm3");
  EXPECT_EQ(schema["features"][1]["unit"], "mm3");
}

}  // namespace
}  // namespace mrnav::classify
