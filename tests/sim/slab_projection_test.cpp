// Slab projections (sim/slab_projection.hpp): the receiver's centring is a shift, the dent of a
// capsule moves with it, and the fit finds the capsule from a prediction a few millimetres off, at
// the frames' receiver noise.

#include <gtest/gtest.h>

#include <random>

#include "core/constants.hpp"
#include "core/json.hpp"
#include "sim/slab_projection.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::sim {
namespace {

Scene water_box_with_capsule(const Eigen::Vector3d& at) {
  const std::string text = R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [260, 60, 260], "center_mm": [0, 0, 0], "material": "water"}],
    "objects": [{"shape": "sphere", "radius_mm": 1.8842, "center_mm": [0, 0, 0], "material": "ferrofluid"}]})";
  Scene s = read_scene(json::Json::parse(text), "test");
  s.objects[0].shape.center_m = at;
  return s;
}

// The parcours' frame: coronal, 10 mm slice at y = -8 mm; projections on its grid (64 x 5 mm).
mri::Encoding parcours_slice() {
  mri::Encoding e;
  e.plane = mri::Plane::kCoronal;
  e.matrix = {64, 64, 1};
  e.fov_m = {0.32, 0.32, 0.01};
  e.slice_thickness_m = 0.01;
  e.center_m = {0.0, -0.008, 0.0};
  return e;
}

mri::ProjectionProtocol slab_protocol() {
  mri::ProjectionProtocol p;
  p.excitation = mri::ProjectionExcitation::kSlab;
  p.samples = 64;
  p.fov_m = 0.32;
  p.bandwidth_Hz_per_px = 260.0;
  p.te_s = 5e-3;
  p.tr_s = 9e-3;
  p.flip_rad = 20.0 * kPi / 180.0;
  return p;
}

TEST(SlabProjection, ShiftMovesABandLimitedProjection) {
  std::vector<std::complex<double>> p(64);
  for (int i = 0; i < 64; ++i) p[i] = std::exp(-0.5 * std::pow((i - 30.0) / 2.0, 2));
  const std::vector<std::complex<double>> q = shifted_projection(p, 2.0);
  for (int i = 0; i < 64; ++i) EXPECT_NEAR(std::abs(q[(i + 2) % 64] - p[i]), 0.0, 1e-9);
}

TEST(SlabProjection, FitsTheCapsuleFromAPredictionOff) {
  MRNAV_SKIP_UNDER_ASAN("fast-model projections");
  const Eigen::Vector3d start(0.02, -0.012, -0.03);
  Scene world = water_box_with_capsule(start);
  // The world's lattice as the simulated scanner's (4 x 4 x 6 per voxel), the model's its own jittered 2 x 2 x 3.
  SlabProjector scanner(world, slab_protocol(), parcours_slice(), SpinSampling{4, 6, 2.0, 0.0, 1});
  SlabProjectionModel model(world, 0, slab_protocol(), parcours_slice(), SpinSampling{2, 3, 2.0, 1.0, 7});
  std::mt19937_64 rng(5);
  // Receiver noise giving the dent a significance of about 20, as the parcours' frames at SNR 40 do.
  std::normal_distribution<double> gauss(0.0, 0.16);
  double sum = 0.0;
  int fits = 0;
  for (const Eigen::Vector3d axis : {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()}) {
    for (const double off_mm : {-4.0, -1.3, 0.0, 2.2, 6.0}) {
      const Eigen::Vector3d truth = start + 0.7e-3 * Eigen::Vector3d(1, 0, 1);
      const Eigen::Vector3d predicted = truth + off_mm * 1e-3 * axis;
      scanner.set_object_center(0, truth);
      std::vector<std::complex<double>> m = scanner.project(axis, predicted);
      for (auto& v : m) v += std::complex<double>(gauss(rng), gauss(rng));
      const ProjectionFix fix = model.fit(m, axis, predicted, predicted, 0.015);
      const double error = predicted.dot(axis) + fix.offset_m - truth.dot(axis);
      // Measured: 0.06-0.92 mm, the fit's own uncertainty 0.55-0.68 mm (the noise's); a fit that kept the
      // prediction would be off by it (up to 6 mm).
      EXPECT_LT(std::abs(error), 1.5e-3) << "axis " << axis.transpose() << ", prediction " << off_mm << " mm off";
      EXPECT_GT(fix.significance, 10.0);
      EXPECT_GT(fix.uncertainty_m, 0.2e-3);
      EXPECT_LT(fix.uncertainty_m, 1.0e-3);
      sum += std::abs(error);
      ++fits;
    }
  }
  EXPECT_LT(sum / fits, 0.7e-3);  // measured 0.50 mm
}

}  // namespace
}  // namespace mrnav::sim
