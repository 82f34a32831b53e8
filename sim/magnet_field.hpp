#pragma once
// The z-field of uniformly magnetised bodies with M along B0 (+z), in closed
// form where one exists (PHYSICS.md, "Magnetic objects and their field"):
// - sphere: exact dipole outside, (2/3) mu0 M inside;
// - axis-aligned cuboid: magnetic surface charges +-M on its z faces, each a
//   charged rectangle with an arctangent closed form;
// - cylinder with its axis along z: Derby & Olbert, Am. J. Phys. 78, 229 (2010),
//   with Bulirsch's generalised complete elliptic integral cel;
// - anything else (tilted cylinders, capsule cores lying across B0): a sum of
//   sub-element dipoles on a lattice filling the shape.
// All return Bz - B0 [T]: the full field, inside the body too (where it includes mu0 M).

#include <Eigen/Core>

namespace mrnav::sim {

double sphere_dbz_T(double mu0_m_T, double radius_m, const Eigen::Vector3d& d_m);
double cuboid_dbz_T(double mu0_m_T, const Eigen::Vector3d& size_m, const Eigen::Vector3d& d_m);
double z_cylinder_dbz_T(double mu0_m_T, double radius_m, double length_m, const Eigen::Vector3d& d_m);
// A point dipole of moment mu0 m [T m^3] along z.
double dipole_dbz_T(double mu0_moment_T_m3, const Eigen::Vector3d& d_m);

// Bulirsch's cel(kc, p, c, s) = int_0^{pi/2} (c cos^2 + s sin^2) / ((cos^2 + p sin^2) sqrt(cos^2 + kc^2 sin^2)) dphi.
double bulirsch_cel(double kc, double p, double c, double s);


}  // namespace mrnav::sim
