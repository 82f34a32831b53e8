#include "register/area_refine.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/error.hpp"
#include "register/nelder_mead.hpp"

namespace mrnav::reg {
namespace {

// [p_lo, p_hi] percentiles of an image (on a subsample), for mapping to bins.
std::pair<float, float> robust_range(const cv::Mat& img) {
  std::vector<float> v;
  const int step = std::max(1, static_cast<int>(std::sqrt(img.total() / 20000.0)));
  for (int r = 0; r < img.rows; r += step)
    for (int c = 0; c < img.cols; c += step) v.push_back(img.at<float>(r, c));
  std::sort(v.begin(), v.end());
  const float lo = v[v.size() / 100], hi = v[v.size() - 1 - v.size() / 100];
  return {lo, hi > lo ? hi : lo + 1.0f};
}

cv::Mat to_bins(const cv::Mat& img, int bins) {
  const auto [lo, hi] = robust_range(img);
  cv::Mat out;
  img.convertTo(out, CV_32F, (bins - 1) / (hi - lo), -lo * (bins - 1) / (hi - lo));
  cv::min(out, bins - 1.0, out);
  cv::max(out, 0.0, out);
  return out;
}

class OverlapMeasure {
 public:
  OverlapMeasure(const cv::Mat& base, const cv::Mat& target, const AreaRefineOptions& o) : o_(o) {
    if (base.type() != CV_32F || target.type() != CV_32F || base.empty() || target.empty())
      throw Error(ErrorCode::kInvalidInput, "refine_area: expects non-empty CV_32F images");
    cv::Mat b = base, t = target;
    if (o.smooth_sigma_px > 0) {
      cv::GaussianBlur(base, b, cv::Size(), o.smooth_sigma_px);
      cv::GaussianBlur(target, t, cv::Size(), o.smooth_sigma_px);
    }
    base_bins_ = to_bins(b, o.bins);
    const cv::Mat tb = to_bins(t, o.bins);
    const int step = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(target.total()) / o.max_samples))));
    for (int r = step / 2; r < target.rows; r += step)
      for (int c = step / 2; c < target.cols; c += step) {
        xs_.push_back(c);
        ys_.push_back(r);
        tv_.push_back(tb.at<float>(r, c));
      }
    joint_.resize(static_cast<std::size_t>(o.bins * o.bins));
  }

  struct Value {
    double measure = 0.0;
    double overlap = 0.0;
  };

  Value operator()(const Eigen::Matrix3d& T) {
    const int bins = o_.bins;
    std::fill(joint_.begin(), joint_.end(), 0.0);
    double n = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    const int w = base_bins_.cols, h = base_bins_.rows;
    for (std::size_t i = 0; i < xs_.size(); ++i) {
      const double zx = T(0, 0) * xs_[i] + T(0, 1) * ys_[i] + T(0, 2);
      const double zy = T(1, 0) * xs_[i] + T(1, 1) * ys_[i] + T(1, 2);
      const double zw = T(2, 0) * xs_[i] + T(2, 1) * ys_[i] + T(2, 2);
      if (zw <= 0) continue;
      const double x = zx / zw, y = zy / zw;
      if (!(x >= 0 && y >= 0 && x < w - 1 && y < h - 1)) continue;
      const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
      const double fx = x - x0, fy = y - y0;
      const float* r0 = base_bins_.ptr<float>(y0);
      const float* r1 = base_bins_.ptr<float>(y0 + 1);
      const double a = (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
      const double b = tv_[i];
      n += 1;
      if (o_.measure == SimilarityMeasure::kCc) {
        sa += a;
        sb += b;
        saa += a * a;
        sbb += b * b;
        sab += a * b;
        continue;
      }
      // Linear splatting on both axes: the histogram moves continuously with T.
      const int ia = std::min(static_cast<int>(a), bins - 2), ib = std::min(static_cast<int>(b), bins - 2);
      const double wa = a - ia, wb = b - ib;
      double* row0 = &joint_[static_cast<std::size_t>(ia * bins + ib)];
      double* row1 = row0 + bins;
      row0[0] += (1 - wa) * (1 - wb);
      row0[1] += (1 - wa) * wb;
      row1[0] += wa * (1 - wb);
      row1[1] += wa * wb;
    }
    Value v;
    v.overlap = n / static_cast<double>(xs_.size());
    if (n < 100) return v;
    if (o_.measure == SimilarityMeasure::kCc) {
      const double cov = sab / n - sa * sb / (n * n), va = saa / n - sa * sa / (n * n), vb = sbb / n - sb * sb / (n * n);
      v.measure = va > 0 && vb > 0 ? cov / std::sqrt(va * vb) : 0.0;
      return v;
    }
    std::vector<double> pa(static_cast<std::size_t>(bins), 0.0), pb(static_cast<std::size_t>(bins), 0.0);
    double hab = 0;
    for (int i = 0; i < bins; ++i)
      for (int j = 0; j < bins; ++j) {
        const double p = joint_[static_cast<std::size_t>(i * bins + j)] / n;
        pa[static_cast<std::size_t>(i)] += p;
        pb[static_cast<std::size_t>(j)] += p;
        if (p > 0) hab -= p * std::log(p);
      }
    double ha = 0, hb = 0;
    for (int i = 0; i < bins; ++i) {
      if (pa[static_cast<std::size_t>(i)] > 0) ha -= pa[static_cast<std::size_t>(i)] * std::log(pa[static_cast<std::size_t>(i)]);
      if (pb[static_cast<std::size_t>(i)] > 0) hb -= pb[static_cast<std::size_t>(i)] * std::log(pb[static_cast<std::size_t>(i)]);
    }
    v.measure = o_.measure == SimilarityMeasure::kMi ? ha + hb - hab : (hab > 0 ? (ha + hb) / hab : 0.0);  // eq. 5.13 / 5.14
    return v;
  }

 private:
  AreaRefineOptions o_;
  cv::Mat base_bins_;
  std::vector<float> xs_, ys_, tv_;
  std::vector<double> joint_;
};

