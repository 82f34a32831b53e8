#include "sim/projection_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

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
  o.move_magnetic_centre_to(center_m);
  s.objects.push_back(o);
  return s;
}

std::size_t require_samples(const std::vector<std::complex<double>>& measured, const ProjectionAcquisition& acq) {
  if (measured.size() != acq.samples)
    throw Error(ErrorCode::kInvalidInput, "projection fit: " + std::to_string(measured.size()) + " samples, the acquisition has " +
                                              std::to_string(acq.samples));
  return acq.samples;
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

ProjectionTemplate::ProjectionTemplate(const ProjectionAcquisition& acq, std::vector<std::complex<double>> kspace)
    : acq_(acq), kspace_(std::move(kspace)) {
  if (kspace_.size() != acq_.samples)
    throw Error(ErrorCode::kInternal, "projection template: " + std::to_string(kspace_.size()) + " samples for an acquisition of " +
                                          std::to_string(acq_.samples));
}

std::vector<std::complex<double>> ProjectionTemplate::predicted_complex(double offset_m) const {
  const std::size_t n = kspace_.size();
  // Sample i at k = (i - N/2) / FOV: the move's phase exp(-i 2 pi k s), stepped.
  std::vector<std::complex<double>> k(n);
  const std::complex<double> step = std::polar(1.0, -2.0 * kPi * offset_m / acq_.fov_m);
  std::complex<double> e = std::polar(1.0, 2.0 * kPi * static_cast<double>(n / 2) * offset_m / acq_.fov_m);
  for (std::size_t i = 0; i < n; ++i, e *= step) k[i] = kspace_[i] * e;
  return projection_from_kspace(k);
}

std::vector<double> ProjectionTemplate::predicted(double offset_m) const {
  const std::vector<std::complex<double>> p = predicted_complex(offset_m);
  std::vector<double> out(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) out[i] = std::abs(p[i]);
  return out;
}

template <typename RollRss, typename Rss>
double ProjectionTemplate::locate(double shift_m, double search_m, const RollRss& rss_of_roll, const Rss& rss,
                                  std::size_t& evaluations) const {
  // Whole samples (a move by j samples is the prediction at the centre rolled by j: the phase ramp of a
  // whole sample is a circular shift, up to a sign the linear amplitude takes), then a golden-section
  // search within one sample of the best.
  const std::size_t n = acq_.samples;
  const double h = acq_.sample_spacing_m();
  double best_s = shift_m, best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(acq_.sample_position_m(i) - shift_m) > search_m + h) continue;
    const double r = rss_of_roll((i + n - n / 2) % n);  // sample i holds the object at sample_position_m(i)
    if (r < best) {
      best = r;
      best_s = acq_.sample_position_m(i);
    }
  }
  ++evaluations;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = best_s - h, hi = best_s + h;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = rss(x1), f2 = rss(x2);
  evaluations += 2;
  while (hi - lo > 1e-4 * h) {
    ++evaluations;
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = rss(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = rss(x2);
    }
  }
  return 0.5 * (lo + hi);
}

ProjectionFix ProjectionTemplate::fit(const std::vector<std::complex<double>>& measured, double background_Hz,
                                      double search_m) const {
  const std::size_t n = require_samples(measured, acq_);
  std::vector<double> m(n);
  for (std::size_t i = 0; i < n; ++i) m[i] = std::abs(measured[i]);
  ProjectionFix fix;
  const double h = acq_.sample_spacing_m();
  const double shift_m = background_Hz / (acq_.bandwidth_Hz_per_px / h);  // the lobes' misregistration
  const std::vector<double> centred = predicted(0.0);
  std::vector<double> rolled(n);
  const double lobes_m = locate(
      shift_m, search_m,
      [&](std::size_t j) {
        for (std::size_t q = 0; q < n; ++q) rolled[(q + j) % n] = centred[q];
        return solve_amplitude(m, rolled).rss;
      },
      [&](double s) { return solve_amplitude(m, predicted(s)).rss; }, fix.evaluations);
  fix.offset_m = lobes_m - shift_m;  // where the prediction sits: the object plus the background's shift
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
  if (lu.isInvertible()) {
    const Eigen::Matrix3d cov = sigma2 * lu.inverse();
    fix.uncertainty_m = std::sqrt(std::max(0.0, cov(0, 0)));
    fix.significance = cov(1, 1) > 0.0 ? lin.a / std::sqrt(cov(1, 1)) : 0.0;
  } else {
    fix.uncertainty_m = std::numeric_limits<double>::infinity();
  }
  return fix;
}

