#pragma once
// Training a 2D pipeline's SVM on labelled image folders (labelled_image.hpp):
// the pipeline runs on every image without a model, each component takes the
// label of the object it holds (match_labels), and the class names map to
// the model's labels through the svm node's "classes". Images run in name
// order through one PipelineState, so the frames of a stream (NNNN.png) build
// their running background as they would live.

#include <string>
#include <vector>

#include "classify/labelled_image.hpp"
#include "classify/pipeline.hpp"
#include "classify/svm_classifier.hpp"
#include "core/json.hpp"

namespace mrnav::classify {

struct ImageTrainingOptions {
  GridSearchOptions grid;
  SvmKernel kernel = SvmKernel::kRbf;
  // The class of components no labelled object explains (segmentation debris
  // of the substrate, say); empty: they are left out of training.
  std::string unlabelled_class;
  bool probability = false;
};

// Throws mrnav::Error(kInvalidInput) when the pipeline has no svm node, a
// label names a class the svm node does not, or fewer than two classes remain.
// The model's training report holds the pipeline's name (classify refuses a
// model of another pipeline), counts per class, the objects not segmented
// and the grid search.
SvmClassifier train_on_labelled_images(const Pipeline& pipeline, const std::vector<LabelledImage>& images,
                                       const ImageTrainingOptions& options = {});

// Runs the pipeline on a labelled image: on its colour planes when it reads
// rgb_input, else on the grey image.
PipelineResult run_on(const Pipeline& pipeline, const LabelledImage& image, const SvmClassifier* model, PipelineState* state);

}  // namespace mrnav::classify
