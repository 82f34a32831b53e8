#pragma once
// SURF (Bay, Ess, Tuytelaars, Van Gool, CVIU 110(3) 2008; thesis 5.1.3/5.1.4),
// implemented here because Debian's OpenCV has no xfeatures2d:
//  - Fast-Hessian detector: box-filter approximations Dxx, Dyy, Dxy of the
//    Gaussian second derivatives on the integral image, filter sizes 9, 15, 21,
//    27 (octave 1), 15, 27, 39, 51 (octave 2), ... with sampling step 2^(o-1),
//    response det = Dxx Dyy - (0.9 Dxy)^2 with each D divided by the filter area,
//    3x3x3 non-maximum suppression, quadratic sub-pixel/sub-scale interpolation,
//    scale sigma = 1.2 L / 9 for filter size L;
//  - orientation: Haar responses (side 4 sigma) at step sigma within 6 sigma,
//    Gaussian weighted (2 sigma), the longest vector sum in a pi/3 sliding window;
//  - descriptor: a 20 sigma square along the orientation, 4 x 4 subregions of
//    5 x 5 samples of Haar responses (side 2 sigma), Gaussian weighted
//    (3.3 sigma), per subregion sum dx, sum dy, sum |dx|, sum |dy| (SURF-64) or
//    the same split by the sign of the other component (SURF-128); unit norm.

#include <memory>

#include "register/descriptors.hpp"
#include "register/detectors.hpp"
#include "register/integral_image.hpp"

namespace mrnav::reg {

struct FastHessianOptions {
  int octaves = 4;
  double threshold = 1e-4;  // on det(H) of the image scaled to [0, 1]
  int max_features = 4000;
};

// The box-filter Hessian at (row, col) for filter size L (9, 15, 21, ...), each
// component normalised by the filter area L^2.
struct BoxHessian {
  double dxx = 0, dyy = 0, dxy = 0;
  double determinant() const { return dxx * dyy - 0.81 * dxy * dxy; }
};
BoxHessian box_hessian(const IntegralImage& ii, int row, int col, int filter_size);

// Features with SURF's own orientation (image frame, y down).
Features fast_hessian(const cv::Mat& image_u8, const FastHessianOptions& options = {});
// SURF's dominant orientation of a feature (rad).
double surf_orientation(const IntegralImage& ii, const Feature& feature);

std::unique_ptr<Detector> make_surf_detector(const DetectorOptions& options);
std::unique_ptr<DescriptorExtractor> make_surf_descriptor(bool extended);

}  // namespace mrnav::reg
