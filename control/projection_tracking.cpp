#include "control/projection_tracking.hpp"

#include <array>
#include <cmath>
#include <string_view>
#include <utility>

#include "control/value_checks.hpp"
#include "core/units.hpp"

namespace mrnav::control {
namespace {

using detail::bad_value;
using detail::require_positive;

// The protocol's members and their JSON keys (the validator names members).
constexpr std::array<std::pair<std::string_view, std::string_view>, 9> kKeys{{{"samples", "samples"},
                                                                             {"fov_m", "fov_mm"},
                                                                             {"bandwidth_Hz_per_px", "bandwidth_hz_per_px"},
                                                                             {"offset_Hz", "offset_hz"},
                                                                             {"pulse_s", "pulse_ms"},
                                                                             {"time_bandwidth", "time_bandwidth"},
                                                                             {"flip_rad", "flip_deg"},
                                                                             {"te_s", "te_ms"},
                                                                             {"tr_s", "tr_ms"}}};

// The protocol's keys from an object that may hold others (the tracking keys).
void read_protocol_keys(json::ObjectReader& r, mri::ProjectionProtocol& p, const std::string& where) {
  std::string excitation(mri::to_string(p.excitation));
  r.optional("excitation", excitation);
  p.excitation = mri::parse_projection_excitation(excitation, where + ".excitation");
  r.optional("samples", p.samples);
  double fov_mm = units::m_to_mm(p.fov_m), pulse_ms = units::s_to_ms(p.pulse_s), te_ms = units::s_to_ms(p.te_s),
         tr_ms = units::s_to_ms(p.tr_s), flip_deg = units::rad_to_deg(p.flip_rad);
  r.optional("fov_mm", fov_mm);
  r.optional("bandwidth_hz_per_px", p.bandwidth_Hz_per_px);
  r.optional("offset_hz", p.offset_Hz);
  r.optional("pulse_ms", pulse_ms);
  r.optional("time_bandwidth", p.time_bandwidth);
  r.optional("flip_deg", flip_deg);
  r.optional("te_ms", te_ms);
  r.optional("tr_ms", tr_ms);
  p.fov_m = units::mm_to_m(fov_mm);
  p.pulse_s = units::ms_to_s(pulse_ms);
  p.te_s = units::ms_to_s(te_ms);
  p.tr_s = units::ms_to_s(tr_ms);
  p.flip_rad = units::deg_to_rad(flip_deg);
}

}  // namespace

void validate_projection_protocol_keys(const mri::ProjectionProtocol& protocol, const std::string& where) {
  // The member's name with its JSON key (the message's range is in the member's SI units).
  mri::validate_projection_protocol(protocol, [&](std::string_view field) {
    for (const auto& [member, key] : kKeys)
      if (member == field) return where + "." + std::string(key) + " (" + std::string(member) + ")";
    return where + "." + std::string(field);
  });
}

mri::ProjectionProtocol read_projection_protocol(const json::Json& object, const std::string& where) {
  json::ObjectReader r(object, where);
  mri::ProjectionProtocol p;
  read_protocol_keys(r, p, where);
  r.finish();
  validate_projection_protocol_keys(p, where);
  return p;
}

json::Json projection_protocol_to_json(const mri::ProjectionProtocol& p) {
  return {{"excitation", std::string(mri::to_string(p.excitation))},
          {"samples", p.samples},
          {"fov_mm", units::m_to_mm(p.fov_m)},
          {"bandwidth_hz_per_px", p.bandwidth_Hz_per_px},
          {"offset_hz", p.offset_Hz},
          {"pulse_ms", units::s_to_ms(p.pulse_s)},
          {"time_bandwidth", p.time_bandwidth},
          {"flip_deg", std::round(units::rad_to_deg(p.flip_rad) * 1e9) / 1e9},  // 30 deg, not 29.999999999999996
          {"te_ms", units::s_to_ms(p.te_s)},
          {"tr_ms", units::s_to_ms(p.tr_s)}};
}

void validate_projection_tracking(const ProjectionTracking& t, const std::string& where) {
  if (t.projections_per_frame > 1000) bad_value(where + ".projections_per_frame", "must lie in 0..1000");
  if (t.projections_at_gates > 1000) bad_value(where + ".projections_at_gates", "must lie in 0..1000");
  if (t.projections_at_gates > 0 && t.projections_per_frame == 0)
    bad_value(where + ".projections_at_gates", "needs projections_per_frame > 0 (frames only play no projection)");
  if (t.axes.size() > 3) bad_value(where + ".axes", "at most three of x, y, z");
  for (std::size_t a : t.axes)
    if (a > 2) bad_value(where + ".axes", "expected axis names x, y, z");
  validate_projection_protocol_keys(t.protocol, where);
  require_positive(t.sigma_floor_m, where + ".sigma_floor_mm");
  require_positive(t.gate_chi2, where + ".gate_chi2");
  detail::require_non_negative(t.min_significance, where + ".min_significance");
  require_positive(t.search_m, where + ".search_mm");
  if (t.search_m >= 0.5 * t.protocol.fov_m) bad_value(where + ".search_mm", "must be less than half of fov_mm");
}

ProjectionTracking read_projection_tracking(const json::Json& object, const std::string& where) {
  json::ObjectReader r(object, where);
  ProjectionTracking t;
  r.optional("projections_per_frame", t.projections_per_frame);
  if (r.has("axes")) {
    r.array("axes", 3);
    for (const std::string& n : r.required<std::vector<std::string>>("axes")) {
      if (n != "x" && n != "y" && n != "z") bad_value(where + ".axes", "\"" + n + "\": expected axis names x, y, z");
      t.axes.push_back(static_cast<std::size_t>(n[0] - 'x'));
    }
  }
  read_protocol_keys(r, t.protocol, where);
  double floor_mm = units::m_to_mm(t.sigma_floor_m), search_mm = units::m_to_mm(t.search_m);
  r.optional("sigma_floor_mm", floor_mm);
  r.optional("gate_chi2", t.gate_chi2);
  r.optional("min_significance", t.min_significance);
  r.optional("search_mm", search_mm);
  r.optional("projections_at_gates", t.projections_at_gates);
  r.finish();
  t.sigma_floor_m = units::mm_to_m(floor_mm);
  t.search_m = units::mm_to_m(search_mm);
  validate_projection_tracking(t, where);
  return t;
}

json::Json projection_tracking_to_json(const ProjectionTracking& t) {
  json::Json axes = json::Json::array();
  for (std::size_t a : t.axes) axes.push_back(std::string(1, static_cast<char>('x' + a)));
  json::Json j = projection_protocol_to_json(t.protocol);
  j["projections_per_frame"] = t.projections_per_frame;
  j["axes"] = axes;
  j["sigma_floor_mm"] = units::m_to_mm(t.sigma_floor_m);
  j["gate_chi2"] = t.gate_chi2;
  j["min_significance"] = t.min_significance;
  j["search_mm"] = units::m_to_mm(t.search_m);
  j["projections_at_gates"] = t.projections_at_gates;
  return j;
}

}  // namespace mrnav::control
