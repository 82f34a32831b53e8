#include "sim/band_limited_grid.hpp"

#include <algorithm>
#include <cmath>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/fft.hpp"

namespace mrnav::sim {
namespace {

constexpr int kTable = 4096;  // kernel samples over half its width (linear interpolation: < 1e-6 of the peak)

}  // namespace

BandLimitedGrid::BandLimitedGrid(const mri::Encoding& enc, const GridOptions& opt) : enc_(enc), opt_(opt) {
  if (!(opt.oversampling >= 1.25) || opt.kernel_width < 2 || opt.kernel_width > 12)
    throw Error(ErrorCode::kInvalidInput, "band-limited grid: oversampling >= 1.25 and kernel width 2..12");
  // A 2D encoding of one phase line is a 1D readout (the projections): no kernel along its unused axes.
  dims_ = enc.is_3d() ? 3 : enc.matrix[1] == 1 ? 1 : 2;
  for (int a = 0; a < dims_; ++a) {
    n_[a] = enc.matrix[a];
    if (n_[a] < 2) throw Error(ErrorCode::kInvalidInput, "band-limited grid: at least 2 samples per encoded axis");
    m_[a] = static_cast<std::size_t>(std::ceil(opt.oversampling * static_cast<double>(n_[a]) / 2.0)) * 2;
    m_[a] = std::max(m_[a], n_[a] + static_cast<std::size_t>(opt.kernel_width));
  }
  const double w = opt.kernel_width, s = opt.oversampling;
  // Beatty et al., IEEE TMI 2005: the Kaiser-Bessel shape that best suppresses aliasing for (W, sigma).
  beta_ = kPi * std::sqrt(std::max(0.0, w * w / (s * s) * (s - 0.5) * (s - 0.5) - 0.8));
  table_.resize(kTable + 2);
  for (int i = 0; i <= kTable + 1; ++i) {
    const double x = std::min(1.0, static_cast<double>(i) / kTable);
    table_[i] = std::cyl_bessel_i(0.0, beta_ * std::sqrt(std::max(0.0, 1.0 - x * x)));
  }
  // Kernel transform Phi(xi) = integral phi(t) exp(-i 2 pi xi t) dt by Simpson's rule (phi is even).
  for (int a = dims_; a < 3; ++a) deapod_[a].assign(1, 1.0);
  for (int a = 0; a < dims_; ++a) {
    deapod_[a].resize(n_[a]);
    const long h = static_cast<long>(n_[a] / 2);
    for (std::size_t n = 0; n < n_[a]; ++n) {
      const double xi = static_cast<double>(static_cast<long>(n) - h) / static_cast<double>(m_[a]);
      const int steps = 2000;
      double sum = 0.0;
      for (int i = 0; i <= steps; ++i) {
        const double t = -w / 2 + w * i / steps;
        const double f = kernel(t) * std::cos(2.0 * kPi * xi * t);
        sum += f * (i == 0 || i == steps ? 1 : (i % 2 ? 4 : 2));
      }
      deapod_[a][n] = 1.0 / (sum * w / steps / 3.0);
    }
  }
  // Rows (and in 3D planes) one longer than the grid: FFTW's strided passes then stay out of cache conflicts.
  pitch_ = fft::padded_pitch(m_[0]);
  plane_rows_ = dims_ == 3 ? fft::padded_pitch(m_[1]) : m_[1];
  grid_.assign(pitch_ * plane_rows_ * m_[2], 0.0);
  touched_.assign(plane_rows_ * m_[2], 0);
}

double BandLimitedGrid::kernel(double t) const {
  const double x = std::abs(t) * 2.0 / opt_.kernel_width * kTable;
  if (x >= kTable) return 0.0;
  const int i = static_cast<int>(x);
  const double f = x - i;
  return table_[i] + f * (table_[i + 1] - table_[i]);
}

void BandLimitedGrid::deposit(const Eigen::Vector3d& u_m, std::complex<double> value) {
  const int w = opt_.kernel_width;
  // Per axis the W grid indices the kernel covers, wrapped once (W < m: at most one wrap inside them).
  std::size_t index[3][13];
  double weight[3][13];
  int count[3] = {1, 1, 1};
  index[1][0] = index[2][0] = 0;
  weight[1][0] = weight[2][0] = 1.0;
  for (int a = 0; a < dims_; ++a) {
    const long m = static_cast<long>(m_[a]);
    const double t = u_m[a] / enc_.fov_m[a] * static_cast<double>(m);  // grid points from the centre (index 0)
    const long first = static_cast<long>(std::ceil(t - w / 2.0));
    long i0 = first % m;
    if (i0 < 0) i0 += m;
    count[a] = w;
    for (int i = 0; i < w; ++i) {
      weight[a][i] = kernel(static_cast<double>(first + i) - t);
      const long g = i0 + i;
      index[a][i] = static_cast<std::size_t>(g < m ? g : g - m);
    }
  }
  for (int k = 0; k < count[2]; ++k) {
    for (int j = 0; j < count[1]; ++j) {
      const std::size_t row = index[1][j] + plane_rows_ * index[2][k];
      touched_[row] = 1;
      std::complex<double>* line = grid_.data() + pitch_ * row;
      const std::complex<double> vjk = value * (weight[2][k] * weight[1][j]);
      for (int i = 0; i < count[0]; ++i) line[index[0][i]] += vjk * weight[0][i];
    }
  }
}

void BandLimitedGrid::clear() {
  for (std::size_t row = 0; row < touched_.size(); ++row)
    if (touched_[row]) {
      std::fill_n(grid_.begin() + static_cast<std::ptrdiff_t>(pitch_ * row), m_[0], std::complex<double>(0.0));
      touched_[row] = 0;
    }
}

void BandLimitedGrid::absorb(BandLimitedGrid& other) {
  if (other.m_ != m_) throw Error(ErrorCode::kInvalidInput, "band-limited grid: absorbing a grid of another size");
  for (std::size_t row = 0; row < touched_.size(); ++row)
    if (other.touched_[row]) {
      touched_[row] = 1;
      for (std::size_t i = pitch_ * row; i < pitch_ * row + m_[0]; ++i) grid_[i] += other.grid_[i];
    }
  other.clear();
}

std::vector<std::complex<double>> BandLimitedGrid::take_kspace() {
  fft::transform_pitched(grid_.data(), m_, pitch_, plane_rows_, fft::Direction::kForward);
  std::vector<std::complex<double>> k(n_[0] * n_[1] * n_[2]);
  auto index = [&](std::size_t n, int a) {  // grid index of frequency n - floor(N/2)
    const long f = static_cast<long>(n) - static_cast<long>(n_[a] / 2);
    const long mm = static_cast<long>(m_[a]);
    return static_cast<std::size_t>((f % mm + mm) % mm);
  };
  for (std::size_t c = 0; c < n_[2]; ++c) {
    const std::size_t gc = dims_ == 3 ? index(c, 2) : 0;
    const double dc = dims_ == 3 ? deapod_[2][c] : 1.0;
    for (std::size_t b = 0; b < n_[1]; ++b) {
      const std::size_t gb = index(b, 1);
      const double dbc = dc * deapod_[1][b];
      for (std::size_t a = 0; a < n_[0]; ++a)
        k[a + n_[0] * (b + n_[1] * c)] = grid_[index(a, 0) + pitch_ * (gb + plane_rows_ * gc)] * (dbc * deapod_[0][a]);
    }
  }
  std::fill(grid_.begin(), grid_.end(), std::complex<double>(0.0));
  std::fill(touched_.begin(), touched_.end(), 0);
  return k;
}

mri::Image BandLimitedGrid::image(const std::vector<std::complex<double>>& kspace) const {
  if (kspace.size() != n_[0] * n_[1] * n_[2])
    throw Error(ErrorCode::kInvalidInput, "band-limited grid: k-space of the wrong size");
  // image(p) = (1/N) sum_n S_n exp(+i 2 pi (n - h)(p - h) / N) per axis, h = floor(N/2)
  // = exp(-i 2 pi h (p - h) / N) * IDFT[S_n exp(-i 2 pi n h / N)] (the reconstruction's conventions).
  std::vector<std::complex<double>> g = kspace;
  std::array<std::vector<std::complex<double>>, 3> pre, post;
  for (int a = 0; a < 3; ++a) {
    pre[a].assign(n_[a], 1.0);
    post[a].assign(n_[a], 1.0);
    if (a >= dims_) continue;
    const double h = static_cast<double>(n_[a] / 2), nn = static_cast<double>(n_[a]);
    for (std::size_t i = 0; i < n_[a]; ++i) {
      pre[a][i] = std::polar(1.0, -2.0 * kPi * std::fmod(static_cast<double>(i) * h, nn) / nn);
      post[a][i] = std::polar(1.0, -2.0 * kPi * h * (static_cast<double>(i) - h) / nn);
    }
  }
  for (std::size_t c = 0; c < n_[2]; ++c)
    for (std::size_t b = 0; b < n_[1]; ++b)
      for (std::size_t a = 0; a < n_[0]; ++a) g[a + n_[0] * (b + n_[1] * c)] *= pre[0][a] * pre[1][b] * pre[2][c];
  fft::transform(g, n_, fft::Direction::kBackward);
  const double norm = 1.0 / static_cast<double>(n_[0] * n_[1] * n_[2]);
  const mri::PlaneAxes ax = mri::plane_axes(enc_.plane);
  const Eigen::Vector3d axis[3] = {ax.read, ax.phase, ax.slice};
  VolumeGeometry geo;
  geo.dims = n_;
  Eigen::Matrix3d dir;
  dir << ax.read, ax.phase, ax.slice;
  geo.direction = dir;
  for (int a = 0; a < 3; ++a)
    geo.spacing_m[a] = a < dims_ || a == 1 ? enc_.fov_m[a] / static_cast<double>(n_[a]) : enc_.slice_thickness_m;
  geo.origin_m = enc_.center_m;
  for (int a = 0; a < dims_; ++a) geo.origin_m -= static_cast<double>(n_[a] / 2) * geo.spacing_m[a] * axis[a];
  mri::Image image;
  image.complex = Volume<std::complex<float>>(geo);
  for (std::size_t c = 0; c < n_[2]; ++c)
    for (std::size_t b = 0; b < n_[1]; ++b)
      for (std::size_t a = 0; a < n_[0]; ++a) {
        const std::size_t i = a + n_[0] * (b + n_[1] * c);
        image.complex.voxels()[i] = std::complex<float>(g[i] * post[0][a] * post[1][b] * post[2][c] * norm);
      }
  return image;
}

}  // namespace mrnav::sim
