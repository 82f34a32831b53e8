#include "classify/ground_plane.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

double normalised(std::size_t i, std::size_t n) { return n > 1 ? 2.0 * static_cast<double>(i) / static_cast<double>(n - 1) - 1.0 : 0.0; }

std::vector<std::array<int, 3>> monomials(int order, const std::array<std::size_t, 3>& dims) {
  std::vector<std::array<int, 3>> out;
  for (int total = 0; total <= order; ++total) {
    for (int a = total; a >= 0; --a) {
      for (int b = total - a; b >= 0; --b) {
        const int c = total - a - b;
        if ((a > 0 && dims[0] < 2) || (b > 0 && dims[1] < 2) || (c > 0 && dims[2] < 2)) continue;
        out.push_back({a, b, c});
      }
    }
  }
  return out;
}

// Powers 0..2 of the three coordinates, then the terms.
void terms_at(const std::vector<std::array<int, 3>>& exps, const std::array<double, 3>& u, double* out) {
  for (std::size_t t = 0; t < exps.size(); ++t) {
    double v = 1.0;
    for (int a = 0; a < 3; ++a) {
      for (int p = 0; p < exps[t][a]; ++p) v *= u[a];
    }
    out[t] = v;
  }
}

}  // namespace

double GroundPlane::at(std::size_t i, std::size_t j, std::size_t k) const {
  std::vector<double> t(exponents.size());
  terms_at(exponents, {normalised(i, dims[0]), normalised(j, dims[1]), normalised(k, dims[2])}, t.data());
  double v = 0.0;
  for (std::size_t n = 0; n < t.size(); ++n) v += coefficients[n] * t[n];
  return v;
}

GroundPlane fit_ground_plane(const Volume<float>& image, int order, const Volume<std::uint8_t>* fit_mask) {
  if (order != 1 && order != 2) {
    throw Error(ErrorCode::kInvalidInput, "ground plane: order must be 1 or 2, got " + std::to_string(order));
  }
  const auto& d = image.dims();
  if (fit_mask && fit_mask->dims() != d) throw Error(ErrorCode::kInvalidInput, "ground plane: the mask's dims differ from the image's");
  GroundPlane plane;
  plane.order = order;
  plane.dims = d;
  plane.exponents = monomials(order, d);
  const std::size_t m = plane.exponents.size();
  // Normal equations accumulated in one pass (m <= 10 terms).
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(m));
  Eigen::VectorXd atb = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m));
  Eigen::VectorXd t(static_cast<Eigen::Index>(m));
  std::size_t n = 0;
  for (std::size_t k = 0; k < d[2]; ++k) {
    for (std::size_t j = 0; j < d[1]; ++j) {
      for (std::size_t i = 0; i < d[0]; ++i) {
        if (fit_mask && !(*fit_mask)(i, j, k)) continue;
        const double v = image(i, j, k);
        if (!std::isfinite(v)) throw Error(ErrorCode::kInvalidInput, "ground plane: a fitted voxel is not finite");
        terms_at(plane.exponents, {normalised(i, d[0]), normalised(j, d[1]), normalised(k, d[2])}, t.data());
        ata.selfadjointView<Eigen::Lower>().rankUpdate(t);
        atb += v * t;
        ++n;
      }
    }
  }
  if (n < m) {
    throw Error(ErrorCode::kInvalidInput, "ground plane: " + std::to_string(n) + " fitted voxels for " + std::to_string(m) + " terms");
  }
  const Eigen::MatrixXd full = ata.selfadjointView<Eigen::Lower>();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(full);
  if (qr.rank() < static_cast<Eigen::Index>(m)) {
    throw Error(ErrorCode::kInvalidInput, "ground plane: the fitted voxels do not determine an order-" + std::to_string(order) + " surface");
  }
  const Eigen::VectorXd c = qr.solve(atb);
  plane.coefficients.assign(c.data(), c.data() + m);
  plane.fitted_voxels = n;
  double ss = 0.0;
  for (std::size_t k = 0; k < d[2]; ++k)
    for (std::size_t j = 0; j < d[1]; ++j)
      for (std::size_t i = 0; i < d[0]; ++i) {
        if (fit_mask && !(*fit_mask)(i, j, k)) continue;
        const double r = image(i, j, k) - plane.at(i, j, k);
        ss += r * r;
      }
  plane.rms_residual = std::sqrt(ss / static_cast<double>(n));
  return plane;
}

Volume<float> subtract_ground_plane(const Volume<float>& image, const GroundPlane& plane) {
  if (image.dims() != plane.dims) throw Error(ErrorCode::kInvalidInput, "ground plane: the image's dims differ from the fitted grid");
  Volume<float> out(image.geometry());
  const auto& d = image.dims();
  for (std::size_t k = 0; k < d[2]; ++k)
    for (std::size_t j = 0; j < d[1]; ++j)
      for (std::size_t i = 0; i < d[0]; ++i) out(i, j, k) = static_cast<float>(image(i, j, k) - plane.at(i, j, k));
  return out;
}

}  // namespace mrnav::classify
