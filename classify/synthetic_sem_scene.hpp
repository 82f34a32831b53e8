#pragma once
// Synthetic SEM scenes of carbon nanotubes on a silicon wafer (thesis 6.1),
// with ground truth per object, for training and testing the cnt-sem preset.
// An appearance model, not electron-optics physics:
//
// - Geometry in the object plane [m]; the pixel size follows the
//   magnification: a frame spans the horizontal field width 114 mm / M
//   (a 1024 px frame at M = 1000 has 111 nm pixels; 800x: 139 nm, 4000x:
//   27.8 nm). The thesis' magnifications refer to a 17" display, so the
//   constant is a choice that puts 10-20 um tubes at 72-720 px.
// - Secondary-electron yield (substrate = 1): a tube or sphere of radius r
//   brightens with the surface tilt at distance d from its axis,
//   y = Y (1 + e (1 / sqrt(1 - (d/r)^2) - 1)), capped at 4 Y (edge
//   brightening). A tube rising out of the focus plane gets a blur sigma that
//   grows linearly from zero at rise_from to blur_at_tip at its second end,
//   rendered as a wider, dimmer profile of the same integrated signal.
// - Objects are unions of capsules (segments with a radius that may change
//   along them: conical tubes, material attached, chaotic debris as a cluster
//   of blobs, spheres as zero-length capsules), supersampled 3 x 3 near edges.
// - Detection: electron counts per pixel ~ Poisson(yield x substrate rate x
//   dwell), then grey = contrast x counts + brightness, rounded and clipped to
//   0..255 (an 8-bit frame), with contrast and brightness drifting linearly
//   over the frame (charging, detector alignment).
//
// Everything is deterministic per seed (std::mt19937).

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "core/volume.hpp"

namespace mrnav::classify {

// Horizontal field width x magnification (a choice, see above) [m].
inline constexpr double kSemFieldWidthAtUnitMagnification_m = 114e-3;
// Object-plane pixel size of a `width_px` wide frame at magnification M [m].
double sem_pixel_size_m(double magnification, std::size_t width_px = 1024);

// A segment with a radius changing linearly from first to second (a capsule:
// distance to the segment below the local radius). first == second: a disc.
struct SemCapsule {
  Eigen::Vector2d first_m = Eigen::Vector2d::Zero();   // object plane, x right, y down, from pixel (0, 0)
  Eigen::Vector2d second_m = Eigen::Vector2d::Zero();
  double radius_first_m = 100e-9;
  double radius_second_m = 100e-9;
  double yield = 3.0;           // SE yield on the axis, substrate = 1
  double edge_gain = 0.5;       // e of the edge brightening
  double rise_from = 1.0;       // fraction of the length where the blur starts (1: in focus)
  double blur_at_tip_m = 0.0;   // blur sigma at `second`
};

struct SemObject {
  std::string class_name;  // "cnt" | "debris"
  std::string kind;        // "tube", "conical_tube", "rising_tube", "tube_with_material", "fragment", "sphere", "chaotic"
  std::vector<SemCapsule> parts;
  // Tubes (cnt and fragment): the axis is parts[0]; the tips are its ends
  // extended by the end radii. Other kinds: the extremes along their longest extent.
  bool crossing = false;   // crosses another tube (the two merge in a segmentation)
  bool isolated = true;    // no other object within SemSceneOptions::min_gap_m
};

struct SemImaging {
  std::size_t width_px = 1024;
  std::size_t height_px = 768;
  double magnification = 2000.0;
  double dwell_time_s = 1e-6;                // per pixel (a 1024 x 768 frame at 1 us: 0.79 s)
  double substrate_electrons_per_s = 4e6;    // detected SE rate on bare substrate
  double contrast_grey_per_electron = 10.0;  // at the top row
  double brightness_grey = 10.0;             // at the top row
  double contrast_drift = 0.0;               // relative change of contrast from the top to the bottom row
  double brightness_drift_grey = 0.0;        // change of brightness from the top to the bottom row
  double substrate_tilt = 0.0;               // relative substrate yield change from the left to the right edge
  double pixel_size_m() const { return sem_pixel_size_m(magnification, width_px); }
};

struct SemScene {
  SemImaging imaging;
  std::vector<SemObject> objects;
};

// Ground truth of one object as the image shows it.
struct SemObjectTruth {
  std::string class_name;
  std::string kind;
  std::array<std::array<double, 2>, 2> endpoints_px{};  // [[x1, y1], [x2, y2]]
  double length_m = 0.0;                               // between the endpoints
  std::array<double, 2> centroid_px{};                 // of the truth pixels (x, y)
  std::array<int, 4> bbox_px{};                        // x0, y0, x1, y1 of the truth pixels, inclusive
  std::size_t pixel_count = 0;                         // pixels whose centre lies inside the object
  bool crossing = false;
  bool isolated = true;
};

struct SemRender {
  Volume<float> image;                 // one slice, grey 0..255, spacing = pixel size
  Volume<std::int32_t> truth_labels;   // 0 substrate, o + 1 for objects[o] (pixel centre inside; later objects on top)
  std::vector<SemObjectTruth> objects; // in SemScene::objects order
};

// Renders the scene; the shot noise comes from `noise_seed`.
SemRender render_sem_scene(const SemScene& scene, unsigned noise_seed);

struct SemSceneOptions {
  std::size_t width_px = 1024, height_px = 768;
  double magnification_min = 800.0, magnification_max = 4000.0;  // log-uniform
  double dwell_min_s = 0.5e-6, dwell_max_s = 3e-6;              // log-uniform
  // Object counts, each uniform in [0, max].
  std::size_t tubes_max = 3;            // isolated CNTs (straight, conical, rising, with material)
  std::size_t crossing_pairs_max = 1;   // two CNTs crossing
  std::size_t touching_max = 1;         // a CNT touching a large debris particle (not isolated)
  std::size_t spheres_max = 4;
  std::size_t chaotic_max = 3;
  std::size_t fragments_max = 3;        // short pieces broken from CNTs: debris
  double tube_length_min_m = 10e-6, tube_length_max_m = 20e-6;
  double tube_diameter_min_m = 150e-9, tube_diameter_max_m = 350e-9;
  double fragment_length_min_m = 0.8e-6, fragment_length_max_m = 4e-6;
  double min_gap_m = 1.5e-6;            // between objects placed apart
  bool drift = true;                    // random brightness / contrast drift and substrate tilt
};

// A random scene; objects that find no room in 400 tries are left out.
SemScene random_sem_scene(const SemSceneOptions& options, std::mt19937& rng);
// A scene of bare substrate (no objects) with random imaging as random_sem_scene.
SemScene bare_substrate_scene(const SemSceneOptions& options, std::mt19937& rng);

}  // namespace mrnav::classify
