#include "register/repeatability.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "register/transform_model.hpp"

namespace mrnav::reg {
namespace {

// The local affine approximation of T at p: its Jacobian.
Eigen::Matrix2d jacobian(const Eigen::Matrix3d& T, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = T * p.homogeneous();
  Eigen::Matrix2d j;
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) j(r, c) = (T(r, c) * q.z() - q(r) * T(2, c)) / (q.z() * q.z());
  return j;
}

bool inside(const Eigen::Vector2d& p, ImageSize s) { return p.x() >= 0 && p.y() >= 0 && p.x() <= s.width - 1 && p.y() <= s.height - 1; }

// The target feature's region mapped into the base frame.
std::pair<Eigen::Vector2d, Eigen::Matrix2d> mapped_region(const Feature& t, const Eigen::Matrix3d& T, double k) {
  const Eigen::Matrix2d j = jacobian(T, t.position_px);
  return {apply_transform(T, t.position_px), j * (t.shape * k * k) * j.transpose()};
}

// A region in the base frame: centre, shape (pixels^2) and the largest semi-axis.
struct Region {
  Eigen::Vector2d c;
  Eigen::Matrix2d s;
  double radius = 0;
};

Region base_region(const Feature& b, const OverlapOptions& o) {
  Region r{b.position_px, b.shape * o.region_in_scales * o.region_in_scales, 0};
  r.radius = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(r.s).eigenvalues()(1)));
  return r;
}

Region target_region(const Feature& t, const Eigen::Matrix3d& T, const OverlapOptions& o) {
  const auto [c, s] = mapped_region(t, T, o.region_in_scales);
  Region r{c, s, 0};
  r.radius = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(r.s).eigenvalues()(1)));
  return r;
}

double region_error(const Region& b, const Region& t, const OverlapOptions& o) {
  // Centres further apart than the two radii cannot overlap (the normalisation scales both alike).
  if ((t.c - b.c).norm() > b.radius + t.radius) return 1.0;
  // The error is at least 1 - (smaller area / larger area).
  const double area_b = std::sqrt(std::max(0.0, b.s.determinant())), area_t = std::sqrt(std::max(0.0, t.s.determinant()));
  if (std::min(area_b, area_t) < (1 - o.max_overlap_error) * std::max(area_b, area_t)) return 1.0;
  return ellipse_overlap_error(b.c, b.s, t.c, t.s, o.normalised_radius_px);
}

double pair_error(const Feature& b, const Feature& t, const Eigen::Matrix3d& T, const OverlapOptions& o) {
  return region_error(base_region(b, o), target_region(t, T, o), o);
}

// 1 for a correct match, 0 for a false one, 2 for a repeat of a correct match
// at the same positions (a feature detected with two orientations is one region):
// repeats count neither as correct nor as false.
std::vector<char> distinct_correct(const std::vector<Match>& matches, const Features& base, const Features& target,
                                   const Eigen::Matrix3d& T, const OverlapOptions& o) {
  std::vector<char> out(matches.size(), 0);
  std::vector<std::pair<long, long>> seen_b, seen_t;
  auto key = [](const Eigen::Vector2d& p) { return std::pair<long, long>(std::lround(p.x() * 2), std::lround(p.y() * 2)); };
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const Feature& b = base[static_cast<std::size_t>(matches[i].base)];
    const Feature& t = target[static_cast<std::size_t>(matches[i].target)];
    if (pair_error(b, t, T, o) >= o.max_overlap_error) continue;
    const auto kb = key(b.position_px), kt = key(t.position_px);
    if (std::find(seen_b.begin(), seen_b.end(), kb) != seen_b.end() || std::find(seen_t.begin(), seen_t.end(), kt) != seen_t.end()) {
      out[i] = 2;
      continue;
    }
    seen_b.push_back(kb);
    seen_t.push_back(kt);
    out[i] = 1;
  }
  return out;
}

}  // namespace

double ellipse_overlap_error(const Eigen::Vector2d& ca, const Eigen::Matrix2d& sa, const Eigen::Vector2d& cb,
                             const Eigen::Matrix2d& sb, double normalised_radius_px) {
  const double det = sa.determinant();
  if (!(det > 0) || !(sb.determinant() > 0)) return 1.0;
  // Scale both regions (and their offset) so that A's equivalent radius is the normalised one.
  const double k = normalised_radius_px / std::sqrt(std::sqrt(det));
  const Eigen::Matrix2d ia = (sa * k * k).inverse(), ib = (sb * k * k).inverse();
  const Eigen::Vector2d d = (cb - ca) * k;
  auto half_extent = [](const Eigen::Matrix2d& s) { return Eigen::Vector2d(std::sqrt(s(0, 0)), std::sqrt(s(1, 1))); };
  const Eigen::Vector2d ea = half_extent(sa * k * k), eb = half_extent(sb * k * k);
  const double y_lo = std::min(-ea.y(), d.y() - eb.y()), y_hi = std::max(ea.y(), d.y() + eb.y());
  // Row by row over the joint extent: each row meets an ellipse p'Ip <= 1 in one interval,
  // found in closed form, so the areas are exact along x and sampled at kRows rows along y.
  auto chord = [](const Eigen::Matrix2d& I, double y, double& x0, double& x1) {
    const double a = I(0, 0), b = I(0, 1) * y, c = I(1, 1) * y * y - 1.0;  // a x^2 + 2 b x + c <= 0
    const double disc = b * b - a * c;
    if (!(disc > 0)) return false;
    const double r = std::sqrt(disc);
    x0 = (-b - r) / a;
    x1 = (-b + r) / a;
    return true;
  };
  constexpr int kRows = 200;
  double both = 0, either = 0;
  for (int j = 0; j < kRows; ++j) {
    const double y = y_lo + (j + 0.5) * (y_hi - y_lo) / kRows;
    double a0 = 0, a1 = 0, b0 = 0, b1 = 0;
    const bool in_a = chord(ia, y, a0, a1), in_b = chord(ib, y - d.y(), b0, b1);
    b0 += d.x();
    b1 += d.x();
    const double la = in_a ? a1 - a0 : 0.0, lb = in_b ? b1 - b0 : 0.0;
    const double overlap = in_a && in_b ? std::max(0.0, std::min(a1, b1) - std::max(a0, b0)) : 0.0;
    both += overlap;
    either += la + lb - overlap;
  }
  return either > 0 ? 1.0 - both / either : 1.0;
}

