#pragma once
// Slab projections (mri::ProjectionExcitation::kSlab): the frame's slice excited on resonance by a
// slice-selective pulse and read along one axis of the frame's plane without phase encoding. Each
// sample sums the slice's water across the other in-plane axis, so the capsule's artifact (its
// void and the signal its field displaces) is a dent in a projection of the whole phantom, not a
// pair of lobes in the dark as an off-resonance projection gives: every spin of the slice carries
// signal, and a projection at the frames' receiver is far above its noise (its sample sums as many
// voxels as the frame has lines, its noise grows as their square root).
//
// The projection is the fast model's (sim/fast_model.hpp FastScanner::projection_now: the ideally
// spoiled steady state at the protocol's TR and flip, the slice profile, the readout's
// misregistration, the spins near the objects in their field, all in the phantom's; the object-free
// projection made once) of a 2D GRE over the frame's
// slice with the protocol's samples, FOV, pixel bandwidth, TE, TR and flip; the readout is centred
// on any point along its axis by a receiver frequency offset (a circular shift of the projection,
// exact for its band-limited samples). Not modelled: the transition between the frames' steady
// state and the projections' when their TR or flip differ (equal ones make it exact).
//
// The fit (SlabProjectionModel) predicts the measured projection as a (T + D(s)): T the phantom's
// projection without the object, D the object's dent made at its predicted place and moved by s
// along the axis (a linear phase of its samples), a complex (the receiver's gain and phase: the
// dent's depth relative to the tissue is the physics'); a and s by least squares (a linear at each
// s; s by a scan over tenths of a sample and a parabola through the best three), predicting the dent
// again where the fix lies more than a sample off.

#include <Eigen/Core>
#include <array>
#include <complex>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "mri/encoding.hpp"
#include "mri/projection.hpp"
#include "sim/projection_fit.hpp"
#include "sim/scene.hpp"
#include "sim/spin_sampler.hpp"

namespace mrnav::sim {

class FastScanner;

// The image axis of `plane` (0: its read axis, 1: its phase axis) a slab projection along the unit
// patient direction `axis` reads; throws kInvalidInput when it is not one of the plane's own axes.
int slab_image_axis(mri::Plane plane, const Eigen::Vector3d& axis);

class SlabProjector {
 public:
  // `frame`: the frame's encoding (plane, centre, slice thickness: a 2D slice or, for 3D frames, their
  // slab). Throws mrnav::Error(kInvalidInput) when the protocol makes no 2D GRE over that slice
  // (naming "projection" and the builder's reason).
  SlabProjector(const Scene& scene, const mri::ProjectionProtocol& protocol, const mri::Encoding& frame,
                const SpinSampling& sampling);
  ~SlabProjector();
  SlabProjector(SlabProjector&&) noexcept;
  SlabProjector& operator=(SlabProjector&&) noexcept;

  int image_axis(const Eigen::Vector3d& axis) const { return slab_image_axis(frame_.plane, axis); }
  void set_object_center(std::size_t index, const Eigen::Vector3d& center_m);
  // The complex projection along `axis` with the objects where they are now, sample n at
  // center_m + (n - N/2) h axis (h = fov / samples), divided like an image (a voxel of the slice
  // gives its value; a sample is the sum of its column's voxels).
  std::vector<std::complex<double>> project(const Eigen::Vector3d& axis, const Eigen::Vector3d& center_m);
  const mri::ProjectionProtocol& protocol() const { return protocol_; }
  const mri::Encoding& frame() const { return frame_; }

 private:
  mri::ProjectionProtocol protocol_;
  mri::Encoding frame_, encoding_;
  std::unique_ptr<FastScanner> scanner_;
};

class SlabProjectionModel {
 public:
  // `scene`: the phantom with the object to track at index `object` (the others are moved out of
  // the way: their dents are not predicted).
  SlabProjectionModel(const Scene& scene, std::size_t object, const mri::ProjectionProtocol& protocol,
                      const mri::Encoding& frame, const SpinSampling& sampling);

  // `measured`: a slab projection along `axis` centred at `center_m`; `predicted_m`: where the
  // object is expected. The fix's offset is from `center_m` along the axis; significance is how much
  // the dent explains in noise units, sqrt((RSS without it - RSS) / sigma^2).
  ProjectionFix fit(const std::vector<std::complex<double>>& measured, const Eigen::Vector3d& axis,
                    const Eigen::Vector3d& center_m, const Eigen::Vector3d& predicted_m, double search_m);

 private:
  SlabProjector projector_;
  std::size_t object_;
  std::size_t objects_;
  // Per image axis, the spectrum of the object-free projection at the frame's centre (moved to each fit's centre).
  std::array<std::optional<std::vector<std::complex<double>>>, 2> tissue_;
};

// The projection moved by `samples` towards higher sample indices (a receiver frequency offset): the
// band-limited samples' Fourier shift, circular.
std::vector<std::complex<double>> shifted_projection(const std::vector<std::complex<double>>& p, double samples);

}  // namespace mrnav::sim
