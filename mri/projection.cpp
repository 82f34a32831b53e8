#include "mri/projection.hpp"

#include <cmath>

#include "core/constants.hpp"
#include "core/error.hpp"

namespace mrnav::mri {

ProjectionExcitation parse_projection_excitation(std::string_view name, const std::string& where) {
  if (name == "off_resonance") return ProjectionExcitation::kOffResonance;
  if (name == "slab") return ProjectionExcitation::kSlab;
  throw Error(ErrorCode::kInvalidInput, where + ": \"" + std::string(name) + "\": expected off_resonance or slab");
}

std::string_view to_string(ProjectionExcitation excitation) {
  return excitation == ProjectionExcitation::kSlab ? "slab" : "off_resonance";
}

void validate_projection_protocol(const ProjectionProtocol& a, const std::function<std::string(std::string_view)>& name) {
  auto require = [&](bool ok, std::string_view field, const std::string& why) {
    if (!ok) throw Error(ErrorCode::kInvalidInput, (name ? name(field) : "projection." + std::string(field)) + ": " + why);
  };
  require(a.samples >= 4 && a.samples <= 4096, "samples", "must lie in [4, 4096]");
  require(a.fov_m > 0.0 && a.fov_m <= 2.0, "fov_m", "must lie in (0, 2] m");
  require(a.bandwidth_Hz_per_px > 0.0 && a.bandwidth_Hz_per_px <= 1e5, "bandwidth_Hz_per_px", "must lie in (0, 1e5]");
  require(a.pulse_s >= 1e-4 && a.pulse_s <= 0.05, "pulse_s", "must lie in [1e-4, 0.05] s");
  require(a.time_bandwidth >= 1.0 && a.time_bandwidth <= 20.0, "time_bandwidth", "must lie in [1, 20]");
  const bool selective = a.excitation == ProjectionExcitation::kOffResonance;
  require(!selective || (std::abs(a.offset_Hz) > 0.5 * a.band_Hz() && std::abs(a.offset_Hz) <= 1e5), "offset_Hz",
          "must exceed half the band (time_bandwidth / pulse_s) so the water stays unexcited, and be at most 1e5");
  require(a.flip_rad > 0.0 && a.flip_rad <= kPi, "flip_rad", "must lie in (0, pi]");
  // Half the pulse (a slab's slice-selective pulse: its builder checks it) and half the readout.
  const double shortest_te_s = (selective ? 0.5 * a.pulse_s : 0.0) + 0.5 * a.readout_s();
  require(a.te_s >= shortest_te_s * (1.0 - 1e-9) && a.te_s <= 1.0, "te_s",
          "must lie in [" + std::to_string(shortest_te_s * 1e3) + " ms (half the pulse and half the readout), 1 s]");
  require(a.tr_s >= a.te_s + 0.5 * a.readout_s() && a.tr_s <= 10.0, "tr_s",
          "must hold the echo and the rest of the readout (te_s + half the readout) and be at most 10 s");
}

}  // namespace mrnav::mri
