#pragma once
// Isochromats in structure-of-arrays layout, the engine's input. Positions in
// the scanner frame [m]; off_resonance_Hz = gamma_bar dBz + any T2' spread.

#include <cstddef>
#include <filesystem>
#include <vector>

namespace mrnav::sim {

struct SpinSet {
  std::vector<double> x_m, y_m, z_m;
  std::vector<double> m0;          // equilibrium magnetisation [1]
  std::vector<double> r1_per_s, r2_per_s;
  std::vector<double> off_resonance_Hz;
  // Kept for reports and CSV round trips:
  std::vector<double> t2star_s, db_T;

  std::size_t size() const { return x_m.size(); }
  void reserve(std::size_t n);
  void push_back(double x, double y, double z, double m0_value, double t1_s, double t2_s, double t2star_s_value,
                 double db_T_value);
};

// The JEMRIS reference layout: x_m,y_m,z_m,m0,t1_s,t2_s,t2star_s,db_T (header required).
// T2* < T2 is honoured by spreading off-resonance deterministically (t2prime_spread).
SpinSet read_spins_csv(const std::filesystem::path& path);
void write_spins_csv(const SpinSet& spins, const std::filesystem::path& path);

// Adds a Lorentzian (Cauchy) off-resonance of half width R2' / (2 pi) = (1/T2* - 1/T2) / (2 pi),
// drawn by stratified quantiles so that the ensemble of `group` neighbouring spins decays as
// exp(-R2' t): the reversible dephasing a spin echo refocuses.
void t2prime_spread(SpinSet& spins, std::size_t group);

}  // namespace mrnav::sim
