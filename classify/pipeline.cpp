#include "classify/pipeline.hpp"

#include <algorithm>
#include <filesystem>
#include <set>
#include <variant>

#include "classify/internal/pipeline_graph.hpp"
#include "classify/preset_cnt_sem.hpp"
#include "classify/preset_oocyte_om.hpp"
#include "core/error.hpp"
#include "core/single_line.hpp"
#include "core/text.hpp"

namespace mrnav::classify {
namespace {

constexpr int kPipelineVersion = 1;

using detail::Node;

}  // namespace

struct Pipeline::Graph {
  std::string name;
  std::vector<Node> nodes;  // topological order
  std::vector<std::string> feature_names;
  bool has_svm = false;
  bool color_input = false;  // rgb_input instead of input
  std::vector<std::pair<std::string, int>> classes;  // of the svm node
};

namespace {

// One entry of "nodes": its op by name, its inputs in the op's port order, its checked parameters.
// Node names wire the graph and appear in every message about it: 1-64 characters, no control
// character (the pipeline_json fuzz target found a name with a newline: a refusal on two lines).
void check_name(const std::string& name, const std::string& where) {
  if (name.empty() || name.size() > 64 || single_line(name) != name)
    throw Error(ErrorCode::kInvalidInput, where + ": expected a name of 1-64 characters without control characters, got \"" +
                                              quote_found(name) + "\"");
}

Node read_node(const json::Json& entry, const std::string& where, std::size_t index) {
  const std::string entry_where = where + ".nodes[" + std::to_string(index) + "]";
  json::ObjectReader nr(entry, entry_where);
  Node n;
  n.name = nr.required<std::string>("name");
  check_name(n.name, entry_where + ".name");
  const std::string op_name = nr.required<std::string>("op");
  const std::string node_where = where + ": node \"" + n.name + "\"";
  n.op = detail::find_node_op(op_name);
  if (!n.op)
    throw Error(ErrorCode::kInvalidInput, node_where + ": unknown op \"" + quote_found(op_name) + "\" (known: " + node_kind_names() + ")");
  const NodeKind& kind = n.op->kind;
  std::map<std::string, std::string> given;
  nr.optional("inputs", given);
  for (const auto& [port, source] : given) {
    check_name(port, entry_where + ".inputs");
    check_name(source, entry_where + ".inputs." + port);
  }
  n.params_json = json::Json::object();
  nr.optional("params", n.params_json);
  nr.finish();
  std::vector<std::string> ports;
  for (const PortSpec& port : kind.inputs) {
    auto it = given.find(port.name);
    if (it == given.end()) {
      if (port.optional) continue;
      throw Error(ErrorCode::kInvalidInput, node_where + ": missing input \"" + port.name + "\" (" + to_string(port.type) + ")");
    }
    n.inputs.emplace_back(port.name, it->second);
    ports.push_back(port.name);
    given.erase(it);
  }
  if (!given.empty()) {
    throw Error(ErrorCode::kInvalidInput, node_where + ": op " + kind.name + " has no input \"" + given.begin()->first + "\"");
  }
  detail::ParamReader params(n.params_json, kind, node_where);
  n.params = n.op->parse(params, ports);
  return n;
}

// Every input names a known node of the right output type; one source, at most one features and svm node.
void check_edges(const std::vector<Node>& nodes, const std::map<std::string, std::size_t>& by_name, const std::string& where) {
  std::size_t inputs = 0, features = 0, svms = 0;
  for (const Node& n : nodes) {
    const NodeKind& spec = n.op->kind;
    inputs += spec.role == NodeRole::kGreyInput || spec.role == NodeRole::kColorInput;
    features += spec.role == NodeRole::kFeatures;
    svms += spec.role == NodeRole::kClassifier;
    for (const auto& edge : n.inputs) {  // not a structured binding: clang 14 cannot capture one
      const std::string& port = edge.first;
      const std::string& source = edge.second;
      auto it = by_name.find(source);
      if (it == by_name.end()) {
        throw Error(ErrorCode::kInvalidInput, where + ": node \"" + n.name + "\" input \"" + port + "\" names unknown node \"" + source + "\"");
      }
      const PortType wanted = std::find_if(spec.inputs.begin(), spec.inputs.end(), [&](const PortSpec& ps) { return ps.name == port; })->type;
      const PortType produced = nodes[it->second].op->kind.output;
      if (produced != wanted) {
        throw Error(ErrorCode::kInvalidInput, where + ": node \"" + n.name + "\" input \"" + port + "\" wants " +
                                                  to_string(wanted) + " but node \"" + source + "\" gives " + to_string(produced));
      }
    }
  }
  if (inputs != 1) {
    throw Error(ErrorCode::kInvalidInput, where + ": a pipeline has exactly one input or rgb_input node, this one has " + std::to_string(inputs));
  }
  if (features > 1 || svms > 1) throw Error(ErrorCode::kInvalidInput, where + ": at most one features node and one svm node");
  if (svms == 1 && features == 0) throw Error(ErrorCode::kInvalidInput, where + ": a svm node needs a features node");
}

// Kahn's algorithm: a node whose inputs are all placed comes next; what is left is a cycle.
std::vector<Node> topological_order(const std::vector<Node>& nodes, const std::string& where) {
  std::vector<Node> ordered;
  std::vector<bool> placed(nodes.size(), false);
  std::set<std::string> done;
  while (ordered.size() < nodes.size()) {
    bool progress = false;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (placed[i]) continue;
      const bool ready = std::all_of(nodes[i].inputs.begin(), nodes[i].inputs.end(), [&](const auto& in) { return done.count(in.second) > 0; });
      if (!ready) continue;
      placed[i] = true;
      done.insert(nodes[i].name);
      ordered.push_back(nodes[i]);
      progress = true;
    }
    if (!progress) {
      std::vector<std::string> cycle;
      for (std::size_t i = 0; i < nodes.size(); ++i)
        if (!placed[i]) cycle.push_back(nodes[i].name);
      throw Error(ErrorCode::kInvalidInput, where + ": the graph has a cycle through nodes " + join(cycle, ", "));
    }
  }
  return ordered;
}

}  // namespace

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
    Node n = read_node(nodes_json[i], where, i);
    if (!by_name.emplace(n.name, nodes.size()).second)
      throw Error(ErrorCode::kInvalidInput, where + ": node \"" + n.name + "\": duplicate node name");
    nodes.push_back(std::move(n));
  }
  check_edges(nodes, by_name, where);
  g->nodes = topological_order(nodes, where);
  for (const Node& n : g->nodes) {
    const NodeRole role = n.op->kind.role;
    if (role == NodeRole::kFeatures) g->feature_names = std::get<detail::FeatureParams>(n.params).features;
    if (role == NodeRole::kClassifier) {
      g->has_svm = true;
      g->classes = std::get<detail::SvmParams>(n.params).classes;
    }
    if (role == NodeRole::kColorInput) g->color_input = true;
  }
  return Pipeline(std::move(g));
}