RepeatabilityResult repeatability(const Features& base, const Features& target, const Eigen::Matrix3d& T, ImageSize bs,
                                  ImageSize ts, const OverlapOptions& o) {
  RepeatabilityResult r;
  const Eigen::Matrix3d Ti = T.inverse();
  std::vector<int> bi, ti;
  for (std::size_t i = 0; i < base.size(); ++i)
    if (inside(apply_transform(Ti, base[i].position_px), ts)) bi.push_back(static_cast<int>(i));
  for (std::size_t i = 0; i < target.size(); ++i)
    if (inside(apply_transform(T, target[i].position_px), bs)) ti.push_back(static_cast<int>(i));
  r.base_in_common = static_cast<int>(bi.size());
  r.target_in_common = static_cast<int>(ti.size());
  // Candidate pairs below the maximum error, then a greedy one-to-one assignment by error.
  struct Pair {
    double error;
    int b, t;
  };
  std::vector<Region> rb, rt;
  for (int b : bi) rb.push_back(base_region(base[static_cast<std::size_t>(b)], o));
  for (int t : ti) rt.push_back(target_region(target[static_cast<std::size_t>(t)], T, o));
  std::vector<Pair> pairs;
  for (std::size_t j = 0; j < ti.size(); ++j)
    for (std::size_t i = 0; i < bi.size(); ++i) {
      const double e = region_error(rb[i], rt[j], o);
      if (e < o.max_overlap_error) pairs.push_back({e, bi[i], ti[j]});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.error < b.error; });
  std::vector<char> used_b(base.size(), 0), used_t(target.size(), 0);
  for (const Pair& p : pairs) {
    if (used_b[static_cast<std::size_t>(p.b)] || used_t[static_cast<std::size_t>(p.t)]) continue;
    used_b[static_cast<std::size_t>(p.b)] = used_t[static_cast<std::size_t>(p.t)] = 1;
    ++r.correspondences;
  }
  const int n = std::min(r.base_in_common, r.target_in_common);
  r.repeatability = n > 0 ? static_cast<double>(r.correspondences) / n : 0.0;
  return r;
}

bool is_correct_match(const Match& m, const Features& base, const Features& target, const Eigen::Matrix3d& T, const OverlapOptions& o) {
  return pair_error(base[static_cast<std::size_t>(m.base)], target[static_cast<std::size_t>(m.target)], T, o) < o.max_overlap_error;
}

MatchingScore matching_score(const std::vector<Match>& matches, const Features& base, const Features& target, const Eigen::Matrix3d& T,
                             ImageSize bs, ImageSize ts, const OverlapOptions& o) {
  MatchingScore s;
  const Eigen::Matrix3d Ti = T.inverse();
  int nb = 0, nt = 0;
  for (const auto& f : base) nb += inside(apply_transform(Ti, f.position_px), ts);
  for (const auto& f : target) nt += inside(apply_transform(T, f.position_px), bs);
  s.matches = static_cast<int>(matches.size());
  for (char c : distinct_correct(matches, base, target, T, o)) s.correct += c == 1;
  const int n = std::min(nb, nt);
  s.score = n > 0 ? static_cast<double>(s.correct) / n : 0.0;
  return s;
}

std::vector<RecallPrecisionPoint> recall_precision(const std::vector<Match>& matches, const Features& base, const Features& target,
                                                   const Eigen::Matrix3d& T, int correspondences,
                                                   const std::vector<double>& thresholds, const OverlapOptions& o) {
  std::vector<RecallPrecisionPoint> curve;
  for (double th : thresholds) {
    std::vector<Match> kept_matches;
    for (const Match& m : matches)
      if (m.ratio < th) kept_matches.push_back(m);
    const auto correct = distinct_correct(kept_matches, base, target, T, o);
    int kept = 0, good = 0;
    for (char c : correct) {
      kept += c != 2;
      good += c == 1;
    }
    RecallPrecisionPoint p;
    p.ratio_threshold = th;
    p.recall = correspondences > 0 ? static_cast<double>(good) / correspondences : 0.0;
    p.one_minus_precision = kept > 0 ? static_cast<double>(kept - good) / kept : 0.0;
    curve.push_back(p);
  }
  return curve;
}

}  // namespace mrnav::reg
