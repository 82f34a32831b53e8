#include "sim/magnet_field.hpp"

#include <cmath>
#include <limits>

#include "core/constants.hpp"

namespace mrnav::sim {

double dipole_dbz_T(double mu0_moment_T_m3, const Eigen::Vector3d& d) {
  const double r2 = d.squaredNorm();
  if (r2 == 0.0) return 0.0;
  const double r = std::sqrt(r2);
  const double cos2 = d.z() * d.z() / r2;
  return mu0_moment_T_m3 / (4.0 * kPi * r2 * r) * (3.0 * cos2 - 1.0);
}

double sphere_dbz_T(double mu0_m_T, double a, const Eigen::Vector3d& d) {
  const double r2 = d.squaredNorm();
  if (r2 <= a * a) return 2.0 / 3.0 * mu0_m_T;
  const double r = std::sqrt(r2);
  const double cos2 = d.z() * d.z() / r2;
  return mu0_m_T / 3.0 * std::pow(a / r, 3) * (3.0 * cos2 - 1.0);
}

namespace {

// H_z / sigma of a uniformly charged rectangle [x1,x2] x [y1,y2] in the plane z = 0, at
// (x, y, h): (1/4 pi) sum (-1)^(i+j) atan(X Y / (h R)) with X, Y the corner offsets.
double rectangle_hz_per_sigma(double x1, double x2, double y1, double y2, double x, double y, double h) {
  if (h == 0.0) h = std::numeric_limits<double>::min();  // on the face plane: the limit from one side
  double sum = 0.0;
  const double xs[2] = {x1 - x, x2 - x}, ys[2] = {y1 - y, y2 - y};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double X = xs[i], Y = ys[j];
      const double R = std::sqrt(X * X + Y * Y + h * h);
      const double sign = (i + j) % 2 == 0 ? 1.0 : -1.0;
      sum += sign * std::atan(X * Y / (h * R));
    }
  return sum / (4.0 * kPi);
}

}  // namespace

double cuboid_dbz_T(double mu0_m_T, const Eigen::Vector3d& size, const Eigen::Vector3d& d) {
  const Eigen::Vector3d half = 0.5 * size;
  // Charges: +M on the top face (z = +c), -M on the bottom face (z = -c). B = mu0 (H + M).
  const double top = rectangle_hz_per_sigma(-half.x(), half.x(), -half.y(), half.y(), d.x(), d.y(), d.z() - half.z());
  const double bottom = rectangle_hz_per_sigma(-half.x(), half.x(), -half.y(), half.y(), d.x(), d.y(), d.z() + half.z());
  const bool inside = (d.cwiseAbs() - half).maxCoeff() < 0.0;
  return mu0_m_T * (top - bottom + (inside ? 1.0 : 0.0));
}

double bulirsch_cel(double kc, double p, double c, double s) {
  if (kc == 0.0) return std::numeric_limits<double>::infinity();
  constexpr double kErrTol = 1e-14;
  double k = std::abs(kc), pp = p, cc = c, ss = s, em = 1.0;
  if (p > 0.0) {
    pp = std::sqrt(p);
    ss = s / pp;
  } else {
    double f = kc * kc;
    double q = 1.0 - f;
    const double g = 1.0 - pp;
    f = f - pp;
    q = q * (ss - c * pp);
    pp = std::sqrt(f / g);
    cc = (c - ss) / g;
    ss = -q / (g * g * pp) + cc * pp;
  }
  double f = cc;
  cc = cc + ss / pp;
  double g = k / pp;
  ss = 2.0 * (ss + f * g);
  pp = g + pp;
  g = em;
  em = k + em;
  double kk = k;
  for (int iter = 0; iter < 100 && std::abs(g - k) > g * kErrTol; ++iter) {
    k = 2.0 * std::sqrt(kk);
    kk = k * em;
    f = cc;
    cc = cc + ss / pp;
    g = kk / pp;
    ss = 2.0 * (ss + f * g);
    pp = g + pp;
    g = em;
    em = k + em;
  }
  return 0.5 * kPi * (ss + cc * em) / (em * (em + pp));
}

double z_cylinder_dbz_T(double mu0_m_T, double a, double length, const Eigen::Vector3d& d) {
  const double b = 0.5 * length;
  double rho = std::hypot(d.x(), d.y());
  if (std::abs(rho - a) < 1e-12 * a) rho = a * (1.0 + 1e-9);  // the rim itself is singular
  const double z = d.z();
  const double b0 = mu0_m_T / kPi;
  const double gamma = (a - rho) / (a + rho);
  auto term = [&](double zpm) {
    const double alpha = a / std::sqrt(zpm * zpm + (rho + a) * (rho + a));
    const double beta = zpm * alpha / a;
    const double kc = std::sqrt((zpm * zpm + (a - rho) * (a - rho)) / (zpm * zpm + (a + rho) * (a + rho)));
    return beta * bulirsch_cel(kc, gamma * gamma, 1.0, gamma);
  };
  // Derby & Olbert give the total B of the equivalent solenoid (surface current K = M):
  // outside the magnet that is B - B0 exactly; inside it includes mu0 M.
  return b0 * a / (a + rho) * (term(z + b) - term(z - b));
}

}  // namespace mrnav::sim
