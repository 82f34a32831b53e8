#pragma once
// The oocyte-om preset (thesis 6.2): quality check of Xenopus oocytes
// flowing through a glass tube under a macro lens (optical microscope).
//
//   frame -> calibrated_threshold (d = (B - F) / mean_roi(B) > 0.12 inside the
//            tube's lumen, 8 px clear of the walls) -> 8-connected objects of
//            >= 20 px -> features [size_half_roi, roundness x 18] -> RBF SVM
//
// Thesis: object size in pixels normalised to half the ROI, roundness R2D
// outweighted by a factor of 18, an RBF SVM with K = exp(-|xi - xj|^2)
// (gamma 1) and C = 0.5 on these values as they are: oocyte_om_svm_parameters()
// (range_scaling off, so the weighting acts). The classes: viable 1, defect 0.

#include <string_view>

#include "classify/svm_classifier.hpp"
#include "core/json.hpp"

namespace mrnav::classify {

json::Json oocyte_om_pipeline_json();

// The thesis' classifier: RBF, C = 0.5, gamma = 1, no range scaling.
SvmParameters oocyte_om_svm_parameters();

// The built-in oocyte-om model (classify/default_oocyte_om_model.json, compiled in; docs/classify.md
// gives the command that made it).
std::string_view default_oocyte_om_model_text();

constexpr int kOocyteViableLabel = 1;
constexpr int kOocyteDefectLabel = 0;

}  // namespace mrnav::classify
