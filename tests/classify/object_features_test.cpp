// Features against closed forms: spheres, discs, ellipses, lines, and
// intensity moments of known distributions.

#include "classify/object_features.hpp"
#include "classify/feature_kind.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {
constexpr double kPi = std::numbers::pi;

struct Scene {
  Mask mask;
  Volume<float> image;
};

// Voxels whose centre (in patient space) satisfies `inside`.
template <typename F>
Scene rasterize(const VolumeGeometry& g, F inside) {
  Scene s{Mask(g, 0), Volume<float>(g, 1.0f)};
  for (std::size_t k = 0; k < g.dims[2]; ++k)
    for (std::size_t j = 0; j < g.dims[1]; ++j)
      for (std::size_t i = 0; i < g.dims[0]; ++i)
        if (inside(g.index_to_patient(Eigen::Vector3d(double(i), double(j), double(k))))) s.mask(i, j, k) = 1;
  return s;
}

ObjectFeatures only_object(const Scene& s, Connectivity c) {
  const ComponentSet set = label_components(s.mask, c);
  EXPECT_EQ(set.components.size(), 1u);
  return compute_object_features(set, s.image).at(0);
}

VolumeGeometry grid(std::array<std::size_t, 3> dims, Eigen::Vector3d spacing_m) {
  VolumeGeometry g;
  g.dims = dims;
  g.spacing_m = spacing_m;
  // Centred at a patient offset and tilted, so nothing relies on identity geometry.
  g.direction = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d half(0.5 * double(dims[0] - 1), 0.5 * double(dims[1] - 1), 0.5 * double(dims[2] - 1));
  g.origin_m = Eigen::Vector3d(0.02, -0.01, 0.05) - g.direction * spacing_m.asDiagonal() * half;
  return g;
}

class SphereTest : public ::testing::TestWithParam<Eigen::Vector3d> {};

TEST_P(SphereTest, VolumeSurfaceRoundnessCentroid) {
  const Eigen::Vector3d spacing = GetParam();
  const double r = 0.012;  // 12 mm: 12-24 voxels across the radius
  const Eigen::Vector3d centre(0.021, -0.0095, 0.0507);
  const auto dims_for = [&](double s) { return static_cast<std::size_t>(std::ceil(2.6 * r / s)) | 1u; };
  const VolumeGeometry g = grid({dims_for(spacing[0]), dims_for(spacing[1]), dims_for(spacing[2])}, spacing);
  const ObjectFeatures f = only_object(rasterize(g, [&](const Eigen::Vector3d& p) { return (p - centre).norm() <= r; }),
                                       Connectivity::k26);
  // Digitisation: the lattice-point count of a ball of radius 12-24 voxels
  // is within ~1 % of its volume; Crofton crossings are unbiased for a
  // sphere up to lattice effects of ~2 %; roundness combines them (V / S^1.5).
  EXPECT_NEAR(f.volume_m3 / (4.0 / 3.0 * kPi * r * r * r), 1.0, 0.01);
  EXPECT_NEAR(f.surface_area_m2 / (4.0 * kPi * r * r), 1.0, 0.02);
  EXPECT_NEAR(f.roundness, 1.0, 0.04);
  EXPECT_LT(f.pc_e, 0.02);
  // The centroid of a symmetric voxel set is the centre to a fraction of a voxel.
  EXPECT_LT((f.centroid_patient_m - centre).norm(), 0.1 * spacing.minCoeff());
  EXPECT_FALSE(f.touches_border);
}

INSTANTIATE_TEST_SUITE_P(Spacings, SphereTest,
                         ::testing::Values(Eigen::Vector3d(1e-3, 1e-3, 1e-3), Eigen::Vector3d(0.5e-3, 0.5e-3, 1e-3),
                                           Eigen::Vector3d(0.8e-3, 0.6e-3, 0.7e-3)));

TEST(ObjectFeatures, CubeVolumeBoxAndSurfaceWithinEdgeLoss) {
  // An axis-aligned 20-voxel cube: Crofton along the axes is exact for its
  // faces, but diagonal lattice lines through the 12 edges lose crossings
  // (a loss ~ 1 / side: 10 % at 20 voxels, measured 0.90). Counting voxel
  // faces would be exact here and 1.5x too large for the sphere above.
  VolumeGeometry g;
  g.dims = {30, 30, 30};
  g.spacing_m = Eigen::Vector3d::Constant(1e-3);
  Scene s{Mask(g, 0), Volume<float>(g, 1.0f)};
  for (std::size_t k = 5; k < 25; ++k)
    for (std::size_t j = 5; j < 25; ++j)
      for (std::size_t i = 5; i < 25; ++i) s.mask(i, j, k) = 1;
  const ObjectFeatures f = only_object(s, Connectivity::k6);
  EXPECT_NEAR(f.volume_m3, 8e-6, 1e-12);
  EXPECT_NEAR(f.surface_area_m2 / 2.4e-3, 0.92, 0.04);
  EXPECT_EQ(f.bbox_min_ijk, (std::array<std::size_t, 3>{5, 5, 5}));
  EXPECT_EQ(f.bbox_max_ijk, (std::array<std::size_t, 3>{24, 24, 24}));
}

VolumeGeometry plane(std::size_t n, double pixel_m) {
  VolumeGeometry g;
  g.dims = {n, n, 1};
  g.spacing_m = Eigen::Vector3d(pixel_m, pixel_m, 1e-3);
  return g;
}

