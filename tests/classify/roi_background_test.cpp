// Region of interest and background subtraction: what the navigation loop's
// localiser does to every frame before segmentation.

#include <gtest/gtest.h>

#include <algorithm>

#include "classify/background_subtraction.hpp"
#include "classify/region_of_interest.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

VolumeGeometry grid(std::size_t nx, std::size_t ny) {
  VolumeGeometry g;
  g.dims = {nx, ny, 1};
  g.spacing_m = {1e-3, 1e-3, 5e-3};
  return g;
}

TEST(RegionOfInterest, OutsideTakesTheInsidesCentralValuesOnly) {
  Volume<float> img(grid(20, 10), 0.0f);
  Volume<std::uint8_t> roi(grid(20, 10), 0);
  // Inside: the left half, values 0..99 (one voxel each of 0..99); outside: an extreme 1000.
  for (std::size_t j = 0; j < 10; ++j)
    for (std::size_t i = 0; i < 20; ++i) {
      if (i < 10) roi(i, j, 0) = 1, img(i, j, 0) = static_cast<float>(i + 10 * j);
      else img(i, j, 0) = 1000.0f;
    }
  const Volume<float> before = img;
  fill_outside_roi(img, roi);
  std::vector<float> filled;
  for (std::size_t j = 0; j < 10; ++j)
    for (std::size_t i = 0; i < 20; ++i) {
      if (i < 10) EXPECT_EQ(img(i, j, 0), before(i, j, 0)) << "inside is untouched";
      else filled.push_back(img(i, j, 0));
    }
  // Between the 10th and 90th percentile of the inside, and not a constant (the tissue class keeps its spread).
  for (float v : filled) {
    EXPECT_GE(v, 10.0f);
    EXPECT_LT(v, 90.0f);
  }
  const auto [lo, hi] = std::minmax_element(filled.begin(), filled.end());
  EXPECT_GT(*hi - *lo, 40.0f);
  EXPECT_THROW(fill_outside_roi(img, Volume<std::uint8_t>(grid(20, 10), 0)), Error) << "empty mask";
  EXPECT_THROW(fill_outside_roi(img, Volume<std::uint8_t>(grid(10, 10), 1)), Error) << "other dims";
}

TEST(BackgroundSubtraction, FlattensWhatDidNotChangeAndKeepsWhatDid) {
  Volume<float> reference(grid(8, 8), 0.0f), image(grid(8, 8), 0.0f);
  for (std::size_t i = 0; i < reference.voxels().size(); ++i) {
    reference.voxels()[i] = 50.0f + static_cast<float>(i % 7) * 10.0f;  // shading
    image.voxels()[i] = reference.voxels()[i];
  }
  image(3, 4, 0) -= 40.0f;  // a signal void appeared
  subtract_background(image, reference, 100.0f);
  for (std::size_t j = 0; j < 8; ++j)
    for (std::size_t i = 0; i < 8; ++i) EXPECT_FLOAT_EQ(image(i, j, 0), i == 3 && j == 4 ? 60.0f : 100.0f);
  EXPECT_THROW(subtract_background(image, Volume<float>(grid(4, 4), 0.0f), 1.0f), Error);
}

TEST(FrameAveraging, IsTheVoxelwiseMean) {
  std::vector<Volume<float>> frames(3, Volume<float>(grid(4, 2), 0.0f));
  for (std::size_t n = 0; n < 3; ++n)
    for (float& v : frames[n].voxels()) v = static_cast<float>(n * n);  // 0, 1, 4
  const Volume<float> mean = average_frames(frames);
  for (float v : mean.voxels()) EXPECT_FLOAT_EQ(v, 5.0f / 3.0f);
  EXPECT_THROW(average_frames({}), Error);
  frames.push_back(Volume<float>(grid(2, 2), 0.0f));
  EXPECT_THROW(average_frames(frames), Error);
}

}  // namespace
}  // namespace mrnav::classify
