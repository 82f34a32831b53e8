// The fast model's translation kernel (FastOptions::translation_kernel): an
// object's contribution shifted in k-space, corrected where the scene at p
// differs from the scene at p - d (walls, the phantom's edge, the field of
// view's edge), equals the region re-simulated at the new place.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/constants.hpp"
#include "sim/fast_model.hpp"

namespace mrnav::sim {
namespace {

Scene water_with_sphere() {
  return read_scene(json::Json::parse(R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [300, 300, 300], "material": "water"}],
    "objects": [{"shape": "sphere", "radius_mm": 1.5, "center_mm": [3.3, -2.1, 0.4], "material": "ferrofluid"}]})"),
                    "test");
}

// A 100 mm water box (its edge inside the field of view) with an acrylic wall 12 mm from the sphere,
// agarose behind it: the surroundings are not the same after a shift.
Scene sphere_beside_a_wall() {
  return read_scene(json::Json::parse(R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [100, 100, 100], "material": "water"},
               {"shape": "box", "size_mm": [6, 100, 100], "center_mm": [18, 0, 0], "material": "acrylic"},
               {"shape": "box", "size_mm": [29, 100, 100], "center_mm": [35.5, 0, 0], "material": "agarose"}],
    "objects": [{"shape": "sphere", "radius_mm": 1.5, "center_mm": [3.3, -2.1, 0.4], "material": "ferrofluid"}]})"),
                    "test");
}

FastSequence axial_gre(std::size_t n, std::size_t partitions) {
  mri::SequenceParams p;
  p.encoding.plane = mri::Plane::kAxial;
  p.encoding.matrix = {n, n, partitions};
  p.encoding.fov_m = {0.128, 0.128, partitions > 1 ? 0.032 : 0.005};
  p.encoding.slice_thickness_m = partitions > 1 ? 0.032 / static_cast<double>(partitions) : 0.005;
  p.te_s = 0.006;
  p.tr_s = 0.020;
  p.flip_rad = 20.0 * kPi / 180.0;
  return fast_sequence("gre", mri::build_gre(p));
}

// A shift by whole voxels moves the object onto the same sub-voxel sampling (lattice and T2' spread):
// the kernel must then equal the re-simulated region up to float rounding. Between cells the re-simulated
// region samples the object's field at other sub-voxel places: that difference is the model's own
// lattice noise (the artifact covers ~5 % of the field of view), and the bound `tolerance` for it.
void expect_kernel_matches_region(std::size_t n, std::size_t partitions, const Eigen::Vector3d& shift_m, double tolerance,
                                  const Scene& scene = water_with_sphere()) {
  const FastSequence seq = axial_gre(n, partitions);
  SpinSampling sampling;
  sampling.jitter = 0.0;
  FastOptions kernel_options;
  kernel_options.translation_kernel = true;
  FastScanner kernel(scene, seq, sampling, kernel_options);
  FastScanner region(scene, seq, sampling);
  kernel.image();  // makes the kernel at the start position
  const Eigen::Vector3d start = scene.objects[0].shape.center_m;
  kernel.set_object_center(0, start + shift_m);
  region.set_object_center(0, start + shift_m);
  const mri::Image shifted = kernel.image();
  EXPECT_TRUE(kernel.last_frame().translated);
  const mri::Image simulated = region.image();
  std::printf("%zu x %zu x %zu, shift (%.1f, %.1f) mm: NRMSE kernel vs region %.5f, %zu spins corrected\n", n, n, partitions,
              shift_m.x() * 1e3, shift_m.y() * 1e3, mri::magnitude_nrmse(shifted, simulated), kernel.last_frame().region_spins);
  EXPECT_LT(mri::magnitude_nrmse(shifted, simulated), tolerance);
  // A kernel shifted the wrong way (or not at all) is far off: the test can tell.
  FastScanner stale(scene, seq, sampling);
  EXPECT_GT(mri::magnitude_nrmse(stale.image(), simulated), 0.05);
}

TEST(TranslationKernel, A2DFrameShiftedInPlaneEqualsTheResimulatedRegion) {
  // Whole voxels (2 mm at 64 x 64): float rounding (0.47 % before the spins carried past the field of
  // view's edge were taken out: the region the kernel was made of reaches past it).
  expect_kernel_matches_region(64, 1, {0.008, -0.004, 0.0}, 1e-4);
  expect_kernel_matches_region(64, 1, {0.0073, -0.0041, 0.0}, 0.04);  // between them
}

TEST(TranslationKernel, A3DVolumeShiftsInPlane) {
  expect_kernel_matches_region(32, 8, {-0.008, 0.004, 0.0}, 0.002);  // whole 4 mm voxels
  expect_kernel_matches_region(32, 8, {-0.0052, 0.0061, 0.0}, 0.06);  // 4 mm voxels: fewer spins per artifact, more lattice noise
}

