#pragma once
// GLOH's PCA basis (272 -> 128) as data: register/data/gloh_pca.inc, compiled
// in, learnt by learn_gloh_pca() (`mrnav register-learn-gloh --out FILE`) on the
// set that command states (synthetic scenes of thesis 7.2.3 with the modality
// effects of fig. 7.11, features of several detectors), as Mikolajczyk learnt
// his on 47 000 patches of unrelated images.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/opencv_adapt.hpp"

namespace mrnav::reg {

constexpr int kGlohRawLength = 17 * 16;
constexpr int kGlohLength = 128;

struct GlohPca {
  Eigen::VectorXf mean;   // 272
  Eigen::MatrixXf basis;  // 272 x 128, orthonormal columns, by decreasing variance
  std::string provenance; // how it was learnt
  bool valid() const { return mean.size() == kGlohRawLength && basis.rows() == kGlohRawLength && basis.cols() == kGlohLength; }
};

// The compiled-in basis (invalid when the data file is a placeholder).
const GlohPca& gloh_pca();

// The raw 272-D GLOH vector of a normalised patch (region_descriptors.hpp).
Eigen::VectorXf gloh272(const cv::Mat& patch);

// The PCA of the raw GLOH vectors of `images_u8`' features (detectors by name).
GlohPca learn_gloh_pca(const std::vector<cv::Mat>& images_u8, const std::vector<std::string>& detectors, std::string provenance);
// Writes `pca` as the C++ initialiser that register/data/gloh_pca.inc holds.
void write_gloh_pca_inc(const GlohPca& pca, const std::string& path);

}  // namespace mrnav::reg
