#pragma once
// A synthetic optical-microscope stream of the thesis' oocyte quality check
// (ch. 6.2.2): a glass tube along x in a 4.74 mm wide field of view
// (640 x 480 frames, 7.4 um pixels), white LED background, 60 fps, 3 ms
// exposure, Xenopus oocytes of about 1 mm flowing at about 30 mm/s (so
// 67 px per frame and up to 10 frames in view) with a dark (animal) and a
// bright (vegetal) pole, oocytes with external damage (irregular outline,
// a torn notch) and fragments of blasted oocytes. Not optics: each object is
// a transmission map (poles, a darker refracting rim) on a vignetted
// background, squashed slightly across the tube (its curved surface
// distorts, so no oocyte is perfectly round in the image; the outline of a
// damaged oocyte or a fragment has R2D <= 0.88, of an intact one >= 0.96), boxcar motion
// blur over the exposure's displacement along x, shadows on the tube walls
// next to a passing object, a slow illumination drift, Gaussian camera noise
// and 8-bit quantisation (the background is saturated, as in the thesis). Everything is deterministic per seed and frame
// index, so any frame can be rendered on its own.
//
// Frame values are in [0, 1] (8-bit grey / 255). Coordinates: x right
// (column), y down (row), pixel centres at integers.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/volume.hpp"

namespace mrnav::classify {

enum class OocyteKind { kViable, kDamaged, kFragment };
std::string to_string(OocyteKind kind);            // "oocyte" | "damaged" | "fragment"
std::string class_name_of(OocyteKind kind);        // "viable" | "defect"

struct OocyteStreamOptions {
  std::size_t frames = 600;
  std::size_t width_px = 640, height_px = 480;
  double field_width_m = 4.74e-3;  // thesis 6.2.2
  double fps = 60.0;
  double exposure_s = 3e-3;
  double mean_speed_m_s = 30e-3;
  double speed_spread = 0.15;       // each object's speed: mean x (1 +- spread), uniform
  double oocyte_diameter_m = 1.0e-3;
  double tube_inner_diameter_m = 2.1e-3;
  double tube_wall_m = 0.15e-3;
  double viable_fraction = 0.5;      // of the objects; the rest are defects
  double fragment_fraction = 0.5;    // of the defects; the rest are damaged oocytes
  // White background at the centre before clipping: > 1 saturates it (thesis
  // 6.2.2: so the difference image is almost noise-free and contours sharp).
  double background_level = 1.08;
  double noise_sigma = 0.01;         // camera noise, before 8-bit quantisation
  double drift_amplitude = 0.02;     // illumination: 1 + a sin(2 pi t / drift_period_s)
  double drift_period_s = 7.0;
  double gap_m = 0.3e-3;             // least free space between consecutive objects
  unsigned seed = 1;
};

// One object of the stream (its whole passage).
struct SyntheticOocyte {
  int track_id = 0;           // 1, 2, ... in order of entry
  OocyteKind kind = OocyteKind::kViable;
  double radius_px = 0.0;     // mean outline radius
  double squash = 1.0;        // y radius / x radius (tube distortion)
  std::vector<double> outline_gain;  // radius factor per outline angle sample (kOutlineSamples)
  double dark_transmission = 0.25, bright_transmission = 0.65;
  double pole_angle_rad = 0.0;       // direction from the centre toward the dark pole at t = 0
  double pole_spin_rad_per_s = 0.0;  // the cell rolls a little in the flow
  double pole_offset = 0.0;          // pole boundary's distance from the centre along that direction / radius
  double entry_time_s = 0.0;         // its leading edge crosses x = -0.5 then
  double speed_px_per_s = 0.0;
  double y_px = 0.0;                 // centre row
  double drift_y_px_per_s = 0.0;
  static constexpr std::size_t kOutlineSamples = 720;
};

// Ground truth of one object in one frame, at mid-exposure, from the
// object's own outline (coverage >= 1/2).
struct OocyteTruth {
  int track_id = 0;
  OocyteKind kind = OocyteKind::kViable;
  std::string class_name;                 // "viable" | "defect"
  std::array<double, 2> centroid_px{};    // x, y
  std::array<int, 4> bbox_px{};           // x0, y0, x1, y1 inclusive, clipped to the frame
  std::size_t area_px = 0;                // pixels in the frame
  bool fully_in_view = false;             // no part outside the frame
  // The pole boundary: the line through boundary_point_px with normal
  // pointing to the dark pole at pole_orientation_deg (atan2(dy, dx), y down).
  double pole_orientation_deg = 0.0;
  std::array<double, 2> boundary_point_px{};
  std::size_t dark_area_px = 0, bright_area_px = 0;
};

struct OocyteFrame {
  std::size_t index = 0;
  double time_s = 0.0;
  Volume<float> grey;  // one slice, spacing = pixel size
  std::vector<OocyteTruth> objects;  // those at least partly in the frame
};

class SyntheticOocyteStream {
 public:
  explicit SyntheticOocyteStream(const OocyteStreamOptions& options);

  const OocyteStreamOptions& options() const { return options_; }
  double pixel_size_m() const;
  VolumeGeometry geometry() const;
  std::size_t frame_count() const { return options_.frames; }
  const std::vector<SyntheticOocyte>& objects() const { return objects_; }
  // Rows of the tube's inner wall surfaces (top, bottom).
  std::array<double, 2> tube_inner_rows_px() const;

  // The calibration frame: the empty tube (mean of 8 noisy exposures at t = 0, quantised).
  Volume<float> calibration() const;
  // Frame `index` (< frame_count(); kInvalidInput otherwise).
  OocyteFrame frame(std::size_t index) const;
  // Track ids that are fully in view in at least one frame (what a held-out
  // test expects one decision for).
  std::vector<int> fully_seen_tracks() const;

 private:
  void render_background(Volume<float>& image, double gain) const;
  OocyteFrame render(std::size_t index, bool with_noise, unsigned noise_stream) const;
  OocyteStreamOptions options_;
  std::vector<SyntheticOocyte> objects_;
  std::vector<float> noise_;  // unit normals
};

}  // namespace mrnav::classify
