#pragma once
// Local feature descriptors (thesis 5.1.4) behind one interface, made by
// name, so that new ones (GLOH, shape context, ...) plug in unchanged.
//   "sift" the SIFT descriptor (OpenCV), 128-D, on the feature's circle of scale sigma
//   "surf64", "surf128" SURF's Haar-wavelet sums (register/surf.hpp)
//   "ncc"  a normalised cross-correlation patch: 15 x 15 samples over +-5 sigma
//          along the feature's shape and orientation, zero mean and unit norm, so
//          that the Euclidean distance is sqrt(2 - 2 NCC)
//   "gloh", "gloh272", "shape-context", "shape-context4", "spin", "steerable", "complex",
//   "moments", and NAME+"+inverted": see register/region_descriptors.hpp
// Every descriptor is normalised per region (contrast and offset invariance).

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/opencv_adapt.hpp"
#include "register/feature.hpp"

namespace mrnav::reg {

// One descriptor per row, row i for features[i].
using DescriptorMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class DescriptorExtractor {
 public:
  virtual ~DescriptorExtractor() = default;
  virtual std::string_view name() const = 0;
  // Features must carry an orientation (assign_orientations). The extractor
  // may drop features it cannot describe; `features` is updated to match the rows.
  virtual DescriptorMatrix compute(const cv::Mat& image_u8, Features& features) const = 0;
};

// SIFT detection and description from one scale space (thesis 7.3.3: the
// detector's computations reused by the descriptor); the pipeline takes this
// path for the profile {"sift"} with the "sift" descriptor. Same features and
// descriptors as detect + compute, half the scale-space work.
struct DescribedFeatures {
  Features features;
  DescriptorMatrix descriptors;
};
DescribedFeatures sift_detect_and_describe(const cv::Mat& image_u8, int max_features, double min_scale_px);

// Throws mrnav::Error kInvalidInput for an unknown name, listing the known ones.
std::unique_ptr<DescriptorExtractor> make_descriptor(std::string_view name);
std::vector<std::string> descriptor_names();

}  // namespace mrnav::reg
