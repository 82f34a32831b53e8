#pragma once
// The descriptors of thesis 5.1.4 that are computed on the feature's
// normalised patch (PatchSampler: scale, affine shape and, where the
// descriptor needs it, the SIFT-method orientation), made by name through
// make_descriptor():
//   "gloh"            log-polar SIFT (Mikolajczyk & Schmid 2005): 17 location
//                     sectors (radii 6/11/15 of a 41-px patch, 8 angles in the two
//                     outer rings) x 16 gradient orientations = 272, projected to
//                     128 by the PCA basis in register/data/gloh_pca.inc
//                     (`mrnav register-learn-gloh`); "gloh272" is the raw vector
//   "shape-context"   Canny edge points in a log-polar histogram (3 rings x 12
//                     sectors = 36, weighted by gradient magnitude); "shape-context4"
//                     one such histogram per edge orientation (0, 45, 90, 135 deg): 144
//   "spin"            spin image: soft 2-D histogram of (distance from the centre,
//                     normalised intensity), 10 x 10 = 100
//   "steerable"       Gaussian derivatives of orders 1..4 at the centre, steered to
//                     the dominant orientation: 2 + 3 + 4 + 5 = 14
//   "complex"         |K_mn| = |(x + iy)^m (x - iy)^n G| responses, m + n <= 6,
//                     m >= n: 16 values (the thesis writes m > n, which gives 12;
//                     Schaffalitzky & Zisserman's 16 include m = n)
//   "moments"         moment invariants: Hu's 7 of the intensity above the patch
//                     minimum, of the gradient magnitude and of |Laplacian| (21)
//   "generalized-moments"  generalised moment invariants (Mindru, Moons & Van Gool;
//                     on derivatives as Mikolajczyk & Schmid 2005): M^a_pq of I_x
//                     and I_y on the oriented patch, 1 <= p + q <= 2, a = 1, 2 (20)
// Every one is invariant to affine intensity changes a I + b with a > 0 (the
// patch is made zero-mean and unit-variance, or only gradients are used) and,
// with the orientation or by construction (spin, complex, moments), to rotation.
//
// Any name + "+inverted" (e.g. "sift+inverted") adds for each feature a second
// row computed on the contrast-inverted image with the orientation turned by pi,
// which is what the feature gives in an inverted modality, so that pairs of
// opposite contrast still match (thesis ch. 8 outlook); twice the rows, twice
// the matching cost, more false matches (docs/register.md).

#include <memory>

#include "register/descriptors.hpp"
#include "register/patch_sampler.hpp"

namespace mrnav::reg {

std::unique_ptr<DescriptorExtractor> make_gloh_descriptor(bool project_to_128);
std::unique_ptr<DescriptorExtractor> make_shape_context_descriptor(bool per_orientation);
std::unique_ptr<DescriptorExtractor> make_spin_image_descriptor();
std::unique_ptr<DescriptorExtractor> make_steerable_descriptor();
std::unique_ptr<DescriptorExtractor> make_complex_filter_descriptor();
std::unique_ptr<DescriptorExtractor> make_moment_invariant_descriptor();
std::unique_ptr<DescriptorExtractor> make_generalized_moment_descriptor();
std::unique_ptr<DescriptorExtractor> make_inverted_copies(std::unique_ptr<DescriptorExtractor> inner);

// The patch every region descriptor starts from: kPatchSize^2 samples over
// +-kPatchRadiusInScales sigma, zero mean and unit standard deviation. False for
// a flat patch (no structure to describe).
constexpr int kPatchSize = 41;
constexpr double kPatchRadiusInScales = 5.0;
bool normalised_patch(const PatchSampler& sampler, const Feature& f, double angle_rad, cv::Mat& patch);

// Runs `describe(patch, feature, row)` for every describable feature; drops the rest.
template <typename Fn>
DescriptorMatrix describe_patches(const cv::Mat& image, Features& features, int length, bool oriented, Fn describe) {
  const PatchSampler sampler(image);
  Features kept;
  DescriptorMatrix out(static_cast<Eigen::Index>(features.size()), length);
  Eigen::Index row = 0;
  cv::Mat patch;
  for (const Feature& f : features) {
    if (!normalised_patch(sampler, f, oriented ? f.orientation_rad : 0.0, patch)) continue;
    auto r = out.row(row);
    if (!describe(patch, r)) continue;
    kept.push_back(f);
    ++row;
  }
  out.conservativeResize(row, length);
  features = std::move(kept);
  return out;
}

// Scales a row to unit Euclidean norm; false for a zero row.
template <typename Row>
bool unit_normalise(Row&& r) {
  const float n = r.norm();
  if (!(n > 0)) return false;
  r /= n;
  return true;
}

}  // namespace mrnav::reg
