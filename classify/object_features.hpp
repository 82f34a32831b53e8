#pragma once
// Per-object features (thesis 4.2.3) in physical units from the voxel
// geometry. One code path for 2D and 3D: a 2D image is a one-slice volume,
// and then size is area, boundary is perimeter and roundness is R2D.
//
// Boundary measures use the Cauchy-Crofton formula on the lattice: along
// each lattice direction d the object/background transitions n_d are
// counted, each standing for one line crossing; with a_d the area per line
// (voxel volume / |d|, or pixel area / |d| in 2D) and w_d the share of the
// unit sphere (circle) nearest to d,
//   S = 2 sum_d w_d n_d a_d        (13 directions in 3D)
//   P = pi/2 sum_d w_d n_d a_d     (4 directions in 2D)
// which, unlike counting voxel faces, does not overestimate the boundary of
// round objects by a factor of about 1.5.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "classify/color_image.hpp"
#include "classify/color_statistics.hpp"
#include "classify/connected_components.hpp"
#include "classify/texture.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

struct IntensityStatistics {
  double mean = 0.0;
  double std_dev = 0.0;         // population standard deviation
  double skewness = 0.0;        // 0 for a constant object
  double excess_kurtosis = 0.0; // 0 for a normal distribution and for a constant object
  double entropy_bits = 0.0;    // of the object's intensity histogram (64 bins over its range)
  double min = 0.0;
  double max = 0.0;
};

struct ObjectFeatures {
  bool planar = false;            // a one-slice image: area, perimeter, R2D
  std::size_t voxel_count = 0;
  double volume_m3 = 0.0;         // voxel count x voxel volume (2D: pixel area x slice thickness)
  double area_m2 = 0.0;           // 2D: pixel count x pixel area
  double surface_area_m2 = 0.0;   // 3D boundary (Crofton)
  double perimeter_m = 0.0;       // 2D boundary (Crofton)
  double roundness = 0.0;         // R3D = 6 sqrt(pi) V / S^1.5, or R2D = 4 pi A / P^2
  // PC_E = 2 l1 / (l1 + l2) - 1 from the two largest eigenvalues of the
  // scatter matrix of the voxel centres: 1 for a line, 0 for a disc or sphere.
  double pc_e = 0.0;
  Eigen::Vector3d centroid_patient_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d principal_axes_patient = Eigen::Matrix3d::Identity();  // columns, by decreasing variance
  Eigen::Vector3d principal_variances_m2 = Eigen::Vector3d::Zero();       // scatter / n, decreasing
  // Thesis eq. 6.1/6.2: extreme projections onto the first principal axis, mapped back.
  Eigen::Vector3d endpoint_first_patient_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d endpoint_second_patient_m = Eigen::Vector3d::Zero();
  IntensityStatistics intensity;
  std::array<std::size_t, 3> bbox_min_ijk{0, 0, 0};
  std::array<std::size_t, 3> bbox_max_ijk{0, 0, 0};  // inclusive
  bool touches_border = false;  // the bounding box reaches the edge of the image
  // Signal level of the surroundings (set by the segmentation) for mean_intensity_rel; 0 when unknown.
  double reference_intensity = 0.0;
  // Pixels of the segmentation's region of interest (set by the pipeline; the whole image when it has none),
  // for size_half_roi = voxel_count / (roi_voxels / 2) (thesis 6.2.2: size normalised to half the ROI).
  std::size_t roi_voxels = 0;
  // Mean squared curvature of the outer contour (contour.hpp), 2D only; 0 in 3D
  // or when not requested.
  double bending_energy_per_m2 = 0.0;
  // Thesis eq. 6.3, P_A = k sqrt(n) / M: k the pixel side at magnification 1
  // (sqrt of the pixel area of the geometry), n the pixel count, M the
  // magnification. When the geometry already holds the object-plane pixel
  // size, M = 1 and P_A = sqrt(area). 2D only; 0 in 3D.
  double projected_size_m = 0.0;
  // Share of the pixels beyond twice the median cross-section width along the
  // first principal axis (axial_width.hpp), 2D only and when requested; 0 otherwise.
  double width_excess = 0.0;
  std::optional<GlcmTexture> texture;  // when requested (FeatureOptions::glcm)
  std::optional<HsvStatistics> color;  // when HSV planes were given
};

struct FeatureOptions {
  bool entropy = true;                // the histogram pass behind entropy_bits
  bool bending_energy = true;         // 2D contour tracing
  double bending_smoothing = 0.8;     // see contour.hpp
  double magnification = 1.0;         // M of P_A, > 0
  bool width_excess = false;          // the axial width profile behind width_excess (2D)
  std::optional<GlcmOptions> glcm;    // texture when set
  const ColorImage* hsv = nullptr;    // HSV planes on the image's grid for colour statistics
};

// Features of every component, measured on `image` (same grid as the labels).
// Throws mrnav::Error(kInvalidInput) when the grids differ.
// `entropy` false skips the histogram pass behind entropy_bits (left 0).
// This overload computes neither bending energy nor texture nor colour.
std::vector<ObjectFeatures> compute_object_features(const ComponentSet& components, const Volume<float>& image,
                                                    bool entropy = true);
// The same with every option; also throws kInvalidInput for magnification <= 0.
std::vector<ObjectFeatures> compute_object_features(const ComponentSet& components, const Volume<float>& image,
                                                    const FeatureOptions& options);

// The named scalar features of these measures, for classifiers: classify/feature_kind.hpp.

}  // namespace mrnav::classify
