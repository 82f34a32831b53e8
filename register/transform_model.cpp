#include "register/transform_model.hpp"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <cmath>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

// Hartley normalisation: centroid to 0, mean distance sqrt(2).
Eigen::Matrix3d normaliser(const Points& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& x : p) c += x;
  c /= static_cast<double>(p.size());
  double d = 0;
  for (const auto& x : p) d += (x - c).norm();
  d /= static_cast<double>(p.size());
  const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
  Eigen::Matrix3d n;
  n << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return n;
}

bool spread_enough(const Points& p, int need_rank) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& x : p) c += x;
  c /= static_cast<double>(p.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& x : p) cov += (x - c) * (x - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  const double big = es.eigenvalues()(1), small = es.eigenvalues()(0);
  if (need_rank >= 1 && big < 1e-6) return false;           // all points (nearly) coincide
  if (need_rank >= 2 && small < 1e-6 * std::max(1.0, big)) return false;  // collinear
  return true;
}

std::optional<Eigen::Matrix3d> fit_affine(const Points& t, const Points& b) {
  const auto n = static_cast<Eigen::Index>(t.size());
  Eigen::MatrixXd a(n, 3);
  Eigen::MatrixXd rhs(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    a.row(i) << t[static_cast<std::size_t>(i)].x(), t[static_cast<std::size_t>(i)].y(), 1.0;
    rhs.row(i) << b[static_cast<std::size_t>(i)].x(), b[static_cast<std::size_t>(i)].y();
  }
  const Eigen::MatrixXd x = a.colPivHouseholderQr().solve(rhs);  // 3 x 2
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m.block<2, 3>(0, 0) = x.transpose();
  return m;
}

std::optional<Eigen::Matrix3d> fit_similarity(const Points& t, const Points& b) {
  // x_b = a x - c y + tx, y_b = c x + a y + ty
  const auto n = static_cast<Eigen::Index>(t.size());
  Eigen::MatrixXd a(2 * n, 4);
  Eigen::VectorXd rhs(2 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& p = t[static_cast<std::size_t>(i)];
    const auto& q = b[static_cast<std::size_t>(i)];
    a.row(2 * i) << p.x(), -p.y(), 1, 0;
    a.row(2 * i + 1) << p.y(), p.x(), 0, 1;
    rhs(2 * i) = q.x();
    rhs(2 * i + 1) = q.y();
  }
  const Eigen::Vector4d x = a.colPivHouseholderQr().solve(rhs);
  Eigen::Matrix3d m;
  m << x(0), -x(1), x(2), x(1), x(0), x(3), 0, 0, 1;
  return m;
}

std::optional<Eigen::Matrix3d> fit_sra(const Points& t, const Points& b) {
  const auto affine = fit_affine(t, b);
  if (!affine) return std::nullopt;
  SraParameters p = sra_parameters(*affine);
  // Gauss-Newton on (s_x, s_y, theta, t_x, t_y): the model is linear in all but theta.
  for (int it = 0; it < 20; ++it) {
    const double c = std::cos(p.theta_rad), s = std::sin(p.theta_rad);
    Eigen::Matrix<double, 5, 5> jtj = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> jtr = Eigen::Matrix<double, 5, 1>::Zero();
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double x = t[i].x(), y = t[i].y();
      const double u = c * x - s * y, v = s * x + c * y;
      const double rx = p.s_x * u + p.t_x - b[i].x();
      const double ry = p.s_y * v + p.t_y - b[i].y();
      Eigen::Matrix<double, 5, 1> jx, jy;
      jx << u, 0, p.s_x * (-s * x - c * y), 1, 0;
      jy << 0, v, p.s_y * (c * x - s * y), 0, 1;
      jtj += jx * jx.transpose() + jy * jy.transpose();
      jtr += jx * rx + jy * ry;
    }
    const Eigen::Matrix<double, 5, 1> step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) return std::nullopt;
    p.s_x += step(0);
    p.s_y += step(1);
    p.theta_rad += step(2);
    p.t_x += step(3);
    p.t_y += step(4);
    if (step.norm() < 1e-12) break;
  }
  return sra_matrix(p);
}

