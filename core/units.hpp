#pragma once
// Unit conversions at the boundaries (DICOM, JSON, CLI, reports). Inside the
// code everything is SI; these are the one tested place per conversion.

#include "core/constants.hpp"

namespace mrnav::units {

inline constexpr double mm_to_m(double mm) { return mm * 1e-3; }
inline constexpr double m_to_mm(double m) { return m * 1e3; }
inline constexpr double ms_to_s(double ms) { return ms * 1e-3; }
inline constexpr double s_to_ms(double s) { return s * 1e3; }
inline constexpr double deg_to_rad(double deg) { return deg * (kPi / 180.0); }
inline constexpr double rad_to_deg(double rad) { return rad * (180.0 / kPi); }
inline constexpr double mT_per_m_to_T_per_m(double g) { return g * 1e-3; }
inline constexpr double T_per_m_to_mT_per_m(double g) { return g * 1e3; }
inline constexpr double ppm_to_fraction(double ppm) { return ppm * 1e-6; }

}  // namespace mrnav::units
