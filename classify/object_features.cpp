#include "classify/object_features.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "classify/axial_width.hpp"
#include "classify/contour.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace mrnav::classify {
namespace {

using Lattice = std::array<int, 3>;

// Lattice directions, one of each +-pair: 13 in 3D, 4 in the plane.
std::vector<Lattice> crofton_directions(bool planar) {
  std::vector<Lattice> out;
  for (int dk = planar ? 0 : -1; dk <= (planar ? 0 : 1); ++dk) {
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        // keep the first nonzero component positive (in k, j, i order): one of each pair
        const int first = dk != 0 ? dk : dj != 0 ? dj : di;
        if (first > 0) out.push_back({di, dj, dk});
      }
    }
  }
  return out;
}

Eigen::Vector3d physical(const Lattice& v, const Eigen::Vector3d& spacing_m) {
  return {v[0] * spacing_m[0], v[1] * spacing_m[1], v[2] * spacing_m[2]};
}

// w_d: the share of directions (uniform on the sphere, or on the circle in 2D)
// nearer to +-d than to any other lattice direction. Deterministic sampling:
// a Fibonacci sphere or evenly spaced angles.
std::vector<double> crofton_weights(const std::vector<Lattice>& dirs, const Eigen::Vector3d& spacing_m, bool planar) {
  std::vector<Eigen::Vector3d> unit;
  for (const auto& v : dirs) unit.push_back(physical(v, spacing_m).normalized());
  std::vector<double> w(dirs.size(), 0.0);
  const int samples = planar ? 7200 : 20000;
  for (int s = 0; s < samples; ++s) {
    Eigen::Vector3d u;
    if (planar) {
      const double a = std::numbers::pi * (s + 0.5) / samples;
      u = {std::cos(a), std::sin(a), 0.0};
    } else {
      const double z = 1.0 - (2.0 * s + 1.0) / samples;
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = s * std::numbers::pi * (3.0 - std::sqrt(5.0));
      u = {r * std::cos(phi), r * std::sin(phi), z};
    }
    std::size_t best = 0;
    double best_dot = -1.0;
    for (std::size_t d = 0; d < unit.size(); ++d) {
      const double dot = std::abs(unit[d].dot(u));
      if (dot > best_dot) {
        best_dot = dot;
        best = d;
      }
    }
    w[best] += 1.0 / samples;
  }
  return w;
}

// One pass of shifted power sums (mean, central moments), one for the histogram.
IntensityStatistics intensity_statistics(const Component& component, const Volume<float>& image, bool entropy) {
  IntensityStatistics st;
  const float* v = image.voxels().data();
  const double n = static_cast<double>(component.voxel_count);
  const double shift = v[component.runs.front().start];  // keeps the power sums small
  // Four independent accumulators per sum: no loop-carried dependency on one register.
  std::array<double, 4> a1{}, a2{}, a3{}, a4{};
  float lo = v[component.runs.front().start], hi = lo;
  for (const VoxelRun& r : component.runs) {
    const float* p = v + r.start;
    for (std::size_t i = 0; i < r.length; ++i) {
      const double x = p[i] - shift, x2 = x * x;
      const std::size_t lane = i & 3;
      a1[lane] += x;
      a2[lane] += x2;
      a3[lane] += x2 * x;
      a4[lane] += x2 * x2;
      lo = p[i] < lo ? p[i] : lo;
      hi = p[i] > hi ? p[i] : hi;
    }
  }
  const double s1 = a1[0] + a1[1] + a1[2] + a1[3], s2 = a2[0] + a2[1] + a2[2] + a2[3];
  const double s3 = a3[0] + a3[1] + a3[2] + a3[3], s4 = a4[0] + a4[1] + a4[2] + a4[3];
  const double m = s1 / n;  // mean - shift
  st.mean = shift + m;
  st.min = lo;
  st.max = hi;
  const double m2 = std::max(0.0, s2 / n - m * m);
  const double m3 = s3 / n - 3 * m * s2 / n + 2 * m * m * m;
  const double m4 = s4 / n - 4 * m * s3 / n + 6 * m * m * s2 / n - 3 * m * m * m * m;
  st.std_dev = std::sqrt(m2);
  // Below ~1e-12 of the squared range the moments are rounding noise: a constant object.
  if (hi > lo && m2 > 1e-12 * (double(hi) - lo) * (double(hi) - lo)) {
    st.skewness = m3 / std::pow(m2, 1.5);
    st.excess_kurtosis = m4 / (m2 * m2) - 3.0;
  }
  if (entropy && hi > lo && m2 > 1e-12 * (double(hi) - lo) * (double(hi) - lo)) {
    constexpr std::size_t kBins = 64;
    std::array<double, kBins> counts{};
    const double scale = kBins / (double(hi) - lo);
    for (const VoxelRun& r : component.runs) {
      for (const float* p = v + r.start; p != v + r.start + r.length; ++p) {
        counts[std::min(kBins - 1, static_cast<std::size_t>((*p - lo) * scale))] += 1.0;
      }
    }
    for (double c : counts) {
      if (c > 0.0) st.entropy_bits -= (c / n) * std::log2(c / n);
    }
  }
  return st;
}

