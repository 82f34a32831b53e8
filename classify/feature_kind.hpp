#pragma once
// The named scalar features a classifier takes, as one table: name (with
// its unit), what must be computed for it (FeatureOptions), and the getter
// from ObjectFeatures. A new feature is a new row here and, when it needs a
// pass of its own, a FeatureNeed; the pipeline and the schema follow.

#include <string>
#include <string_view>
#include <vector>

#include "classify/object_features.hpp"

namespace mrnav::classify {

// What a feature needs beyond the base pass of compute_object_features.
enum class FeatureNeed {
  kNone,
  kEntropy,        // FeatureOptions::entropy
  kBendingEnergy,  // FeatureOptions::bending_energy
  kWidthExcess,    // FeatureOptions::width_excess
  kTexture,        // FeatureOptions::glcm
  kColor,          // FeatureOptions::hsv (the pipeline's hsv input)
  kReference,      // ObjectFeatures::reference_intensity, set by the segmentation
  kRegionOfInterest,  // ObjectFeatures::roi_voxels, set by the pipeline
};

struct FeatureKind {
  std::string name;  // with its unit: "volume_mm3", "hue_mean_deg"
  std::string unit;  // "mm3", "deg", "" (a ratio or count)
  FeatureNeed needs;
  double (*value)(const ObjectFeatures& f);
  std::string doc;
};

// Every feature, in the order `feature_names()` lists them.
const std::vector<FeatureKind>& feature_kinds();
// nullptr when no feature has that name.
const FeatureKind* find_feature(std::string_view name);
// The options compute_object_features needs for `names` (bending smoothing, magnification, GLCM
// settings and HSV planes stay the caller's; texture is switched on with `glcm`).
FeatureOptions feature_options_for(const std::vector<std::string>& names, const GlcmOptions& glcm = {});

// The names of feature_kinds(), for classifiers, with units in the names.
const std::vector<std::string>& feature_names();
// Throws mrnav::Error(kInvalidInput) for an unknown name, a relative
// intensity without a reference, or a texture / colour feature that was not computed.
double feature_value(const ObjectFeatures& features, std::string_view name);
void check_feature_names(const std::vector<std::string>& names, std::string_view where);
bool is_texture_feature(std::string_view name);  // needs kTexture (glcm_*)
bool is_color_feature(std::string_view name);    // needs kColor (hue_*, saturation_*, value_*)

}  // namespace mrnav::classify
