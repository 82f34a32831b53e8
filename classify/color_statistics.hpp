#pragma once
// HSV colour statistics per object (thesis 4.2.3, colour features), on the
// planes of rgb_to_hsv (H in degrees, S and V in [0, 1]). Hue is an angle:
// its mean is the circular mean atan2(mean sin H, mean cos H) in [0, 360)
// and its spread the circular standard deviation sqrt(-2 ln R) (R the length
// of the mean unit vector; R is floored at 1e-12, i.e. at most 424 degrees),
// which is the ordinary standard deviation for a narrow hue distribution and
// does not break at the 0/360 wrap. Grey pixels carry H = 0 (OpenCV), so
// objects of low saturation have a meaningless hue: read it with S.
// S and V: mean and population standard deviation.

#include <vector>

#include "classify/color_image.hpp"
#include "classify/connected_components.hpp"

namespace mrnav::classify {

struct HsvStatistics {
  double hue_mean_deg = 0.0;
  double hue_std_deg = 0.0;
  double saturation_mean = 0.0, saturation_std = 0.0;
  double value_mean = 0.0, value_std = 0.0;
};

// One per component. Throws mrnav::Error(kInvalidInput) when a plane's grid differs from the labels'.
std::vector<HsvStatistics> hsv_statistics(const ComponentSet& components, const ColorImage& hsv);

}  // namespace mrnav::classify
