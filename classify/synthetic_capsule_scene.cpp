#include "classify/synthetic_capsule_scene.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace mrnav::classify {
namespace {

// Noise-free signal at a patient point.
double signal_at(const SyntheticScene& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = p.cwiseAbs();
  if (q.x() > s.phantom_half_size_m.x() || q.y() > s.phantom_half_size_m.y() || q.z() > s.phantom_half_size_m.z()) return 0.0;
  for (const auto& c : s.capsules) {
    const Eigen::Vector3d d = p - c.center_m;
    const double r = d.norm();
    if (r <= c.void_radius_m) return 0.0;
    // Rim lobes where the dipole field along B0 adds: |cos theta| > 0.55.
    if (r <= c.void_radius_m + c.rim_thickness_m && std::abs(d.z()) > 0.55 * r) return s.rim_signal_rel * s.phantom_signal;
  }
  for (const auto& t : s.structures) {
    const Eigen::Vector3d d = p - t.center_m;
    const double along = std::clamp(d.dot(t.axis), -t.half_length_m, t.half_length_m);
    if ((d - along * t.axis).norm() <= t.radius_m) return t.signal_rel * s.phantom_signal;
  }
  return s.phantom_signal;
}

}  // namespace

VolumeGeometry default_scene_geometry() {
  VolumeGeometry g;
  g.dims = {96, 96, 48};
  g.spacing_m = Eigen::Vector3d::Constant(1e-3);
  g.origin_m = -0.5 * Eigen::Vector3d(95e-3, 95e-3, 47e-3);
  return g;
}

Volume<float> render_scene(const SyntheticScene& s, unsigned noise_seed) {
  Volume<float> v(s.geometry, 0.0f);
  std::mt19937 rng(noise_seed);
  std::normal_distribution<double> noise(0.0, s.noise_sigma);
  const auto& d = s.geometry.dims;
  for (std::size_t k = 0; k < d[2]; ++k) {
    for (std::size_t j = 0; j < d[1]; ++j) {
      for (std::size_t i = 0; i < d[0]; ++i) {
        double sum = 0.0;
        for (int sub = 0; sub < 8; ++sub) {
          const Eigen::Vector3d offset(((sub & 1) ? 0.25 : -0.25), ((sub & 2) ? 0.25 : -0.25), ((sub & 4) ? 0.25 : -0.25));
          sum += signal_at(s, s.geometry.index_to_patient(Eigen::Vector3d(double(i), double(j), double(k)) + offset));
        }
        const double re = sum / 8.0 + noise(rng), im = noise(rng);
        v(i, j, k) = static_cast<float>(std::sqrt(re * re + im * im));
      }
    }
  }
  return v;
}

SyntheticScene random_scene(const VolumeGeometry& geometry, std::size_t capsules, std::size_t structures, std::mt19937& rng) {
  SyntheticScene s;
  s.geometry = geometry;
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  struct Placed {
    Eigen::Vector3d c;
    double extent;
  };
  std::vector<Placed> placed;
  // Inside the phantom with `reach` (per axis) to spare, at least 3 mm from
  // everything placed (bounding spheres of radius `extent`); nullopt if no room.
  auto place = [&](const Eigen::Vector3d& reach, double extent) -> std::optional<Eigen::Vector3d> {
    for (int attempt = 0; attempt < 2000; ++attempt) {
      const Eigen::Vector3d room = (s.phantom_half_size_m - reach).array().max(0.0).matrix();
      const Eigen::Vector3d c(u(rng) * room.x(), u(rng) * room.y(), u(rng) * room.z());
      const bool apart = std::all_of(placed.begin(), placed.end(), [&](const Placed& p) { return (p.c - c).norm() > p.extent + extent + 3e-3; });
      if (apart) {
        placed.push_back({c, extent});
        return c;
      }
    }
    return std::nullopt;
  };
  for (std::size_t n = 0; n < capsules; ++n) {
    SyntheticCapsule c;
    c.void_radius_m = 1.5e-3 + 3.5e-3 * unit(rng);
    c.rim_thickness_m = (0.3 + 0.3 * unit(rng)) * c.void_radius_m + 0.5e-3;
    const double extent = c.void_radius_m + c.rim_thickness_m;
    if (const auto at = place(Eigen::Vector3d::Constant(extent + 2e-3), extent)) {
      c.center_m = *at;
      s.capsules.push_back(c);
    }
  }
  for (std::size_t n = 0; n < structures; ++n) {
    SyntheticStructure t;
    t.radius_m = 1.5e-3 + 2.5e-3 * unit(rng);
    t.half_length_m = 6e-3 + 10e-3 * unit(rng);
    Eigen::Vector3d a(u(rng), u(rng), 0.3 * u(rng));
    t.axis = a.norm() > 1e-6 ? a.normalized() : Eigen::Vector3d::UnitX();
    t.signal_rel = unit(rng) < 0.5 ? 0.05 + 0.3 * unit(rng) : 1.5 + 0.3 * unit(rng);
    const Eigen::Vector3d reach = (t.half_length_m * t.axis.cwiseAbs()).array() + t.radius_m + 2e-3;
    if (const auto at = place(reach, t.half_length_m + t.radius_m)) {
      t.center_m = *at;
      s.structures.push_back(t);
    }
  }
  return s;
}

}  // namespace mrnav::classify