// The model's parameters about the target centre c: T(x) = A (x - c) + u, with
// A built from the model's own parameters; the last two parameters are u.
struct CentredModel {
  ModelKind model;
  Eigen::Vector2d c;
  Eigen::VectorXd to_params(const Eigen::Matrix3d& T) const {
    const Eigen::Matrix2d a = T.block<2, 2>(0, 0);
    const Eigen::Vector2d u = a * c + T.block<2, 1>(0, 2);
    switch (model) {
      case ModelKind::kTranslation: return u;
      case ModelKind::kSimilarity: {
        Eigen::VectorXd p(4);
        p << std::sqrt(std::abs(a.determinant())), std::atan2(a(1, 0) - a(0, 1), a(0, 0) + a(1, 1)), u.x(), u.y();
        return p;
      }
      case ModelKind::kSra: {
        const SraParameters s = sra_parameters(T);
        Eigen::VectorXd p(5);
        p << s.s_x, s.s_y, s.theta_rad, u.x(), u.y();
        return p;
      }
      default: {
        Eigen::VectorXd p(6);
        p << a(0, 0), a(0, 1), a(1, 0), a(1, 1), u.x(), u.y();
        return p;
      }
    }
  }
  Eigen::Matrix3d to_matrix(const Eigen::VectorXd& p) const {
    Eigen::Matrix2d a = Eigen::Matrix2d::Identity();
    const Eigen::Vector2d u = p.tail<2>();
    switch (model) {
      case ModelKind::kTranslation: break;
      case ModelKind::kSimilarity: a << p(0) * std::cos(p(1)), -p(0) * std::sin(p(1)), p(0) * std::sin(p(1)), p(0) * std::cos(p(1)); break;
      case ModelKind::kSra: {
        SraParameters s{p(0), p(1), p(2), 0, 0};
        a = sra_matrix(s).block<2, 2>(0, 0);
        break;
      }
      default: a << p(0), p(1), p(2), p(3); break;
    }
    Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
    T.block<2, 2>(0, 0) = a;
    T.block<2, 1>(0, 2) = u - a * c;
    return T;
  }
};

double corner_shift(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, int w, int h) {
  double worst = 0;
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(w - 1, 0), Eigen::Vector2d(0, h - 1), Eigen::Vector2d(w - 1, h - 1)})
    worst = std::max(worst, (apply_transform(a, p) - apply_transform(b, p)).norm());
  return worst;
}

}  // namespace

std::string_view to_string(SimilarityMeasure m) {
  switch (m) {
    case SimilarityMeasure::kMi: return "mi";
    case SimilarityMeasure::kNmi: return "nmi";
    case SimilarityMeasure::kCc: return "cc";
  }
  return "?";
}

