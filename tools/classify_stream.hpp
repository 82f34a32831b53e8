#pragma once
// `mrnav classify --preset oocyte-om` on a stream: a video file or a folder
// of frames, the calibration image of the empty scene, the quality check of
// classify/oocyte_quality_check (one decision per tracked object) and
// annotated frames.

#include <filesystem>
#include <vector>

#include "classify/pipeline.hpp"
#include "classify/svm_classifier.hpp"
#include "core/json.hpp"

namespace mrnav::tools {

struct StreamInput {
  std::filesystem::path source;       // video file or frame folder
  std::filesystem::path calibration;  // empty: calibration.png in the folder
  double pixel_size_m = 0.0;
};

// One record per tracked object (class, label, score, centroid_px, bbox_px, the features by name,
// the poles, the track's frames). With `frames_dir` set, writes NNNN.png per frame there: each
// object's box (green viable, red defect) and track number. Throws mrnav::Error(kInvalidInput)
// naming the source for a missing calibration, frames of another size, an unreadable frame.
std::vector<json::Json> classify_stream(const classify::Pipeline& pipeline, const classify::SvmClassifier& model,
                                        const StreamInput& input, const std::filesystem::path& frames_dir);

// The calibration image of a stream input: `calibration` or SOURCE/calibration.png.
std::filesystem::path calibration_path(const StreamInput& input);

}  // namespace mrnav::tools
