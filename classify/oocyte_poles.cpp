#include "classify/oocyte_poles.hpp"

#include <cmath>
#include <numbers>

#include "core/error.hpp"

namespace mrnav::classify {

std::vector<PoleSplit> split_poles(const ComponentSet& objects, const CalibratedBackground& background, const Volume<float>& frame,
                                   double dark_threshold) {
  if (objects.geometry.dims != frame.dims() || frame.dims() != background.calibration().dims()) {
    throw Error(ErrorCode::kInvalidInput, "pole split: the objects', the frame's and the calibration's grids differ");
  }
  const std::size_t nx = frame.dims()[0];
  const auto cut = static_cast<float>(dark_threshold);
  std::vector<PoleSplit> out(objects.components.size());
  for (std::size_t c = 0; c < objects.components.size(); ++c) {
    PoleSplit& s = out[c];
    double dx = 0.0, dy = 0.0, bx = 0.0, by = 0.0;
    for (const VoxelRun& r : objects.components[c].runs) {
      const double y = static_cast<double>(r.start / nx);
      for (std::size_t i = r.start; i < r.start + r.length; ++i) {
        const double x = static_cast<double>(i % nx);
        if (background.difference(frame, i) > cut) {
          ++s.dark_px;
          dx += x;
          dy += y;
        } else {
          ++s.bright_px;
          bx += x;
          by += y;
        }
      }
    }
    const std::size_t n = s.dark_px + s.bright_px;
    s.dark_fraction = n ? static_cast<double>(s.dark_px) / static_cast<double>(n) : 0.0;
    if (s.dark_px) s.dark_centroid_px = {dx / static_cast<double>(s.dark_px), dy / static_cast<double>(s.dark_px)};
    if (s.bright_px) s.bright_centroid_px = {bx / static_cast<double>(s.bright_px), by / static_cast<double>(s.bright_px)};
    s.both_poles = s.dark_px > 0 && s.bright_px > 0;
    if (s.both_poles) {
      s.orientation_deg = std::atan2(s.dark_centroid_px[1] - s.bright_centroid_px[1], s.dark_centroid_px[0] - s.bright_centroid_px[0]) *
                          180.0 / std::numbers::pi;
    }
  }
  return out;
}

}  // namespace mrnav::classify
