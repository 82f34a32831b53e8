#pragma once
// Exact rotations of the magnetisation under dM/dt = gamma M x B in the
// rotating frame (PHYSICS.md sign convention: Mxy ~ exp(-i gamma dB t)).
// With Omega = 2 pi (B1x, B1y, df) [rad/s] (B1 and df in Hz), M rotates about
// Omega by the angle -|Omega| dt (clockwise seen from the tip of Omega).

#include <array>
#include <cmath>
#include <complex>

namespace mrnav::sim {

using Rotation = std::array<double, 9>;  // row-major 3x3

inline Rotation identity_rotation() { return {1, 0, 0, 0, 1, 0, 0, 0, 1}; }

// The rotation for a constant effective field over dt.
inline Rotation bloch_rotation(std::complex<double> b1_Hz, double df_Hz, double dt_s) {
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  const double wx = kTwoPi * b1_Hz.real(), wy = kTwoPi * b1_Hz.imag(), wz = kTwoPi * df_Hz;
  const double w = std::sqrt(wx * wx + wy * wy + wz * wz);
  if (w == 0.0) return identity_rotation();
  const double nx = wx / w, ny = wy / w, nz = wz / w;
  const double theta = -w * dt_s;
  const double c = std::cos(theta), s = std::sin(theta), t = 1.0 - c;
  // Rodrigues: R = c I + s [n]x + t n n^T.
  return {c + t * nx * nx,      t * nx * ny - s * nz, t * nx * nz + s * ny,
          t * nx * ny + s * nz, c + t * ny * ny,      t * ny * nz - s * nx,
          t * nx * nz - s * ny, t * ny * nz + s * nx, c + t * nz * nz};
}

inline Rotation compose(const Rotation& a, const Rotation& b) {  // a * b: b first
  Rotation r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  return r;
}

inline void apply(const Rotation& r, double& mx, double& my, double& mz) {
  const double x = r[0] * mx + r[1] * my + r[2] * mz;
  const double y = r[3] * mx + r[4] * my + r[5] * mz;
  const double z = r[6] * mx + r[7] * my + r[8] * mz;
  mx = x;
  my = y;
  mz = z;
}

// Rz(angle) on the transverse plane: Mxy -> Mxy exp(i angle).
inline Rotation z_rotation(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

}  // namespace mrnav::sim
