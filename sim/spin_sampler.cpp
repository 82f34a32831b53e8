#include "sim/spin_sampler.hpp"

#include <cmath>
#include <numeric>
#include <random>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/parallel.hpp"
#include "mri/kspace_trajectory.hpp"

namespace mrnav::sim {

int crusher_resolving_per_slice(const mri::Sequence& seq, const mri::Encoding& enc) {
  if (enc.is_3d()) return 1;
  bool refocusing = false;
  for (const mri::Block& b : seq.blocks) refocusing = refocusing || (b.rf && mri::rf_role(*b.rf) == 'r');
  if (!refocusing) return 1;
  const Eigen::Vector3d slice = mri::plane_axes(enc.plane).slice;
  double largest = 0.0;  // cycles per metre
  for (const mri::Block& b : seq.blocks) {
    if (b.adc) continue;
    double area = 0.0;
    for (int a = 0; a < 3; ++a)
      if (b.gradient(a)) area += slice[a] * b.gradient(a)->area_Hz_s_per_m();
    largest = std::max(largest, std::abs(area));
  }
  return std::max(1, static_cast<int>(std::ceil(8.0 * largest * enc.slice_thickness_m)));
}

SampledSpins sample_spins(const Scene& scene, const FieldModel& field, const mri::Encoding& enc,
                          const SpinSampling& sp) {
  if (sp.per_voxel_inplane < 1 || sp.per_slice < 1 || !(sp.slab_factor >= 1.0) || !(sp.jitter >= 0.0 && sp.jitter <= 1.0))
    throw Error(ErrorCode::kInvalidInput, "spin sampling: spins per voxel >= 1, slab factor >= 1, jitter in [0, 1]");
  const mri::PlaneAxes ax = mri::plane_axes(enc.plane);
  const Eigen::Vector3d axis[3] = {ax.read, ax.phase, ax.slice};
  double extent[3], cell[3];
  std::size_t n[3];
  for (int a = 0; a < 2; ++a) {
    extent[a] = enc.fov_m[a];
    n[a] = enc.matrix[a] * static_cast<std::size_t>(sp.per_voxel_inplane);
  }
  if (enc.is_3d()) {
    extent[2] = enc.fov_m[2];
    n[2] = enc.matrix[2] * static_cast<std::size_t>(sp.per_slice);
  } else {
    extent[2] = sp.slab_factor * enc.slice_thickness_m;
    n[2] = static_cast<std::size_t>(std::ceil(sp.slab_factor * sp.per_slice));
  }
  for (int a = 0; a < 3; ++a) cell[a] = extent[a] / static_cast<double>(n[a]);
  const std::size_t total = n[0] * n[1] * n[2];
  if (total > 200'000'000)
    throw Error(ErrorCode::kInvalidInput, "spin sampling: " + std::to_string(total) +
                                              " cells is more than 2e8; lower the matrix or the spins per voxel");

  // Slices of the slab in parallel, each with its own seeded generator (reproducible for any thread count).
  std::vector<SpinSet> parts(n[2]);
  const std::size_t nv = static_cast<std::size_t>(sp.per_voxel_inplane), ns = static_cast<std::size_t>(sp.per_slice);
  const std::size_t group = nv * nv * ns;
  std::size_t scramble = 7;  // coprime to the group size: a permutation of the quantiles
  while (std::gcd(scramble, group) != 1) scramble += 2;
  auto sample_slice = [&](std::size_t k) {
    std::mt19937_64 rng(sp.seed * 1000003u + k);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    SpinSet& out = parts[k];
    for (std::size_t j = 0; j < n[1]; ++j)
      for (std::size_t i = 0; i < n[0]; ++i) {
        const double c[3] = {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)};
        Eigen::Vector3d p = enc.center_m;
        for (int a = 0; a < 3; ++a)
          p += (-0.5 * extent[a] + (c[a] + 0.5 + sp.jitter * u(rng)) * cell[a]) * axis[a];
        const Material& m = scene.material_at(p);
        if (!m.has_signal() || scene.inside_object(p)) continue;
        out.push_back(p.x(), p.y(), p.z(), m.pd, m.t1_s, m.t2_s, m.t2star_s, field.dbz_T(p));
        // T2': a Lorentzian spread of off-resonance by stratified quantiles, the whole set in every
        // voxel (keyed by the spin's place in its voxel, scrambled), so that every voxel decays
        // alike and no voxel-to-voxel noise appears.
        const double r2prime = 1.0 / m.t2star_s - 1.0 / m.t2_s;
        if (r2prime > 0.0) {
          const std::size_t q = i % nv + nv * ((j % nv) + nv * (k % ns));
          const double quantile = (static_cast<double>((q * scramble) % group) + 0.5) / static_cast<double>(group);
          out.off_resonance_Hz.back() += r2prime / (2.0 * kPi) * std::tan(kPi * (quantile - 0.5));
        }
      }
  };
  parallel_for(n[2], worker_threads(0, n[2]), sample_slice);

  SampledSpins result;
  std::size_t count = 0;
  for (const SpinSet& p : parts) count += p.size();
  result.spins.reserve(count);
  for (const SpinSet& p : parts)
    for (std::size_t i = 0; i < p.size(); ++i) {
      result.spins.push_back(p.x_m[i], p.y_m[i], p.z_m[i], p.m0[i], 1.0 / p.r1_per_s[i], 1.0 / p.r2_per_s[i],
                             p.t2star_s[i], p.db_T[i]);
      result.spins.off_resonance_Hz.back() = p.off_resonance_Hz[i];  // keeps the T2' spread
    }
  result.spins_per_voxel = static_cast<double>(sp.per_voxel_inplane * sp.per_voxel_inplane * sp.per_slice);
  result.cells = total;
  return result;
}

}  // namespace mrnav::sim
