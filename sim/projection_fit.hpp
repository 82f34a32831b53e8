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

#include <Eigen/Core>
#include <complex>
#include <cstddef>
#include <limits>
#include <memory>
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
  double explained = 0.0;        // 1 - RSS / sum (|m| - mean)^2 (coherent: 1 - RSS / sum |m|^2)
  double significance = 0.0;     // the fitted amplitude over its standard error: how surely there are lobes
  std::size_t evaluations = 0;   // predictions computed
};

class ProjectionTemplate {
 public:
  // Throws mrnav::Error(kInvalidInput) as SelectiveProjector does.
  ProjectionTemplate(const MagneticObject& object, const Material& medium, double b0_T, const ProjectionAcquisition& acquisition);
  // A prediction made elsewhere (PhantomProjectionModel): the acquired samples with the object at the
  // acquisition's centre.
  ProjectionTemplate(const ProjectionAcquisition& acquisition, std::vector<std::complex<double>> kspace);

  // The predicted magnitude with the object `offset_m` along the axis from the acquisition's centre (a = 1, c = 0).
  std::vector<double> predicted(double offset_m) const;
  // `background_Hz`: the medium's own off-resonance at the object (a field map of the phantom, taken at
  // the tracked position), which moves the lobes by background / (gamma_bar G_read) along the axis; the
  // fix is the object's place. `search_m`: the object is looked for within this distance of the
  // acquisition's centre (its predicted place), the whole field of view by default. Throws
  // kInvalidInput when `measured` has another sample count than the acquisition.
  ProjectionFix fit(const std::vector<std::complex<double>>& measured, double background_Hz = 0.0,
                    double search_m = std::numeric_limits<double>::infinity()) const;

  // The coherent fit: m_n = alpha T_n(s) with T the complex prediction and alpha complex (the
  // amplitude and the receiver's phase), solved linearly at each s: the matched filter, and the
  // maximum-likelihood place under white complex Gaussian noise. Where the lobes are near the noise
  // the magnitude fit is biased by the noise floor and this is not (the lobes' phase across the
  // object is part of the prediction); it needs a projection whose phase the model predicts up to
  // one constant (no eddy-current or drift phase ramp along it). The uncertainty and significance
  // come from the Jacobian in (s, Re alpha, Im alpha) with the residual's variance per real degree
  // of freedom.
  ProjectionFix fit_coherent(const std::vector<std::complex<double>>& measured, double background_Hz = 0.0,
                             double search_m = std::numeric_limits<double>::infinity()) const;

  const ProjectionAcquisition& acquisition() const { return acq_; }

 private:
  std::vector<std::complex<double>> predicted_complex(double offset_m) const;
  // The best whole-sample shift within the search (by `rss_of_roll(j)`, j the roll of the centred
  // prediction to sample i), refined by golden section on `rss(s)` within one sample; evaluations counted.
  template <typename RollRss, typename Rss>
  double locate(double shift_m, double search_m, const RollRss& rss_of_roll, const Rss& rss, std::size_t& evaluations) const;
  ProjectionAcquisition acq_;
  std::vector<std::complex<double>> kspace_;  // of the object at the centre
};

// The prediction made in the phantom itself: the object's projection at its predicted place with the
// phantom's own field on every spin (its misregistration and its phase at TE, which differ between
// the lobes along B0 by tens of Hz, most of a radian at TE 4.5 ms) and the phantom's walls and water
// surface cutting the lobes (SelectiveProjector on the phantom's scene, steady state), moved rigidly
// by the linear phase for the coherent fit, then made again at the fix when that lies more than a
// sample from the prediction. Costs a prediction (about a millisecond) per fit and per re-prediction.
class PhantomProjectionModel {
 public:
  // `scene`: the phantom with the object to track at index `object` (the others are left out: their
  // lobes are not predicted); its background field is computed here, once.
  PhantomProjectionModel(const Scene& scene, std::size_t object, const ProjectionAcquisition& protocol);
  ~PhantomProjectionModel();

  // `measured`: a projection along the unit `axis` centred at `center_m`, the object's predicted place.
  // The fix's offset is from `center_m` along the axis.
  ProjectionFix fit(const std::vector<std::complex<double>>& measured, const Eigen::Vector3d& axis, const Eigen::Vector3d& center_m,
                    double search_m);

 private:
  std::unique_ptr<SelectiveProjector> projector_;
};

}  // namespace mrnav::sim
