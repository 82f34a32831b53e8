#pragma once
// Capsule localisation in MR volumes (thesis 6.3.3): the capsule-mri
// pipeline (3D EM segmentation on the raw values, 26-connected objects,
// artifact volume and relative mean intensity) and an SVM that tells
// capsule artifacts from air and anatomy. Positions are artifact centroids
// in patient coordinates (LPS), less a position bias that calibration on
// labelled frames measures (mri/localizer_calibration.hpp).
//
// Object classes: "capsule" when the SVM says so and the object's volume lies within a factor 1.5
// of the capsule artifacts' volume range the model was trained on (the training report's
// "capsule_volume_mm3"; no range, no limit); otherwise "background"
// when the object reaches the edge of the volume (the air around the body),
// else "anatomy".

#include <Eigen/Core>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "classify/pipeline.hpp"
#include "classify/svm_classifier.hpp"
#include "core/json.hpp"
#include "core/volume.hpp"

namespace mrnav::mri {

constexpr int kCapsuleLabel = 1;
constexpr int kNonCapsuleLabel = -1;

struct CapsuleDetection {
  Eigen::Vector3d centroid_patient_m = Eigen::Vector3d::Zero();
  double volume_m3 = 0.0;       // artifact volume: voxel count x voxel volume
  double mean_intensity = 0.0;  // raw values of the input
  std::string object_class;     // "capsule" | "background" | "anatomy"
  double score = 0.0;           // > 0 exactly when the class is "capsule" (svm: the decision value, model: the fit's)
  bool touches_border = false;  // the segmented object reaches the volume's edge
  std::string method = "svm";   // "svm" | "model": what placed and classed it
  // The model fit (sim/artifact_fit.hpp) of a "model" detection: 1 sigma of the position along
  // patient x, y, z, and the fit's figures.
  struct Fit {
    Eigen::Vector3d uncertainty_m = Eigen::Vector3d::Zero();
    double residual = 0.0;   // RMS residual / medium level
    double explained = 0.0;  // fraction of the patch's variance the model explains
    int iterations = 0;
    double moment_A_m2 = 0.0;  // of the object the model was made for
  };
  std::optional<Fit> fit;
};

// A DICOM folder or file (one readable series) or a .nrrd file.
Volume<float> read_localize_input(const std::filesystem::path& path);

class CapsuleLocalizer {
 public:
  // Throws mrnav::Error(kInvalidInput) when the model was trained on other features than the pipeline computes.
  CapsuleLocalizer(classify::Pipeline pipeline, classify::SvmClassifier model);
  // The capsule-mri preset with the model built into mrnav (see docs/classify.md).
  static CapsuleLocalizer with_default_model();

  // Every segmented object with its class; an image with no object gives an
  // empty list. Bad volumes (empty, constant, NaN) throw kInvalidInput.
  std::vector<CapsuleDetection> localize(const Volume<float>& volume) const;

  // The artifact centroid's offset from the capsule centre (readout misregistration, the lobes'
  // asymmetry, a 2D slice beside the capsule), subtracted from every reported centroid.
  void set_position_bias(const Eigen::Vector3d& bias_m) { position_bias_m_ = bias_m; }
  // Sets the position bias to the readout-direction bias stored with the model for this sequence type
  // ("gre" | "se"; the model's training report "readout_bias", measured on simulator volumes by
  // `mrnav train --simulated`), in readout pixels times `read_voxel_m`, along `read_axis` (LPS unit
  // vector of the readout gradient's positive direction). Returns false (and leaves the bias) when
  // the model has none for that type. See readout_bias_px for the bandwidth.
  bool correct_readout_bias(const std::string& sequence_type, const Eigen::Vector3d& read_axis, double read_voxel_m,
                            double bandwidth_Hz_per_px = std::numeric_limits<double>::quiet_NaN());
  // The stored readout bias in readout pixels at this pixel bandwidth. An off-resonance field dB
  // moves a spin gamma_bar dB / BW_px pixels along the readout, so the bias is stored as a frequency,
  // "hz" (the offset in pixels times the pixel bandwidth, median over the training objects), and
  // divided by the bandwidth. A model with only "px" (the mean offset in pixels over the training
  // bandwidths), or no bandwidth given (NaN), gives "px" as it is. nullopt: none for the type.
  std::optional<double> readout_bias_px(const std::string& sequence_type, double bandwidth_Hz_per_px) const;
  const Eigen::Vector3d& position_bias() const { return position_bias_m_; }
  const classify::SvmClassifier& model() const { return model_; }
  const classify::Pipeline& pipeline() const { return pipeline_; }

