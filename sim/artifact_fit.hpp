#pragma once
// Model-based localisation (SMART-tracking-like: the image against fast simulations of the object's
// artifact): the position of a magnetic object fitted to a magnitude volume by nonlinear least
// squares on the forward model of sim/artifact_model.hpp, with the medium's level as a linear
// parameter solved at every step (variable projection). Levenberg-Marquardt in Eigen, numerical
// Jacobian (2-3 parameters, one inverse FFT of the patch per evaluation): Ceres would add a
// dependency for a problem this small and gives the same covariance.
//
// The fit starts at the nearest voxel to a start position (a segmented candidate's centroid), first
// on whole-voxel shifts within +-2 voxels (a shift of the predicted patch), then LM on the sub-voxel
// position. The uncertainty is the fit's covariance sigma^2 (J^T J)^-1, sigma^2 from the residual;
// along the normal of a single 2D slice (not observable) it is the slice profile's sd, thickness/sqrt(12),
// unless the object's offset from the slice is known (ArtifactAcquisition::slice_offset_known).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "core/volume.hpp"
#include "mri/capsule_localizer.hpp"
#include "sim/artifact_model.hpp"

namespace mrnav::sim {

struct ArtifactFitOptions {
  int max_iterations = 30;
  // A candidate is the object when the fit explains at least this fraction of the patch's variance
  // (1 - RSS / sum (y - mean y)^2): the model cannot make a flat patch (noise alone explains <= 0),
  // and a wall or the air explain little of it. Noise lowers it for the object too: 0.72-0.85 at
  // SNR 20, 0.8-0.94 at SNR 40 (tests/sim/artifact_fit_test.cpp).
  double min_explained = 0.45;
  // Fit the object's motion during the acquisition too (sequential line order; 2D in plane, 3D along
  // every axis; the position is then the one at the k-space centre line). For frames of a moving
  // capsule (the navigation loop).
  bool fit_motion = false;
  // With fit_motion: the motion expected over the frame (volume axes, first k-space line to last: a
  // track's velocity times the lines' duration). The whole-voxel search then runs from rest and from
  // it, and LM starts from the better: from rest alone, 5 voxels of motion along the phase axis fall
  // into a wrong minimum (4-8 mm off on half the frames of a capsule moving along B0).
  std::optional<Eigen::Vector3d> motion_prior_vox;
};

struct ArtifactFit {
  bool valid = false;              // false: too few voxels of the patch in the volume (and mask)
  Eigen::Vector3d position_patient_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d uncertainty_m = Eigen::Vector3d::Zero();  // 1 sigma along patient x, y, z
  double medium_level = 0.0;       // the fitted uniform medium's magnitude, in image units
  double residual = 0.0;           // RMS residual over the patch / medium_level
  double explained = 0.0;          // 1 - RSS / sum (y - mean y)^2
  Eigen::Vector3d motion_vox = Eigen::Vector3d::Zero();  // fit_motion: first to last line, volume axes
  int iterations = 0;              // LM steps tried
  bool converged = false;          // the last step moved less than 1e-3 voxel
  std::size_t voxels = 0;          // of the patch inside the volume (and mask)
};

// `mask`: where the volume may be compared (the fluid's region of interest), same grid, nonzero = use.
ArtifactFit fit_artifact(const ArtifactModel& model, const Volume<float>& volume, const Eigen::Vector3d& start_patient_m,
                         const Volume<std::uint8_t>* mask = nullptr, const ArtifactFitOptions& options = {});

// Where the volume looks most like the object's artifact, for when the segmentation finds nothing:
// the cross-correlation (by FFT over the whole volume) of the predicted artifact's deviation from
// the medium with the volume's deviation from its median (voxels outside `mask` count 0), and its
// `count` highest peaks at least a quarter of the model's patch apart, as patient positions. Empty
// for volumes above 2^24 voxels.
std::vector<Eigen::Vector3d> template_peaks(const ArtifactModel& model, const Volume<float>& volume,
                                            const Volume<std::uint8_t>* mask, std::size_t count);

// The model method of `mrnav localize` and the loop: every object the segmentation finds (the SVM's
// candidates, whatever their class) is fitted from its raw centroid; a fit that explains the patch is
// the object ("capsule", score = explained - min_explained > 0), fits that converge to the same place
// (lobes of one artifact segmented apart) are one detection. Other objects keep their segmentation
// centroid and a non-capsule class. At most `max_candidates` objects are fitted, those whose
// whole-voxel match of the predicted artifact explains most first. When no object's match explains
// fit.min_explained (the segmentation found nothing, or merged the void into a large region, as at
// SNR 400 and more), template_peaks gives candidates too.
struct ModelLocalizeOptions {
  ArtifactFitOptions fit;
  std::size_t max_candidates = 32;
  // The medium's own off-resonance at a place (a field map; Hz), where known: it moves the whole
  // artifact along the readout by f / BW_px pixels, which no fit can tell from a move, so the
  // fitted position is moved back by it. Empty: none.
  std::function<double(const Eigen::Vector3d& p_patient_m)> background_Hz;
};
std::vector<mri::CapsuleDetection> localize_by_model(const mri::CapsuleLocalizer& segmentation, const ArtifactModel& model,
                                                     const Volume<float>& volume, const Volume<std::uint8_t>* mask = nullptr,
                                                     const ModelLocalizeOptions& options = {});

// The same with the object's moment fitted too, on a log grid: a model per moment `scales` x the
// object's (its magnetisation scaled: the void is the object's), each fitted detection kept from the
// model that explains it best (its fit's moment_A_m2 says which); a weaker fit within a quarter of a
// better one's patch is a lobe of the same artifact and dropped. Objects no model calls a capsule
// are reported as the first scale's run reports them. Cost: one model and one localisation per scale.
std::vector<mri::CapsuleDetection> localize_by_model_and_moment(const mri::CapsuleLocalizer& segmentation,
                                                                const MagneticObject& object, const Material& medium,
                                                                const ArtifactAcquisition& acquisition,
                                                                const Volume<float>& volume, const std::vector<double>& scales,
                                                                const ModelLocalizeOptions& options = {});

}  // namespace mrnav::sim
