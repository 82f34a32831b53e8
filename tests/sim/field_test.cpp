// Fields of magnetised bodies: closed forms against each other, the far-field
// dipole and the FFT kernel (PHYSICS.md "Magnetic objects and their field").

#include <gtest/gtest.h>

#include <cmath>

#include "core/constants.hpp"
#include "sim/background_field_cache.hpp"
#include "sim/field_model.hpp"
#include "sim/magnet_field.hpp"
#include "sim/scene.hpp"

namespace mrnav::sim {
namespace {

const double kMu0M = 1.7;  // chrome steel, T

TEST(MagnetField, SphereSurfaceValues) {
  const double a = 1e-3;
  // Equator at the surface: -mu0 M / 3; pole: +2 mu0 M / 3 (PHYSICS.md).
  EXPECT_NEAR(sphere_dbz_T(kMu0M, a, {a * (1 + 1e-12), 0, 0}), -kMu0M / 3, 1e-9);
  EXPECT_NEAR(sphere_dbz_T(kMu0M, a, {0, 0, a * (1 + 1e-12)}), 2 * kMu0M / 3, 1e-9);
  // Outside a sphere equals the dipole of moment M V.
  const Eigen::Vector3d p(2.1e-3, -1.3e-3, 1.7e-3);
  EXPECT_NEAR(sphere_dbz_T(kMu0M, a, p), dipole_dbz_T(kMu0M * 4.0 / 3.0 * kPi * a * a * a, p), 1e-15);
}

TEST(MagnetField, BulirschCelAgainstQuadrature) {
  for (double kc : {0.1, 0.5, 0.9, 1.0})
    for (double p : {0.04, 0.5, 1.0, 2.0})
      for (double s : {-1.0, 0.3, 1.0}) {
        // 20000-point midpoint rule: error ~1e-9 for these smooth integrands.
        const int n = 20000;
        double sum = 0.0;
        for (int i = 0; i < n; ++i) {
          const double phi = (i + 0.5) * (kPi / 2) / n;
          const double c2 = std::cos(phi) * std::cos(phi), s2 = std::sin(phi) * std::sin(phi);
          sum += (c2 + s * s2) / ((c2 + p * s2) * std::sqrt(c2 + kc * kc * s2));
        }
        sum *= (kPi / 2) / n;
        EXPECT_NEAR(bulirsch_cel(kc, p, 1.0, s), sum, 1e-8) << kc << " " << p << " " << s;
      }
}

TEST(MagnetField, CylinderOnAxisIsTheSolenoidFormula) {
  const double a = 1e-3, l = 3e-3;
  for (double z : {0.0, 1e-3, 2e-3, 5e-3, -4e-3}) {
    const double zp = z + l / 2, zm = z - l / 2;
    const double expected = kMu0M / 2 * (zp / std::hypot(zp, a) - zm / std::hypot(zm, a));
    // Outside the magnet this is B - B0; inside it includes mu0 M (both are the total B).
    EXPECT_NEAR(z_cylinder_dbz_T(kMu0M, a, l, {0, 0, z}), expected, 1e-12) << z;
  }
}

// The field of `shape` by a fine sub-element dipole sum (60 per diameter): the reference for closed forms.
double dipole_sum(const Shape& shape, const Eigen::Vector3d& p) {
  const Eigen::Vector3d lo = shape.min_corner_m(), hi = shape.max_corner_m();
  const double h = (hi - lo).minCoeff() / 60.0;
  double sum = 0.0;
  for (double x = lo.x() + h / 2; x < hi.x(); x += h)
    for (double y = lo.y() + h / 2; y < hi.y(); y += h)
      for (double z = lo.z() + h / 2; z < hi.z(); z += h)
        if (shape.contains({x, y, z})) sum += dipole_dbz_T(kMu0M * h * h * h, p - Eigen::Vector3d(x, y, z));
  return sum;
}

TEST(MagnetField, CuboidAndCylinderAgreeWithDipoleSums) {
  Shape cube;
  cube.kind = Shape::Kind::kBox;
  cube.size_m = {2e-3, 1e-3, 1.5e-3};
  Shape cyl;
  cyl.kind = Shape::Kind::kCylinder;
  cyl.radius_m = 1e-3;
  cyl.length_m = 2e-3;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(3e-3, 0.5e-3, 0.2e-3), Eigen::Vector3d(0.3e-3, -0.2e-3, 3e-3),
                                   Eigen::Vector3d(2e-3, 2e-3, 2e-3), Eigen::Vector3d(-1.5e-3, 0.0, -2.5e-3)}) {
    // Points at least ~1 mm from the surface: a 60-per-diameter lattice is good to ~0.5 % there.
    const double c_ref = dipole_sum(cube, p), y_ref = dipole_sum(cyl, p);
    EXPECT_NEAR(cuboid_dbz_T(kMu0M, cube.size_m, p), c_ref, 5e-3 * std::abs(c_ref) + 1e-7) << p.transpose();
    EXPECT_NEAR(z_cylinder_dbz_T(kMu0M, cyl.radius_m, cyl.length_m, p), y_ref, 5e-3 * std::abs(y_ref) + 1e-7)
        << p.transpose();
  }
  // Far away both are the dipole of moment M V (quadrupole terms ~ (size/r)^2 ~ 1e-4 at 100 sizes).
  const Eigen::Vector3d far(0.05, 0.08, 0.11);
  const double cube_dip = dipole_dbz_T(kMu0M * cube.volume_m3(), far);
  EXPECT_NEAR(cuboid_dbz_T(kMu0M, cube.size_m, far), cube_dip, 1e-3 * std::abs(cube_dip));
  const double cyl_dip = dipole_dbz_T(kMu0M * cyl.volume_m3(), far);
  EXPECT_NEAR(z_cylinder_dbz_T(kMu0M, cyl.radius_m, cyl.length_m, far), cyl_dip, 1e-3 * std::abs(cyl_dip));
}

