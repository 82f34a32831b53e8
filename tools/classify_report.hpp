#pragma once
// What `mrnav classify` says of each object: its JSON record (class, score,
// centroid_px, bbox_px, the features by name; endpoints_px, orientation_deg
// and length_m for elongated objects) and the overlay PNG of an input.

#include <opencv2/core.hpp>
#include <vector>

#include "classify/pipeline.hpp"
#include "core/json.hpp"
#include "tools/classify_input.hpp"

namespace mrnav::tools {

// PC_E at or above this marks an object as elongated (a line has 1, a disc 0;
// an ellipse of axis ratio 2:1 has 0.6): its endpoints and length are reported.
constexpr double kElongatedPcE = 0.5;

// The record of object `index` of `result`. Without predictions (no model)
// "class" is "unclassified" and "score" null.
// `capsule_model` (the capsule-mri preset's model): class and score by mri::capsule_class, as
// `mrnav localize` names them.
json::Json object_json(const ClassifyInput& input, const classify::Pipeline& pipeline, const classify::PipelineResult& result,
                       std::size_t index, const classify::SvmClassifier* capsule_model = nullptr);

// The image (8-bit, windowed to its 1st-99th percentile; a volume: its minimum
// projection along k, where voids are dark) with each object's outline or box
// (green: the positive class, red: the other, yellow: unclassified), its
// number and, for elongated objects, the endpoint axis.
cv::Mat overlay_image(const ClassifyInput& input, const classify::PipelineResult& result, const std::vector<json::Json>& objects);

}  // namespace mrnav::tools
