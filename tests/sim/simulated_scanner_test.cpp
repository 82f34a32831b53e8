// The simulated scanner of the navigation loop: the sequence as played with the
// propulsion lobe in every TR, the frame's propulsion waveform, the capsule
// moving under it while it is imaged, the clock, and the world's phantom.

#include "sim/simulated_scanner.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "sim/world_scene.hpp"

namespace mrnav::sim {
namespace {

// A 200 mm water box with a floating ferrofluid capsule (the parcours' capsule) and one obstacle.
World small_world() {
  World w;
  w.container.min_m = {-0.1, -0.04, -0.1};
  w.container.max_m = {0.1, 0.02, 0.1};
  w.container.water_surface_m = 0.02;  // surface at y = -20 mm (up is -y)
  Obstacle o;
  o.min_m = {0.03, -0.04, 0.03};
  o.max_m = {0.07, 0.02, 0.07};
  w.obstacles.push_back(o);
  CapsuleBody c;
  c.name = "capsule";
  c.radius_m = 3e-3;
  c.mass_kg = 0.07e-3;
  c.magnetic_volume_m3 = 28e-9;
  c.saturation_A_per_m = 23873;
  c.floating = true;
  w.capsules.push_back(c);
  w.start_positions_m.push_back({-0.05, -0.02, -0.05});
  return w;
}

mri::ImagingRequest coronal_gre(std::size_t n) {
  mri::ImagingRequest r;
  r.sequence = "gre";
  mri::Encoding& e = r.params.encoding;
  e.plane = mri::Plane::kCoronal;
  e.matrix = {n, n, 1};
  e.fov_m = {0.22, 0.22, 0.01};
  e.slice_thickness_m = 0.01;
  e.center_m = {0.0, -0.008, 0.0};
  r.params.te_s = 5e-3;
  r.params.tr_s = 9e-3;
  r.params.flip_rad = 20.0 * kPi / 180.0;
  return r;
}

SimulatedScannerOptions quick_options() {
  SimulatedScannerOptions o;
  o.imaging.snr = 0.0;  // noise-free: the tests compare images
  o.imaging.motion_segments = 2;
  o.field_grid_mm = 4.0;
  return o;
}

TEST(PlaySequence, StretchesEveryTrByTheLobeOnTheRaster) {
  mri::ImagingRequest r = coronal_gre(16);
  const PlayedSequence still = play_sequence(r);
  EXPECT_NEAR(still.repetition_s, 9e-3, 1e-12);
  EXPECT_NEAR(still.duration_s, 16 * 9e-3, 1e-9);
  // 4.003 ms of lobe rounds up to the 10 us block raster: 4.01 ms.
  r.propulsion_per_tr = mri::GradientWaveform::trapezoid({0.02, 0, 0}, 0.2e-3, 3.603e-3);
  const PlayedSequence played = play_sequence(r);
  EXPECT_NEAR(played.repetition_s, 9e-3 + 4.01e-3, 1e-9);
  EXPECT_NEAR(played.lobe_offset_s, 9e-3, 1e-12) << "the lobe follows the imaging block";
  EXPECT_NEAR(played.duration_s, 16 * played.repetition_s, 1e-9);
  EXPECT_GT(played.k_center_s, 7 * played.repetition_s);  // line 8 of 16, linear order
  EXPECT_LT(played.k_center_s, 9 * played.repetition_s);
  r.sequence = "bssfp";  // a lobe in every TR would unbalance the steady state the fast model images
  EXPECT_THROW(play_sequence(r), Error);
  r.sequence = "ssfse";  // one shot per frame, the lobe after the echo train
  r.params.te_s = r.params.tr_s = 0.0;  // the minimum echo spacing; TR the shot
  const PlayedSequence shot = play_sequence(r);
  EXPECT_NEAR(shot.duration_s, shot.repetition_s, 1e-9);
  EXPECT_NEAR(shot.lobe_offset_s + 4.01e-3, shot.repetition_s, 1e-9);
}

TEST(SimulatedScanner, FrameWaveformPlaysOneLobePerTrAfterTheImagingBlock) {
  mri::ImagingRequest r = coronal_gre(8);
  const mri::GradientWaveform lobe = mri::GradientWaveform::trapezoid({0.01, 0, -0.02}, 0.2e-3, 4.6e-3);
  r.propulsion_per_tr = lobe;
  const PlayedSequence played = play_sequence(r);
  const mri::GradientWaveform w = SimulatedScanner::frame_waveform(played, lobe);
  EXPECT_NEAR(w.duration_s(), played.duration_s, 1e-12);
  // |G|^2 dt of the frame = 8 lobes' worth (exact for piecewise linear waveforms).
  EXPECT_NEAR(w.energy_T2_per_m2_s(), 8.0 * lobe.energy_T2_per_m2_s(), 1e-12 * lobe.energy_T2_per_m2_s());
  for (int n = 0; n < 8; ++n) {
    const double tr0 = n * played.repetition_s;
    EXPECT_TRUE(w.at(tr0 + 0.5 * played.lobe_offset_s).isZero()) << "imaging block of TR " << n;
    EXPECT_NEAR(w.at(tr0 + played.lobe_offset_s + 2.5e-3).z(), -0.02, 1e-12) << "flat top of lobe " << n;
  }
}

TEST(SimulatedScanner, CapsuleMovesUnderTheLobesWhileItIsImaged) {
  SimulatedScanner scanner(small_world(), quick_options());
  mri::ImagingRequest r = coronal_gre(32);
  r.propulsion_per_tr = mri::GradientWaveform::trapezoid({0.02, 0, 0}, 0.2e-3, 8.6e-3);  // +x at 20 mT/m
  const mri::AcquiredFrame f = scanner.acquire(r);
  const PlayedSequence played = play_sequence(r);
  EXPECT_NEAR(f.end_s - f.start_s, played.duration_s, 1e-12);
  EXPECT_NEAR(scanner.time_s(), f.end_s, 1e-12);
  EXPECT_NEAR(f.k_center_s - f.start_s, played.k_center_s, 1e-12);
  EXPECT_EQ(f.image.dims()[0], 32u);
  // The same waveform applied to the dynamics alone moves the capsule to the same place: the scanner
  // plays exactly the frame's lobes.
  CapsuleDynamics alone(small_world());
  alone.advance(SimulatedScanner::frame_waveform(played, *r.propulsion_per_tr));
  const Eigen::Vector3d end = scanner.dynamics().positions_m()[0];
  EXPECT_NEAR((end - alone.positions_m()[0]).norm(), 0.0, 1e-9);
  EXPECT_GT(end.x() - (-0.05), 1e-3) << "pushed along +x";
  EXPECT_NEAR(end.y(), -0.02, 1e-9) << "it floats";
  // Truth at the k-space centre lies between the start and the end of the frame.
  const Eigen::Vector3d at_k = scanner.truth_at_last_k_center()[0];
  EXPECT_GT(at_k.x(), -0.05);
  EXPECT_LT(at_k.x(), end.x());
  // apply() advances clock and dynamics together.
  scanner.apply(mri::GradientWaveform::zero(0.25));
  EXPECT_NEAR(scanner.time_s(), f.end_s + 0.25, 1e-12);
  EXPECT_NEAR(scanner.dynamics().time_s(), scanner.time_s(), 1e-12);
  EXPECT_GE(scanner.history().back().first, scanner.time_s() - 1e-12);
}

TEST(SimulatedScanner, TheArtifactFollowsTheCapsule) {
  // Two frames, the capsule moved 40 mm along x in between: the image changes where the capsule was
  // and where it is, not in the far corner of the box.
  SimulatedScannerOptions o = quick_options();
  o.imaging.motion_segments = 1;
  SimulatedScanner scanner(small_world(), o);
  const mri::ImagingRequest r = coronal_gre(32);
  FrameImager& imager = scanner.imager();
  imager.prepare(r);
  const Volume<float> a = imager.image_at({{-0.05, -0.02, -0.05}});
  const Volume<float> b = imager.image_at({{-0.01, -0.02, -0.05}});
  auto change_near = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d ijk = a.geometry().patient_to_index(p).array().round();
    const auto i = static_cast<std::size_t>(ijk.x()), j = static_cast<std::size_t>(ijk.y());
    return std::abs(a(i, j, 0) - b(i, j, 0));
  };
  float peak = 0.0f;
  for (std::size_t i = 0; i < a.voxels().size(); ++i) peak = std::max(peak, a.voxels()[i]);
  EXPECT_GT(change_near({-0.05, -0.008, -0.05}), 0.3f * peak);
  EXPECT_GT(change_near({-0.01, -0.008, -0.05}), 0.3f * peak);
  EXPECT_LT(change_near({0.09, -0.008, 0.09}), 0.01f * peak);
}

// A projection (mri::Scanner::acquire_projection): the TR, then its lobe on the clock and the capsule;
// the profile is sim::SelectiveProjector's with the capsule where it was at the echo.
TEST(SimulatedScanner, PlaysAProjectionAndItsLobe) {
  SimulatedScanner scanner(small_world(), quick_options());
  const Eigen::Vector3d start = small_world().start_positions_m[0];
  mri::ProjectionRequest r;
  r.axis = Eigen::Vector3d::UnitX();
  r.center_m = start;
  r.propulsion = mri::GradientWaveform::trapezoid({0.02, 0, 0}, 0.2e-3, 9.6e-3);
  const mri::AcquiredProjection p = scanner.acquire_projection(r);
  EXPECT_EQ(p.start_s, 0.0);
  EXPECT_NEAR(p.k_center_s, r.protocol.te_s, 1e-12);
  EXPECT_NEAR(p.end_s, r.protocol.tr_s + 10e-3, 1e-12);
  EXPECT_NEAR(scanner.time_s(), p.end_s, 1e-12);
  EXPECT_GT(scanner.dynamics().positions_m()[0].x(), start.x());  // pushed along +x by the lobe
  ASSERT_EQ(p.profile.size(), r.protocol.samples);
  SelectiveProjector reference(world_scene(small_world(), 3.0, 4.0), ProjectionAcquisition(r.protocol, r.axis, r.center_m));
  reference.set_object_center(0, scanner.truth_at_last_projection()[0]);
  const std::vector<std::complex<double>> expected = reference.acquire(0.0);  // relaxed water: the first projection
  double peak = 0.0, worst = 0.0;
  for (std::size_t n = 0; n < expected.size(); ++n) {
    peak = std::max(peak, std::abs(expected[n]));
    worst = std::max(worst, std::abs(std::complex<double>(p.profile[n]) - expected[n]));
  }
  EXPECT_GT(peak, 0.0);
  EXPECT_LT(worst, 1e-5 * peak);  // float samples
}

// The projection's receiver noise is the frames' receiver scaled by volume and acquisition time;
// far from the capsule the samples are that noise alone (400 values: the sigma within 15 %, 3 of its
// standard errors).
TEST(SimulatedScanner, ProjectionNoiseIsTheFramesReceiverScaled) {
  SimulatedScannerOptions o = quick_options();
  o.imaging.snr = 40.0;
  SimulatedScanner scanner(small_world(), o);
  mri::ProjectionRequest r;
  r.center_m = small_world().start_positions_m[0];
  EXPECT_THROW(scanner.projection_noise_sigma(r.protocol), Error);  // no frame, no receiver level yet
  const mri::ImagingRequest frame = coronal_gre(32);
  scanner.acquire(frame);
  const mri::BuiltSequence& b = scanner.imager().played().built;
  const double voxel_m3 = 0.22 / 32 * 0.22 / 32 * 0.01, h = r.protocol.sample_spacing_m();
  const double expected = scanner.imager().noise_sigma() * voxel_m3 / (h * h * h) *
                          std::sqrt(32.0 / b.bandwidth_Hz_per_px / r.protocol.readout_s());
  EXPECT_NEAR(scanner.projection_noise_sigma(r.protocol), expected, 1e-12 * expected);
  const mri::AcquiredProjection p = scanner.acquire_projection(r);
  double sum2 = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.profile.size(); ++i)
    if (std::abs(r.protocol.sample_position_m(i)) > 0.04) {
      sum2 += std::norm(std::complex<double>(p.profile[i]));
      n += 2;
    }
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(n)), expected, 0.15 * expected);
}

