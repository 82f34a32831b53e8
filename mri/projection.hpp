#pragma once
// A 1D projection as the navigation loop plays it between frames, the way
// MS-SET tracks magnetic carriers (Felfoul, Martel et al.): a sinc pulse
// without a slice gradient, centred `offset_Hz` off the water, excites only the
// spins a magnetic object's field moves into its band; a readout along one
// axis, without phase encoding, gives the object's field lobes along that axis
// and no image of the phantom behind them. sim::SelectiveProjector images it;
// sim::ProjectionTemplate fits it; mri::Scanner plays it (mri/scanner.hpp).

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <string>
#include <string_view>

namespace mrnav::mri {

// How a projection excites. kOffResonance: the MS-SET sinc above (`offset_Hz`, `pulse_s`,
// `time_bandwidth`), only the spins the object's field moves into its band. kSlab: the frame's slice
// (its plane, centre and thickness) excited on resonance by a slice-selective pulse, read along an
// axis of the frame's plane: the slice's water summed across the other in-plane axis, with the
// object's artifact (its void and its displaced signal) in it; `offset_Hz`, `pulse_s` and
// `time_bandwidth` are not used.
enum class ProjectionExcitation { kOffResonance, kSlab };
// "off_resonance" | "slab"; throws mrnav::Error(kInvalidInput) naming `where`.
ProjectionExcitation parse_projection_excitation(std::string_view name, const std::string& where);
std::string_view to_string(ProjectionExcitation excitation);

// What is played, wherever the projection points.
struct ProjectionProtocol {
  ProjectionExcitation excitation = ProjectionExcitation::kOffResonance;
  // 2.5 mm samples at 250 Hz/px: a 4 ms readout, twice the SNR of 1.25 mm at 1000 Hz/px (noise falls
  // as the square root of the readout, a lobe's matched SNR grows as the root of the sample size) at
  // the same accuracy once the fit predicts the phantom's field (bench/projection_localize_bench).
  std::size_t samples = 128;
  double fov_m = 0.32;
  double bandwidth_Hz_per_px = 250.0;
  double offset_Hz = 2500.0;     // the band's centre above the water (negative: below)
  double pulse_s = 4e-3;         // sinc duration; the band is time_bandwidth / pulse_s wide
  double time_bandwidth = 4.0;
  double flip_rad = 0.5235987755982988;  // 30 deg at the band's centre
  double te_s = 4.5e-3;          // from the pulse centre to the k-space centre (>= half the pulse and half the readout)
  double tr_s = 10e-3;

  double band_Hz() const { return time_bandwidth / pulse_s; }
  double sample_spacing_m() const { return fov_m / static_cast<double>(samples); }
  // Where sample n lies along the axis, from the projection's centre.
  double sample_position_m(std::size_t n) const {
    return (static_cast<double>(n) - static_cast<double>(samples / 2)) * sample_spacing_m();
  }
  double readout_s() const { return 1.0 / bandwidth_Hz_per_px; }
  bool operator==(const ProjectionProtocol&) const = default;
};

// Throws mrnav::Error(kInvalidInput) for a value that makes no acquisition, naming the field as
// `name(field)` gives it (by default "projection.<field>", field being the member's name).
void validate_projection_protocol(const ProjectionProtocol& protocol,
                                  const std::function<std::string(std::string_view field)>& name = {});

}  // namespace mrnav::mri
