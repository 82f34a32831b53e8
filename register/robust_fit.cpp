#include "register/robust_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

std::vector<double> squared_errors(const Eigen::Matrix3d& T, const Points& target, const Points& base) {
  std::vector<double> e(target.size());
  for (std::size_t i = 0; i < target.size(); ++i) {
    const Eigen::Vector3d q = T * target[i].homogeneous();
    e[i] = q.z() > 1e-12 ? (q.hnormalized() - base[i]).squaredNorm() : std::numeric_limits<double>::infinity();
  }
  return e;
}

// MLESAC: -log likelihood of errors under gamma N(0, sigma^2 I) + (1 - gamma) U(area),
// gamma by a few EM steps (Torr & Zisserman 2000).
double mlesac_cost(const std::vector<double>& e2, double sigma, double area) {
  const double norm_in = 1.0 / (2 * M_PI * sigma * sigma), p_out = 1.0 / area;
  double gamma = 0.5;
  for (int it = 0; it < 5; ++it) {
    double sum = 0;
    for (double e : e2) {
      const double pi = gamma * norm_in * std::exp(-e / (2 * sigma * sigma));
      sum += pi / (pi + (1 - gamma) * p_out);
    }
    gamma = std::clamp(sum / static_cast<double>(e2.size()), 1e-6, 1 - 1e-6);
  }
  double cost = 0;
  for (double e : e2) cost -= std::log(gamma * norm_in * std::exp(-e / (2 * sigma * sigma)) + (1 - gamma) * p_out);
  return cost;
}

double cost_of(const std::vector<double>& e2, const RobustFitOptions& o, double area) {
  const double t2 = o.threshold_px * o.threshold_px;
  switch (o.method) {
    case RobustMethod::kRansac: {
      double n = 0;
      for (double e : e2) n += e < t2 ? 1 : 0;
      return -n;
    }
    case RobustMethod::kMsac: {
      double c = 0;
      for (double e : e2) c += std::min(e, t2);
      return c;
    }
    case RobustMethod::kMlesac:
      // Inliers within the threshold are the 95 % region of a 2D Gaussian: sigma = t / sqrt(5.99).
      return mlesac_cost(e2, o.threshold_px / std::sqrt(5.991), area);
  }
  return 0;
}

bool plausible(const Eigen::Matrix3d& T, const RobustFitOptions& o) {
  const Eigen::Matrix2d a = T.block<2, 2>(0, 0) / T(2, 2);
  if (a.determinant() <= 0) return false;  // a mirror image: neither scan is flipped
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(a);
  const double big = svd.singularValues()(0), small = svd.singularValues()(1);
  return small > 1.0 / o.max_scale_ratio && big < o.max_scale_ratio;
}

int distinct_count(const std::vector<int>& idx, const Points& target, const Points& base) {
  std::set<std::pair<long, long>> t, b;
  for (int i : idx) {
    t.emplace(std::lround(target[static_cast<std::size_t>(i)].x() * 2), std::lround(target[static_cast<std::size_t>(i)].y() * 2));
    b.emplace(std::lround(base[static_cast<std::size_t>(i)].x() * 2), std::lround(base[static_cast<std::size_t>(i)].y() * 2));
  }
  return static_cast<int>(std::min(t.size(), b.size()));
}

double min_spread(const std::vector<int>& idx, const Points& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int i : idx) c += p[static_cast<std::size_t>(i)];
  c /= static_cast<double>(idx.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (int i : idx) cov += (p[static_cast<std::size_t>(i)] - c) * (p[static_cast<std::size_t>(i)] - c).transpose();
  cov /= static_cast<double>(idx.size());
  return 2.0 * std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues()(0)));
}

RobustFitResult fit_single_stage(const Points& target, const Points& base, const RobustFitOptions& o);

}  // namespace

std::string_view to_string(RobustMethod method) {
  switch (method) {
    case RobustMethod::kRansac: return "ransac";
    case RobustMethod::kMsac: return "msac";
    case RobustMethod::kMlesac: return "mlesac";
  }
  return "?";
}

RobustMethod parse_robust_method(std::string_view name) {
  for (RobustMethod m : {RobustMethod::kRansac, RobustMethod::kMsac, RobustMethod::kMlesac})
    if (to_string(m) == name) return m;
  throw Error(ErrorCode::kInvalidInput, "unknown robust method '" + std::string(name) + "' (known: ransac, msac, mlesac)");
}

RobustFitResult fit_robust(const Points& target, const Points& base, const RobustFitOptions& o) {
  RobustFitResult coarse = fit_single_stage(target, base, o);
  if (!coarse.found || o.fine_threshold_fraction <= 0) return coarse;
  Points ct, cb;
  for (int i : coarse.inliers) {
    ct.push_back(target[static_cast<std::size_t>(i)]);
    cb.push_back(base[static_cast<std::size_t>(i)]);
  }
  RobustFitOptions fine_o = o;
  fine_o.threshold_px = o.threshold_px * o.fine_threshold_fraction;
  fine_o.seed = o.seed + 1;
  const RobustFitResult fine = fit_single_stage(ct, cb, fine_o);
  if (!fine.found) return coarse;  // too few at the tight threshold: the coarse fit stands
  RobustFitResult r = fine;
  r.iterations += coarse.iterations;
  r.inliers.clear();
  for (int i : fine.inliers) r.inliers.push_back(coarse.inliers[static_cast<std::size_t>(i)]);
  return r;
}

