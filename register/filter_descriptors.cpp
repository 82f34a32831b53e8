// Filter-bank descriptors evaluated at the region's centre (thesis 5.1.4):
// steerable Gaussian derivatives (Freeman & Adelson 1991) and complex filters
// (Schaffalitzky & Zisserman 2002, eq. 5.7).
#include <complex>
#include <vector>

#include "register/region_descriptors.hpp"

namespace mrnav::reg {
namespace {

// The filters' Gaussian: one feature scale, i.e. the patch's half-size / 5.
constexpr double kFilterSigma = (kPatchSize - 1) / 2.0 / kPatchRadiusInScales;

double offset(int i) { return (i - (kPatchSize - 1) / 2.0) / kFilterSigma; }  // in units of sigma

// n-th derivative of the 1-D Gaussian times sigma^n (scale normalised): (-1)^n He_n(x) g(x).
std::vector<double> gaussian_derivative(int n) {
  std::vector<double> k(kPatchSize);
  for (int i = 0; i < kPatchSize; ++i) {
    const double x = offset(i);
    double he = 0;
    switch (n) {
      case 0: he = 1; break;
      case 1: he = x; break;
      case 2: he = x * x - 1; break;
      case 3: he = x * x * x - 3 * x; break;
      default: he = x * x * x * x - 6 * x * x + 3; break;
    }
    k[static_cast<std::size_t>(i)] = (n % 2 ? -1.0 : 1.0) * he * std::exp(-0.5 * x * x);
  }
  return k;
}

class SteerableFilters final : public DescriptorExtractor {
 public:
  std::string_view name() const override { return "steerable"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    std::vector<std::vector<double>> g;
    for (int n = 0; n <= 4; ++n) g.push_back(gaussian_derivative(n));
    // Sampling the patch along the dominant orientation steers every derivative to it.
    return describe_patches(image, features, 14, true, [&](const cv::Mat& patch, auto& row) {
      int c = 0;
      for (int order = 1; order <= 4; ++order)
        for (int ny = 0; ny <= order; ++ny) {
          const int nx = order - ny;
          double s = 0;
          for (int v = 0; v < kPatchSize; ++v) {
            double line = 0;
            for (int u = 0; u < kPatchSize; ++u) line += patch.at<float>(v, u) * g[static_cast<std::size_t>(nx)][static_cast<std::size_t>(u)];
            s += line * g[static_cast<std::size_t>(ny)][static_cast<std::size_t>(v)];
          }
          row(c++) = static_cast<float>(s);
        }
      return unit_normalise(row);
    });
  }
};

class ComplexFilters final : public DescriptorExtractor {
 public:
  ComplexFilters() {
    for (int m = 0; m <= 6; ++m)
      for (int n = 0; n <= m && m + n <= 6; ++n) {
        cv::Mat re(kPatchSize, kPatchSize, CV_32F), im(kPatchSize, kPatchSize, CV_32F);
        for (int v = 0; v < kPatchSize; ++v)
          for (int u = 0; u < kPatchSize; ++u) {
            const std::complex<double> z(offset(u), offset(v));
            const std::complex<double> k = std::pow(z, m) * std::pow(std::conj(z), n) * std::exp(-0.5 * std::norm(z));
            re.at<float>(v, u) = static_cast<float>(k.real());
            im.at<float>(v, u) = static_cast<float>(k.imag());
          }
        kernels_.push_back({re, im});
      }
  }
  std::string_view name() const override { return "complex"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    // Rotating the region multiplies K_mn's response by e^{i (m - n) theta}: the magnitude is invariant.
    return describe_patches(image, features, static_cast<int>(kernels_.size()), false, [&](const cv::Mat& patch, auto& row) {
      for (std::size_t k = 0; k < kernels_.size(); ++k)
        row(static_cast<Eigen::Index>(k)) = static_cast<float>(std::hypot(patch.dot(kernels_[k].first), patch.dot(kernels_[k].second)));
      return unit_normalise(row);
    });
  }

 private:
  std::vector<std::pair<cv::Mat, cv::Mat>> kernels_;  // 16: m + n <= 6, m >= n
};

}  // namespace

std::unique_ptr<DescriptorExtractor> make_steerable_descriptor() { return std::make_unique<SteerableFilters>(); }
std::unique_ptr<DescriptorExtractor> make_complex_filter_descriptor() { return std::make_unique<ComplexFilters>(); }

}  // namespace mrnav::reg
