#pragma once
// Global thresholds from an intensity histogram (thesis 4.2.2). Each method
// splits the bins into class 0 = bins 0..split_bin and class 1 = the rest;
// the threshold is the upper edge of split_bin, so a value v is foreground
// (class 1) when v > threshold.

#include <cstddef>

#include "classify/histogram.hpp"

namespace mrnav::classify {

struct ThresholdResult {
  double threshold = 0.0;      // intensity; foreground is value > threshold
  std::size_t split_bin = 0;   // last bin of class 0
  double criterion = 0.0;      // the maximised quantity (between-class variance or summed entropy [nats])
};

// Otsu (1979): the split that minimises the within-class variance, i.e.
// maximises the between-class variance w0 w1 (mu0 - mu1)^2.
ThresholdResult otsu_threshold(const IntensityHistogram& histogram);

// Kapur, Sahoo and Wong (1985): the split that maximises the sum of the
// entropies of the two class distributions, H0 + H1 with
// H_c = -sum_{b in c} (p_b / P_c) ln(p_b / P_c). Leaves a substrate-only image
// as one class more often than Otsu or EM (the thesis' choice for SEM).
ThresholdResult kapur_threshold(const IntensityHistogram& histogram);

// The level and spread of the dominant class (the substrate of a microscope
// image): the median and 1.4826 x the median absolute deviation (the standard
// deviation for normal noise), each interpolated linearly within bins. Objects
// covering less than half the image move neither much.
struct RobustLevel {
  double median = 0.0;
  double sigma = 0.0;
};
RobustLevel robust_level(const IntensityHistogram& histogram);

// A fixed threshold expressed as a ThresholdResult over `histogram`.
ThresholdResult fixed_threshold(const IntensityHistogram& histogram, double threshold);

}  // namespace mrnav::classify
