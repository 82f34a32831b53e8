#include "classify/histogram.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "core/error.hpp"

namespace mrnav::classify {

std::size_t IntensityHistogram::bin_of(double value) const {
  const double t = (value - min_value) / bin_width();
  if (!(t > 0.0)) return 0;
  const auto b = static_cast<std::size_t>(t);
  return std::min(b, counts.size() - 1);
}

std::pair<float, float> require_segmentable(std::span<const float> values, std::string_view where) {
  const std::string w(where);
  if (values.empty()) throw Error(ErrorCode::kInvalidInput, w + ": empty image (no voxels)");
  // Branch-free pass (vectorises): |v| <= FLT_MAX is false for NaN and infinities.
  float lo = values[0], hi = values[0];
  int finite = 1;
  for (const float v : values) {
    lo = v < lo ? v : lo;
    hi = v > hi ? v : hi;
    finite &= static_cast<int>(std::abs(v) <= std::numeric_limits<float>::max());
  }
  if (!finite) {
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (!std::isfinite(values[i])) {
        throw Error(ErrorCode::kInvalidInput, w + ": voxel " + std::to_string(i) + " is " +
                                                  (std::isnan(values[i]) ? "NaN" : "infinite") + ": the image must hold finite values");
      }
    }
  }
  if (!(hi > lo)) {
    throw Error(ErrorCode::kInvalidInput, w + ": constant image (every voxel is " + std::to_string(lo) + "): nothing to segment");
  }
  return {lo, hi};
}

IntensityHistogram make_histogram(std::span<const float> values, std::size_t bins, std::string_view where) {
  if (bins < 2) throw Error(ErrorCode::kInvalidInput, std::string(where) + ": histogram needs at least 2 bins, got " + std::to_string(bins));
  const auto [lo, hi] = require_segmentable(values, where);
  return make_histogram_in_range(values, bins, lo, hi);
}

IntensityHistogram make_histogram_in_range(std::span<const float> values, std::size_t bins, float min_value, float max_value) {
  IntensityHistogram h;
  h.min_value = min_value;
  h.max_value = max_value;
  h.counts.assign(std::max<std::size_t>(bins, 2), 0.0);
  const IntensityHistogram::Binner bin(h);
  // Four integer sub-histograms: consecutive equal values (a flat substrate)
  // do not wait on one counter's store.
  const std::size_t nb = h.counts.size();
  std::vector<std::uint32_t> lanes(4 * nb, 0);
  std::size_t i = 0;
  for (; i + 4 <= values.size(); i += 4) {
    ++lanes[bin(values[i])];
    ++lanes[nb + bin(values[i + 1])];
    ++lanes[2 * nb + bin(values[i + 2])];
    ++lanes[3 * nb + bin(values[i + 3])];
  }
  for (; i < values.size(); ++i) ++lanes[bin(values[i])];
  for (std::size_t b = 0; b < nb; ++b) {
    h.counts[b] = static_cast<double>(lanes[b]) + static_cast<double>(lanes[nb + b]) + static_cast<double>(lanes[2 * nb + b]) +
                  static_cast<double>(lanes[3 * nb + b]);
  }
  h.total = static_cast<double>(values.size());
  return h;
}

IntensityHistogram histogram_from_counts(std::vector<double> counts, double min_value, double max_value) {
  if (counts.size() < 2 || !(max_value > min_value)) {
    throw Error(ErrorCode::kInvalidInput, "histogram: need >= 2 bins and max > min");
  }
  IntensityHistogram h;
  h.min_value = min_value;
  h.max_value = max_value;
  h.counts = std::move(counts);
  for (double c : h.counts) h.total += c;
  if (!(h.total > 0.0)) throw Error(ErrorCode::kInvalidInput, "histogram: all counts are zero");
  return h;
}

}  // namespace mrnav::classify
