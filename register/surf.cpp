#include "register/surf.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

// Filter size L of layer i (0..3) in octave o (0-based): 9, 15, 21, 27; 15, 27, 39, 51; ...
int filter_size(int octave, int layer) { return 3 * ((1 << (octave + 1)) * (layer + 1) + 1); }

void require_u8(const cv::Mat& image) {
  if (image.empty() || image.type() != CV_8UC1) throw Error(ErrorCode::kInvalidInput, "surf: expects a non-empty 8-bit single-channel image");
}

IntegralImage unit_integral(const cv::Mat& image_u8) {
  cv::Mat f;
  image_u8.convertTo(f, CV_64F, 1.0 / 255.0);
  return IntegralImage(f);
}

class SurfDetector final : public Detector {
 public:
  explicit SurfDetector(const DetectorOptions& o) : o_(o) {}
  std::string_view name() const override { return "surf"; }
  Features detect(const cv::Mat& image) const override {
    FastHessianOptions f;
    f.max_features = o_.max_features;
    Features out = fast_hessian(image, f);
    out.erase(std::remove_if(out.begin(), out.end(), [&](const Feature& x) { return x.scale_px < o_.min_scale_px; }), out.end());
    return out;
  }

 private:
  DetectorOptions o_;
};

class SurfDescriptor final : public DescriptorExtractor {
 public:
  explicit SurfDescriptor(bool extended) : extended_(extended) {}
  std::string_view name() const override { return extended_ ? "surf128" : "surf64"; }
  DescriptorMatrix compute(const cv::Mat& image, Features& features) const override {
    require_u8(image);
    const IntegralImage ii = unit_integral(image);
    const int dims = extended_ ? 128 : 64;
    DescriptorMatrix out(static_cast<Eigen::Index>(features.size()), dims);
    Features kept;
    Eigen::Index row = 0;
    for (const Feature& f : features) {
      const double s = f.scale_px;
      const double co = std::cos(f.orientation_rad), si = std::sin(f.orientation_rad);
      const int haar = std::max(2, 2 * static_cast<int>(std::lround(s)));
      std::vector<double> d(static_cast<std::size_t>(dims), 0.0);
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
          double* sub = &d[static_cast<std::size_t>((j * 4 + i) * (extended_ ? 8 : 4))];
          for (int k = 0; k < 5; ++k)
            for (int l = 0; l < 5; ++l) {
              const double u = (i * 5 + k - 10 + 0.5) * s, v = (j * 5 + l - 10 + 0.5) * s;
              const double x = f.position_px.x() + co * u - si * v, y = f.position_px.y() + si * u + co * v;
              const double g = std::exp(-(u * u + v * v) / (2 * (3.3 * s) * (3.3 * s)));
              const int r = static_cast<int>(std::lround(y)), c = static_cast<int>(std::lround(x));
              const double hx = ii.haar_x(r, c, haar), hy = ii.haar_y(r, c, haar);
              const double rx = g * (co * hx + si * hy), ry = g * (-si * hx + co * hy);  // into the feature's frame
              if (!extended_) {
                sub[0] += rx;
                sub[1] += ry;
                sub[2] += std::abs(rx);
                sub[3] += std::abs(ry);
              } else {
                // SURF-128: sums of dx, |dx| split by the sign of dy, and of dy, |dy| by the sign of dx.
                const int a = ry < 0 ? 0 : 2, b = rx < 0 ? 4 : 6;
                sub[a] += rx;
                sub[a + 1] += std::abs(rx);
                sub[b] += ry;
                sub[b + 1] += std::abs(ry);
              }
            }
        }
      double n = 0;
      for (double x : d) n += x * x;
      if (n <= 0) continue;  // a flat region: no descriptor
      const double inv = 1.0 / std::sqrt(n);
      for (int c = 0; c < dims; ++c) out(row, c) = static_cast<float>(d[static_cast<std::size_t>(c)] * inv);
      kept.push_back(f);
      ++row;
    }
    out.conservativeResize(row, dims);
    features = std::move(kept);
    return out;
  }

 private:
  bool extended_;
};

}  // namespace

BoxHessian box_hessian(const IntegralImage& ii, int r, int c, int L) {
  const int b = (L - 1) / 2, l = L / 3;
  const double inv_area = 1.0 / (static_cast<double>(L) * L);
  BoxHessian h;
  // Dxx: three lobes of l columns (weights 1, -2, 1) over 2l - 1 rows; Dyy the same transposed.
  h.dxx = (ii.box(r - l + 1, c - b, 2 * l - 1, L) - 3.0 * ii.box(r - l + 1, c - l / 2, 2 * l - 1, l)) * inv_area;
  h.dyy = (ii.box(r - b, c - l + 1, L, 2 * l - 1) - 3.0 * ii.box(r - l / 2, c - l + 1, l, 2 * l - 1)) * inv_area;
  // Dxy: four l x l quadrants around the centre, +1 top-left and bottom-right (y down:
  // the sign of d2/dxdy), -1 top-right and bottom-left. The determinant needs only dxy^2.
  h.dxy = (ii.box(r - l, c - l, l, l) + ii.box(r + 1, c + 1, l, l) - ii.box(r - l, c + 1, l, l) - ii.box(r + 1, c - l, l, l)) * inv_area;
  return h;
}