// Runs of every component, grouped by x row (CSR layout), for boundary crossings.
struct RowIndex {
  struct Entry {
    std::size_t x0, x1;  // inclusive
    std::int32_t label;
  };
  std::vector<std::size_t> begin;  // rows + 1
  std::vector<Entry> entries;      // sorted by x within a row

  RowIndex(const ComponentSet& set, std::size_t nx, std::size_t rows) : begin(rows + 1, 0) {
    for (const auto& c : set.components) {
      for (const VoxelRun& r : c.runs) ++begin[r.start / nx + 1];
    }
    for (std::size_t row = 0; row < rows; ++row) begin[row + 1] += begin[row];
    entries.resize(begin[rows]);
    std::vector<std::size_t> fill(begin.begin(), begin.end() - 1);
    for (std::size_t c = 0; c < set.components.size(); ++c) {
      for (const VoxelRun& r : set.components[c].runs) {
        const std::size_t x0 = r.start % nx;
        entries[fill[r.start / nx]++] = {x0, x0 + r.length - 1, static_cast<std::int32_t>(c + 1)};
      }
    }
    for (std::size_t row = 0; row < rows; ++row) {
      std::sort(entries.begin() + static_cast<std::ptrdiff_t>(begin[row]), entries.begin() + static_cast<std::ptrdiff_t>(begin[row + 1]),
                [](const Entry& a, const Entry& b) { return a.x0 < b.x0; });
    }
  }

  // How many x in [x0, x1] (may run past the row) are in `label` in `row`.
  std::size_t overlap(std::size_t row, std::ptrdiff_t x0, std::ptrdiff_t x1, std::int32_t label) const {
    std::size_t n = 0;
    for (std::size_t e = begin[row]; e < begin[row + 1]; ++e) {
      const Entry& en = entries[e];
      if (static_cast<std::ptrdiff_t>(en.x0) > x1) break;
      if (en.label != label) continue;
      const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(x0, static_cast<std::ptrdiff_t>(en.x0));
      const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(x1, static_cast<std::ptrdiff_t>(en.x1));
      if (hi >= lo) n += static_cast<std::size_t>(hi - lo + 1);
    }
    return n;
  }
};

double sum_of_squares_to(double m) { return m * (m + 1) * (2 * m + 1) / 6.0; }  // 0^2 + ... + m^2

}  // namespace

std::vector<ObjectFeatures> compute_object_features(const ComponentSet& set, const Volume<float>& image, bool entropy) {
  FeatureOptions o;
  o.entropy = entropy;
  o.bending_energy = false;
  return compute_object_features(set, image, o);
}

