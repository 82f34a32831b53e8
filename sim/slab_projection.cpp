#include "sim/slab_projection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/fft.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/fast_model.hpp"

namespace mrnav::sim {
namespace {

// Where the model's other objects wait: far enough that no field of theirs reaches the slice.
const Eigen::Vector3d kOutOfTheWay(0.0, 0.0, 100.0);

double signed_frequency(std::size_t m, std::size_t n) {
  return m < (n + 1) / 2 ? static_cast<double>(m) : static_cast<double>(m) - static_cast<double>(n);
}

std::vector<std::complex<double>> spectrum(std::vector<std::complex<double>> p) {
  fft::transform(p, {p.size(), 1, 1}, fft::Direction::kForward);
  return p;
}

// The inverse of spectrum() after the shift theorem's ramp: the projection moved by `samples`.
std::vector<std::complex<double>> moved(const std::vector<std::complex<double>>& spectrum_of, double samples) {
  const std::size_t n = spectrum_of.size();
  std::vector<std::complex<double>> k(n);
  for (std::size_t m = 0; m < n; ++m) {
    const double f = signed_frequency(m, n);
    // The Nyquist term belongs to +-N/2 alike: its symmetric part, so a real projection stays real.
    const std::complex<double> ramp = 2 * m == n ? std::complex<double>(std::cos(kPi * samples), 0.0)
                                                 : std::polar(1.0, -2.0 * kPi * f * samples / static_cast<double>(n));
    k[m] = spectrum_of[m] * ramp;
  }
  fft::transform(k, {n, 1, 1}, fft::Direction::kBackward);
  for (std::complex<double>& v : k) v /= static_cast<double>(n);
  return k;
}

// m ~ a (T + D) by least squares, a complex (the receiver's gain and phase: the dent's size relative to
// the tissue is the physics', not a free parameter): the residual and a.
struct GainFit {
  double rss = 0.0;
  std::complex<double> a = 0.0;
};

// Over the samples `use` marks.
GainFit fit_gain(const std::vector<std::complex<double>>& m, const std::vector<std::complex<double>>& t,
                 const std::vector<std::complex<double>>& d, const std::vector<char>& use) {
  std::complex<double> pm = 0.0;
  double pp = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (use[i]) {
      const std::complex<double> p = t[i] + d[i];
      pp += std::norm(p);
      pm += std::conj(p) * m[i];
    }
  GainFit f;
  f.a = pp > 0.0 ? pm / pp : 0.0;
  for (std::size_t i = 0; i < m.size(); ++i)
    if (use[i]) f.rss += std::norm(m[i] - f.a * (t[i] + d[i]));
  return f;
}

// The samples the fit compares: where the dent predicted at the object's place reaches (2 % of its
// deepest), widened by the search either side. Far from the object the measured tissue differs from
// the predicted one by what no model of the phantom knows exactly (its walls' edges, the spins'
// lattice: 0.65 of the variance explained along B0 with the whole projection, 0.91 with the world's own
// lattice, measured on the parcours), and it would pull the gain, and with it the shift.
std::vector<char> dent_window(const std::vector<std::complex<double>>& dent, double search_samples) {
  double deepest = 0.0;
  for (const std::complex<double>& v : dent) deepest = std::max(deepest, std::abs(v));
  const long n = static_cast<long>(dent.size()), widen = static_cast<long>(std::ceil(search_samples)) + 1;
  std::vector<char> use(dent.size(), 0);
  for (long i = 0; i < n; ++i)
    if (std::abs(dent[static_cast<std::size_t>(i)]) > 0.02 * deepest)
      for (long j = std::max(0L, i - widen); j <= std::min(n - 1, i + widen); ++j) use[static_cast<std::size_t>(j)] = 1;
  return use;
}

}  // namespace

std::vector<std::complex<double>> shifted_projection(const std::vector<std::complex<double>>& p, double samples) {
  return moved(spectrum(p), samples);
}

SlabProjector::SlabProjector(const Scene& scene, const mri::ProjectionProtocol& protocol, const mri::Encoding& frame,
                             const SpinSampling& sampling)
    : protocol_(protocol), frame_(frame) {
  mri::SequenceParams p;
  encoding_.plane = frame.plane;
  encoding_.matrix = {protocol.samples, protocol.samples, 1};
  const double thickness_m = frame.is_3d() ? frame.fov_m[2] : frame.slice_thickness_m;
  encoding_.fov_m = {protocol.fov_m, protocol.fov_m, thickness_m};
  encoding_.slice_thickness_m = thickness_m;
  encoding_.center_m = frame.center_m;
  p.encoding = encoding_;
  p.te_s = protocol.te_s;
  p.tr_s = protocol.tr_s;
  p.flip_rad = protocol.flip_rad;
  p.bandwidth_Hz_per_px = protocol.bandwidth_Hz_per_px;
  FastSequence fast;
  try {
    fast = fast_sequence("gre", mri::build_gre(p));
  } catch (const Error& e) {
    throw Error(ErrorCode::kInvalidInput, std::string("projection: no slab projection of the frame's slice with this protocol: ") + e.what());
  }
  scanner_ = std::make_unique<FastScanner>(scene, fast, sampling);
}

SlabProjector::~SlabProjector() = default;
SlabProjector::SlabProjector(SlabProjector&&) noexcept = default;
SlabProjector& SlabProjector::operator=(SlabProjector&&) noexcept = default;

int slab_image_axis(mri::Plane plane, const Eigen::Vector3d& axis) {
  const mri::PlaneAxes ax = mri::plane_axes(plane);
  if (axis.dot(ax.read) > 0.999) return 0;
  if (axis.dot(ax.phase) > 0.999) return 1;
  throw Error(ErrorCode::kInvalidInput, "projection: a slab projection reads along the frame plane's own axes (" +
                                            mri::plane_name(plane) + ": +read or +phase), not (" + std::to_string(axis.x()) +
                                            ", " + std::to_string(axis.y()) + ", " + std::to_string(axis.z()) + ")");
}

void SlabProjector::set_object_center(std::size_t index, const Eigen::Vector3d& center_m) { scanner_->set_object_center(index, center_m); }

std::vector<std::complex<double>> SlabProjector::project(const Eigen::Vector3d& axis, const Eigen::Vector3d& center_m) {
  const int a = image_axis(axis);
  const double from_frame_samples = (center_m - encoding_.center_m).dot(axis) / protocol_.sample_spacing_m();
  // The receiver centred on center_m: sample n then shows what sample n + offset of the frame-centred one did.
  return shifted_projection(scanner_->projection_now(a), -from_frame_samples);
}

SlabProjectionModel::SlabProjectionModel(const Scene& scene, std::size_t object, const mri::ProjectionProtocol& protocol,
                                         const mri::Encoding& frame, const SpinSampling& sampling)
    : projector_(scene, protocol, frame, sampling), object_(object), objects_(scene.objects.size()) {
  if (object >= objects_) throw Error(ErrorCode::kInvalidInput, "slab projection model: no object " + std::to_string(object));
}

ProjectionFix SlabProjectionModel::fit(const std::vector<std::complex<double>>& measured, const Eigen::Vector3d& axis,
                                       const Eigen::Vector3d& center_m, const Eigen::Vector3d& predicted_m, double search_m) {
  const mri::ProjectionProtocol& p = projector_.protocol();
  const std::size_t n = p.samples;
  if (measured.size() != n)
    throw Error(ErrorCode::kInvalidInput, "slab projection fit: " + std::to_string(measured.size()) + " samples, the protocol has " +
                                              std::to_string(n));
  const double h = p.sample_spacing_m();
  const int a = projector_.image_axis(axis);
  for (std::size_t o = 0; o < objects_; ++o) projector_.set_object_center(o, kOutOfTheWay);
  std::optional<std::vector<std::complex<double>>>& tissue_at_frame = tissue_[static_cast<std::size_t>(a)];
  if (!tissue_at_frame) tissue_at_frame = spectrum(projector_.project(axis, projector_.frame().center_m));
  const std::vector<std::complex<double>> tissue = moved(*tissue_at_frame, -(center_m - projector_.frame().center_m).dot(axis) / h);

  ProjectionFix fix;
  const double reach = std::min(search_m / h, 0.5 * static_cast<double>(n) - 1.0);  // samples either side of the centre
  Eigen::Vector3d at = predicted_m;
  double best_t = 0.0, dent_at = 0.0;  // the dent's shift from `at`, and where `at` lies from the centre (samples)
  std::vector<std::complex<double>> dent_k;
  std::vector<char> use;
  for (int round = 0; round < 2; ++round) {
    projector_.set_object_center(object_, at);
    std::vector<std::complex<double>> dent = projector_.project(axis, center_m);
    for (std::size_t i = 0; i < n; ++i) dent[i] -= tissue[i];
    ++fix.evaluations;
    use = dent_window(dent, reach);
    dent_k = spectrum(dent);
    dent_at = (at - center_m).dot(axis) / h;
    // Shifts that keep the dent within the search, a tenth of a sample apart, and a parabola through the best three.
    const double lo = -reach - dent_at, hi = reach - dent_at;
    const auto steps = static_cast<long>(std::floor((hi - lo) / 0.1));
    std::vector<double> rss(static_cast<std::size_t>(std::max(0L, steps + 1)));
    std::size_t best = 0;
    for (std::size_t j = 0; j < rss.size(); ++j) {
      rss[j] = fit_gain(measured, tissue, moved(dent_k, lo + 0.1 * static_cast<double>(j)), use).rss;
      if (rss[j] < rss[best]) best = j;
    }
    if (rss.empty()) break;
    best_t = lo + 0.1 * static_cast<double>(best);
    if (best > 0 && best + 1 < rss.size()) {
      const double c = rss[best - 1] - 2.0 * rss[best] + rss[best + 1];
      if (c > 0.0) best_t += 0.1 * 0.5 * (rss[best - 1] - rss[best + 1]) / c;
    }
    if (std::abs(best_t) <= 1.0) break;
    at += best_t * h * axis;  // predicted again where the fix lies (the dent's shape changes with the walls)
  }
  const std::vector<std::complex<double>> d = moved(dent_k, best_t);
  const GainFit f = fit_gain(measured, tissue, d, use);
  const GainFit alone = fit_gain(measured, tissue, std::vector<std::complex<double>>(n, 0.0), use);
  const auto compared = static_cast<double>(std::count(use.begin(), use.end(), 1));
  const double dof = std::max(1.0, 2.0 * compared - 3.0);  // a complex; the shift
  const double sigma2 = f.rss / dof;                                    // per real part
  const std::vector<std::complex<double>> plus = moved(dent_k, best_t + 0.05), minus = moved(dent_k, best_t - 0.05);
  double slope2 = 0.0, model_peak = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (use[i]) {
      slope2 += std::norm(f.a * (plus[i] - minus[i]) / 0.1);
      model_peak = std::max(model_peak, std::abs(f.a * (tissue[i] + d[i])));
    }
  fix.offset_m = (dent_at + best_t) * h;
  fix.uncertainty_m = slope2 > 0.0 ? std::sqrt(sigma2 / slope2) * h : std::numeric_limits<double>::infinity();
  fix.amplitude = std::abs(f.a);
  fix.residual = model_peak > 0.0 ? std::sqrt(f.rss / std::max(1.0, compared)) / model_peak : 0.0;
  fix.explained = alone.rss > 0.0 ? 1.0 - f.rss / alone.rss : 0.0;
  // How much the dent explains, in noise units (the likelihood ratio's root): the tissue alone leaves
  // the dent in the residual, a dent placed where the data show none adds to it.
  fix.significance = sigma2 > 0.0 ? std::sqrt(std::max(0.0, alone.rss - f.rss) / sigma2) : 0.0;
  return fix;
}

}  // namespace mrnav::sim