double surf_orientation(const IntegralImage& ii, const Feature& f) {
  const double s = f.scale_px;
  const int haar = std::max(2, 2 * static_cast<int>(std::lround(2 * s)));  // side 4 s, even
  std::vector<double> ang, rx, ry;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j) {
      if (i * i + j * j >= 36) continue;
      const int r = static_cast<int>(std::lround(f.position_px.y() + j * s));
      const int c = static_cast<int>(std::lround(f.position_px.x() + i * s));
      const double g = std::exp(-(i * i + j * j) / (2.0 * 2.0 * 2.0));  // sigma 2 s, in units of s
      const double hx = g * ii.haar_x(r, c, haar), hy = g * ii.haar_y(r, c, haar);
      if (hx == 0 && hy == 0) continue;
      rx.push_back(hx);
      ry.push_back(hy);
      ang.push_back(std::atan2(hy, hx));
    }
  double best = -1, best_angle = 0;
  for (double start = -M_PI; start < M_PI; start += 0.15) {
    double sx = 0, sy = 0;
    for (std::size_t k = 0; k < ang.size(); ++k) {
      double d = ang[k] - start;
      while (d < 0) d += 2 * M_PI;
      if (d < M_PI / 3) {
        sx += rx[k];
        sy += ry[k];
      }
    }
    const double len = sx * sx + sy * sy;
    if (len > best) {
      best = len;
      best_angle = std::atan2(sy, sx);
    }
  }
  return best_angle;
}

Features fast_hessian(const cv::Mat& image, const FastHessianOptions& o) {
  require_u8(image);
  const IntegralImage ii = unit_integral(image);
  Features out;
  for (int oct = 0; oct < o.octaves; ++oct) {
    const int step = 1 << oct;
    const int rows = image.rows / step, cols = image.cols / step;
    const int border = (filter_size(oct, 3) - 1) / 2 / step + 1;
    if (rows <= 2 * border + 2 || cols <= 2 * border + 2) break;
    std::vector<cv::Mat> layers(4);
    for (int i = 0; i < 4; ++i) {
      layers[static_cast<std::size_t>(i)] = cv::Mat::zeros(rows, cols, CV_64F);
      const int L = filter_size(oct, i);
      for (int r = border; r < rows - border; ++r)
        for (int c = border; c < cols - border; ++c)
          layers[static_cast<std::size_t>(i)].at<double>(r, c) = box_hessian(ii, r * step, c * step, L).determinant();
    }
    for (int i = 1; i <= 2; ++i) {
      const cv::Mat& m = layers[static_cast<std::size_t>(i)];
      for (int r = border + 1; r < rows - border - 1; ++r)
        for (int c = border + 1; c < cols - border - 1; ++c) {
          const double v = m.at<double>(r, c);
          if (v < o.threshold) continue;
          bool is_max = true;
          for (int di = -1; di <= 1 && is_max; ++di)
            for (int dr = -1; dr <= 1 && is_max; ++dr)
              for (int dc = -1; dc <= 1; ++dc) {
                if (di == 0 && dr == 0 && dc == 0) continue;
                if (layers[static_cast<std::size_t>(i + di)].at<double>(r + dr, c + dc) >= v) {
                  is_max = false;
                  break;
                }
              }
          if (!is_max) continue;
          // Quadratic interpolation in (x, y, layer).
          auto R = [&](int di, int dr, int dc) { return layers[static_cast<std::size_t>(i + di)].at<double>(r + dr, c + dc); };
          const Eigen::Vector3d g((R(0, 0, 1) - R(0, 0, -1)) / 2, (R(0, 1, 0) - R(0, -1, 0)) / 2, (R(1, 0, 0) - R(-1, 0, 0)) / 2);
          Eigen::Matrix3d h;
          h(0, 0) = R(0, 0, 1) - 2 * v + R(0, 0, -1);
          h(1, 1) = R(0, 1, 0) - 2 * v + R(0, -1, 0);
          h(2, 2) = R(1, 0, 0) - 2 * v + R(-1, 0, 0);
          h(0, 1) = h(1, 0) = (R(0, 1, 1) - R(0, 1, -1) - R(0, -1, 1) + R(0, -1, -1)) / 4;
          h(0, 2) = h(2, 0) = (R(1, 0, 1) - R(1, 0, -1) - R(-1, 0, 1) + R(-1, 0, -1)) / 4;
          h(1, 2) = h(2, 1) = (R(1, 1, 0) - R(1, -1, 0) - R(-1, 1, 0) + R(-1, -1, 0)) / 4;
          const Eigen::Vector3d off = -h.fullPivLu().solve(g);
          if (!off.allFinite() || off.cwiseAbs().maxCoeff() >= 0.5) continue;
          const double L = filter_size(oct, i) + off.z() * (filter_size(oct, i + 1) - filter_size(oct, i));
          Feature f = Feature::circle((c + off.x()) * step, (r + off.y()) * step, 1.2 * L / 9.0, v);
          out.push_back(f);
        }
    }
  }
  if (static_cast<int>(out.size()) > o.max_features) {
    std::nth_element(out.begin(), out.begin() + o.max_features, out.end(), [](const Feature& a, const Feature& b) { return a.response > b.response; });
    out.resize(static_cast<std::size_t>(o.max_features));
  }
  for (auto& f : out) f.orientation_rad = surf_orientation(ii, f);
  return out;
}

std::unique_ptr<Detector> make_surf_detector(const DetectorOptions& options) { return std::make_unique<SurfDetector>(options); }
std::unique_ptr<DescriptorExtractor> make_surf_descriptor(bool extended) { return std::make_unique<SurfDescriptor>(extended); }

}  // namespace mrnav::reg
