#pragma once
// The oocyte quality check on a stream (thesis 6.2): each frame runs the
// oocyte-om pipeline (calibrated background, objects, size and roundness, SVM)
// with the calibration image of the empty tube, splits each cell's poles,
// and tracks the objects across the frames they are in view; a track that
// leaves the view is decided once (object_track.hpp), which is what a sorting
// pump downstream acts on.
//
// Training: the same pipeline on frames with ground truth; each object
// clear of the image border whose mask holds a ground-truth centroid (or,
// failing that, whose centroid lies within 20 px of one) is a sample, with
// its class name mapped to viable 1 / defect 0.

#include <array>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "classify/object_track.hpp"
#include "classify/oocyte_poles.hpp"
#include "classify/pipeline.hpp"
#include "classify/svm_classifier.hpp"
#include "classify/synthetic_oocyte_stream.hpp"
#include "core/json.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

struct OocyteCheckOptions {
  // d = (B - F) / mean(B) above which a cell pixel is dark pole: between a
  // bright pole's attenuation (about 0.3-0.45 with its rim) and a dark
  // pole's (about 0.7-0.8).
  double pole_threshold = 0.5;
  TrackerOptions tracking;
};

struct OocyteObject {  // one object in one frame
  int track_id = 0;
  std::string class_name;   // "viable" | "defect" (empty without a model)
  int label = 0;
  double score = 0.0;       // SVM decision value, > 0 viable
  std::array<double, 2> centroid_px{};
  std::array<int, 4> bbox_px{};
  std::size_t area_px = 0;
  bool touches_border = false;
  std::vector<double> features;  // the pipeline's rows (scaled), feature_names() order
  PoleSplit poles;
};

struct OocyteFrameResult {
  std::size_t frame = 0;
  std::vector<OocyteObject> objects;
  ComponentSet components;  // the frame's objects (for overlays)
};

struct OocyteDecision {  // one per tracked object
  ObjectTrack track;
  std::string class_name;
  PoleSplit poles;                   // of the observation with the largest area clear of the border
  std::array<double, 2> centroid_px{};  // of that observation
  std::array<int, 4> bbox_px{};
  std::size_t frame = 0;             // of that observation
  std::vector<double> features;      // of that observation
};

std::string oocyte_class_name(int label);  // 1 viable, otherwise defect
int oocyte_class_label(const std::string& class_name);  // viable 1, defect 0; kInvalidInput otherwise

class OocyteQualityCheck {
 public:
  // Throws mrnav::Error(kInvalidInput) when the model's features are not the pipeline's.
  OocyteQualityCheck(Pipeline pipeline, SvmClassifier model, Volume<float> calibration, const OocyteCheckOptions& options = {});

  const Pipeline& pipeline() const { return pipeline_; }
  // Frame indices must increase. Throws kInvalidInput for a frame of other dims than the calibration.
  OocyteFrameResult process(std::size_t frame_index, const Volume<float>& frame);
  // Decisions of the tracks closed so far (each returned once).
  std::vector<OocyteDecision> take_decisions();
  // Closes the open tracks; returns every decision not taken yet, by track id.
  std::vector<OocyteDecision> finish();

 private:
  OocyteDecision decide(const ObjectTrack& track);
  Pipeline pipeline_;
  SvmClassifier model_;
  OocyteCheckOptions options_;
  PipelineState state_;
  ObjectTracker tracker_;
  std::map<int, std::map<std::pair<std::size_t, std::size_t>, OocyteObject>> observed_;  // per open track, by (frame, object)
  std::vector<OocyteDecision> ready_;
};

json::Json to_json(const OocyteDecision& decision, const std::vector<std::string>& feature_names);

// Samples of the pipeline's features from frames with ground truth (see above).
struct LabelledFrame {
  const Volume<float>* grey = nullptr;
  std::vector<std::pair<std::array<double, 2>, std::string>> objects;  // centroid_px, class name
};
TrainingSet oocyte_training_set(const Pipeline& pipeline, const Volume<float>& calibration, const std::vector<LabelledFrame>& frames);
// Every `stride`-th frame of a synthetic stream.
TrainingSet oocyte_training_set(const Pipeline& pipeline, const SyntheticOocyteStream& stream, std::size_t stride = 1);

}  // namespace mrnav::classify
