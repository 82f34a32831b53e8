#include "register/transfer_error.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "register/transform_model.hpp"

namespace mrnav::reg {
namespace {

bool inside(const Eigen::Vector2d& p, ImageSize s) { return p.x() >= 0 && p.y() >= 0 && p.x() <= s.width - 1 && p.y() <= s.height - 1; }

// mean squared |T_true(x) - T_est(x)| over x in `from` with T_true(x) inside `to`.
double mean_sq(const Eigen::Matrix3d& est, const Eigen::Matrix3d& truth, ImageSize from, ImageSize to, int step, bool& any) {
  double sum = 0;
  long n = 0;
  for (int y = 0; y < from.height; y += step)
    for (int x = 0; x < from.width; x += step) {
      const Eigen::Vector2d p(x, y);
      const Eigen::Vector2d q = apply_transform(truth, p);
      if (!inside(q, to)) continue;
      sum += (q - apply_transform(est, p)).squaredNorm();
      ++n;
    }
  any = n > 0;
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

}  // namespace

double rms_transfer_error(const Eigen::Matrix3d& est, const Eigen::Matrix3d& truth, ImageSize base, ImageSize target, int step) {
  bool fwd = false, bwd = false;
  const double d1 = mean_sq(est, truth, target, base, step, fwd);
  const double d2 = mean_sq(est.inverse(), truth.inverse(), base, target, step, bwd);
  if (!fwd || !bwd) return std::numeric_limits<double>::infinity();
  return std::sqrt(0.5 * (d1 + d2));
}

}  // namespace mrnav::reg
