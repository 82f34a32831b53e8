#pragma once
// The pole split of an oocyte (thesis 6.2.2, figure 6.8, lower row): inside
// the segmented cell, a second threshold on the background difference d
// (calibrated_background.hpp) separates the pigmented dark (animal) pole
// from the bright (vegetal) pole. Per object: both areas, their centroids and
// the orientation of the cell, the direction from the bright pole's centroid
// to the dark pole's.

#include <array>
#include <cstddef>
#include <vector>

#include "classify/calibrated_background.hpp"
#include "classify/connected_components.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

struct PoleSplit {
  std::size_t dark_px = 0, bright_px = 0;
  double dark_fraction = 0.0;                    // dark_px / (dark_px + bright_px)
  std::array<double, 2> dark_centroid_px{};      // x, y (valid when dark_px > 0)
  std::array<double, 2> bright_centroid_px{};
  // atan2(dy, dx) of bright -> dark centroid, degrees, y down; 0 when a pole is empty.
  double orientation_deg = 0.0;
  bool both_poles = false;                       // both poles non-empty
};

// One split per component of `objects` (on the frame's grid): pixels with
// d > dark_threshold form the dark pole, the rest of the cell the bright one.
// Throws mrnav::Error(kInvalidInput) when the grids differ.
std::vector<PoleSplit> split_poles(const ComponentSet& objects, const CalibratedBackground& background, const Volume<float>& frame,
                                   double dark_threshold);

}  // namespace mrnav::classify
