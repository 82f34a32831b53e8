// The features added for 2D microscopy against closed forms: bending energy
// of digital discs (1/r^2 within the stated discretisation bias), projected
// size P_A = k sqrt(n) / M, GLCM properties of checkerboards and stripes
// computed by hand, circular hue statistics.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "classify/contour.hpp"
#include "classify/feature_kind.hpp"
#include "classify/texture.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

VolumeGeometry plane(std::size_t nx, std::size_t ny, double pixel_m = 1e-3) {
  VolumeGeometry g;
  g.dims = {nx, ny, 1};
  g.spacing_m = {pixel_m, pixel_m, 1e-3};
  return g;
}

Mask disc_mask(const VolumeGeometry& g, double cx, double cy, double r_px) {
  Mask m(g, 0);
  for (std::size_t j = 0; j < g.dims[1]; ++j)
    for (std::size_t i = 0; i < g.dims[0]; ++i)
      if (std::hypot(double(i) - cx, double(j) - cy) <= r_px) m(i, j, 0) = 1;
  return m;
}

TEST(BendingEnergy, ADiscGivesOneOverRSquaredWithinTheChainBias) {
  for (double r : {10.0, 20.0, 40.0, 80.0}) {
    const auto n = static_cast<std::size_t>(2 * r + 10);
    const double pixel_m = 5e-6;  // physical units: E in 1/m^2 scales with 1/pixel^2
    const VolumeGeometry g = plane(n, n, pixel_m);
    const ComponentSet set = label_components(disc_mask(g, 0.5 * double(n - 1) + 0.3, 0.5 * double(n - 1) - 0.17, r), Connectivity::k8);
    ASSERT_EQ(set.components.size(), 1u);
    const double e_r2 = bending_energy_per_length(set.components[0], g) * (r * pixel_m) * (r * pixel_m);
    // contour.hpp: the centre chain lies ~half a pixel inside r (+1/r) and the
    // smoothing shrinks the circle (+c^2/r = 0.64/r): E r^2 = 1 + ~1.8/r. Bound: 1 + 2.5/r.
    EXPECT_GT(e_r2, 1.0) << r;
    EXPECT_LT(e_r2, 1.0 + 2.5 / r) << r;
  }
}

TEST(BendingEnergy, CornersRaiseItAndTheBoundaryChainIsClosed) {
  const VolumeGeometry g = plane(60, 60);
  Mask square(g, 0);
  for (std::size_t j = 10; j < 46; ++j)
    for (std::size_t i = 10; i < 46; ++i) square(i, j, 0) = 1;
  const ComponentSet sq = label_components(square, Connectivity::k8);
  const ComponentSet disc = label_components(disc_mask(g, 29.5, 29.5, 36.0 / std::sqrt(std::numbers::pi)), Connectivity::k8);
  // Same area; the square's curvature sits in four corners: E is larger.
  EXPECT_GT(bending_energy_per_length(sq.components[0], g), 1.5 * bending_energy_per_length(disc.components[0], g));
  const auto chain = outer_boundary(sq.components[0], g);
  EXPECT_EQ(chain.size(), 4u * 35u);  // the 36 x 36 square's boundary pixels
  for (std::size_t i = 0; i < chain.size(); ++i) EXPECT_LE((chain[(i + 1) % chain.size()] - chain[i]).norm(), std::sqrt(2.0) + 1e-12);
  EXPECT_THROW(bending_energy_per_length(sq.components[0], g, 0.0), Error);
}