SimilarityMeasure parse_similarity(std::string_view name) {
  for (auto m : {SimilarityMeasure::kMi, SimilarityMeasure::kNmi, SimilarityMeasure::kCc})
    if (to_string(m) == name) return m;
  throw Error(ErrorCode::kInvalidInput, "unknown similarity measure '" + std::string(name) + "' (known: mi, nmi, cc)");
}

std::string_view to_string(Regularisation r) {
  switch (r) {
    case Regularisation::kNone: return "none";
    case Regularisation::kR1: return "r1";
    case Regularisation::kR2: return "r2";
  }
  return "?";
}

Regularisation parse_regularisation(std::string_view name) {
  for (auto r : {Regularisation::kNone, Regularisation::kR1, Regularisation::kR2})
    if (to_string(r) == name) return r;
  throw Error(ErrorCode::kInvalidInput, "unknown regularisation '" + std::string(name) + "' (known: none, r1, r2)");
}

double similarity_at(const cv::Mat& base, const cv::Mat& target, const Eigen::Matrix3d& T, const AreaRefineOptions& o) {
  OverlapMeasure m(base, target, o);
  return m(T).measure;
}

AreaRefineResult refine_area(const cv::Mat& base, const cv::Mat& target, ModelKind model, const Eigen::Matrix3d& T_start,
                             const AreaRefineOptions& o) {
  AreaRefineResult r;
  r.T_base_target = T_start;
  OverlapMeasure measure(base, target, o);
  const auto start = measure(T_start);
  r.initial_measure = r.final_measure = start.measure;
  r.overlap_fraction = start.overlap;
  if (model == ModelKind::kHomography) {
    r.termination = "not refined: homographies are kept from the feature step";
    return r;
  }
  if (start.overlap < o.min_overlap_fraction) {
    r.termination = "not refined: overlap of the start below the minimum";
    return r;
  }
  const CentredModel cm{model, Eigen::Vector2d((target.cols - 1) / 2.0, (target.rows - 1) / 2.0)};
  const Eigen::VectorXd p0 = cm.to_params(T_start);
  // z (the simplex's variables) in pixels of displacement at the target's radius.
  const double radius = 0.5 * std::max(target.cols, target.rows);
  Eigen::VectorXd unit = Eigen::VectorXd::Constant(p0.size(), 1.0 / radius);
  unit.tail<2>().setOnes();
  auto penalty = [&](const Eigen::VectorXd& z) {
    const double s2 = o.regularisation_sigma_px * o.regularisation_sigma_px;
    switch (o.regularisation) {
      case Regularisation::kNone: return 0.0;
      case Regularisation::kR1: return o.regularisation_weight * (1 - std::exp(-z.squaredNorm() / (2 * s2)));
      case Regularisation::kR2: {
        const double e2 = (z.cwiseAbs().array() - o.regularisation_zone_px).max(0.0).square().sum();
        return o.regularisation_weight * (1 - std::exp(-e2 / (2 * s2)));
      }
    }
    return 0.0;
  };
  auto cost = [&](const Eigen::VectorXd& z) {
    const auto v = measure(cm.to_matrix(p0 + z.cwiseProduct(unit)));
    if (v.overlap < o.min_overlap_fraction) return 1e3;
    return -v.measure + penalty(z);
  };
  NelderMeadOptions nm;
  nm.max_evaluations = o.max_evaluations;
  nm.initial_step = o.initial_step_px;
  nm.x_tolerance = o.tolerance_px;
  nm.f_tolerance = 1e-7;
  const NelderMeadResult res = nelder_mead(cost, Eigen::VectorXd::Zero(p0.size()), nm);
  r.evaluations = res.evaluations;
  const Eigen::Matrix3d T = cm.to_matrix(p0 + res.x.cwiseProduct(unit));
  const auto end = measure(T);
  r.termination = res.termination;
  if (corner_shift(T, T_start, target.cols, target.rows) > o.max_shift_px) {
    r.termination = "refused: the optimum moves a corner more than max_shift_px from the feature result";
    return r;
  }
  if (!(end.measure > start.measure)) {
    r.termination = "not improved: " + res.termination;
    return r;
  }
  r.T_base_target = T;
  r.final_measure = end.measure;
  r.overlap_fraction = end.overlap;
  r.improved = true;
  return r;
}

}  // namespace mrnav::reg
