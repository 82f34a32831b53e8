#include "register/levelling.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

void basis(double x, double y, double* out) {
  const double xs[3] = {1.0, x, x * x};
  const double ys[3] = {1.0, y, y * y};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j] = xs[i] * ys[j];
}

double norm_coord(int index, int size) { return size > 1 ? 2.0 * index / (size - 1) - 1.0 : 0.0; }

void require_f32(const cv::Mat& m, const char* where) {
  if (m.type() != CV_32F || m.empty()) throw Error(ErrorCode::kInvalidInput, std::string(where) + ": expects a non-empty CV_32F height map");
}

}  // namespace

double GroundPolynomial::operator()(double x, double y) const {
  double b[9];
  basis(x, y, b);
  double v = 0.0;
  for (int k = 0; k < 9; ++k) v += alpha[static_cast<std::size_t>(k)] * b[k];
  return v;
}

GroundPolynomial fit_ground_polynomial(const cv::Mat& height, const GroundFitOptions& options) {
  require_f32(height, "fit_ground_polynomial");
  const long long total = static_cast<long long>(height.rows) * height.cols;
  const int step = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(total) / options.max_samples))));
  struct Sample {
    double b[9];
    double z;
  };
  std::vector<Sample> samples;
  for (int r = 0; r < height.rows; r += step)
    for (int c = 0; c < height.cols; c += step) {
      const float z = height.at<float>(r, c);
      if (!std::isfinite(z)) continue;
      Sample s;
      basis(norm_coord(c, height.cols), norm_coord(r, height.rows), s.b);
      s.z = z;
      samples.push_back(s);
    }
  if (samples.size() < 9) throw Error(ErrorCode::kInvalidInput, "fit_ground_polynomial: fewer than 9 finite height values");

  GroundPolynomial fit;
  std::vector<char> ground(samples.size(), 1);
  for (int it = 0; it < options.max_iterations; ++it) {
    Eigen::Matrix<double, 9, 9> ata = Eigen::Matrix<double, 9, 9>::Zero();
    Eigen::Matrix<double, 9, 1> atb = Eigen::Matrix<double, 9, 1>::Zero();
    std::size_t used = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (!ground[k]) continue;
      const Eigen::Map<const Eigen::Matrix<double, 9, 1>> b(samples[k].b);
      ata.noalias() += b * b.transpose();
      atb.noalias() += b * samples[k].z;
      ++used;
    }
    if (used < 9) break;
    const Eigen::Matrix<double, 9, 1> a = ata.ldlt().solve(atb);
    for (int k = 0; k < 9; ++k) fit.alpha[static_cast<std::size_t>(k)] = a[k];
    fit.iterations = it + 1;
    fit.ground_fraction = static_cast<double>(used) / static_cast<double>(samples.size());

    std::vector<double> residual(samples.size());
    std::vector<double> ground_residual;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const Eigen::Map<const Eigen::Matrix<double, 9, 1>> b(samples[k].b);
      residual[k] = samples[k].z - a.dot(b);
      if (ground[k]) ground_residual.push_back(residual[k]);
    }
    const double med = median_of(ground_residual);
    for (auto& r : ground_residual) r = std::abs(r - med);
    const double sigma = 1.4826 * median_of(ground_residual);
    if (sigma <= 0.0) break;  // an exact fit on the ground: nothing left to exclude
    bool changed = false;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const char g = std::abs(residual[k] - med) <= options.inlier_sigmas * sigma ? 1 : 0;
      changed = changed || g != ground[k];
      ground[k] = g;
    }
    if (!changed) break;
  }
  return fit;
}

cv::Mat subtract_ground(const cv::Mat& height, const GroundPolynomial& ground) {
  require_f32(height, "subtract_ground");
  cv::Mat out(height.size(), CV_32F);
  for (int r = 0; r < height.rows; ++r) {
    const double y = norm_coord(r, height.rows);
    const float* in = height.ptr<float>(r);
    float* o = out.ptr<float>(r);
    for (int c = 0; c < height.cols; ++c) o[c] = static_cast<float>(in[c] - ground(norm_coord(c, height.cols), y));
  }
  return out;
}

cv::Mat align_row_medians(const cv::Mat& height) {
  require_f32(height, "align_row_medians");
  std::vector<double> medians(static_cast<std::size_t>(height.rows));
  for (int r = 0; r < height.rows; ++r) {
    const float* p = height.ptr<float>(r);
    std::vector<double> row;
    row.reserve(static_cast<std::size_t>(height.cols));
    for (int c = 0; c < height.cols; ++c)
      if (std::isfinite(p[c])) row.push_back(p[c]);
    medians[static_cast<std::size_t>(r)] = median_of(row);
  }
  const double level = median_of(medians);
  cv::Mat out(height.size(), CV_32F);
  for (int r = 0; r < height.rows; ++r) {
    const float shift = static_cast<float>(medians[static_cast<std::size_t>(r)] - level);
    const float* p = height.ptr<float>(r);
    float* o = out.ptr<float>(r);
    for (int c = 0; c < height.cols; ++c) o[c] = p[c] - shift;
  }
  return out;
}

}  // namespace mrnav::reg
