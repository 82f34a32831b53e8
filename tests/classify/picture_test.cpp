// picture_from_image: every 2D reader's way from a decoded picture to the
// pipelines' grey volume and colour planes, on one grid.

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "classify/picture.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

TEST(Picture, GreyDepthsScaleToUnitRange) {
  cv::Mat u8(2, 3, CV_8U, cv::Scalar(51)), u16(2, 3, CV_16U, cv::Scalar(13107)), f32(2, 3, CV_32F, cv::Scalar(-4.5));
  u8.at<std::uint8_t>(1, 2) = 255;
  const Picture a = picture_from_image(Image2D{u8, {2e-6, 2e-6}}, "a");
  EXPECT_FALSE(a.rgb);
  EXPECT_EQ(a.grey.dims(), (std::array<std::size_t, 3>{3, 2, 1}));
  EXPECT_FLOAT_EQ(a.grey(0, 0, 0), 0.2f);
  EXPECT_FLOAT_EQ(a.grey(2, 1, 0), 1.0f);  // x is the column, y the row
  EXPECT_FLOAT_EQ(picture_from_image(Image2D{u16, {}}, "b").grey(1, 1, 0), 0.2f);
  EXPECT_FLOAT_EQ(picture_from_image(Image2D{f32, {}}, "c").grey(1, 1, 0), -4.5f);  // floats as given (SEM scans)
  // The plane of image_plane_geometry: square pixels, a slice as thick as a pixel, 1 mm when unknown.
  EXPECT_EQ(a.grey.geometry().spacing_m, Eigen::Vector3d(2e-6, 2e-6, 2e-6));
  EXPECT_EQ(picture_from_image(Image2D{u16, {}}, "b").grey.geometry().spacing_m, Eigen::Vector3d(1e-3, 1e-3, 1e-3));
}

TEST(Picture, ColourPlanesAndGreyShareTheGrid) {
  cv::Mat bgra(2, 2, CV_8UC4, cv::Scalar(255, 0, 51, 7));  // B 1, G 0, R 0.2, alpha dropped
  const Picture p = picture_from_image(Image2D{bgra, {5e-6, 5e-6}}, "colour.png");
  ASSERT_TRUE(p.rgb);
  EXPECT_FLOAT_EQ(p.rgb->planes[0](1, 1, 0), 0.2f);
  EXPECT_FLOAT_EQ(p.rgb->planes[1](1, 1, 0), 0.0f);
  EXPECT_FLOAT_EQ(p.rgb->planes[2](1, 1, 0), 1.0f);
  EXPECT_FLOAT_EQ(p.grey(0, 1, 0), 0.4f);  // the mean of R, G and B
  for (const auto& plane : p.rgb->planes) EXPECT_EQ(plane.geometry().spacing_m, p.grey.geometry().spacing_m);
}

TEST(Picture, RefusesWhatIsNoPictureNamingIt) {
  for (const cv::Mat& bad : {cv::Mat(), cv::Mat(2, 2, CV_8UC2), cv::Mat(2, 2, CV_32SC1), cv::Mat(2, 2, CV_32FC3, cv::Scalar(2.0, 0, 0))}) {
    try {
      picture_from_image(Image2D{bad, {}}, "where.png");
      ADD_FAILURE() << "accepted type " << bad.type();
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find("where.png"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mrnav::classify