TEST(TranslationKernel, CorrectsWhereTheSurroundingsDiffer) {
  // Whole voxels: the corrections (the spins of the wall's, the agarose's and the box edge's cells whose
  // counterpart across the shift holds another tissue) make the shifted kernel the re-simulated region
  // (measured 0 to float rounding; without them the wall's water-like kernel signal and the box edge
  // carried along gave 8.7 % in bench/fast_model_bench). Between voxels the counterparts pair to the
  // nearest lattice cell: lattice noise as in the uniform case (2.8 % there, 4.5 % measured here; 4.1 %
  // before the kernel moved for good by whole voxels, when the 7 mm strips of re-simulated spins covered
  // more of the field).
  expect_kernel_matches_region(64, 1, {0.008, -0.004, 0.0}, 1e-4, sphere_beside_a_wall());
  expect_kernel_matches_region(64, 1, {0.0073, -0.0041, 0.0}, 0.05, sphere_beside_a_wall());
  expect_kernel_matches_region(32, 8, {-0.008, 0.004, 0.0}, 1e-4, sphere_beside_a_wall());
}

TEST(TranslationKernel, SpinsCarriedPastTheFieldOfViewEdgeAreTakenOut) {
  // Far enough that the kernel's region reaches past the field of view's edge: the spins the shift
  // carries beyond it would wrap round to the other side (the FOV is periodic in k-space) unless taken
  // out. Before that was done these shifts gave 32 % (2D) and 16 % (3D); now whole voxels match to float
  // rounding here too.
  expect_kernel_matches_region(64, 1, {-0.046, 0.036, 0.0}, 1e-4, sphere_beside_a_wall());
  expect_kernel_matches_region(32, 8, {-0.044, 0.036, 0.0}, 1e-4, sphere_beside_a_wall());
}

TEST(TranslationKernel, StepsOfLessThanAVoxelKeepItExactAtWholeVoxels) {
  // Ten steps of 0.8 x 0.4 voxels beside the wall: the kernel moves for good whenever the object has
  // gone half a voxel further, each time by whole voxels and corrected (exact on this lattice), so the
  // last frame, 4 x 2 voxels from the start, equals the re-simulated region to float rounding however
  // many moves it took. The frames between carry the lattice noise above: 4.1-5.5 % measured, the same
  // in steps 6-9 as in steps 1-4 (nothing accumulates).
  const Scene scene = sphere_beside_a_wall();
  const FastSequence seq = axial_gre(64, 1);
  SpinSampling sampling;
  sampling.jitter = 0.0;
  FastOptions o;
  o.translation_kernel = true;
  FastScanner kernel(scene, seq, sampling, o);
  kernel.image();
  const Eigen::Vector3d start = scene.objects[0].shape.center_m;
  mri::Image last;
  for (int step = 1; step <= 10; ++step) {
    const Eigen::Vector3d at = start + step * Eigen::Vector3d(0.0008, -0.0004, 0.0);
    kernel.set_object_center(0, at);
    last = kernel.image();
    EXPECT_TRUE(kernel.last_frame().translated);
    if (step % 5 == 0) continue;  // whole voxels: below
    FastScanner region(scene, seq, sampling);
    region.set_object_center(0, at);
    const double between = mri::magnitude_nrmse(last, region.image());
    std::printf("step %d: NRMSE kernel vs region %.4f\n", step, between);
    EXPECT_LT(between, 0.06) << "step " << step;
  }
  FastScanner region(scene, seq, sampling);
  region.set_object_center(0, start + Eigen::Vector3d(0.008, -0.004, 0.0));
  const double error = mri::magnitude_nrmse(last, region.image());
  std::printf("after 10 steps of (0.8, -0.4) mm: NRMSE kernel vs region %.2e\n", error);
  EXPECT_LT(error, 1e-4);
}

TEST(TranslationKernel, AMoveThroughTheSliceResimulates) {
  const Scene scene = water_with_sphere();
  FastOptions o;
  o.translation_kernel = true;
  FastScanner scanner(scene, axial_gre(32, 1), SpinSampling{}, o);
  scanner.image();
  scanner.set_object_center(0, scene.objects[0].shape.center_m + Eigen::Vector3d(0.004, 0.0, 0.0));
  scanner.image();
  EXPECT_TRUE(scanner.last_frame().translated);
  scanner.set_object_center(0, scene.objects[0].shape.center_m + Eigen::Vector3d(0.004, 0.0, 0.001));
  scanner.image();
  EXPECT_FALSE(scanner.last_frame().translated) << "1 mm along the slice normal: the profile changed";
  EXPECT_GT(scanner.last_frame().region_spins, 0u);
}

}  // namespace
}  // namespace mrnav::sim
