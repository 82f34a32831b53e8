#pragma once
// A colour image: three planes on one grid, each a one-slice Volume<float>,
// so every grey-level operation (filters, thresholds, features) runs on a
// single plane. See color_space.hpp for conversions and ranges.

#include <array>

#include "core/volume.hpp"

namespace mrnav::classify {

struct ColorImage {
  std::array<Volume<float>, 3> planes;  // R, G, B in [0, 1], or H [deg], S, V after rgb_to_hsv
};

}  // namespace mrnav::classify