TEST(ObjectFeatures2D, ProjectedSizeAndBendingEnergyAsNamedFeatures) {
  const VolumeGeometry g = plane(40, 40, 2e-6);
  const ComponentSet set = label_components(disc_mask(g, 19.5, 19.5, 12.0), Connectivity::k8);
  FeatureOptions o;
  o.magnification = 4.0;
  const auto f = compute_object_features(set, Volume<float>(g, 1.0f), o).at(0);
  // P_A = k sqrt(n) / M with k = 2 um: exactly, in mm.
  EXPECT_DOUBLE_EQ(feature_value(f, "projected_size_mm"), 2e-3 * std::sqrt(double(f.voxel_count)) / 4.0);
  const double r_mm = 12.0 * 2e-3;
  EXPECT_NEAR(feature_value(f, "bending_energy_per_mm2") * r_mm * r_mm, 1.0, 2.5 / 12.0);
  EXPECT_THROW(feature_value(f, "glcm_contrast"), Error);  // not requested
  EXPECT_THROW(feature_value(f, "hue_mean_deg"), Error);
  o.magnification = 0.0;
  EXPECT_THROW(compute_object_features(set, Volume<float>(g, 1.0f), o), Error);
}

// The whole image as one object.
ComponentSet whole(const VolumeGeometry& g) { return label_components(Mask(g, 1), Connectivity::k8); }

