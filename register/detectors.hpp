#pragma once
// Local feature detectors (thesis 5.1.3) behind one interface, made by name,
// so that new ones (IBR, salient regions, ...) plug in unchanged.
//   "sift"            DoG extrema of OpenCV's SIFT, with SIFT orientations
//   "surf"            SURF's Fast-Hessian with SURF orientations (register/surf.hpp)
//   "mser"            OpenCV MSER regions with their second-moment ellipse
//   "hessian-laplace" VLFeat covdet Hessian-Laplace; "hesaff" adds affine shape
//   "harris-laplace"  VLFeat covdet Harris-Laplace; "haraff" adds affine shape
//   "ibr", "salient"  intensity-based and salient regions (register/region_detectors.hpp)
//   "random"          uniformly random positions and log-uniform scales (the baseline)

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/opencv_adapt.hpp"
#include "register/feature.hpp"

namespace mrnav::reg {

struct DetectorOptions {
  int max_features = 4000;   // strongest kept per detector and image
  unsigned random_seed = 1;  // for "random"
  double min_scale_px = 1.0; // features finer than this are dropped
};

class Detector {
 public:
  virtual ~Detector() = default;
  virtual std::string_view name() const = 0;
  // image_u8: one channel, CV_8U.
  virtual Features detect(const cv::Mat& image_u8) const = 0;
};

// Throws mrnav::Error kInvalidInput for an unknown name (listing the known
// ones), kUnavailable for a detector whose library is not built in.
std::unique_ptr<Detector> make_detector(std::string_view name, const DetectorOptions& options = {});
std::vector<std::string> detector_names();

// Eq. 5.15: the union of the detectors' features, each tagged with its detector index.
Features detect_union(const std::vector<std::unique_ptr<Detector>>& detectors, const cv::Mat& image_u8);

}  // namespace mrnav::reg
