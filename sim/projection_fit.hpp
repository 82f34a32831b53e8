#pragma once
// Where an object lies along an off-resonance-selective projection's axis
// (sim/selective_projection.hpp), by fitting the predicted projection to the
// measured magnitude. The prediction is the projection of the named object in a
// uniform medium, made once with the object at the projection's centre; in a
// uniform medium a move s along the axis is the linear phase exp(-i 2 pi k s) of
// its acquired samples (the misregistration moves with it), exact, so a
// prediction costs one inverse FFT of N samples. Model: |m_n| = a |T_n(s)| + c,
// with the amplitude a (how much of the lobes the medium around the object
// holds: a water surface cuts them) and the floor c (noise, stray in-band
// tissue) solved linearly at each s; s by a scan over whole samples and a
// golden-section refinement of the best, +- one sample. The uncertainty is
// sigma sqrt([(J^T J)^-1]_ss) with J the model's derivatives in (s, a, c) and
// sigma^2 the residual per degree of freedom: the fit's noise alone.

#include <complex>
#include <cstddef>
#include <limits>
#include <vector>

#include "sim/material.hpp"
#include "sim/scene.hpp"
#include "sim/selective_projection.hpp"

namespace mrnav::sim {

struct ProjectionFix {
  double offset_m = 0.0;         // the object's centre along the axis, from the acquisition's centre
  double uncertainty_m = 0.0;    // 1 sigma
  double amplitude = 0.0;        // a
  double floor = 0.0;            // c
  double residual = 0.0;         // RMS residual / peak of the fitted model
  double explained = 0.0;        // 1 - RSS / sum (|m| - mean)^2
  std::size_t evaluations = 0;   // predictions computed
};

class ProjectionTemplate {
 public:
  // Throws mrnav::Error(kInvalidInput) as SelectiveProjector does.
  ProjectionTemplate(const MagneticObject& object, const Material& medium, double b0_T, const ProjectionAcquisition& acquisition);

  // The predicted magnitude with the object `offset_m` along the axis from the acquisition's centre (a = 1, c = 0).
  std::vector<double> predicted(double offset_m) const;
  // `background_Hz`: the medium's own off-resonance at the object (a field map of the phantom, taken at
  // the tracked position), which moves the lobes by background / (gamma_bar G_read) along the axis; the
  // fix is the object's place. `search_m`: the object is looked for within this distance of the
  // acquisition's centre (its predicted place), the whole field of view by default. Throws
  // kInvalidInput when `measured` has another sample count than the acquisition.
  ProjectionFix fit(const std::vector<std::complex<double>>& measured, double background_Hz = 0.0,
                    double search_m = std::numeric_limits<double>::infinity()) const;

  const ProjectionAcquisition& acquisition() const { return acq_; }

 private:
  ProjectionAcquisition acq_;
  std::vector<std::complex<double>> kspace_;  // of the object at the centre
};

}  // namespace mrnav::sim
