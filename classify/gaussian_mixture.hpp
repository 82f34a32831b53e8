#pragma once
// EM for a 1D Gaussian mixture with K classes, fitted to an intensity
// histogram (thesis 4.2.2 and 6.3.3): every bin is a data point at its centre
// with its count as weight, so one iteration costs bins x K, not voxels x K.
// Classes come out sorted by mean; the fit reports how it ended.

#include <cstddef>
#include <string>
#include <vector>

#include "classify/histogram.hpp"

namespace mrnav::classify {

enum class GmmInit {
  kUniform,    // means evenly spaced over the histogram range, sigma = range / 6K: the
               // narrow start keeps a small outlying class (a bright rim) from being
               // drawn into a large neighbour
  kQuantiles,  // means at the (k + 0.5)/K quantiles of the histogram (follows the mass)
};

struct GmmOptions {
  std::size_t classes = 3;
  std::size_t max_iterations = 500;
  // Stops when the log-likelihood per voxel changes by less than this [nats].
  double tolerance = 1e-9;
  GmmInit init = GmmInit::kUniform;
};

struct GaussianClass {
  double weight = 0.0;  // prior probability
  double mean = 0.0;
  double sigma = 0.0;
};

enum class GmmTermination { kConverged, kMaxIterations };

struct GmmFit {
  std::vector<GaussianClass> classes;  // sorted by mean
  std::size_t iterations = 0;
  GmmTermination termination = GmmTermination::kMaxIterations;
  double log_likelihood_per_voxel = 0.0;  // of the histogram data under the final fit [nats]
  bool converged() const { return termination == GmmTermination::kConverged; }

  // The class of highest posterior for each histogram bin.
  std::vector<std::size_t> bin_classes(const IntensityHistogram& histogram) const;
};

// Throws mrnav::Error(kInvalidInput) for classes < 1 or more classes than occupied bins.
GmmFit fit_gaussian_mixture(const IntensityHistogram& histogram, const GmmOptions& options = {});

std::string to_string(GmmTermination termination);

}  // namespace mrnav::classify