// A minimal homography sample with three collinear points fixes no homography.
bool no_three_collinear(const Points& p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      for (std::size_t k = j + 1; k < p.size(); ++k) {
        const Eigen::Vector2d a = p[j] - p[i], c = p[k] - p[i];
        const double area2 = std::abs(a.x() * c.y() - a.y() * c.x());
        if (area2 < 1e-3 * std::max(1.0, a.norm() * c.norm())) return false;
      }
  return true;
}

// The DLT minimises an algebraic error, biased under perspective; a few
// Gauss-Newton steps on the transfer error sum |H t - b|^2 (8 parameters, h33 = 1) remove the bias.
Eigen::Matrix3d refine_homography_geometric(Eigen::Matrix3d h, const Points& t, const Points& b) {
  for (int it = 0; it < 10; ++it) {
    Eigen::Matrix<double, 8, 8> jtj = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> jtr = Eigen::Matrix<double, 8, 1>::Zero();
    double before = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double x = t[i].x(), y = t[i].y();
      const Eigen::Vector3d q = h * Eigen::Vector3d(x, y, 1);
      if (q.z() <= 1e-12) return h;
      const double u = q.x() / q.z(), v = q.y() / q.z(), w = q.z();
      const double rx = u - b[i].x(), ry = v - b[i].y();
      before += rx * rx + ry * ry;
      Eigen::Matrix<double, 8, 1> jx, jy;
      jx << x / w, y / w, 1 / w, 0, 0, 0, -u * x / w, -u * y / w;
      jy << 0, 0, 0, x / w, y / w, 1 / w, -v * x / w, -v * y / w;
      jtj += jx * jx.transpose() + jy * jy.transpose();
      jtr += jx * rx + jy * ry;
    }
    const Eigen::Matrix<double, 8, 1> step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) return h;
    Eigen::Matrix3d next = h;
    for (int k = 0; k < 8; ++k) next(k / 3, k % 3) += step(k);
    double after = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const Eigen::Vector3d q = next * Eigen::Vector3d(t[i].x(), t[i].y(), 1);
      after += (q.hnormalized() - b[i]).squaredNorm();
    }
    if (!(after < before)) return h;
    h = next;
    if (step.norm() < 1e-12) break;
  }
  return h;
}

std::optional<Eigen::Matrix3d> fit_homography(const Points& t, const Points& b) {
  if (t.size() == 4 && (!no_three_collinear(t) || !no_three_collinear(b))) return std::nullopt;
  const Eigen::Matrix3d nt = normaliser(t), nb = normaliser(b);
  const auto n = static_cast<Eigen::Index>(t.size());
  Eigen::MatrixXd a(2 * n, 9);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = nt * t[static_cast<std::size_t>(i)].homogeneous();
    const Eigen::Vector3d q = nb * b[static_cast<std::size_t>(i)].homogeneous();
    a.row(2 * i) << -p.x(), -p.y(), -1, 0, 0, 0, q.x() * p.x(), q.x() * p.y(), q.x();
    a.row(2 * i + 1) << 0, 0, 0, -p.x(), -p.y(), -1, q.y() * p.x(), q.y() * p.y(), q.y();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d hn;
  hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Eigen::Matrix3d m = nb.inverse() * hn * nt;
  if (std::abs(m(2, 2)) < 1e-12) return std::nullopt;
  m /= m(2, 2);
  if (t.size() > 4) m = refine_homography_geometric(m, t, b);
  return m;
}

}  // namespace

std::string_view to_string(ModelKind model) {
  switch (model) {
    case ModelKind::kTranslation: return "translation";
    case ModelKind::kSimilarity: return "similarity";
    case ModelKind::kSra: return "sra";
    case ModelKind::kAffine: return "affine";
    case ModelKind::kHomography: return "homography";
  }
  return "?";
}

