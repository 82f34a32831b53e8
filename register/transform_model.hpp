#pragma once
// Transformation models T mapping TARGET pixel coordinates to BASE pixel
// coordinates (thesis 7.1.2), as 3x3 homogeneous matrices, with their
// minimal-sample and least-squares estimators:
//   translation (2 dof), similarity (4), sra = S.R + t with anisotropic
//   S = diag(s_x, s_y) (eq. 7.2/7.3, 5 dof), affine (6), homography (8).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mrnav::reg {

enum class ModelKind { kTranslation, kSimilarity, kSra, kAffine, kHomography };

std::string_view to_string(ModelKind model);
// Throws mrnav::Error kInvalidInput for an unknown name.
ModelKind parse_model(std::string_view name);
int minimal_sample_size(ModelKind model);
int degrees_of_freedom(ModelKind model);

using Points = std::vector<Eigen::Vector2d>;

// Least-squares estimate of T with T(target[i]) ~ base[i] (exact for a minimal
// sample); nullopt for degenerate input (too few or collinear points).
// Homographies by the normalised DLT; sra by Gauss-Newton from the affine
// estimate's nearest S.R.
std::optional<Eigen::Matrix3d> fit_model(ModelKind model, const Points& target, const Points& base);

Eigen::Vector2d apply_transform(const Eigen::Matrix3d& T, const Eigen::Vector2d& p);

// The parameters of eq. 7.2/7.3 (pixels, radians). For a non-sra T: those of
// the S.R nearest (Frobenius) to its linear part.
struct SraParameters {
  double s_x = 1.0, s_y = 1.0, theta_rad = 0.0, t_x = 0.0, t_y = 0.0;
};
SraParameters sra_parameters(const Eigen::Matrix3d& T);
Eigen::Matrix3d sra_matrix(const SraParameters& p);

}  // namespace mrnav::reg
