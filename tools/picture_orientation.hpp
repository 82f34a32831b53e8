#pragma once
// 2D pictures of an image plane shown as a scanner console shows them (radiological
// convention): axial with anterior up and the patient's left on the right, coronal with
// superior up and the patient's left on the right, sagittal with superior up and
// anterior on the left; each edge labelled with its patient direction (L/R, A/P, S/I,
// from the geometry's direction cosines) and a scale bar. The pictures of one run then
// agree with each other and with its plots (issue 22: frames put +z at the bottom while
// trajectory.png put it at the top). Only flips: a plane stored with its axes swapped
// keeps them swapped, and its letters say so.

#include <opencv2/core.hpp>
#include <string>

#include "core/volume.hpp"

namespace mrnav::tools {

struct PictureOrientation {
  bool flip_columns = false, flip_rows = false;  // applied to a picture drawn in index order
  std::string left, right, top, bottom;          // the patient direction at each edge after the flips
};

// How to show slices of `g` (its voxel axes i, j across, down).
PictureOrientation console_orientation(const VolumeGeometry& g);

// Flips a picture drawn in index order (any scale) as `o` says.
void orient(cv::Mat& picture, const PictureOrientation& o);

// The four edge letters and a scale bar of a round length (bottom right) on an oriented BGR
// picture whose pixels are `mm_per_px` wide; `margin_px` keeps them clear of a caption line.
void draw_orientation_and_scale(cv::Mat& bgr, const PictureOrientation& o, double mm_per_px, int margin_px = 0);

// The scale bar alone (bottom right; nothing when the pixel size is unknown, <= 0): for pictures
// without a patient orientation (microscope images, registrations).
void draw_scale_bar(cv::Mat& bgr, double mm_per_px, int margin_px = 0);
// A bar's length in the unit a microscope or a scanner shows it in: "50 nm", "500 um", "20 mm".
std::string scale_bar_label(double bar_mm);

}  // namespace mrnav::tools