std::vector<ObjectFeatures> compute_object_features(const ComponentSet& set, const Volume<float>& image, const FeatureOptions& options) {
  const bool entropy = options.entropy;
  if (!(options.magnification > 0.0)) throw Error(ErrorCode::kInvalidInput, "object features: magnification must be > 0");
  const auto& d = image.dims();
  if (set.geometry.dims != d) {
    throw Error(ErrorCode::kInvalidInput, "object features: the label grid differs from the image grid");
  }
  const VolumeGeometry& g = image.geometry();
  const bool planar = d[2] == 1;
  const std::vector<Lattice> dirs = crofton_directions(planar);
  // The weights depend only on the spacing: computed once per grid and thread
  // (their sampling costs about as much as a 640 x 480 frame's objects).
  thread_local Eigen::Vector3d cached_spacing = Eigen::Vector3d::Zero();
  thread_local bool cached_planar = false;
  thread_local std::vector<double> cached_weights;
  if (cached_weights.empty() || cached_spacing != g.spacing_m || cached_planar != planar) {
    cached_weights = crofton_weights(dirs, g.spacing_m, planar);
    cached_spacing = g.spacing_m;
    cached_planar = planar;
  }
  const std::vector<double>& weights = cached_weights;
  const double cell = planar ? g.spacing_m[0] * g.spacing_m[1] : g.spacing_m.prod();
  const Eigen::Matrix3d A = g.direction * g.spacing_m.asDiagonal();  // index step -> patient step
  const std::size_t nx = d[0], ny = d[1], rows = d[1] * d[2];
  const RowIndex index(set, nx, rows);

  std::vector<ObjectFeatures> out(set.components.size());
  for (std::size_t c = 0; c < set.components.size(); ++c) {
    const Component& comp = set.components[c];
    const auto label = static_cast<std::int32_t>(c + 1);
    ObjectFeatures& f = out[c];
    f.planar = planar;
    f.voxel_count = comp.voxel_count;
    const double n = static_cast<double>(comp.voxel_count);
    // A 2D frame is a slab: its artifact volume is the pixels times the slice thickness.
    if (planar) f.area_m2 = n * cell;
    f.volume_m3 = planar ? n * cell * g.spacing_m[2] : n * cell;

    // Moments in index space and the bounding box, in closed form per run;
    // boundary crossings per direction from run overlaps with neighbour rows.
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
    std::vector<double> crossings(dirs.size(), 0.0);
    f.bbox_min_ijk = {d[0], d[1], d[2]};
    f.bbox_max_ijk = {0, 0, 0};
    for (const VoxelRun& r : comp.runs) {
      const std::size_t row = r.start / nx, x0 = r.start % nx, x1 = x0 + r.length - 1;
      const std::size_t j = row % ny, k = row / ny;
      const double len = static_cast<double>(r.length), y = static_cast<double>(j), z = static_cast<double>(k);
      const double sx = len * (static_cast<double>(x0) + static_cast<double>(x1)) / 2.0;
      const double sxx = sum_of_squares_to(static_cast<double>(x1)) - sum_of_squares_to(static_cast<double>(x0) - 1.0);
      sum += Eigen::Vector3d(sx, len * y, len * z);
      outer(0, 0) += sxx;
      outer(1, 1) += len * y * y;
      outer(2, 2) += len * z * z;
      outer(0, 1) += y * sx;
      outer(0, 2) += z * sx;
      outer(1, 2) += len * y * z;
      f.bbox_min_ijk = {std::min(f.bbox_min_ijk[0], x0), std::min(f.bbox_min_ijk[1], j), std::min(f.bbox_min_ijk[2], k)};
      f.bbox_max_ijk = {std::max(f.bbox_max_ijk[0], x1), std::max(f.bbox_max_ijk[1], j), std::max(f.bbox_max_ijk[2], k)};
      for (std::size_t di = 0; di < dirs.size(); ++di) {
        for (int sign : {-1, 1}) {
          const int dx = sign * dirs[di][0], dy = sign * dirs[di][1], dz = sign * dirs[di][2];
          const std::ptrdiff_t nj = static_cast<std::ptrdiff_t>(j) + dy, nk = static_cast<std::ptrdiff_t>(k) + dz;
          std::size_t inside = 0;  // voxels of the run whose neighbour p + d is in the object
          if (nj >= 0 && nk >= 0 && nj < static_cast<std::ptrdiff_t>(ny) && nk < static_cast<std::ptrdiff_t>(d[2])) {
            inside = index.overlap(static_cast<std::size_t>(nj) + ny * static_cast<std::size_t>(nk),
                                   static_cast<std::ptrdiff_t>(x0) + dx, static_cast<std::ptrdiff_t>(x1) + dx, label);
          }
          crossings[di] += len - static_cast<double>(inside);
        }
      }
    }
    outer(1, 0) = outer(0, 1);
    outer(2, 0) = outer(0, 2);
    outer(2, 1) = outer(1, 2);
    double boundary_sum = 0.0;
    for (std::size_t di = 0; di < dirs.size(); ++di) {
      boundary_sum += weights[di] * crossings[di] * cell / physical(dirs[di], g.spacing_m).norm();
    }
    if (planar) {
      f.perimeter_m = std::numbers::pi / 2.0 * boundary_sum;
      f.roundness = 4.0 * std::numbers::pi * f.area_m2 / (f.perimeter_m * f.perimeter_m);
    } else {
      f.surface_area_m2 = 2.0 * boundary_sum;
      f.roundness = 6.0 * std::sqrt(std::numbers::pi) * f.volume_m3 / std::pow(f.surface_area_m2, 1.5);
    }
    for (int a = 0; a < 3; ++a) {
      if (d[a] > 1 && (f.bbox_min_ijk[a] == 0 || f.bbox_max_ijk[a] + 1 == d[a])) f.touches_border = true;
    }

    // Principal components in patient space.
    const Eigen::Vector3d mean_ijk = sum / n;
    const Eigen::Matrix3d scatter_ijk = outer - n * mean_ijk * mean_ijk.transpose();
    const Eigen::Matrix3d scatter = A * scatter_ijk * A.transpose();
    f.centroid_patient_m = g.index_to_patient(mean_ijk);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
    // Eigen sorts ascending: reverse to decreasing variance.
    for (int a = 0; a < 3; ++a) {
      f.principal_axes_patient.col(a) = eig.eigenvectors().col(2 - a);
      f.principal_variances_m2[a] = std::max(0.0, eig.eigenvalues()[2 - a]) / n;
    }
    const double l1 = f.principal_variances_m2[0], l2 = f.principal_variances_m2[1];
    f.pc_e = l1 + l2 > 0.0 ? 2.0 * l1 / (l1 + l2) - 1.0 : 0.0;
    // Projections are linear along a run: its extremes are at the run's ends.
    const Eigen::Vector3d axis = f.principal_axes_patient.col(0);
    double t_min = std::numeric_limits<double>::infinity(), t_max = -t_min;
    for (const VoxelRun& r : comp.runs) {
      const std::size_t row = r.start / nx, x0 = r.start % nx;
      for (const std::size_t x : {x0, x0 + r.length - 1}) {
        const Eigen::Vector3d p(static_cast<double>(x), static_cast<double>(row % ny), static_cast<double>(row / ny));
        const double t = axis.dot(A * (p - mean_ijk));
        t_min = std::min(t_min, t);
        t_max = std::max(t_max, t);
      }
    }
    f.endpoint_first_patient_m = f.centroid_patient_m + t_min * axis;
    f.endpoint_second_patient_m = f.centroid_patient_m + t_max * axis;
    f.intensity = intensity_statistics(comp, image, entropy);
    if (planar) {
      f.projected_size_m = std::sqrt(n * cell) / options.magnification;
      if (options.bending_energy) f.bending_energy_per_m2 = bending_energy_per_length(comp, g, options.bending_smoothing);
      if (options.width_excess) {
        f.width_excess = width_excess(axial_width_profile(comp, g, f.centroid_patient_m, axis, t_min, t_max), comp.voxel_count);
      }
    }
  }
  if (options.glcm) {
    const std::vector<GlcmTexture> t = glcm_texture(set, image, *options.glcm);
    for (std::size_t c = 0; c < out.size(); ++c) out[c].texture = t[c];
  }
  if (options.hsv) {
    const std::vector<HsvStatistics> h = hsv_statistics(set, *options.hsv);
    for (std::size_t c = 0; c < out.size(); ++c) out[c].color = h[c];
  }
  return out;
}

}  // namespace mrnav::classify