TEST(Glcm, CheckerboardAndStripesMatchHandComputedMatrices) {
  const VolumeGeometry g = plane(9, 9);
  Volume<float> checker(g), stripes1(g), stripes2(g);
  for (std::size_t j = 0; j < 9; ++j)
    for (std::size_t i = 0; i < 9; ++i) {
      checker(i, j, 0) = float((i + j) % 2);
      stripes1(i, j, 0) = float(i % 2);        // vertical stripes, 1 px
      stripes2(i, j, 0) = float((i / 2) % 2);  // vertical stripes, 2 px
    }
  GlcmOptions horizontal;
  horizontal.levels = 2;
  horizontal.offsets = {{1, 0, 0}};
  GlcmOptions diagonal = horizontal;
  diagonal.offsets = {{1, 1, 0}};
  GlcmOptions vertical = horizontal;
  vertical.offsets = {{0, 1, 0}};
  // Every horizontal pair of the checkerboard differs: p = [[0, .5], [.5, 0]].
  GlcmTexture t = glcm_texture(whole(g), checker, horizontal).at(0);
  EXPECT_DOUBLE_EQ(t.contrast, 1.0);
  EXPECT_DOUBLE_EQ(t.correlation, -1.0);
  EXPECT_DOUBLE_EQ(t.energy, 0.5);
  EXPECT_DOUBLE_EQ(t.homogeneity, 0.5);
  EXPECT_EQ(t.pairs, 8u * 9u);
  // Diagonal pairs are equal: p = [[.5 +- e, 0], [0, .5 -+ e]]; 8x8 pairs, 32 of each colour.
  t = glcm_texture(whole(g), checker, diagonal).at(0);
  EXPECT_DOUBLE_EQ(t.contrast, 0.0);
  EXPECT_DOUBLE_EQ(t.correlation, 1.0);
  EXPECT_DOUBLE_EQ(t.energy, 0.5);
  EXPECT_DOUBLE_EQ(t.homogeneity, 1.0);
  // 1-px stripes: horizontally like the checkerboard, vertically constant pairs.
  t = glcm_texture(whole(g), stripes1, horizontal).at(0);
  EXPECT_DOUBLE_EQ(t.contrast, 1.0);
  t = glcm_texture(whole(g), stripes1, vertical).at(0);
  EXPECT_DOUBLE_EQ(t.contrast, 0.0);
  EXPECT_DOUBLE_EQ(t.correlation, 1.0);
  // 2-px stripes 0 0 1 1 0 0 1 1 0 along x: of the 8 horizontal pairs per
  // row, those starting at x = 0, 2, 4, 6 are equal ((0,0) at 0 and 4, (1,1)
  // at 2 and 6), those at 1, 3, 5, 7 differ; p =
  // [[.25, .25], [.25, .25]] -> contrast .5, correlation 0, energy .25, homogeneity .75.
  t = glcm_texture(whole(g), stripes2, horizontal).at(0);
  EXPECT_DOUBLE_EQ(t.contrast, 0.5);
  EXPECT_NEAR(t.correlation, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(t.energy, 0.25);
  EXPECT_DOUBLE_EQ(t.homogeneity, 0.75);
  // Averaged over offsets: checkerboard horizontal (contrast 1) and diagonal (0).
  GlcmOptions both = horizontal;
  both.offsets = {{1, 0, 0}, {1, 1, 0}};
  EXPECT_DOUBLE_EQ(glcm_texture(whole(g), checker, both).at(0).contrast, 0.5);
}

TEST(Glcm, PairsStayInsideTheObjectAndBadOptionsAreRefused) {
  const VolumeGeometry g = plane(10, 4);
  Volume<float> image(g, 0.0f);
  Mask m(g, 0);
  for (std::size_t i = 0; i < 4; ++i) m(i, 1, 0) = 1;  // object: a row of 4 constant pixels
  for (std::size_t i = 4; i < 10; ++i) image(i, 1, 0) = 1.0f;  // bright outside, next to it
  GlcmOptions o;
  o.offsets = {{1, 0, 0}};
  const GlcmTexture t = glcm_texture(label_components(m, Connectivity::k8), image, o).at(0);
  EXPECT_EQ(t.pairs, 3u);  // (0,1), (1,2), (2,3): the pair reaching the bright pixel 4 is outside
  EXPECT_DOUBLE_EQ(t.contrast, 0.0);
  EXPECT_DOUBLE_EQ(t.energy, 1.0);
  EXPECT_DOUBLE_EQ(t.correlation, 1.0);  // constant object
  o.levels = 1;
  EXPECT_THROW(glcm_texture(label_components(m, Connectivity::k8), image, o), Error);
  o.levels = 8;
  o.offsets = {{0, 0, 0}};
  EXPECT_THROW(glcm_texture(label_components(m, Connectivity::k8), image, o), Error);
}

TEST(HsvStatistics, CircularHueMeanAcrossTheWrapAndPlainSV) {
  const VolumeGeometry g = plane(4, 1);
  ColorImage hsv{{Volume<float>(g), Volume<float>(g), Volume<float>(g)}};
  const float hues[4] = {350.0f, 10.0f, 350.0f, 10.0f};
  const float sat[4] = {0.2f, 0.4f, 0.6f, 0.8f};
  for (std::size_t i = 0; i < 4; ++i) {
    hsv.planes[0](i, 0, 0) = hues[i];
    hsv.planes[1](i, 0, 0) = sat[i];
    hsv.planes[2](i, 0, 0) = 0.5f;
  }
  const ComponentSet set = label_components(Mask(g, 1), Connectivity::k8);
  const HsvStatistics st = hsv_statistics(set, hsv).at(0);
  // Mean direction of +-10 degrees is 0 (not 180); R = cos 10 deg, std = sqrt(-2 ln R).
  EXPECT_NEAR(std::min(st.hue_mean_deg, 360.0 - st.hue_mean_deg), 0.0, 1e-4);
  const double R = std::cos(10.0 * std::numbers::pi / 180.0);
  EXPECT_NEAR(st.hue_std_deg, std::sqrt(-2.0 * std::log(R)) * 180.0 / std::numbers::pi, 1e-3);
  EXPECT_NEAR(st.saturation_mean, 0.5, 1e-6);
  EXPECT_NEAR(st.saturation_std, std::sqrt(0.05), 1e-6);  // population std of .2 .4 .6 .8
  EXPECT_NEAR(st.value_mean, 0.5, 1e-6);
  EXPECT_NEAR(st.value_std, 0.0, 1e-6);
  FeatureOptions o;
  o.hsv = &hsv;
  const auto f = compute_object_features(set, hsv.planes[2], o).at(0);
  EXPECT_NEAR(feature_value(f, "saturation_mean"), 0.5, 1e-6);
}

}  // namespace
}  // namespace mrnav::classify
