#include "classify/gaussian_mixture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

double log_normal(double x, double mean, double sigma) {
  const double z = (x - mean) / sigma;
  return -0.5 * z * z - std::log(sigma) - 0.5 * std::log(2.0 * std::numbers::pi);
}

// log sum_k exp(a_k), safe for very negative terms.
double log_sum_exp(const std::vector<double>& a) {
  const double m = *std::max_element(a.begin(), a.end());
  if (!std::isfinite(m)) return m;
  double s = 0.0;
  for (double v : a) s += std::exp(v - m);
  return m + std::log(s);
}

std::vector<GaussianClass> initial_classes(const IntensityHistogram& h, const GmmOptions& o) {
  const std::size_t k = o.classes;
  std::vector<GaussianClass> classes(k);
  const double range = h.max_value - h.min_value;
  if (o.init == GmmInit::kUniform) {
    for (std::size_t c = 0; c < k; ++c) {
      classes[c] = {1.0 / static_cast<double>(k), h.min_value + range * (static_cast<double>(c) + 0.5) / static_cast<double>(k),
                    range / (6.0 * static_cast<double>(k))};
    }
    return classes;
  }
  double cumulative = 0.0;
  std::size_t c = 0;
  for (std::size_t b = 0; b < h.bins() && c < k; ++b) {
    cumulative += h.counts[b];
    while (c < k && cumulative >= h.total * (static_cast<double>(c) + 0.5) / static_cast<double>(k)) {
      classes[c] = {1.0 / static_cast<double>(k), h.bin_center(b), range / (2.0 * static_cast<double>(k))};
      ++c;
    }
  }
  return classes;
}

}  // namespace

std::vector<std::size_t> GmmFit::bin_classes(const IntensityHistogram& h) const {
  std::vector<std::size_t> out(h.bins(), 0);
  for (std::size_t b = 0; b < h.bins(); ++b) {
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < classes.size(); ++c) {
      const double lp = std::log(classes[c].weight) + log_normal(h.bin_center(b), classes[c].mean, classes[c].sigma);
      if (lp > best) {
        best = lp;
        out[b] = c;
      }
    }
  }
  return out;
}

GmmFit fit_gaussian_mixture(const IntensityHistogram& h, const GmmOptions& o) {
  const std::size_t occupied = static_cast<std::size_t>(std::count_if(h.counts.begin(), h.counts.end(), [](double c) { return c > 0; }));
  if (o.classes < 1 || o.classes > occupied) {
    throw Error(ErrorCode::kInvalidInput, "EM segmentation: " + std::to_string(o.classes) + " classes for a histogram with " +
                                              std::to_string(occupied) + " occupied bins");
  }
  const std::size_t k = o.classes, n = h.bins();
  // A class narrower than a bin is an artefact of binning: sigma >= width / sqrt(12)
  // (the standard deviation of a uniform value within one bin).
  const double sigma_floor = h.bin_width() / std::sqrt(12.0);
  GmmFit fit;
  fit.classes = initial_classes(h, o);
  std::vector<double> resp(n * k), log_terms(k);
  double previous = -std::numeric_limits<double>::infinity();
  for (std::size_t it = 1; it <= o.max_iterations; ++it) {
    // E step: responsibilities of every class for every bin; log-likelihood.
    double log_likelihood = 0.0;
    for (std::size_t b = 0; b < n; ++b) {
      if (h.counts[b] <= 0.0) continue;
      const double x = h.bin_center(b);
      for (std::size_t c = 0; c < k; ++c) {
        log_terms[c] = fit.classes[c].weight > 0.0
                           ? std::log(fit.classes[c].weight) + log_normal(x, fit.classes[c].mean, fit.classes[c].sigma)
                           : -std::numeric_limits<double>::infinity();
      }
      const double norm = log_sum_exp(log_terms);
      log_likelihood += h.counts[b] * norm;
      for (std::size_t c = 0; c < k; ++c) resp[b * k + c] = std::exp(log_terms[c] - norm);
    }
    log_likelihood /= h.total;
    // M step: weighted means, variances and priors.
    for (std::size_t c = 0; c < k; ++c) {
      double w = 0.0, s = 0.0;
      for (std::size_t b = 0; b < n; ++b) {
        const double r = resp[b * k + c] * h.counts[b];
        w += r;
        s += r * h.bin_center(b);
      }
      GaussianClass& g = fit.classes[c];
      g.weight = w / h.total;
      if (w <= 0.0) continue;  // an emptied class keeps its place but no weight
      g.mean = s / w;
      double v = 0.0;
      for (std::size_t b = 0; b < n; ++b) {
        const double d = h.bin_center(b) - g.mean;
        v += resp[b * k + c] * h.counts[b] * d * d;
      }
      g.sigma = std::max(std::sqrt(v / w), sigma_floor);
    }
    fit.iterations = it;
    fit.log_likelihood_per_voxel = log_likelihood;
    if (std::abs(log_likelihood - previous) < o.tolerance) {
      fit.termination = GmmTermination::kConverged;
      break;
    }
    previous = log_likelihood;
  }
  std::sort(fit.classes.begin(), fit.classes.end(), [](const GaussianClass& a, const GaussianClass& b) { return a.mean < b.mean; });
  return fit;
}

std::string to_string(GmmTermination termination) {
  return termination == GmmTermination::kConverged ? "converged" : "max_iterations";
}

}  // namespace mrnav::classify
