#pragma once
// `mrnav classify --preset oocyte-om` on a stream: a video file or a folder
// of frames, the calibration image of the empty scene, the quality check of
// classify/oocyte_quality_check (one decision per tracked object) and the
// annotated stream: a video, and optionally a PNG per frame.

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

// Where the annotated frames go (each object's box, green viable, red defect, with its track number
// and class); an empty path writes nothing.
struct StreamAnnotation {
  std::filesystem::path video;       // Motion-JPEG AVI at the source's frame rate (OpenCV's own writer)
  std::filesystem::path frames_dir;  // NNNN.png per frame
};

// One record per tracked object (class, label, score, centroid_px, bbox_px, the features by name,
// the poles, the track's frames), and the annotated frames. Throws mrnav::Error(kInvalidInput)
// naming the source for a missing calibration, frames of another size, an unreadable frame;
// kDataLoss when an output cannot be written.
std::vector<json::Json> classify_stream(const classify::Pipeline& pipeline, const classify::SvmClassifier& model,
                                        const StreamInput& input, const StreamAnnotation& annotation);

// The calibration image of a stream input: `calibration` or SOURCE/calibration.png.
std::filesystem::path calibration_path(const StreamInput& input);

}  // namespace mrnav::tools