Pipeline Pipeline::load(const std::filesystem::path& path) { return from_json(json::parse_file(path), path.string()); }

json::Json Pipeline::to_json() const {
  json::Json nodes = json::Json::array();
  for (const Node& n : graph_->nodes) {
    json::Json j{{"name", n.name}, {"op", n.op->kind.name}};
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
bool Pipeline::reads_color() const { return graph_->color_input; }

const std::vector<std::pair<std::string, int>>& Pipeline::classes() const { return graph_->classes; }

std::string Pipeline::class_name(int label) const {
  for (const auto& [name, l] : graph_->classes)
    if (l == label) return name;
  return std::to_string(label);
}

int Pipeline::class_label(std::string_view name) const {
  for (const auto& [n, l] : graph_->classes)
    if (n == name) return l;
  const std::string known = join(graph_->classes, ", ", [](const auto& c) { return c.first; });
  throw Error(ErrorCode::kInvalidInput, "pipeline " + graph_->name + ": no class \"" + std::string(name) + "\"" +
                                            (known.empty() ? std::string(" (its svm node names none)") : " (it has " + known + ")"));
}

PipelineResult Pipeline::run(const Volume<float>& image, const SvmClassifier* model, PipelineState* state) const {
  if (graph_->color_input) {
    throw Error(ErrorCode::kInvalidInput, "pipeline " + graph_->name + ": reads a colour image (rgb_input), given a grey one");
  }
  return run_graph(&image, nullptr, model, state);
}

PipelineResult Pipeline::run(const ColorImage& rgb, const SvmClassifier* model, PipelineState* state) const {
  if (!graph_->color_input) {
    throw Error(ErrorCode::kInvalidInput, "pipeline " + graph_->name + ": reads a grey image (input), given a colour one");
  }
  return run_graph(nullptr, &rgb, model, state);
}

PipelineResult Pipeline::run_graph(const Volume<float>* grey, const ColorImage* rgb, const SvmClassifier* model, PipelineState* state) const {
  const std::string where = "pipeline " + graph_->name;
  if (grey && grey->voxels().empty()) throw Error(ErrorCode::kInvalidInput, where + ": empty image (no voxels)");
  if (model && graph_->has_svm) model->require_features(graph_->feature_names, where);
  std::map<std::string, detail::Value> values;
  for (const Node& n : graph_->nodes) {
    detail::NodeRun run{n, where + ": node \"" + n.name + "\"", values, grey, rgb, model, state};
    if (auto v = n.op->run(n.params, run)) values.emplace(n.name, std::move(*v));
  }
  for (auto it = graph_->nodes.rbegin(); it != graph_->nodes.rend(); ++it) {
    auto v = values.find(it->name);
    if (v != values.end() && std::holds_alternative<detail::FeaturesValue>(v->second))
      return std::get<detail::FeaturesValue>(std::move(v->second)).result;
  }
  return {};
}

std::vector<std::string> preset_names() { return {"capsule-mri", "cnt-sem", "oocyte-om"}; }

json::Json preset_pipeline_json(std::string_view name) {
  if (name == "oocyte-om") return oocyte_om_pipeline_json();
  if (name == "capsule-mri") {
    // Thesis 6.3.3: EM on the raw values (3 classes: air and signal voids,
    // tissue, bright misregistration peaks), 26-connected objects, artifact
    // volume and mean intensity (relative to the tissue level) into an SVM.
    // Two guards the thesis' agar containers did not need (docs/classify.md
    // "GRE detection"): a fit with one class over nearly every voxel (air and
    // tissue together) is refitted from quantiles; a tissue class so wide that
    // 4 sigmas below it reach the air (SSFSE, bSSFP: "Bright-fluid and
    // thick-slice contrasts") masks what the darker classes explain; an artifact joined to
    // the air at the edge of the field of view through a neck of 1-2 voxels
    // is cut off it (classify/border_detach.hpp).
    return json::parse_text(R"({
      "pipeline": "capsule-mri", "version": 1,
      "nodes": [
        {"name": "volume", "op": "input"},
        {"name": "segment", "op": "em_segment", "inputs": {"image": "volume"},
         "params": {"classes": 3, "bins": 1024, "init": "uniform", "mask": "outliers", "reference": "heaviest_signal",
                    "separation_sigmas": 4.0, "degenerate_weight": 0.9, "darker_classes_masked": true}},
        {"name": "objects", "op": "connected_components", "inputs": {"mask": "segment"},
         "params": {"connectivity": 26, "min_volume_mm3": 4.0, "detach_border_voxels": 1}},
        {"name": "features", "op": "features", "inputs": {"objects": "objects", "image": "volume"},
         "params": {"features": ["log10_volume_mm3", "mean_intensity_rel"]}},
        {"name": "classify", "op": "svm", "inputs": {"features": "features"}, "params": {"classes": {"capsule": 1, "other": -1}}}
      ]})",
                            "preset capsule-mri");
  }
  if (name == "cnt-sem") return cnt_sem_pipeline_json();
  const std::string known = join(preset_names(), ", ");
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
