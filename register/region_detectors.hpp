#pragma once
// The two detectors of thesis 5.1.3 that grow a region from a seed rather than
// finding a blob in scale space; both return oriented ellipses (Feature) whose
// shape is the second moment of the region, as MSER's do (one scale unit = half
// the region's equivalent radius), with no orientation (assign_orientations).
//   "ibr"     intensity-based regions (Tuytelaars & Van Gool, BMVC 2000): from
//             each local intensity extremum in scale space (the image smoothed at
//             sigma 1.5, 3, 6, ..., extrema in windows ~5.3 sigma wide) rays are
//             cast on that smoothed image; on each ray the point
//             where f(t) = |I(t) - I0| / max(mean_{[0,t]} |I - I0|, d) peaks is
//             the region border; the region is the polygon through those points.
//   "salient" salient regions (Kadir & Brady, IJCV 2001): on a grid of centres,
//             the entropy H(s) of the intensity histogram in the disc of radius s,
//             at the scales where H peaks, weighted by the inter-scale saliency
//             W(s) = s^2 / (2 s - 1) sum |p_s - p_{s-1}|; the strongest
//             (x, y, s) maxima of Y = H W are the regions.

#include <memory>

#include "register/detectors.hpp"

namespace mrnav::reg {

std::unique_ptr<Detector> make_ibr_detector(const DetectorOptions& options);
std::unique_ptr<Detector> make_salient_detector(const DetectorOptions& options);

// The second-moment ellipse of a region given by its pixels (centroid, covariance):
// shape = covariance, scale = det^(1/4). False when the region is degenerate.
bool region_feature(const cv::Mat& mask_u8, const cv::Rect& roi, Feature& out);

}  // namespace mrnav::reg
