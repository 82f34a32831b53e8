#pragma once
// Prior knowledge as windows on the scale ratio and orientation difference of
// each match (thesis 5.3.2, eq. 5.18/5.19): s = sigma_base / sigma_target and
// theta = alpha_base - alpha_target (mod 2 pi) must fall near the expected
// values; a hard border applied after matching, before robust fitting.

#include <optional>
#include <vector>

#include "register/feature.hpp"
#include "register/matching.hpp"

namespace mrnav::reg {

struct PriorWindow {
  std::optional<double> scale;   // expected s (base pixels per target pixel)
  double scale_tolerance = 0.25; // relative: s in [scale (1 - tol), scale (1 + tol)]
  std::optional<double> rotation_rad;  // expected theta (target -> base, image frame)
  double rotation_tolerance_rad = M_PI / 16;  // half width of the window (pi/8 wide)
  bool active() const { return scale.has_value() || rotation_rad.has_value(); }
};

std::vector<Match> apply_prior_window(const std::vector<Match>& matches, const Features& base, const Features& target,
                                      const PriorWindow& window);

// theta wrapped to (-pi, pi].
double wrap_angle(double theta_rad);

}  // namespace mrnav::reg
