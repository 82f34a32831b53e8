#include "classify/texture.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace mrnav::classify {

std::vector<GlcmTexture> glcm_texture(const ComponentSet& set, const Volume<float>& image, const GlcmOptions& o) {
  if (o.levels < 2) throw Error(ErrorCode::kInvalidInput, "GLCM: need at least 2 levels");
  if (o.offsets.empty()) throw Error(ErrorCode::kInvalidInput, "GLCM: no offsets");
  for (const auto& d : o.offsets) {
    if (d[0] == 0 && d[1] == 0 && d[2] == 0) throw Error(ErrorCode::kInvalidInput, "GLCM: a zero offset");
  }
  if (set.geometry.dims != image.dims()) throw Error(ErrorCode::kInvalidInput, "GLCM: the label grid differs from the image grid");
  std::vector<GlcmTexture> out(set.components.size());
  if (set.components.empty()) return out;
  const auto& v = image.voxels();
  for (float x : v) {
    if (!std::isfinite(x)) throw Error(ErrorCode::kInvalidInput, "GLCM: the image holds a non-finite value");
  }
  const auto [lo_it, hi_it] = std::minmax_element(v.begin(), v.end());
  const double lo = *lo_it, hi = *hi_it;
  const std::size_t L = o.levels;
  const double scale = hi > lo ? static_cast<double>(L) / (hi - lo) : 0.0;
  std::vector<std::uint8_t> q(v.size());  // levels <= 255 checked below
  if (L > 256) throw Error(ErrorCode::kInvalidInput, "GLCM: at most 256 levels");
  for (std::size_t i = 0; i < v.size(); ++i) q[i] = static_cast<std::uint8_t>(std::min<double>(static_cast<double>(L - 1), std::floor((v[i] - lo) * scale)));
  const Volume<std::int32_t> labels = set.label_volume();
  const auto& d = image.dims();
  std::vector<double> counts(L * L);
  for (std::size_t c = 0; c < set.components.size(); ++c) {
    const auto label = static_cast<std::int32_t>(c + 1);
    GlcmTexture& t = out[c];
    std::size_t used = 0;
    GlcmTexture sum;
    for (const auto& off : o.offsets) {
      std::fill(counts.begin(), counts.end(), 0.0);
      double total = 0.0;
      for (const VoxelRun& r : set.components[c].runs) {
        for (std::size_t idx = r.start; idx < r.start + r.length; ++idx) {
          const auto i = static_cast<std::ptrdiff_t>(idx % d[0]) + off[0];
          const auto j = static_cast<std::ptrdiff_t>((idx / d[0]) % d[1]) + off[1];
          const auto k = static_cast<std::ptrdiff_t>(idx / (d[0] * d[1])) + off[2];
          if (i < 0 || j < 0 || k < 0 || i >= static_cast<std::ptrdiff_t>(d[0]) || j >= static_cast<std::ptrdiff_t>(d[1]) ||
              k >= static_cast<std::ptrdiff_t>(d[2]))
            continue;
          const std::size_t n = labels.linear_index(static_cast<std::size_t>(i), static_cast<std::size_t>(j), static_cast<std::size_t>(k));
          if (labels.voxels()[n] != label) continue;
          counts[q[idx] * L + q[n]] += 1.0;
          if (o.symmetric) counts[q[n] * L + q[idx]] += 1.0;
          total += o.symmetric ? 2.0 : 1.0;
        }
      }
      if (total == 0.0) continue;
      t.pairs += static_cast<std::size_t>(o.symmetric ? total / 2.0 : total);
      ++used;
      double mi = 0.0, mj = 0.0;
      for (std::size_t a = 0; a < L; ++a)
        for (std::size_t b = 0; b < L; ++b) {
          const double p = counts[a * L + b] / total;
          mi += p * static_cast<double>(a);
          mj += p * static_cast<double>(b);
        }
      double vi = 0.0, vj = 0.0, cov = 0.0;
      for (std::size_t a = 0; a < L; ++a)
        for (std::size_t b = 0; b < L; ++b) {
          const double p = counts[a * L + b] / total;
          if (p == 0.0) continue;
          const double da = static_cast<double>(a) - mi, db = static_cast<double>(b) - mj, diff = static_cast<double>(a) - static_cast<double>(b);
          vi += p * da * da;
          vj += p * db * db;
          cov += p * da * db;
          sum.contrast += p * diff * diff;
          sum.energy += p * p;
          sum.homogeneity += p / (1.0 + std::abs(diff));
        }
      // Below ~1e-12 the variance is rounding: a constant object, perfectly correlated.
      sum.correlation += vi > 1e-12 && vj > 1e-12 ? cov / std::sqrt(vi * vj) : 1.0;
    }
    if (used == 0) continue;
    const double n = static_cast<double>(used);
    t.contrast = sum.contrast / n;
    t.correlation = sum.correlation / n;
    t.energy = sum.energy / n;
    t.homogeneity = sum.homogeneity / n;
  }
  return out;
}

}  // namespace mrnav::classify
