#pragma once
// IntensityHistogram: the counts of an image's values over [min, max] in
// equal bins. Histogram-based segmentation (thresholds, EM) works on it, so
// its cost is bins x classes per iteration instead of voxels x classes.

#include <algorithm>
#include <cstddef>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

namespace mrnav::classify {

struct IntensityHistogram {
  double min_value = 0.0;  // lower edge of bin 0
  double max_value = 0.0;  // upper edge of the last bin
  std::vector<double> counts;
  double total = 0.0;  // sum of counts

  std::size_t bins() const { return counts.size(); }
  double bin_width() const { return (max_value - min_value) / static_cast<double>(counts.size()); }
  double bin_center(std::size_t b) const { return min_value + (static_cast<double>(b) + 0.5) * bin_width(); }
  // The bin a value falls in (values outside [min, max] go to the end bins).
  std::size_t bin_of(double value) const;
  // The same for many values: one multiplication each instead of a division.
  class Binner {
   public:
    explicit Binner(const IntensityHistogram& h) : min_(h.min_value), scale_(double(h.bins()) / (h.max_value - h.min_value)), last_(h.bins() - 1) {}
    std::size_t operator()(double value) const {
      const double t = (value - min_) * scale_;
      return t > 0.0 ? std::min(static_cast<std::size_t>(t), last_) : 0;
    }

   private:
    double min_, scale_;
    std::size_t last_;
  };
};

// Throws mrnav::Error(kInvalidInput) naming `where` for no values, a NaN or
// infinity, or a constant image; returns the range [min, max].
std::pair<float, float> require_segmentable(std::span<const float> values, std::string_view where);

// Counts `values` into `bins` bins over their range. Throws
// mrnav::Error(kInvalidInput) naming `where` for no values, a NaN or
// infinity, or a constant image (nothing to segment).
IntensityHistogram make_histogram(std::span<const float> values, std::size_t bins, std::string_view where);

// The same over a range already checked by require_segmentable (one pass instead of two).
IntensityHistogram make_histogram_in_range(std::span<const float> values, std::size_t bins, float min_value, float max_value);

// A histogram over given counts (bin b centred at min + (b + 0.5) * width), for tests and 8-bit images.
IntensityHistogram histogram_from_counts(std::vector<double> counts, double min_value, double max_value);

}  // namespace mrnav::classify
