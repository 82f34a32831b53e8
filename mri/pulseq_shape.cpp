#include "mri/pulseq_shape.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace mrnav::mri {

std::vector<double> decompress_shape(const std::vector<double>& packed, std::size_t num_samples) {
  std::vector<double> out;
  out.reserve(num_samples);
  std::size_t i = 0;
  while (i < packed.size()) {
    const double v = packed[i];
    if (i + 1 < packed.size() && packed[i + 1] == v) {
      if (i + 2 >= packed.size())
        throw std::invalid_argument("a repeated value at the end of the data lacks its run count");
      const double count = packed[i + 2];
      if (!(count >= 0.0) || count != std::floor(count))
        throw std::invalid_argument("run count " + std::to_string(count) + " is not a non-negative integer");
      if (out.size() + count + 2.0 > static_cast<double>(num_samples))
        throw std::invalid_argument("the runs give more than num_samples " + std::to_string(num_samples) + " samples");
      out.insert(out.end(), static_cast<std::size_t>(count) + 2, v);
      i += 3;
    } else {
      out.push_back(v);
      ++i;
    }
    if (out.size() > num_samples)
      throw std::invalid_argument("the data gives more than num_samples " + std::to_string(num_samples) + " samples");
  }
  if (out.size() != num_samples)
    throw std::invalid_argument("the data gives " + std::to_string(out.size()) + " samples, num_samples says " +
                                std::to_string(num_samples));
  double sum = 0.0;
  for (double& x : out) {
    sum += x;
    x = sum;
  }
  return out;
}

std::vector<double> compress_shape(const std::vector<double>& samples) {
  // Differences quantised to 1e-7 of the unit (as the Pulseq toolboxes do) so that runs of equal
  // steps are recognised despite rounding; the quantisation error does not accumulate because the
  // steps are taken between quantised cumulative values.
  constexpr double kQuantum = 1e-7;
  std::vector<double> steps;
  steps.reserve(samples.size());
  double previous = 0.0;
  for (double s : samples) {
    const double q = std::round(s / kQuantum);
    steps.push_back(q - previous);
    previous = q;
  }
  std::vector<double> packed;
  for (std::size_t i = 0; i < steps.size();) {
    std::size_t j = i + 1;
    while (j < steps.size() && steps[j] == steps[i]) ++j;
    const std::size_t run = j - i;
    packed.push_back(steps[i] * kQuantum);
    if (run >= 2) {
      packed.push_back(steps[i] * kQuantum);
      packed.push_back(static_cast<double>(run - 2));
    }
    i = j;
  }
  return packed;
}

}  // namespace mrnav::mri