TEST(ObjectFeatures, DiscAreaPerimeterRoundness) {
  const VolumeGeometry g = plane(101, 1e-5);  // 10 um pixels
  const Eigen::Vector3d c = g.index_to_patient(Eigen::Vector3d(50.3, 49.8, 0));
  const double r = 40e-5;
  const ObjectFeatures f = only_object(rasterize(g, [&](const Eigen::Vector3d& p) { return (p - c).norm() <= r; }),
                                       Connectivity::k8);
  ASSERT_TRUE(f.planar);
  // Radius 40 pixels: pixel count within 0.5 % of pi r^2; Crofton perimeter
  // with 4 directions within 2 % (its lattice error for circles is ~1 %).
  EXPECT_NEAR(f.area_m2 / (kPi * r * r), 1.0, 0.005);
  EXPECT_NEAR(f.perimeter_m / (2 * kPi * r), 1.0, 0.02);
  EXPECT_NEAR(f.roundness, 1.0, 0.04);
  EXPECT_LT(f.pc_e, 0.01);
}

TEST(ObjectFeatures, EllipseElongationAxisAndEndpoints) {
  const VolumeGeometry g = plane(161, 1e-3);
  const Eigen::Vector3d c = g.index_to_patient(Eigen::Vector3d(80, 80, 0));
  const double a = 60e-3, b = 20e-3, angle = 0.5;
  const Eigen::Vector3d u(std::cos(angle), std::sin(angle), 0), v(-std::sin(angle), std::cos(angle), 0);
  const ObjectFeatures f = only_object(rasterize(g,
                                                 [&](const Eigen::Vector3d& p) {
                                                   const double x = (p - c).dot(u) / a, y = (p - c).dot(v) / b;
                                                   return x * x + y * y <= 1.0;
                                                 }),
                                       Connectivity::k8);
  // Filled ellipse: scatter eigenvalues a^2/4 and b^2/4, so
  // PC_E = (a^2 - b^2) / (a^2 + b^2) = 0.8; digitisation moves it < 0.005.
  EXPECT_NEAR(f.pc_e, (a * a - b * b) / (a * a + b * b), 0.005);
  EXPECT_NEAR(f.principal_variances_m2[0], a * a / 4, 0.02 * a * a / 4);
  EXPECT_NEAR(std::abs(f.principal_axes_patient.col(0).dot(u)), 1.0, 1e-4);
  // Endpoints: the extreme pixel centres along the axis, within one pixel of c +- a u.
  const Eigen::Vector3d e1 = f.endpoint_first_patient_m, e2 = f.endpoint_second_patient_m;
  EXPECT_LT(std::min((e1 - (c - a * u)).norm(), (e1 - (c + a * u)).norm()), 1.5e-3);
  EXPECT_NEAR((e2 - e1).norm(), 2 * a, 2e-3);
  // Ramanujan's perimeter; area pi a b.
  const double h = (a - b) * (a - b) / ((a + b) * (a + b));
  const double perimeter = kPi * (a + b) * (1 + 3 * h / (10 + std::sqrt(4 - 3 * h)));
  EXPECT_NEAR(f.perimeter_m / perimeter, 1.0, 0.02);
  EXPECT_NEAR(f.area_m2 / (kPi * a * b), 1.0, 0.01);
}

TEST(ObjectFeatures, LineIsFullyElongated) {
  const VolumeGeometry g = plane(64, 1e-3);
  Scene s{Mask(g, 0), Volume<float>(g, 1.0f)};
  for (std::size_t t = 2; t < 60; ++t) s.mask(t, t / 2 + 3, 0) = 1;
  const ObjectFeatures f = only_object(s, Connectivity::k8);
  EXPECT_GT(f.pc_e, 0.99);
}

TEST(ObjectFeatures, IntensityMomentsOfATwoValueObject) {
  const VolumeGeometry g = plane(20, 1e-3);
  Scene s{Mask(g, 0), Volume<float>(g, 0.0f)};
  for (std::size_t i = 2; i < 18; ++i) {
    s.mask(i, 5, 0) = 1;
    s.image(i, 5, 0) = (i % 2) ? 2.0f : 0.0f;
  }
  const ObjectFeatures f = only_object(s, Connectivity::k4);
  // Values 0 and 2 in equal numbers: mean 1, std 1, skewness 0, excess kurtosis -2, entropy 1 bit.
  EXPECT_DOUBLE_EQ(f.intensity.mean, 1.0);
  EXPECT_DOUBLE_EQ(f.intensity.std_dev, 1.0);
  EXPECT_NEAR(f.intensity.skewness, 0.0, 1e-12);
  EXPECT_NEAR(f.intensity.excess_kurtosis, -2.0, 1e-12);
  EXPECT_NEAR(f.intensity.entropy_bits, 1.0, 1e-12);
  EXPECT_TRUE(f.touches_border == false);
}

TEST(ObjectFeatures, NamedValuesAndRefusals) {
  ObjectFeatures f;
  f.volume_m3 = 2e-9;  // 2 mm^3
  f.intensity.mean = 300.0;
  EXPECT_DOUBLE_EQ(feature_value(f, "volume_mm3"), 2.0);
  EXPECT_NEAR(feature_value(f, "log10_volume_mm3"), std::log10(2.0), 1e-12);
  EXPECT_THROW(feature_value(f, "mean_intensity_rel"), Error);  // no reference intensity
  f.reference_intensity = 1000.0;
  EXPECT_DOUBLE_EQ(feature_value(f, "mean_intensity_rel"), 0.3);
  EXPECT_THROW(feature_value(f, "colour"), Error);
  EXPECT_THROW(check_feature_names({"volume_mm3", "nope"}, "model"), Error);
}

}  // namespace
}  // namespace mrnav::classify