TEST(FrameImager, MaterialRoiLeavesOutTheWallsAndTheirMargin) {
  SimulatedScanner scanner(small_world(), quick_options());
  scanner.imager().prepare(coronal_gre(32));
  const Volume<std::uint8_t> roi0 = scanner.imager().material_roi("water", 0);
  const Volume<std::uint8_t> roi2 = scanner.imager().material_roi("water", 2);
  auto at = [](const Volume<std::uint8_t>& v, const Eigen::Vector3d& p) {
    const Eigen::Vector3d ijk = v.geometry().patient_to_index(p).array().round();
    return v(static_cast<std::size_t>(ijk.x()), static_cast<std::size_t>(ijk.y()), 0);
  };
  EXPECT_EQ(at(roi0, {0.0, -0.008, 0.0}), 1);
  EXPECT_EQ(at(roi0, {0.05, -0.008, 0.05}), 0) << "inside the obstacle";
  EXPECT_EQ(at(roi0, {0.105, -0.008, 0.0}), 0) << "outside the container";
  // 2 voxels of 6.9 mm: a point 5 mm from the obstacle's face is in the eroded margin.
  EXPECT_EQ(at(roi0, {0.025, -0.008, 0.05}), 1);
  EXPECT_EQ(at(roi2, {0.025, -0.008, 0.05}), 0);
  std::size_t n0 = 0, n2 = 0;
  for (auto v : roi0.voxels()) n0 += v;
  for (auto v : roi2.voxels()) n2 += v;
  EXPECT_LT(n2, n0);
  // A slice whose centre lies 2 mm below the surface (y = -18 mm) but whose 10 mm reach above it is
  // not in the water: its voxels hold air too, and none is in the region.
  mri::ImagingRequest cut = coronal_gre(32);
  cut.params.encoding.center_m.y() = -0.018;
  scanner.imager().prepare(cut);
  const Volume<std::uint8_t> roi_cut = scanner.imager().material_roi("water", 0);
  std::size_t n_cut = 0;
  for (auto v : roi_cut.voxels()) n_cut += v;
  EXPECT_EQ(n_cut, 0u);
}

TEST(WorldScene, ImagesTheWorldsOwnPhantom) {
  const World w = small_world();
  const Scene s = world_scene(w, 1.5, 4.0);
  EXPECT_EQ(s.b0_T, 1.5);
  ASSERT_EQ(s.bodies.size(), 3u);  // air above, water below the surface, the obstacle
  EXPECT_EQ(s.material_at({0.0, -0.03, 0.0}).name, "air");
  EXPECT_EQ(s.material_at({0.0, 0.0, 0.0}).name, "water");
  EXPECT_EQ(s.material_at({0.05, 0.0, 0.05}).name, "acrylic");
  ASSERT_EQ(s.objects.size(), 1u);
  // The core sphere holds the capsule's magnetic volume, saturated at its Ms.
  EXPECT_NEAR(4.0 / 3.0 * kPi * std::pow(s.objects[0].shape.radius_m, 3), 28e-9, 1e-15);
  EXPECT_NEAR(s.objects[0].magnetisation_A_per_m(1.5), 23873.0, 1e-9);
  World tilted = w;
  tilted.gravity_m_s2 = {0.0, 6.0, 6.0};
  EXPECT_THROW(world_scene(tilted, 3.0, 4.0), Error);
}

}  // namespace
}  // namespace mrnav::sim
