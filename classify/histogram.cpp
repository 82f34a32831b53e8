#include "classify/histogram.hpp"

#include <algorithm>
#include <bit>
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
  // One branch-free integer pass (it vectorises; float min/max does not
  // without -ffinite-math-only): a float's bits as a sign-magnitude integer,
  // mapped to two's-complement order, compare as the floats do; exponent bits
  // all set mean NaN or infinity.
  std::int32_t lo_key = std::numeric_limits<std::int32_t>::max(), hi_key = std::numeric_limits<std::int32_t>::min();
  std::uint32_t non_finite = 0;
  for (const float v : values) {
    const auto bits = std::bit_cast<std::int32_t>(v);
    const std::int32_t key = bits ^ ((bits >> 31) & 0x7fffffff);
    lo_key = key < lo_key ? key : lo_key;
    hi_key = key > hi_key ? key : hi_key;
    non_finite |= static_cast<std::uint32_t>((bits & 0x7f800000) == 0x7f800000);
  }
  const auto from_key = [](std::int32_t key) { return std::bit_cast<float>(key ^ ((key >> 31) & 0x7fffffff)); };
  const bool finite = non_finite == 0;
  const float lo = from_key(lo_key), hi = from_key(hi_key);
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
  // Bin indices a block at a time (that part vectorises), then counted into
  // eight integer sub-histograms: consecutive equal values (a flat substrate)
  // do not wait on one counter's store. The same bins as Binner: t clamped to
  // the last bin before the conversion, t <= 0 (and NaN) to bin 0.
  const std::size_t nb = h.counts.size();
  constexpr std::size_t kLanes = 8, kBlock = 16;
  std::vector<std::uint32_t> lanes(kLanes * nb, 0);
  const double lo = h.min_value, scale = static_cast<double>(nb) / (h.max_value - h.min_value), last = static_cast<double>(nb - 1);
  std::uint32_t index[kBlock];
  std::size_t i = 0;
  for (; i + kBlock <= values.size(); i += kBlock) {
    for (std::size_t l = 0; l < kBlock; ++l) {
      const double t = (static_cast<double>(values[i + l]) - lo) * scale;
      const double clamped = t < last ? t : last;
      index[l] = static_cast<std::uint32_t>(t > 0.0 ? static_cast<std::int32_t>(clamped) : 0) + static_cast<std::uint32_t>((l % kLanes) * nb);
    }
    for (std::size_t l = 0; l < kBlock; ++l) ++lanes[index[l]];
  }
  for (; i < values.size(); ++i) ++lanes[bin(values[i])];
  for (std::size_t b = 0; b < nb; ++b) {
    std::uint64_t n = 0;
    for (std::size_t l = 0; l < kLanes; ++l) n += lanes[l * nb + b];
    h.counts[b] = static_cast<double>(n);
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
