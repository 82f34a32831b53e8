#pragma once
// Synthetic SEM ground truth against a segmentation: which truth object each
// component is, and the cnt-sem training set of generated scenes.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "classify/connected_components.hpp"
#include "classify/labelled_image.hpp"
#include "classify/pipeline.hpp"
#include "classify/svm_classifier.hpp"
#include "classify/synthetic_sem_scene.hpp"

namespace mrnav::classify {

inline constexpr int kCntLabel = 1;
inline constexpr int kDebrisLabel = 0;

// Per component: the index of the truth object holding most of its pixels,
// or -1 when none holds any (noise). Throws kInvalidInput when the grids differ.
std::vector<int> match_truth_objects(const ComponentSet& components, const Volume<std::int32_t>& truth_labels);

// Runs `pipeline` (its features, no model) on each render and labels each
// component by the truth object holding most of its pixels: kCntLabel for an
// isolated CNT, kDebrisLabel for debris (also debris a CNT touches) and
// noise. Left out as ambiguous: components that are mostly a crossing or
// touching CNT (the thesis neither separates nor uses them) and pieces
// holding less than half a CNT's pixels.
TrainingSet sem_training_set(const Pipeline& pipeline, const std::vector<SemRender>& renders);

// `scenes` random scenes (SemSceneOptions defaults) and `scenes / 10 + 1`
// bare-substrate ones from `seed`, rendered with noise seeds from the same generator.
std::vector<SemRender> generate_sem_renders(std::size_t scenes, unsigned seed, const SemSceneOptions& options = {});

// A render as a labelled image (labelled_image.hpp) named `name`: per object
// its class, centroid and bbox of the truth pixels, and in `extra` kind,
// endpoints_px, length_m, isolated and crossing. Objects without truth pixels
// (too small to cover a pixel centre) are left out.
LabelledImage to_labelled_image(const SemRender& render, const std::string& name);

// RBF C-SVC with C = 2^-5..2^15 and gamma = 2^-15..2^9 by grid search (5
// folds), the grid report in the training report.
SvmClassifier train_sem_model(const TrainingSet& set);

}  // namespace mrnav::classify
