#include "mri/cartesian_recon.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <string>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/fft.hpp"

namespace mrnav::mri {
namespace {

std::vector<Eigen::Vector3d> k_positions(const KSpaceTrajectory& t) {
  std::vector<Eigen::Vector3d> k;
  k.reserve(t.samples.size());
  for (const KSpaceSample& s : t.samples) k.push_back(s.k_per_m);
  return k;
}

// Smallest gap between distinct values (tolerance relative to the range); 0 if only one value.
double smallest_gap(std::vector<double> v) {
  if (v.size() < 2) return 0.0;
  std::sort(v.begin(), v.end());
  const double range = v.back() - v.front();
  if (range <= 0.0) return 0.0;
  double gap = range;
  for (std::size_t i = 1; i < v.size(); ++i) {
    const double d = v[i] - v[i - 1];
    if (d > 1e-6 * range) gap = std::min(gap, d);
  }
  return gap;
}

std::vector<double> fov_definition(const Sequence& seq) {
  auto it = seq.definitions.find("FOV");
  std::vector<double> fov;
  if (it == seq.definitions.end()) return fov;
  std::istringstream ss(it->second);
  double v;
  while (ss >> v) fov.push_back(v);
  if (fov.size() != 3) fov.clear();
  return fov;
}

}  // namespace

double magnitude_nrmse(const Image& a, const Image& ref) {
  if (a.complex.voxels().size() != ref.complex.voxels().size())
    throw Error(ErrorCode::kInvalidInput, "magnitude NRMSE: images of different sizes");
  double e = 0.0, r = 0.0;
  for (std::size_t i = 0; i < ref.complex.voxels().size(); ++i) {
    const double m = std::abs(ref.complex.voxels()[i]);
    e += std::pow(std::abs(a.complex.voxels()[i]) - m, 2);
    r += m * m;
  }
  return std::sqrt(e / r);
}

Volume<float> Image::magnitude() const {
  Volume<float> out(complex.geometry());
  for (std::size_t i = 0; i < out.voxels().size(); ++i) out.voxels()[i] = std::abs(complex.voxels()[i]);
  return out;
}

Volume<float> Image::phase_rad() const {
  Volume<float> out(complex.geometry());
  for (std::size_t i = 0; i < out.voxels().size(); ++i) out.voxels()[i] = std::arg(complex.voxels()[i]);
  return out;
}

Encoding infer_encoding(const Sequence& seq, const KSpaceTrajectory& trajectory) {
  const std::vector<Eigen::Vector3d> k = k_positions(trajectory);
  if (k.empty()) throw Error(ErrorCode::kInvalidInput, "sequence: no ADC samples to reconstruct");
  // Readout axis: where k moves within readouts; phase axes: where readout centres differ.
  Eigen::Vector3d within = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> centres;
  std::size_t pos = 0, samples_per_readout = 0;
  for (const Block& b : seq.blocks) {
    if (!b.adc) continue;
    const std::size_t n = b.adc->num_samples;
    samples_per_readout = std::max(samples_per_readout, n);
    within += (k[pos + n - 1] - k[pos]).cwiseAbs();
    centres.push_back(k[pos + n / 2]);
    pos += n;
  }
  int read = 0;
  within.maxCoeff(&read);
  Eigen::Vector3d spread = Eigen::Vector3d::Zero();
  std::vector<double> along[3];
  for (const auto& c : centres)
    for (int a = 0; a < 3; ++a) along[a].push_back(c[a]);
  for (int a = 0; a < 3; ++a)
    if (a != read && !along[a].empty())
      spread[a] = *std::max_element(along[a].begin(), along[a].end()) - *std::min_element(along[a].begin(), along[a].end());
  spread[read] = -1.0;
  int phase = 0;
  spread.maxCoeff(&phase);
  const int third = 3 - read - phase;
  // A spread under 1 cycle/m resolves nothing inside a scanner (a FOV over 1 m): it is the
  // rounding of a file's gradient shapes (pypulseq's write_tse.seq: 1e-3 /m), not partitions.
  constexpr double kMinEncodedSpread_per_m = 1.0;
  const bool partitions = spread[third] > kMinEncodedSpread_per_m;
  const int lo = std::min(read, phase), hi = std::max(read, phase);
  Encoding e;
  e.plane = (lo == 0 && hi == 1) ? Plane::kAxial : (lo == 0 && hi == 2) ? Plane::kCoronal : Plane::kSagittal;
  const PlaneAxes axes = plane_axes(e.plane);
  const std::vector<double> fov_def = fov_definition(seq);
  const Eigen::Vector3d axis[3] = {axes.read, axes.phase, axes.slice};
  for (int i = 0; i < 3; ++i) {
    int a = 0;
    axis[i].cwiseAbs().maxCoeff(&a);
    if (i == 2 && !partitions) {
      e.matrix[2] = 1;
      e.fov_m[2] = fov_def.empty() ? 0.005 : fov_def[a];
      e.slice_thickness_m = e.fov_m[2];
      continue;
    }
    double dk = 0.0, extent = 0.0;
    if (a == read) {
      dk = within[read] / static_cast<double>(centres.size()) / static_cast<double>(samples_per_readout - 1);
      extent = dk * static_cast<double>(samples_per_readout - 1);
    } else {
      dk = smallest_gap(along[a]);
      extent = *std::max_element(along[a].begin(), along[a].end()) - *std::min_element(along[a].begin(), along[a].end());
    }
    if (dk <= 0.0) throw Error(ErrorCode::kInvalidInput, "sequence: no k-space encoding along one image axis");
    e.fov_m[i] = 1.0 / dk;
    e.matrix[i] = static_cast<std::size_t>(std::llround(extent / dk)) + 1;
    if (i == 2) e.slice_thickness_m = e.fov_m[2] / static_cast<double>(e.matrix[2]);
  }
  return e;
}

Image reconstruct_cartesian(const RawData& raw, const KSpaceTrajectory& trajectory, const Encoding& enc,
                            const ReconOptions& options) {
  const std::vector<Eigen::Vector3d> k = k_positions(trajectory);
  const std::vector<std::complex<double>> s = raw.flattened();
  if (s.size() != k.size())
    throw Error(ErrorCode::kInvalidInput, "reconstruction: " + std::to_string(s.size()) + " samples but " +
                                              std::to_string(k.size()) + " k-space positions");
  if (s.empty()) throw Error(ErrorCode::kInvalidInput, "reconstruction: no samples");
  const PlaneAxes ax = plane_axes(enc.plane);
  const Eigen::Vector3d axis[3] = {ax.read, ax.phase, ax.slice};
  const int encoded = enc.is_3d() ? 3 : 2;
  std::array<double, 3> kmin{0, 0, 0};
  std::array<std::size_t, 3> n_acq{1, 1, 1}, n{1, 1, 1};
  std::vector<std::array<long, 3>> index(s.size(), {0, 0, 0});
  for (int a = 0; a < encoded; ++a) {
    double lo = 1e300;
    for (const auto& kk : k) lo = std::min(lo, kk.dot(axis[a]) * enc.fov_m[a]);
    long max_index = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double u = k[i].dot(axis[a]) * enc.fov_m[a] - lo;
      const long r = std::lround(u);
      if (std::abs(u - static_cast<double>(r)) > 0.05)
        throw Error(ErrorCode::kInvalidInput, "reconstruction: sample " + std::to_string(i) +
                                                  " is off the Cartesian grid of the given FOV (non-Cartesian sequence?)");
      index[i][a] = r;
      max_index = std::max(max_index, r);
    }
    n_acq[a] = static_cast<std::size_t>(max_index) + 1;
    n[a] = std::max({n_acq[a], enc.matrix[a], options.matrix[a]});
    const std::size_t offset = (n[a] - n_acq[a]) / 2;  // zero-filling: acquired lines centred
    for (auto& idx : index) idx[a] += static_cast<long>(offset);
    kmin[a] = (lo - static_cast<double>(offset)) / enc.fov_m[a];
  }
  // Grid the samples (duplicates averaged), demodulated to the FOV centre, and modulated so that
  // voxel p lands at (p - floor(N/2)) FOV/N.
  std::vector<std::complex<double>> grid(n[0] * n[1] * n[2], 0.0);
  std::vector<int> hits(grid.size(), 0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::size_t lin = index[i][0] + n[0] * (index[i][1] + n[1] * index[i][2]);
    const double shift = 2.0 * kPi * k[i].dot(enc.center_m);
    grid[lin] += s[i] * std::polar(1.0, shift);
    hits[lin] += 1;
  }
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (hits[i] > 1) grid[i] /= hits[i];
    const std::size_t q[3] = {i % n[0], (i / n[0]) % n[1], i / (n[0] * n[1])};
    double turn = 0.0;  // exp(-i 2 pi q h / N), h = floor(N/2): (-1)^q for even N
    for (int a = 0; a < 3; ++a) turn += static_cast<double>(q[a] * (n[a] / 2) % n[a]) / static_cast<double>(n[a]);
    grid[i] *= std::polar(1.0, -2.0 * kPi * turn);
  }
  fft::transform(grid, n, fft::Direction::kBackward);
  const double norm = 1.0 / static_cast<double>(n_acq[0] * n_acq[1] * n_acq[2]);
  VolumeGeometry g;
  g.dims = n;
  Eigen::Matrix3d dir;
  dir << ax.read, ax.phase, ax.slice;
  g.direction = dir;
  for (int a = 0; a < 3; ++a) g.spacing_m[a] = a < encoded ? enc.fov_m[a] / static_cast<double>(n[a]) : enc.slice_thickness_m;
  g.origin_m = enc.center_m;
  for (int a = 0; a < encoded; ++a) g.origin_m -= static_cast<double>(n[a] / 2) * g.spacing_m[a] * axis[a];
  Image image;
  image.complex = Volume<std::complex<float>>(g);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const std::size_t p[3] = {i % n[0], (i / n[0]) % n[1], i / (n[0] * n[1])};
    double phase = 0.0;  // exp(i 2 pi kmin . x): the absolute phase of the voxel
    for (int a = 0; a < encoded; ++a)
      phase += 2.0 * kPi * kmin[a] * (static_cast<double>(p[a]) - static_cast<double>(n[a] / 2)) * g.spacing_m[a];
    image.complex.voxels()[i] = std::complex<float>(grid[i] * norm * std::polar(1.0, phase));
  }
  return image;
}

}  // namespace mrnav::mri
