// The console orientation of 2D pictures (tools/picture_orientation.hpp): the flips and the edge
// letters of axial, coronal and sagittal planes as DICOM stores them, the parcours' frames
// (coronal, stored with +z down: shown superior up, as trajectory.png draws z), an oblique plane,
// a plane stored with its axes swapped, and the scale bar drawn inside the picture.

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "tools/picture_orientation.hpp"

namespace mrnav::tools {
namespace {

VolumeGeometry plane(const Eigen::Vector3d& across, const Eigen::Vector3d& down) {
  VolumeGeometry g;
  g.dims = {4, 3, 1};
  g.direction.col(0) = across.normalized();
  g.direction.col(1) = down.normalized();
  g.direction.col(2) = across.cross(down).normalized();
  return g;
}

void expect_letters(const PictureOrientation& o, const char* left, const char* right, const char* top, const char* bottom) {
  EXPECT_EQ(o.left, left);
  EXPECT_EQ(o.right, right);
  EXPECT_EQ(o.top, top);
  EXPECT_EQ(o.bottom, bottom);
}

TEST(PictureOrientation, DicomStandardPlanesAreShownAsStored) {
  const PictureOrientation axial = console_orientation(plane({1, 0, 0}, {0, 1, 0}));
  EXPECT_FALSE(axial.flip_columns || axial.flip_rows);
  expect_letters(axial, "R", "L", "A", "P");
  const PictureOrientation coronal = console_orientation(plane({1, 0, 0}, {0, 0, -1}));
  EXPECT_FALSE(coronal.flip_columns || coronal.flip_rows);
  expect_letters(coronal, "R", "L", "S", "I");
  const PictureOrientation sagittal = console_orientation(plane({0, 1, 0}, {0, 0, -1}));
  EXPECT_FALSE(sagittal.flip_columns || sagittal.flip_rows);
  expect_letters(sagittal, "A", "P", "S", "I");
}

TEST(PictureOrientation, ParcoursFramesAreFlippedSuperiorUp) {
  const PictureOrientation o = console_orientation(plane({1, 0, 0}, {0, 0, 1}));  // 1\0\0\0\0\1
  EXPECT_FALSE(o.flip_columns);
  EXPECT_TRUE(o.flip_rows);
  expect_letters(o, "R", "L", "S", "I");
  cv::Mat m = (cv::Mat_<unsigned char>(2, 2) << 1, 2, 3, 4);
  orient(m, o);
  EXPECT_EQ(m.at<unsigned char>(0, 0), 3);  // the last stored row (most superior) is now on top
}

TEST(PictureOrientation, ObliqueAndSwappedPlanesSayWhatTheyShow) {
  // Axial turned 30 degrees about z: the right edge points mostly left, partly posterior.
  const double c = std::cos(0.5236), s = std::sin(0.5236);
  const PictureOrientation oblique = console_orientation(plane({c, s, 0}, {-s, c, 0}));
  EXPECT_EQ(oblique.right, "LP");
  EXPECT_EQ(oblique.top, "AL");
  // Coronal stored with its axes swapped (i along z, j along x): only flips, each axis toward the
  // direction its edge would have after a transpose (S left, patient's left at the bottom), and the
  // letters say so.
  const PictureOrientation swapped = console_orientation(plane({0, 0, 1}, {1, 0, 0}));
  EXPECT_TRUE(swapped.flip_columns);
  EXPECT_FALSE(swapped.flip_rows);
  expect_letters(swapped, "S", "I", "R", "L");
}

TEST(PictureOrientation, LettersAndScaleBarAreDrawnInside) {
  cv::Mat bgr(200, 300, CV_8UC3, cv::Scalar::all(0));
  draw_orientation_and_scale(bgr, console_orientation(plane({1, 0, 0}, {0, 1, 0})), 0.5);  // 150 x 100 mm
  // Something was drawn near each edge and on the bar's row (bottom right).
  EXPECT_GT(cv::countNonZero(bgr(cv::Rect(140, 0, 20, 20)).reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(bgr(cv::Rect(0, 90, 20, 20)).reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(bgr(cv::Rect(280, 90, 20, 20)).reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(bgr(cv::Rect(200, 180, 86, 12)).reshape(1)), 0);  // 20 mm = 40 px of the fifth (30 mm)
}

TEST(PictureOrientation, AScaleBarAloneOnlyWhereThePixelSizeIsKnownInTheImagesUnit) {
  cv::Mat bgr(200, 300, CV_8UC3, cv::Scalar::all(0));
  draw_scale_bar(bgr, 0.0);  // unknown: nothing
  EXPECT_EQ(cv::countNonZero(bgr.reshape(1)), 0);
  draw_scale_bar(bgr, 5e-5);  // 50 nm pixels: 15 um wide, a 2 um bar (40 px)
  EXPECT_GT(cv::countNonZero(bgr(cv::Rect(200, 180, 86, 12)).reshape(1)), 0);
  EXPECT_EQ(cv::countNonZero(bgr(cv::Rect(0, 0, 200, 150)).reshape(1)), 0);
  EXPECT_EQ(scale_bar_label(2e-3), "2 um");
  EXPECT_EQ(scale_bar_label(5e-5), "50 nm");
  EXPECT_EQ(scale_bar_label(20.0), "20 mm");
}

}  // namespace
}  // namespace mrnav::tools
