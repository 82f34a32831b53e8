#pragma once
// Physical constants, SI, each with its source. The only place they are written.

namespace mrnav {

// Gyromagnetic ratio of 1H [rad/(s T)] and gamma/(2 pi) [Hz/T]; CODATA 2018
// (shielded proton in water would be 2.6751525e8; mrnav uses the bare proton
// value as PHYSICS.md does).
inline constexpr double kGammaProton_rad_per_s_T = 2.6752218744e8;
inline constexpr double kGammaBarProton_Hz_per_T = 42.577478e6;

// Vacuum permeability [T m/A] = [H/m]; CODATA 2018 (4 pi 1e-7 to 1e-10).
inline constexpr double kMu0_T_m_per_A = 1.25663706212e-6;

// Standard gravity [m/s^2]; CGPM 1901.
inline constexpr double kStandardGravity_m_per_s2 = 9.80665;

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace mrnav