TEST(MagnetField, TiltedCapsuleCoreUsesDipoleSumThatMatchesExactCylinder) {
  // A capsule core along z evaluated by the exact cylinder, and the same core tilted by a tiny
  // angle (forcing the dipole lattice of FieldModel): the two agree away from the surface.
  Scene scene;
  scene.susceptibility_field = false;
  Body water;
  water.shape.kind = Shape::Kind::kBox;
  water.shape.size_m = {0.1, 0.1, 0.1};
  water.material = find_material("water", "test");
  scene.bodies = {water};
  MagneticObject exact;
  exact.shape.kind = Shape::Kind::kCylinder;
  exact.shape.radius_m = 2e-3;
  exact.shape.length_m = 5e-3;
  exact.material = find_material("ferrofluid", "test");
  MagneticObject tilted = exact;
  tilted.shape.axis = Eigen::Vector3d(1e-4, 0, 1).normalized();
  scene.objects = {exact};
  const FieldModel a(scene);
  scene.objects = {tilted};
  const FieldModel b(scene);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(5e-3, 0, 0), Eigen::Vector3d(0, 0, 7e-3), Eigen::Vector3d(4e-3, 3e-3, 5e-3),
                                   Eigen::Vector3d(30e-3, 0, 10e-3)}) {
    // 12 elements per diameter: ~2 % at 1.5 element spacings from the surface, less further out.
    EXPECT_NEAR(b.object_dbz_T(p), a.object_dbz_T(p), 0.02 * std::abs(a.object_dbz_T(p))) << p.transpose();
  }
}

TEST(SusceptibilityField, FftKernelMatchesSphereDipoleOutside) {
  // A voxelised sphere (radius 8 voxels) of delta chi = 1 ppm at 3 T against the analytic
  // (dchi B0 / 3) (a/r)^3 (3 cos^2 - 1) beyond a + 2 voxels: a few percent (PHYSICS.md).
  VolumeGeometry g;
  g.dims = {48, 48, 48};
  g.spacing_m = Eigen::Vector3d::Constant(1e-3);
  g.origin_m = Eigen::Vector3d::Constant(-23.5e-3);
  Volume<double> chi(g, 0.0);
  const double a = 8e-3, dchi = 1e-6, b0 = 3.0;
  // 4x4x4 supersampled occupancy, so the voxelised sphere has the right volume.
  for (std::size_t k = 0; k < 48; ++k)
    for (std::size_t j = 0; j < 48; ++j)
      for (std::size_t i = 0; i < 48; ++i) {
        int in = 0;
        for (int q = 0; q < 64; ++q) {
          const Eigen::Vector3d off((q % 4 - 1.5) / 4, ((q / 4) % 4 - 1.5) / 4, (q / 16 - 1.5) / 4);
          in += (g.index_to_patient(Eigen::Vector3d(i, j, k) + off)).norm() <= a;
        }
        chi(i, j, k) = dchi * in / 64.0;
      }
  const Volume<double> field = susceptibility_dbz_T(chi, b0, 2);
  const double surface = dchi * b0 / 3.0 * 2.0;  // |dBz| scale at the pole
  double worst = 0.0;
  for (std::size_t k = 0; k < 48; ++k)
    for (std::size_t j = 0; j < 48; ++j)
      for (std::size_t i = 0; i < 48; ++i) {
        const Eigen::Vector3d p = g.index_to_patient(Eigen::Vector3d(i, j, k));
        if (p.norm() < a + 2e-3 || p.cwiseAbs().maxCoeff() > 18e-3) continue;
        worst = std::max(worst, std::abs(field(i, j, k) - sphere_dbz_T(dchi * b0, a, p)) / surface);
      }
  // The residual comes from the voxelised surface and the 2x padding's periodic images.
  EXPECT_LT(worst, 0.03);
}

// The background field is computed once per distinct chi map in a process (a navigation run built
// it twice, for the scanner and the localiser): the second model of the same scene takes the kept
// field, bit for bit the computed one; a changed scene (B0 here) computes again.
TEST(SusceptibilityField, ASceneSeenBeforeReusesItsFieldExactly) {
  const Scene scene = read_scene(example_scene("ferrofluid"), "ferrofluid");
  ASSERT_TRUE(scene.susceptibility_field);
  const std::size_t before = background_field_computations();
  const FieldModel first(scene);
  const std::size_t after_first = background_field_computations();
  const FieldModel second(scene);
  EXPECT_EQ(background_field_computations(), after_first) << "the same scene computed its field again";
  EXPECT_LE(after_first, before + 1);
  ASSERT_TRUE(first.background_map() && second.background_map());
  EXPECT_EQ(first.background_map()->voxels(), second.background_map()->voxels());
  EXPECT_GT(std::abs(first.background_map()->voxels()[first.background_map()->voxels().size() / 2]), 0.0);

  Scene other = scene;
  other.b0_T = 1.5;
  const FieldModel third(other);
  EXPECT_EQ(background_field_computations(), after_first + 1);
  EXPECT_NE(third.background_map()->voxels(), first.background_map()->voxels());
}

}  // namespace
}  // namespace mrnav::sim
