#include "sim/projection_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/constants.hpp"
#include "core/error.hpp"

namespace mrnav::sim {
namespace {

// The object alone at `center_m` in a box of the medium reaching far beyond its lobes, no body field.
Scene uniform_medium(const MagneticObject& object, const Material& medium, double b0_T, const Eigen::Vector3d& center_m) {
  Scene s;
  s.b0_T = b0_T;
  s.susceptibility_field = false;
  Body body;
  body.shape.kind = Shape::Kind::kBox;
  body.shape.center_m = center_m;
  body.shape.size_m = Eigen::Vector3d::Constant(4.0);
  body.material = medium;
  s.bodies.push_back(body);
  MagneticObject o = object;
  const Eigen::Vector3d d = center_m - o.magnetic_shape().center_m;
  o.shape.center_m += d;
  if (o.core) o.core->center_m += d;
  s.objects.push_back(o);
  return s;
}

// a and c of |m| = a T + c by least squares, and the residual sum of squares.
struct LinearFit {
  double a = 0.0, c = 0.0, rss = 0.0;
};
LinearFit solve_amplitude(const std::vector<double>& m, const std::vector<double>& t) {
  const double n = static_cast<double>(m.size());
  double st = 0, stt = 0, sm = 0, smt = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    st += t[i];
    stt += t[i] * t[i];
    sm += m[i];
    smt += m[i] * t[i];
  }
  LinearFit f;
  const double det = stt * n - st * st;
  if (det > 1e-300 * std::max(1.0, stt * n)) {
    f.a = (smt * n - st * sm) / det;
    f.c = (stt * sm - st * smt) / det;
  }
  if (!(f.a > 0.0)) {  // no lobes at this place: the floor alone
    f.a = 0.0;
    f.c = sm / n;
  }
  for (std::size_t i = 0; i < m.size(); ++i) f.rss += (m[i] - f.a * t[i] - f.c) * (m[i] - f.a * t[i] - f.c);
  return f;
}

}  // namespace

ProjectionTemplate::ProjectionTemplate(const MagneticObject& object, const Material& medium, double b0_T,
                                       const ProjectionAcquisition& acq)
    : acq_(acq) {
  if (!medium.has_signal()) throw Error(ErrorCode::kInvalidInput, "projection template: the medium '" + medium.name + "' gives no signal");
  kspace_ = SelectiveProjector(uniform_medium(object, medium, b0_T, acq.center_m), acq).kspace();
}

std::vector<double> ProjectionTemplate::predicted(double offset_m) const {
  const std::size_t n = kspace_.size();
  // Sample i at k = (i - N/2) / FOV: the move's phase exp(-i 2 pi k s), stepped.
  std::vector<std::complex<double>> k(n);
  const std::complex<double> step = std::polar(1.0, -2.0 * kPi * offset_m / acq_.fov_m);
  std::complex<double> e = std::polar(1.0, 2.0 * kPi * static_cast<double>(n / 2) * offset_m / acq_.fov_m);
  for (std::size_t i = 0; i < n; ++i, e *= step) k[i] = kspace_[i] * e;
  const std::vector<std::complex<double>> p = projection_from_kspace(k);
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = std::abs(p[i]);
  return out;
}

ProjectionFix ProjectionTemplate::fit(const std::vector<std::complex<double>>& measured, double background_Hz,
                                      double search_m) const {
  const std::size_t n = acq_.samples;
  if (measured.size() != n)
    throw Error(ErrorCode::kInvalidInput, "projection fit: " + std::to_string(measured.size()) + " samples, the acquisition has " +
                                              std::to_string(n));
  std::vector<double> m(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = std::abs(measured[i]);
  ProjectionFix fix;
  auto rss_at = [&](double s) {
    ++fix.evaluations;
    return solve_amplitude(m, predicted(s)).rss;
  };
  // Whole samples over the field of view (a move by j samples is the prediction at the centre rolled by j:
  // the phase ramp of a whole sample is a circular shift), then a golden-section search within one
  // sample of the best.
  const double h = acq_.sample_spacing_m();
  const double shift_m = background_Hz / (acq_.bandwidth_Hz_per_px / h);  // the lobes' misregistration
  const std::vector<double> centred = predicted(0.0);
  std::vector<double> rolled(n);
  double best_s = 0.0, best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(acq_.sample_position_m(i) - shift_m) > search_m + h) continue;
    const std::size_t j = (i + n - n / 2) % n;  // sample i holds the object at sample_position_m(i)
    for (std::size_t q = 0; q < n; ++q) rolled[(q + j) % n] = centred[q];
    const double r = solve_amplitude(m, rolled).rss;
    if (r < best) {
      best = r;
      best_s = acq_.sample_position_m(i);
    }
  }
  ++fix.evaluations;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = best_s - h, hi = best_s + h;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = rss_at(x1), f2 = rss_at(x2);
  while (hi - lo > 1e-4 * h) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = rss_at(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = rss_at(x2);
    }
  }
  const double lobes_m = 0.5 * (lo + hi);  // where the prediction sits: the object plus the background's shift
  fix.offset_m = lobes_m - shift_m;
  const std::vector<double> t = predicted(lobes_m);
  const LinearFit lin = solve_amplitude(m, t);
  fix.amplitude = lin.a;
  fix.floor = lin.c;
  double mean = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mean += m[i] / static_cast<double>(n);
    peak = std::max(peak, lin.a * t[i] + lin.c);
  }
  double total = 0.0;
  for (double v : m) total += (v - mean) * (v - mean);
  fix.explained = total > 0.0 ? 1.0 - lin.rss / total : 0.0;
  fix.residual = peak > 0.0 ? std::sqrt(lin.rss / static_cast<double>(n)) / peak : 0.0;
  // Covariance of (s, a, c) from the Jacobian at the optimum (central differences along s).
  const double ds = 1e-3 * h;
  const std::vector<double> tp = predicted(lobes_m + ds), tm = predicted(lobes_m - ds);
  fix.evaluations += 3;
  Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d j(lin.a * (tp[i] - tm[i]) / (2.0 * ds), t[i], 1.0);
    jtj += j * j.transpose();
  }
  const double sigma2 = n > 3 ? lin.rss / static_cast<double>(n - 3) : 0.0;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(jtj);
  fix.uncertainty_m = lu.isInvertible() ? std::sqrt(std::max(0.0, sigma2 * lu.inverse()(0, 0)))
                                        : std::numeric_limits<double>::infinity();
  return fix;
}

}  // namespace mrnav::sim