ModelKind parse_model(std::string_view name) {
  for (ModelKind m : {ModelKind::kTranslation, ModelKind::kSimilarity, ModelKind::kSra, ModelKind::kAffine, ModelKind::kHomography})
    if (to_string(m) == name) return m;
  throw Error(ErrorCode::kInvalidInput, "unknown model '" + std::string(name) + "' (known: translation, similarity, sra, affine, homography)");
}

int minimal_sample_size(ModelKind model) {
  switch (model) {
    case ModelKind::kTranslation: return 1;
    case ModelKind::kSimilarity: return 2;
    case ModelKind::kSra: return 3;
    case ModelKind::kAffine: return 3;
    case ModelKind::kHomography: return 4;
  }
  return 4;
}

int degrees_of_freedom(ModelKind model) {
  switch (model) {
    case ModelKind::kTranslation: return 2;
    case ModelKind::kSimilarity: return 4;
    case ModelKind::kSra: return 5;
    case ModelKind::kAffine: return 6;
    case ModelKind::kHomography: return 8;
  }
  return 8;
}

std::optional<Eigen::Matrix3d> fit_model(ModelKind model, const Points& target, const Points& base) {
  if (target.size() != base.size() || static_cast<int>(target.size()) < minimal_sample_size(model)) return std::nullopt;
  const int rank = model == ModelKind::kTranslation ? 0 : (model == ModelKind::kSimilarity ? 1 : 2);
  if (!spread_enough(target, rank) || !spread_enough(base, rank)) return std::nullopt;
  std::optional<Eigen::Matrix3d> m;
  switch (model) {
    case ModelKind::kTranslation: {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      for (std::size_t i = 0; i < target.size(); ++i) d += base[i] - target[i];
      d /= static_cast<double>(target.size());
      Eigen::Matrix3d t = Eigen::Matrix3d::Identity();
      t.block<2, 1>(0, 2) = d;
      m = t;
      break;
    }
    case ModelKind::kSimilarity: m = fit_similarity(target, base); break;
    case ModelKind::kSra: m = fit_sra(target, base); break;
    case ModelKind::kAffine: m = fit_affine(target, base); break;
    case ModelKind::kHomography: m = fit_homography(target, base); break;
  }
  if (!m || !m->allFinite()) return std::nullopt;
  return m;
}

Eigen::Vector2d apply_transform(const Eigen::Matrix3d& T, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = T * p.homogeneous();
  return q.hnormalized();
}

SraParameters sra_parameters(const Eigen::Matrix3d& T) {
  const double a11 = T(0, 0), a12 = T(0, 1), a21 = T(1, 0), a22 = T(1, 1);
  // max over theta of (a11 c - a12 s)^2 + (a21 s + a22 c)^2
  //   = (P + Q)/2 + (P - Q)/2 cos 2theta + K sin 2theta
  const double pp = a11 * a11 + a22 * a22, qq = a12 * a12 + a21 * a21, k = a21 * a22 - a11 * a12;
  double theta = 0.5 * std::atan2(k, 0.5 * (pp - qq));
  SraParameters p;
  auto scales = [&](double th) {
    return std::pair{a11 * std::cos(th) - a12 * std::sin(th), a21 * std::sin(th) + a22 * std::cos(th)};
  };
  auto [sx, sy] = scales(theta);
  if (sx + sy < 0) {  // theta + pi gives the same S.R with positive scales
    theta += M_PI;
    std::tie(sx, sy) = scales(theta);
  }
  p.s_x = sx;
  p.s_y = sy;
  p.theta_rad = std::atan2(std::sin(theta), std::cos(theta));
  p.t_x = T(0, 2) / T(2, 2);
  p.t_y = T(1, 2) / T(2, 2);
  return p;
}

Eigen::Matrix3d sra_matrix(const SraParameters& p) {
  const double c = std::cos(p.theta_rad), s = std::sin(p.theta_rad);
  Eigen::Matrix3d m;
  m << p.s_x * c, -p.s_x * s, p.t_x, p.s_y * s, p.s_y * c, p.t_y, 0, 0, 1;
  return m;
}

}  // namespace mrnav::reg
