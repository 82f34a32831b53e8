#include "register/prior_window.hpp"

#include <cmath>

namespace mrnav::reg {

double wrap_angle(double t) {
  t = std::fmod(t + M_PI, 2 * M_PI);
  if (t <= 0) t += 2 * M_PI;
  return t - M_PI;
}

std::vector<Match> apply_prior_window(const std::vector<Match>& matches, const Features& base, const Features& target,
                                      const PriorWindow& w) {
  if (!w.active()) return matches;
  std::vector<Match> out;
  for (const Match& m : matches) {
    const Feature& b = base[static_cast<std::size_t>(m.base)];
    const Feature& t = target[static_cast<std::size_t>(m.target)];
    if (w.scale) {
      const double s = b.scale_px / t.scale_px;
      if (s < *w.scale * (1 - w.scale_tolerance) || s > *w.scale * (1 + w.scale_tolerance)) continue;
    }
    if (w.rotation_rad) {
      if (!b.has_orientation() || !t.has_orientation()) continue;
      const double theta = b.orientation_rad - t.orientation_rad;
      if (std::abs(wrap_angle(theta - *w.rotation_rad)) > w.rotation_tolerance_rad) continue;
    }
    out.push_back(m);
  }
  return out;
}

}  // namespace mrnav::reg
