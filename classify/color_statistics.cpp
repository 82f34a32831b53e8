#include "classify/color_statistics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.hpp"

namespace mrnav::classify {

std::vector<HsvStatistics> hsv_statistics(const ComponentSet& set, const ColorImage& hsv) {
  for (const auto& p : hsv.planes) {
    if (p.dims() != set.geometry.dims) throw Error(ErrorCode::kInvalidInput, "HSV statistics: a plane's grid differs from the labels'");
  }
  constexpr double kRadPerDeg = std::numbers::pi / 180.0;
  std::vector<HsvStatistics> out(set.components.size());
  const float *h = hsv.planes[0].voxels().data(), *s = hsv.planes[1].voxels().data(), *v = hsv.planes[2].voxels().data();
  for (std::size_t c = 0; c < set.components.size(); ++c) {
    double sc = 0, ss = 0, s1 = 0, s2 = 0, v1 = 0, v2 = 0;
    const double n = static_cast<double>(set.components[c].voxel_count);
    for (const VoxelRun& r : set.components[c].runs) {
      for (std::size_t i = r.start; i < r.start + r.length; ++i) {
        sc += std::cos(h[i] * kRadPerDeg);
        ss += std::sin(h[i] * kRadPerDeg);
        s1 += s[i];
        s2 += double(s[i]) * s[i];
        v1 += v[i];
        v2 += double(v[i]) * v[i];
      }
    }
    HsvStatistics& st = out[c];
    if (n == 0) continue;
    double mean = std::atan2(ss / n, sc / n) / kRadPerDeg;
    if (mean < 0.0) mean += 360.0;
    st.hue_mean_deg = mean >= 360.0 ? 0.0 : mean;
    const double R = std::max(1e-12, std::min(1.0, std::hypot(sc / n, ss / n)));
    st.hue_std_deg = std::sqrt(-2.0 * std::log(R)) / kRadPerDeg;
    st.saturation_mean = s1 / n;
    st.saturation_std = std::sqrt(std::max(0.0, s2 / n - st.saturation_mean * st.saturation_mean));
    st.value_mean = v1 / n;
    st.value_std = std::sqrt(std::max(0.0, v2 / n - st.value_mean * st.value_mean));
  }
  return out;
}

}  // namespace mrnav::classify