namespace {

RobustFitResult fit_single_stage(const Points& target, const Points& base, const RobustFitOptions& o) {
  RobustFitResult r;
  const int m = minimal_sample_size(o.model);
  const int n = static_cast<int>(target.size());
  if (n != static_cast<int>(base.size())) throw Error(ErrorCode::kInternal, "fit_robust: point lists differ in length");
  if (n < std::max(m, o.min_inliers)) {
    r.failure = std::to_string(n) + " candidate matches, at least " + std::to_string(std::max(m, o.min_inliers)) + " needed";
    return r;
  }
  double area = o.outlier_area_px2;
  if (area <= 0) {
    Eigen::Vector2d lo = base[0], hi = base[0];
    for (const auto& p : base) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    area = std::max(1.0, (hi - lo).prod());
  }
  std::mt19937 rng(o.seed);
  std::vector<int> all(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) all[static_cast<std::size_t>(i)] = i;
  const double t2 = o.threshold_px * o.threshold_px;

  double best_cost = std::numeric_limits<double>::infinity();
  Eigen::Matrix3d best = Eigen::Matrix3d::Identity();
  int best_inliers = 0;
  long needed = o.max_iterations;
  int it = 0;
  Points st(static_cast<std::size_t>(m)), sb(static_cast<std::size_t>(m));
  for (; it < needed && it < o.max_iterations; ++it) {
    for (int k = 0; k < m; ++k) {  // partial Fisher-Yates: m distinct indices
      std::uniform_int_distribution<int> pick(k, n - 1);
      std::swap(all[static_cast<std::size_t>(k)], all[static_cast<std::size_t>(pick(rng))]);
      st[static_cast<std::size_t>(k)] = target[static_cast<std::size_t>(all[static_cast<std::size_t>(k)])];
      sb[static_cast<std::size_t>(k)] = base[static_cast<std::size_t>(all[static_cast<std::size_t>(k)])];
    }
    const auto model = fit_model(o.model, st, sb);
    if (!model || !plausible(*model, o)) continue;
    const auto e2 = squared_errors(*model, target, base);
    const double cost = cost_of(e2, o, area);
    if (cost < best_cost) {
      best_cost = cost;
      best = *model;
      best_inliers = static_cast<int>(std::count_if(e2.begin(), e2.end(), [&](double e) { return e < t2; }));
      const double w = static_cast<double>(best_inliers) / n;
      const double p_good = std::pow(w, m);
      if (p_good >= 1.0) needed = it + 1;
      else if (p_good > 0) needed = std::min<long>(o.max_iterations, static_cast<long>(std::ceil(std::log(1 - o.confidence) / std::log(1 - p_good))));
    }
  }
  r.iterations = it;
  if (best_inliers == 0) {
    r.failure = "no plausible model from " + std::to_string(n) + " candidate matches";
    return r;
  }
  // Least-squares refit on the consensus set, repeated while the truncated
  // squared error (MSAC's cost) falls: a plain refit-while-it-grows loop drifts,
  // pulling in near-miss outliers at every round.
  auto truncated = [&](const Eigen::Matrix3d& M) {
    double c = 0;
    for (double e : squared_errors(M, target, base)) c += std::min(e, t2);
    return c;
  };
  Eigen::Matrix3d T = best;
  double t_cost = truncated(T);
  for (int round = 0; round < 10; ++round) {
    const auto e2 = squared_errors(T, target, base);
    Points it_t, it_b;
    for (int i = 0; i < n; ++i)
      if (e2[static_cast<std::size_t>(i)] < t2) {
        it_t.push_back(target[static_cast<std::size_t>(i)]);
        it_b.push_back(base[static_cast<std::size_t>(i)]);
      }
    const auto refit = fit_model(o.model, it_t, it_b);
    if (!refit || !plausible(*refit, o)) break;
    const double c = truncated(*refit);
    if (!(c < t_cost - 1e-9 * t_cost)) break;
    T = *refit;
    t_cost = c;
  }
  std::vector<int> inliers;
  {
    const auto e2 = squared_errors(T, target, base);
    for (int i = 0; i < n; ++i)
      if (e2[static_cast<std::size_t>(i)] < t2) inliers.push_back(i);
  }
  r.distinct_inliers = inliers.empty() ? 0 : distinct_count(inliers, target, base);
  if (r.distinct_inliers < o.min_inliers) {
    r.failure = "largest consistent set has " + std::to_string(r.distinct_inliers) + " distinct matches, at least " +
                std::to_string(o.min_inliers) + " needed";
    return r;
  }
  if (min_spread(inliers, base) < o.min_spread_px || min_spread(inliers, target) < o.min_spread_px) {
    r.failure = "the consistent matches lie on a line or in one spot (spread below " + std::to_string(o.min_spread_px) + " px)";
    return r;
  }
  const auto e2 = squared_errors(T, target, base);
  double sum = 0;
  for (int i : inliers) sum += e2[static_cast<std::size_t>(i)];
  r.rms_residual_px = std::sqrt(sum / static_cast<double>(inliers.size()));
  r.found = true;
  r.T_base_target = T;
  r.inliers = std::move(inliers);
  return r;
}

}  // namespace
}  // namespace mrnav::reg
