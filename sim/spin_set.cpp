#include "sim/spin_set.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/staged_output.hpp"

namespace mrnav::sim {

void SpinSet::reserve(std::size_t n) {
  for (auto* v : {&x_m, &y_m, &z_m, &m0, &r1_per_s, &r2_per_s, &off_resonance_Hz, &t2star_s, &db_T}) v->reserve(n);
}

void SpinSet::push_back(double x, double y, double z, double m0_value, double t1_s, double t2_s, double t2star_s_value,
                        double db_T_value) {
  x_m.push_back(x);
  y_m.push_back(y);
  z_m.push_back(z);
  m0.push_back(m0_value);
  r1_per_s.push_back(1.0 / t1_s);
  r2_per_s.push_back(1.0 / t2_s);
  t2star_s.push_back(t2star_s_value);
  db_T.push_back(db_T_value);
  off_resonance_Hz.push_back(kGammaBarProton_Hz_per_T * db_T_value);
}

SpinSet read_spins_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "x_m,y_m,z_m,m0,t1_s,t2_s,t2star_s,db_T")
    throw Error(ErrorCode::kInvalidInput, path.string() + ":1: expected the header x_m,y_m,z_m,m0,t1_s,t2_s,t2star_s,db_T");
  SpinSet spins;
  std::size_t line_no = 1;
  bool any_t2prime = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    double v[8];
    for (double& x : v)
      if (!(ss >> x) || !std::isfinite(x))
        throw Error(ErrorCode::kInvalidInput, path.string() + ":" + std::to_string(line_no) + ": expected 8 finite numbers");
    std::string rest;
    if (ss >> rest) throw Error(ErrorCode::kInvalidInput, path.string() + ":" + std::to_string(line_no) + ": more than 8 columns");
    const char* bad = nullptr;
    if (v[3] < 0) bad = "m0 must be >= 0";
    else if (!(v[4] > 0)) bad = "t1_s must be > 0";
    else if (!(v[5] > 0)) bad = "t2_s must be > 0";
    else if (!(v[6] > 0) || v[6] > v[5] * (1 + 1e-12)) bad = "t2star_s must lie in (0, t2_s]";
    if (bad) throw Error(ErrorCode::kInvalidInput, path.string() + ":" + std::to_string(line_no) + ": " + bad);
    any_t2prime = any_t2prime || v[6] < v[5] * (1 - 1e-12);
    spins.push_back(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]);
  }
  if (spins.size() == 0) throw Error(ErrorCode::kInvalidInput, path.string() + ": no spins");
  if (any_t2prime) t2prime_spread(spins, 16);
  return spins;
}

void write_spins_csv(const SpinSet& s, const std::filesystem::path& path) {
  StagedPath staged(path, StagedPath::Kind::kFile);
  {
    std::ofstream out(staged.staging());
    out << "x_m,y_m,z_m,m0,t1_s,t2_s,t2star_s,db_T\n" << std::setprecision(17);
    for (std::size_t i = 0; i < s.size(); ++i)
      out << s.x_m[i] << ',' << s.y_m[i] << ',' << s.z_m[i] << ',' << s.m0[i] << ',' << 1.0 / s.r1_per_s[i] << ','
          << 1.0 / s.r2_per_s[i] << ',' << s.t2star_s[i] << ',' << s.db_T[i] << '\n';
    if (!out) throw Error(ErrorCode::kUnavailable, path.string() + ": write failed");
  }
  staged.commit();
}

void t2prime_spread(SpinSet& s, std::size_t group) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double r2prime = 1.0 / s.t2star_s[i] - s.r2_per_s[i];
    if (r2prime <= 0.0) continue;
    // Stratified quantile of the Cauchy distribution, scrambled so neighbours differ.
    const std::size_t q = (i * 7919u) % group;
    const double u = (static_cast<double>(q) + 0.5) / static_cast<double>(group);
    s.off_resonance_Hz[i] += r2prime / (2.0 * kPi) * std::tan(kPi * (u - 0.5));
  }
}

}  // namespace mrnav::sim