ProjectionFix ProjectionTemplate::fit_coherent(const std::vector<std::complex<double>>& m, double background_Hz,
                                               double search_m) const {
  const std::size_t n = require_samples(m, acq_);
  double energy = 0.0;
  for (const auto& v : m) energy += std::norm(v);
  // RSS of the best alpha for a prediction t: |m|^2 - |<t, m>|^2 / |t|^2.
  const auto rss_of = [&](const std::vector<std::complex<double>>& t) {
    std::complex<double> dot = 0.0;
    double tt = 0.0;
    for (std::size_t i = 0; i < n; ++i) dot += std::conj(t[i]) * m[i], tt += std::norm(t[i]);
    return tt > 0.0 ? energy - std::norm(dot) / tt : energy;
  };
  ProjectionFix fix;
  const double h = acq_.sample_spacing_m();
  const double shift_m = background_Hz / (acq_.bandwidth_Hz_per_px / h);
  const std::vector<std::complex<double>> centred = predicted_complex(0.0);
  std::vector<std::complex<double>> rolled(n);
  const double lobes_m = locate(
      shift_m, search_m,
      [&](std::size_t j) {
        for (std::size_t q = 0; q < n; ++q) rolled[(q + j) % n] = centred[q];
        return rss_of(rolled);
      },
      [&](double s) { return rss_of(predicted_complex(s)); }, fix.evaluations);
  fix.offset_m = lobes_m - shift_m;
  const std::vector<std::complex<double>> t = predicted_complex(lobes_m);
  std::complex<double> dot = 0.0;
  double tt = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < n; ++i) dot += std::conj(t[i]) * m[i], tt += std::norm(t[i]);
  const std::complex<double> alpha = tt > 0.0 ? dot / tt : 0.0;
  double rss = 0.0;
  for (std::size_t i = 0; i < n; ++i) rss += std::norm(m[i] - alpha * t[i]), peak = std::max(peak, std::abs(alpha * t[i]));
  fix.amplitude = std::abs(alpha);
  fix.explained = energy > 0.0 ? 1.0 - rss / energy : 0.0;
  fix.residual = peak > 0.0 ? std::sqrt(rss / static_cast<double>(n)) / peak : 0.0;
  // The real Jacobian of (Re, Im) of every sample in (s, Re alpha, Im alpha).
  const double ds = 1e-3 * h;
  const std::vector<std::complex<double>> tp = predicted_complex(lobes_m + ds), tm = predicted_complex(lobes_m - ds);
  fix.evaluations += 3;
  Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const std::complex<double> d_s = alpha * (tp[i] - tm[i]) / (2.0 * ds), d_re = t[i], d_im = std::complex<double>(0.0, 1.0) * t[i];
    const Eigen::Vector3d re(d_s.real(), d_re.real(), d_im.real()), im(d_s.imag(), d_re.imag(), d_im.imag());
    jtj += re * re.transpose() + im * im.transpose();
  }
  const double sigma2 = 2 * n > 3 ? rss / static_cast<double>(2 * n - 3) : 0.0;  // per real part
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(jtj);
  if (lu.isInvertible()) {
    const Eigen::Matrix3d cov = sigma2 * lu.inverse();
    fix.uncertainty_m = std::sqrt(std::max(0.0, cov(0, 0)));
    const double sigma_alpha = std::sqrt(std::max(0.0, 0.5 * (cov(1, 1) + cov(2, 2))));
    fix.significance = sigma_alpha > 0.0 ? fix.amplitude / sigma_alpha : 0.0;
  } else {
    fix.uncertainty_m = std::numeric_limits<double>::infinity();
  }
  return fix;
}

PhantomProjectionModel::PhantomProjectionModel(const Scene& scene, std::size_t object, const ProjectionAcquisition& protocol) {
  Scene alone = scene;
  alone.objects = {scene.objects.at(object)};
  projector_ = std::make_unique<SelectiveProjector>(alone, protocol);
}

PhantomProjectionModel::~PhantomProjectionModel() = default;

ProjectionFix PhantomProjectionModel::fit(const std::vector<std::complex<double>>& measured, const Eigen::Vector3d& axis,
                                          const Eigen::Vector3d& center_m, double search_m) {
  const double h = projector_->acquisition().sample_spacing_m();
  projector_->aim(axis, center_m);
  // The prediction with the object `d` along the axis from the projection's centre; the template
  // shifts it rigidly from there, so its fix is d + its own offset.
  const auto fit_about = [&](double d, double search) {
    projector_->set_object_center(0, center_m + d * axis);
    ProjectionFix f = ProjectionTemplate(projector_->acquisition(), projector_->kspace()).fit_coherent(measured, 0.0, search);
    f.offset_m += d;
    return f;
  };
  ProjectionFix fix = fit_about(0.0, search_m);
  if (std::abs(fix.offset_m) > h) {  // far from the prediction: predicted again where it was found
    const std::size_t evaluations = fix.evaluations;
    fix = fit_about(fix.offset_m, 2.0 * h);
    fix.evaluations += evaluations;
  }
  return fix;
}

}  // namespace mrnav::sim
