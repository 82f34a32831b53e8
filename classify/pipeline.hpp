#pragma once
// A classification pipeline as a data-flow graph (thesis ch. 4: acquisition,
// preprocessing, segmentation, features, classification), read from JSON:
//
//   {"pipeline": "capsule-mri", "version": 1, "nodes": [
//     {"name": "in", "op": "input"},
//     {"name": "seg", "op": "em_segment", "inputs": {"image": "in"}, "params": {"classes": 3}},
//     ...]}
//
// Every node has a name, an op, named typed inputs (port -> producing node)
// and parameters. Loading validates the whole graph: unknown ops, ports,
// nodes or parameters, type mismatches, cycles, and more than one input,
// features or svm node are errors naming the node. A Pipeline is an
// immutable value: the control loop can swap one for another between cycles.
//
// The ops, their typed ports and their parameters (type, unit, default,
// range, choices) are one table: node_kinds() in classify/pipeline_node.hpp,
// printed by `mrnav classify --print-node-kinds`. Exactly one input or
// rgb_input node; at most one features and one svm node.
//
// em_segment fits the mixture, takes a reference class (the heaviest, or
// with heaviest_signal the heaviest above the lowest class, for MRI where air
// and voids may outweigh the tissue) and masks the voxels that lie more
// than separation_sigmas reference standard deviations from the reference
// mean (on both sides, or below or above it): what the tissue does not
// explain. So signal voids and bright misregistration peaks are
// masked together (thesis 6.3.3), and an image of one tissue yields no mask.
// The reference intensity of every segmentation (for mean_intensity_rel) is
// the mean of the unmasked voxels.

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "classify/background_subtraction.hpp"
#include "classify/calibrated_background.hpp"
#include "classify/color_image.hpp"
#include "classify/connected_components.hpp"
#include "classify/gaussian_mixture.hpp"
#include "classify/feature_kind.hpp"
#include "classify/pipeline_node.hpp"
#include "classify/svm_classifier.hpp"
#include "core/json.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

struct SegmentationSummary {
  std::string method;                 // "em" | "fixed" | "otsu" | "kapur"
  std::optional<GmmFit> gmm;          // for em_segment
  std::size_t reference_class = 0;    // em: the class taken as the surrounding tissue
  double threshold = 0.0;             // for threshold
  double reference_intensity = 0.0;   // mean of the unmasked voxels
  std::size_t masked_voxels = 0;
  std::size_t roi_voxels = 0;         // pixels of the region of interest (calibrated_threshold); 0: the whole image
};

struct PipelineResult {
  SegmentationSummary segmentation;              // of the segmentation feeding the features node
  ComponentSet components;                        // of the features node's objects
  std::vector<std::string> feature_names;         // of the features node
  std::vector<ObjectFeatures> objects;            // one per component
  std::vector<std::vector<double>> feature_rows;  // one per component, feature_names order
  std::vector<SvmPrediction> predictions;         // one per component when there is a svm node and a model
};

// What a pipeline carries from one run to the next (running_background
// nodes' averages, by node name). The Pipeline stays an immutable value; the
// caller owns the state and resets it (clear()) when it swaps pipelines or scenes.
// A calibration image (the empty scene) for calibrated_threshold nodes is set
// by the caller; each node derives its ROI and level from it on first use.
struct PipelineState {
  std::map<std::string, RunningBackground> running_backgrounds;
  std::optional<Volume<float>> calibration;
  std::map<std::string, CalibratedBackground> calibrated_backgrounds;  // by node name, from `calibration`
  void set_calibration(Volume<float> image) {
    calibration = std::move(image);
    calibrated_backgrounds.clear();
  }
  void clear() {
    running_backgrounds.clear();
    calibration.reset();
    calibrated_backgrounds.clear();
  }
};

class Pipeline {
 public:
  // Throws mrnav::Error(kInvalidInput) naming `where` and the node for every graph problem.
  static Pipeline from_json(const json::Json& graph, std::string_view where);
  static Pipeline load(const std::filesystem::path& path);
  json::Json to_json() const;

  const std::string& name() const;
  // The features node's list (empty when there is none): what a model must be trained on.
  const std::vector<std::string>& feature_names() const;
  bool has_classifier() const;
  bool reads_color() const;  // rgb_input rather than input
  // The svm node's "classes" {name: label} (empty when it names none), and lookups both ways:
  // class_name of an unnamed label is the number; class_label of an unknown name throws kInvalidInput.
  const std::vector<std::pair<std::string, int>>& classes() const;
  std::string class_name(int label) const;
  int class_label(std::string_view name) const;

  // Runs the graph on an image (a 2D image is a one-slice volume). A svm
  // node needs `model` (its features must match, else kInvalidInput); with
  // no model the svm node is skipped (training). Bad images (empty,
  // constant, NaN) throw kInvalidInput. A running_background node needs
  // `state` (kInvalidInput without). A pipeline with rgb_input runs only on a
  // ColorImage (planes in [0, 1]), one with input only on a grey image.
  PipelineResult run(const Volume<float>& image, const SvmClassifier* model = nullptr, PipelineState* state = nullptr) const;
  PipelineResult run(const ColorImage& rgb, const SvmClassifier* model = nullptr, PipelineState* state = nullptr) const;

 private:
  PipelineResult run_graph(const Volume<float>* grey, const ColorImage* rgb, const SvmClassifier* model, PipelineState* state) const;
  struct Graph;
  explicit Pipeline(std::shared_ptr<const Graph> graph) : graph_(std::move(graph)) {}
  std::shared_ptr<const Graph> graph_;
};

// Presets by name: "capsule-mri". Throws mrnav::Error(kInvalidInput) listing the known ones.
json::Json preset_pipeline_json(std::string_view name);
std::vector<std::string> preset_names();
// A preset name or a path to a pipeline JSON file.
Pipeline pipeline_from_name_or_file(const std::string& name_or_path);

}  // namespace mrnav::classify