 private:
  classify::Pipeline pipeline_;
  classify::SvmClassifier model_;
  Eigen::Vector3d position_bias_m_ = Eigen::Vector3d::Zero();
};

// The class and score of one segmented object by the SVM model and its volume guard (class comment
// above): `mrnav localize` and `mrnav classify --preset capsule-mri` name objects alike, and the
// score is > 0 exactly for "capsule".
struct CapsuleClass {
  std::string name;
  double score = 0.0;
};
CapsuleClass capsule_class(const classify::ObjectFeatures& object, const classify::SvmPrediction& prediction,
                           const classify::SvmClassifier& model);

json::Json detections_json(const std::vector<CapsuleDetection>& detections);

// The model text built into the binary (mri/default_capsule_model.json).
std::string_view default_capsule_model_text();

// ---- Training -------------------------------------------------------------

struct LabelledVolume {
  std::string name;
  Volume<float> volume;
  std::vector<Eigen::Vector3d> capsule_centers_patient_m;
};

// A folder of NAME.nrrd volumes, each with NAME.json beside it:
//   {"capsules_mm": [[x, y, z], ...]}   (patient LPS, mm; [] for none)
// Throws mrnav::Error naming the file for a missing or bad label file.
std::vector<LabelledVolume> read_training_folder(const std::filesystem::path& folder);
void write_training_volume(const LabelledVolume& volume, const std::filesystem::path& folder);

// Synthetic scenes (classify/synthetic_capsule_scene.hpp): 0-2 capsules and
// 2-4 tissue-like negatives each, deterministic for a seed.
std::vector<LabelledVolume> synthetic_training_set(std::size_t count, unsigned seed);

struct CapsuleTrainingOptions {
  classify::GridSearchOptions grid;
  classify::SvmKernel kernel = classify::SvmKernel::kRbf;
  // An object holding a listed centre but larger than this is the capsule's artifact merged with the
  // air or the phantom (segmented as one object): it is left out of training, neither a clean capsule
  // nor a clean negative, and the report counts it ("capsules_merged"). 0: no limit. 25 cm^3 is twice
  // the largest artifact of the simulator's training objects at 3 T (sim/training_volumes.hpp).
  double max_capsule_volume_m3 = 0.0;
  // A listed centre whose voxel is in no object takes the object voxel nearest within this distance
  // (simulated artifact cores are speckled; `mrnav train --simulated` uses 3 mm). 0: the voxel only.
  double label_search_m = 0.0;
  // Store the capsule objects' volume range in the report ("capsule_volume_mm3"), which turns on the
  // localiser's extrapolation guard for the model (`mrnav train` does; the loop's calibration does not).
  bool store_volume_range = false;
  // libsvm's class weights (C of a class is weight x C), e.g. {{kCapsuleLabel, 0.5}}: fewer false
  // detections for more misses where the two features overlap.
  std::vector<std::pair<int, double>> class_weights;
};

// Runs the pipeline (without classifier) on every volume, labels each object
// (capsule: it holds the voxel nearest to a listed centre), grid-searches
// C and gamma and trains the final model on all objects. The model carries
// the report: counts, missed capsules, grid map, cross-validation confusion.
// A listed centre with no object at it (within `label_search_m`) counts as not segmented.
classify::SvmClassifier train_capsule_model(const classify::Pipeline& pipeline, const std::vector<LabelledVolume>& data,
                                            const CapsuleTrainingOptions& options = {});

}  // namespace mrnav::mri
