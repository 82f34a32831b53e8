#include "classify/feature_kind.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/text.hpp"

namespace mrnav::classify {
namespace {

constexpr double kMm3PerM3 = 1e9, kMm2PerM2 = 1e6, kMmPerM = 1e3;

}  // namespace

const std::vector<FeatureKind>& feature_kinds() {
  using N = FeatureNeed;
  using F = const ObjectFeatures&;
  static const std::vector<FeatureKind> kinds{
      {"voxel_count", "", N::kNone, [](F f) { return static_cast<double>(f.voxel_count); }, "voxels (pixels) of the object"},
      {"volume_mm3", "mm3", N::kNone, [](F f) { return f.volume_m3 * kMm3PerM3; }, "voxel count x voxel volume"},
      {"log10_volume_mm3", "log10 mm3", N::kNone, [](F f) { return std::log10(f.volume_m3 * kMm3PerM3); }, "the artifact volume, decades"},
      {"area_mm2", "mm2", N::kNone, [](F f) { return f.area_m2 * kMm2PerM2; }, "2D: pixel count x pixel area"},
      {"surface_area_mm2", "mm2", N::kNone, [](F f) { return f.surface_area_m2 * kMm2PerM2; }, "3D boundary (Crofton)"},
      {"perimeter_mm", "mm", N::kNone, [](F f) { return f.perimeter_m * kMmPerM; }, "2D boundary (Crofton)"},
      {"roundness", "", N::kNone, [](F f) { return f.roundness; }, "R3D = 6 sqrt(pi) V / S^1.5, or R2D = 4 pi A / P^2"},
      {"pc_e", "", N::kNone, [](F f) { return f.pc_e; }, "2 l1 / (l1 + l2) - 1 of the scatter matrix: 1 a line, 0 a disc"},
      {"mean_intensity", "", N::kNone, [](F f) { return f.intensity.mean; }, "mean raw value"},
      {"mean_intensity_rel", "", N::kReference, [](F f) { return f.intensity.mean / f.reference_intensity; },
       "mean / the segmentation's reference (tissue) level"},
      {"std_intensity", "", N::kNone, [](F f) { return f.intensity.std_dev; }, "population standard deviation"},
      {"skewness", "", N::kNone, [](F f) { return f.intensity.skewness; }, "of the values"},
      {"kurtosis", "", N::kNone, [](F f) { return f.intensity.excess_kurtosis; }, "excess kurtosis of the values"},
      {"entropy_bits", "bits", N::kEntropy, [](F f) { return f.intensity.entropy_bits; }, "of the object's 64-bin histogram"},
      {"bending_energy_per_mm2", "1/mm2", N::kBendingEnergy, [](F f) { return f.bending_energy_per_m2 / kMm2PerM2; },
       "mean squared curvature of the outer contour (2D)"},
      {"projected_size_mm", "mm", N::kNone, [](F f) { return f.projected_size_m * kMmPerM; }, "P_A = k sqrt(n) / M (2D, thesis eq. 6.3)"},
      {"glcm_contrast", "", N::kTexture, [](F f) { return f.texture->contrast; }, "GLCM contrast"},
      {"glcm_correlation", "", N::kTexture, [](F f) { return f.texture->correlation; }, "GLCM correlation"},
      {"glcm_energy", "", N::kTexture, [](F f) { return f.texture->energy; }, "GLCM energy (angular second moment)"},
      {"glcm_homogeneity", "", N::kTexture, [](F f) { return f.texture->homogeneity; }, "GLCM homogeneity"},
      {"hue_mean_deg", "deg", N::kColor, [](F f) { return f.color->hue_mean_deg; }, "circular mean hue"},
      {"hue_std_deg", "deg", N::kColor, [](F f) { return f.color->hue_std_deg; }, "circular standard deviation of the hue"},
      {"saturation_mean", "", N::kColor, [](F f) { return f.color->saturation_mean; }, "mean saturation"},
      {"saturation_std", "", N::kColor, [](F f) { return f.color->saturation_std; }, "standard deviation of the saturation"},
      {"value_mean", "", N::kColor, [](F f) { return f.color->value_mean; }, "mean HSV value"},
      {"value_std", "", N::kColor, [](F f) { return f.color->value_std; }, "standard deviation of the HSV value"},
      {"size_half_roi", "", N::kRegionOfInterest,
       [](F f) { return static_cast<double>(f.voxel_count) / (static_cast<double>(f.roi_voxels) / 2.0); },
       "voxel count / (ROI pixels / 2), thesis 6.2.2"},
      {"width_excess", "", N::kWidthExcess, [](F f) { return f.width_excess; },
       "share of the pixels beyond twice the median cross-section width (2D)"},
  };
  return kinds;
}

const FeatureKind* find_feature(std::string_view name) {
  for (const FeatureKind& k : feature_kinds())
    if (k.name == name) return &k;
  return nullptr;
}

const std::vector<std::string>& feature_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const FeatureKind& k : feature_kinds()) n.push_back(k.name);
    return n;
  }();
  return names;
}

FeatureOptions feature_options_for(const std::vector<std::string>& names, const GlcmOptions& glcm) {
  const auto wants = [&](FeatureNeed need) {
    return std::any_of(names.begin(), names.end(), [&](const std::string& n) {
      const FeatureKind* k = find_feature(n);
      return k && k->needs == need;
    });
  };
  FeatureOptions options;
  options.entropy = wants(FeatureNeed::kEntropy);
  options.bending_energy = wants(FeatureNeed::kBendingEnergy);
  options.width_excess = wants(FeatureNeed::kWidthExcess);
  if (wants(FeatureNeed::kTexture)) options.glcm = glcm;
  return options;
}

bool is_texture_feature(std::string_view name) {
  const FeatureKind* k = find_feature(name);
  return k && k->needs == FeatureNeed::kTexture;
}

bool is_color_feature(std::string_view name) {
  const FeatureKind* k = find_feature(name);
  return k && k->needs == FeatureNeed::kColor;
}

void check_feature_names(const std::vector<std::string>& names, std::string_view where) {
  if (names.empty()) throw Error(ErrorCode::kInvalidInput, std::string(where) + ": the feature list is empty");
  for (const auto& n : names) {
    if (!find_feature(n))
      throw Error(ErrorCode::kInvalidInput, std::string(where) + ": unknown feature \"" + n + "\" (known: " + join(feature_names(), ", ") + ")");
  }
}

double feature_value(const ObjectFeatures& f, std::string_view name) {
  const FeatureKind* k = find_feature(name);
  if (!k) check_feature_names({std::string(name)}, "features");  // throws, listing the names
  const std::string n(name);
  switch (k->needs) {
    case FeatureNeed::kReference:
      if (!(f.reference_intensity > 0.0))
        throw Error(ErrorCode::kInvalidInput, "feature " + n + ": no reference intensity from the segmentation");
      break;
    case FeatureNeed::kRegionOfInterest:
      if (f.roi_voxels == 0) throw Error(ErrorCode::kInvalidInput, "feature " + n + ": the region of interest's size is unknown");
      break;
    case FeatureNeed::kTexture:
      if (!f.texture) throw Error(ErrorCode::kInvalidInput, "feature " + n + ": no GLCM texture was computed");
      break;
    case FeatureNeed::kColor:
      if (!f.color) throw Error(ErrorCode::kInvalidInput, "feature " + n + ": no HSV planes were given");
      break;
    case FeatureNeed::kNone:
    case FeatureNeed::kEntropy:
    case FeatureNeed::kBendingEnergy:
    case FeatureNeed::kWidthExcess: break;
  }
  return k->value(f);
}

}  // namespace mrnav::classify
