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
// Ops (port types in brackets):
//   input                                   -> [image]
//   gaussian   image[image]                 -> [image]   sigma_mm (1.0), or sigma_voxels (per axis, in-plane in 2D)
//   median     image[image]                 -> [image]   radius_voxels (1)
//   threshold  image[image]                 -> [mask]    method fixed|otsu|kapur (otsu), value (fixed), bins (256),
//                                                        foreground above|below (above), min_contrast_sigmas (0:
//                                                        off; otsu/kapur: the threshold at least this many robust
//                                                        sigmas beyond the median, threshold.hpp robust_level)
//   em_segment image[image]                 -> [mask]    classes (3), bins (1024), init uniform|quantiles (uniform),
//                                                        max_iterations (500), mask outliers|below|above (outliers),
//                                                        reference heaviest|heaviest_signal (heaviest),
//                                                        separation_sigmas (4.0)
//   fill_holes mask[mask]                   -> [mask]    connectivity of the objects 4|8|6|18|26 (26)
//   connected_components mask[mask]         -> [objects] connectivity 4|8|6|18|26 (26), min_voxels (1),
//                                                        min_volume_mm3 (0; area in mm^2 for 2D)
//   features   objects[objects] image[image] -> [features] features [names] (see object_features.hpp)
//   svm        features[features]           -> [detections] (the model is given to run()), classes
//                                                        {name: label} ({}: the labels are the names)
//   rgb_input                               -> [rgb]     R, G, B planes in [0, 1] (run() with a ColorImage)
//   hsv        rgb[rgb]                     -> [hsv]     OpenCV's HSV (color_space.hpp): H [deg], S, V
//   hsv_channel hsv[hsv]                    -> [image]   channel h|s|v (v)
//   ground_plane image[image] mask[mask]?   -> [image]   order 1|2 (2), fit outside_mask|inside_mask
//                                                        (outside_mask: the mask marks objects, the fit
//                                                        uses the rest); no mask: all voxels
//   running_background image[image]         -> [image]   alpha (0.05), level (0): frame - running average
//                                                        + level; the average lives in the PipelineState
//   canny      image[image]                 -> [mask]    low, high (required; Sobel units, edges.hpp),
//                                                        l2_gradient (true)
//   calibrated_threshold image[image]       -> [mask]    value (required): fixed threshold on
//                                                        d = (B - F) / mean_roi(B) against the calibration
//                                                        image B of PipelineState (calibrated_background.hpp),
//                                                        roi tube|rect|all (tube: the tube's lumen found in B,
//                                                        margin_px (8) inside its walls), roi_px [x0,y0,x1,y1]
//                                                        (rect); the ROI's pixel count feeds size_half_roi
//   features also takes an optional hsv[hsv] input (needed by the hue_/saturation_/value_ features) and
//   params magnification (1.0, M of projected_size_mm), bending_smoothing (0.8, contour.hpp),
//   glcm_levels (8), glcm_offsets ([[1,0],[0,1],[1,1],[-1,1]]; [dx,dy] or [dx,dy,dz]),
//   scales ({name: factor}: a feature's value in the rows (and to the SVM) is multiplied by its factor,
//   the thesis' weighting of roundness x18 in the oocyte check; 1 for features not named).
//   Exactly one input or rgb_input node; a port marked ? is optional.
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
#include "classify/object_features.hpp"
#include "classify/svm_classifier.hpp"
#include "core/json.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

enum class PortType { kImage, kMask, kObjects, kFeatures, kDetections, kRgb, kHsv };
std::string to_string(PortType type);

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
