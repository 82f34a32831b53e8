#pragma once
// One control cycle's MRI frame of the simulated world: the sequence as the
// scanner plays it (the builder's, with each TR stretched by the propulsion
// lobe of the modified FLASH), imaged by the fast artifact model with the
// objects moving during the acquisition, plus receiver noise.
//
// The fast model (and its tissue cache, whose body-susceptibility field is the
// costly part) is built once per distinct sequence; a loop that keeps its
// imaging request pays it once.

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/volume.hpp"
#include "mri/scanner.hpp"
#include "sim/fast_model.hpp"
#include "sim/scene.hpp"

namespace mrnav::sim {

struct FrameImagerOptions {
  SpinSampling sampling{2, 3, 2.0, 0.0, 1};  // 2 x 2 x 3 spins per voxel on the lattice (ideal spoiling)
  FastOptions fast;
  // Receiver noise: magnitude SNR of the brightest tissue (0: no noise).
  double snr = 40.0;
  // The acquisition is split into this many windows with the objects piecewise constant
  // (FastScanner::image_during): 1 images everything at the k-space centre's position.
  std::size_t motion_segments = 4;
  std::uint64_t seed = 1;
};

// The sequence as played: built by its builder with TR = imaging TR + lobe.
struct PlayedSequence {
  std::string name;
  mri::BuiltSequence built;
  FastSequence fast;
  double repetition_s = 0.0;    // TR as played
  double lobe_offset_s = 0.0;   // where in each TR the propulsion lobe starts (after the imaging block)
  double duration_s = 0.0;      // first excitation to the end of the last TR
  double k_center_s = 0.0;      // when the central k-space line is acquired, from the start
};

// Throws mrnav::Error(kInvalidInput) for sequences the fast model cannot image or a lobe that does
// not fit the raster.
PlayedSequence play_sequence(const mri::ImagingRequest& request);

class FrameImager {
 public:
  FrameImager(Scene scene, FrameImagerOptions options);
  ~FrameImager();

  // Prepares (or reuses) the model for this request and returns the sequence as played.
  const PlayedSequence& prepare(const mri::ImagingRequest& request);
  // The magnitude frame with object i at centres(t)[i], t from the start of the acquisition
  // (the sequence of the last prepare()).
  Volume<float> image(const std::function<std::vector<Eigen::Vector3d>(double t_s)>& centres);
  // The frame with the objects at rest at these centres.
  Volume<float> image_at(const std::vector<Eigen::Vector3d>& centres);

  const Scene& scene() const { return scene_; }
  // The voxels of the last prepared frame whose neighbourhood of +-margin voxels in the image plane
  // (and through partitions in 3D) lies in `material` at the voxel centres and across each voxel's
  // whole slice or partition: the localiser's region of interest, with the walls, the slices and
  // partitions they cut, and what lies beyond them left out.
  Volume<std::uint8_t> material_roi(const std::string& material, int margin_voxels) const;
  // The receiver noise of the last prepared frame (sigma per real and imaginary part of a voxel, in
  // the image's units: a voxel of PD 1, fully relaxed, is 1; 0 without noise) and its sequence.
  // Throws kInvalidInput before prepare().
  double noise_sigma() const;
  const PlayedSequence& played() const;
  // Wall time of the last prepare() that built a model (0 when reused) and of the last image().
  double last_prepare_wall_s() const { return prepare_wall_s_; }
  double last_image_wall_s() const { return image_wall_s_; }

 private:
  Volume<float> finish(mri::Image img, std::chrono::steady_clock::time_point t0);

  Scene scene_;
  FrameImagerOptions options_;
  std::string key_;  // the request the model was built for
  PlayedSequence played_;
  std::unique_ptr<FastScanner> model_;
  double noise_sigma_ = 0.0;
  std::uint64_t frames_ = 0;
  double prepare_wall_s_ = 0.0, image_wall_s_ = 0.0;
};

}  // namespace mrnav::sim
