// Model-based localisation (sim/artifact_model.hpp, sim/artifact_fit.hpp) on images made another
// way than its templates: full-FOV fast-model images on a jittered spin lattice (the templates use
// a regular one on a small patch), and the exact Bloch engine playing the sequence's own RF and
// gradients. The object lies at random sub-voxel positions; the bounds are the issue's (mean error
// < 0.2 voxel at SNR 40, < 0.3 at SNR 20), and empty phantoms give no capsule.

#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "core/constants.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/artifact_fit.hpp"
#include "sim/fast_model.hpp"
#include "sim/image_noise.hpp"
#include "sim/scan.hpp"
#include "tests/testing/parcours_frame.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::sim {
namespace {

Scene water_with_sphere(const Eigen::Vector3d& center_m, double radius_mm = 0.5) {
  const std::string text = R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [200, 200, 200], "center_mm": [0, 0, 0], "material": "water"}],
    "objects": [{"shape": "sphere", "radius_mm": )" + std::to_string(radius_mm) + R"(, "center_mm": [0, 0, 0], "material": "chrome_steel"}]})";
  Scene s = read_scene(json::Json::parse(text), "test");
  s.objects[0].shape.center_m = center_m;
  return s;
}

mri::SequenceParams gre_params(int dims) {
  mri::SequenceParams p;
  p.encoding.plane = mri::Plane::kAxial;
  p.encoding.matrix = {48, 48, dims == 3 ? std::size_t(16) : std::size_t(1)};
  p.encoding.fov_m = {0.072, 0.072, dims == 3 ? 0.032 : 0.003};  // 1.5 mm pixels; 3D: 2 mm partitions
  p.encoding.slice_thickness_m = dims == 3 ? 0.002 : 0.003;
  p.te_s = 0.008;
  p.tr_s = 0.030;
  p.flip_rad = 20.0 * kPi / 180.0;
  p.bandwidth_Hz_per_px = 260.0;
  return p;
}

ArtifactAcquisition acquisition_of(const mri::SequenceParams& p) { return artifact_acquisition("gre", p, 3.0); }

// Error of the fit from a start 1.5 voxels off the truth, in voxels of the volume.
double fit_error_vox(const ArtifactModel& model, const Volume<float>& image, const Eigen::Vector3d& truth, int axes) {
  const VolumeGeometry& g = image.geometry();
  const Eigen::Vector3d start = truth + 1.5 * g.spacing_m[0] * g.direction.col(0) - 1.0 * g.spacing_m[1] * g.direction.col(1);
  const ArtifactFit f = fit_artifact(model, image, start);
  EXPECT_TRUE(f.valid);
  EXPECT_GT(f.explained, 0.6);  // well above the capsule threshold at SNR 20 (measured 0.72-0.94)

  Eigen::Vector3d d = g.patient_to_index(f.position_patient_m) - g.patient_to_index(truth);
  if (axes == 2) d.z() = 0.0;
  return d.norm();
}

TEST(ArtifactFit, FastModelImagesAtSubVoxelPositions2dAnd3d) {
  MRNAV_SKIP_UNDER_ASAN("dozens of fast-model images");
  for (int dims : {2, 3}) {
    const mri::SequenceParams params = gre_params(dims);
    const mri::BuiltSequence built = mri::build_gre(params);
    const FastSequence fast = fast_sequence("gre", built);
    Scene scene = water_with_sphere(Eigen::Vector3d::Zero());
    FastScanner scanner(scene, fast, SpinSampling{2, 3, 2.0, 1.0, 7});
    const ArtifactModel model(scene.objects[0], find_material("water", "test"), acquisition_of(params),
                              scanner.tissue_image().complex.geometry());
    for (double snr : {40.0, 20.0}) {
      std::mt19937_64 rng(11);
      std::uniform_real_distribution<double> u(-6e-3, 6e-3);
      double sum = 0.0;
      const int n = 6;
      for (int t = 0; t < n; ++t) {
        const Eigen::Vector3d truth(u(rng), u(rng), dims == 3 ? u(rng) : 0.0);
        scanner.set_object_center(0, truth);
        mri::Image img = scanner.full_image();
        const double level = std::abs(std::complex<double>(scanner.tissue_image().complex(24, 24, 0)));
        add_complex_noise(img, noise_sigma(level, snr), 100 + static_cast<std::uint64_t>(t));
        sum += fit_error_vox(model, img.magnitude(), truth, model.observable_axes());
      }
      EXPECT_LT(sum / n, snr >= 40.0 ? 0.2 : 0.3) << dims << "D at SNR " << snr;
    }
  }
}

TEST(ArtifactFit, MultiSliceSpinEchoAtSeveralFields) {
  // Five 3 mm slices, each its own acquisition; the object between them: the fit finds it along the
  // slice axis from how its artifact falls into the slices (bench/model_localize_bench: 0.02-0.04 voxel).
  MRNAV_SKIP_UNDER_ASAN("a stack of fast-model slices per field");
  for (double b0 : {1.5, 7.0}) {
    SCOPED_TRACE(b0);
    mri::SequenceParams p = gre_params(2);
    p.te_s = 0.020;
    p.tr_s = 0.500;
    p.flip_rad = 0.0;
    Scene scene = water_with_sphere(Eigen::Vector3d::Zero(), 0.4);
    scene.b0_T = b0;
    std::vector<std::unique_ptr<FastScanner>> slices;
    for (int k = 0; k < 5; ++k) {
      p.encoding.center_m = {0.0, 0.0, (k - 2) * 0.003};
      slices.push_back(std::make_unique<FastScanner>(scene, fast_sequence("se", mri::build_spin_echo(p)), SpinSampling{2, 3, 2.0, 1.0, 7}));
    }
    VolumeGeometry g = slices.front()->tissue_image().complex.geometry();
    g.dims[2] = 5;
    g.spacing_m[2] = 0.003;
    ArtifactAcquisition a = acquisition_of(p);
    a.sequence = "se";
    a.b0_T = b0;
    const ArtifactModel model(scene.objects[0], find_material("water", "test"), a, g);
    for (const Eigen::Vector3d& truth : {Eigen::Vector3d(0.4e-3, -0.6e-3, 1.1e-3), Eigen::Vector3d(-0.7e-3, 0.2e-3, -0.5e-3)}) {
      Volume<float> v(g);
      for (std::size_t k = 0; k < slices.size(); ++k) {
        slices[k]->set_object_center(0, truth);
        mri::Image img = slices[k]->full_image();
        add_complex_noise(img, noise_sigma(std::abs(std::complex<double>(slices[k]->tissue_image().complex(24, 24, 0))), 40.0), 20 + k);
        const std::vector<float> m = img.magnitude().voxels();
        std::copy(m.begin(), m.end(), v.voxels().begin() + static_cast<std::ptrdiff_t>(k * m.size()));
      }
      EXPECT_LT(fit_error_vox(model, v, truth, 3), 0.2);
    }
  }
}

TEST(ArtifactFit, ExactBlochEngineImageOf3dGre) {
  MRNAV_SKIP_UNDER_ASAN("an exact Bloch simulation of a 3D GRE");
  mri::SequenceParams params = gre_params(3);
  // A slab wide enough that the artifact does not alias along partitions (the model's patch has no
  // such wrap; real slabs are wider than an artifact).
  params.encoding.matrix = {32, 32, 12};
  params.encoding.fov_m = {0.048, 0.048, 0.024};
  params.rf_shape = mri::RfShape::kHard;
  params.rf_duration_s = 1e-4;
  params.dummy_scans = 40;  // to the steady state the model assumes
  const mri::BuiltSequence built = mri::build_gre(params);
  const Eigen::Vector3d truth(0.6e-3, -0.45e-3, 0.3e-3);
  const Scene scene = water_with_sphere(truth, 0.3);
  CompileOptions compile;
  compile.ideal_spoiling = true;
  SpinSampling sampling;
  sampling.jitter = 0.0;
  const Volume<float> exact = run_scan(scene, built.sequence, built.encoding, sampling, {}, compile).image.magnitude();
  const ArtifactModel model(scene.objects[0], find_material("water", "test"), acquisition_of(params), exact.geometry());
  // The exact engine plays the hard pulse's off-resonance response and the real readout; the bound
  // is the issue's SNR-40 one (no noise here: what is left is model error).
  EXPECT_LT(fit_error_vox(model, exact, truth, 3), 0.2);
}

TEST(ArtifactFit, TemplatePeaksFindTheArtifactWithoutASegmentation) {
  // The candidates of last resort: the highest correlation of the predicted artifact with the frame.
  MRNAV_SKIP_UNDER_ASAN("fast-model images");
  const mri::SequenceParams params = gre_params(2);
  const Eigen::Vector3d truth(7.3e-3, -11.6e-3, 0.0);
  const Scene scene = water_with_sphere(truth);
  FastScanner scanner(scene, fast_sequence("gre", mri::build_gre(params)), SpinSampling{2, 3, 2.0, 1.0, 7});
  const Volume<float> image = scanner.full_image().magnitude();
  const ArtifactModel model(scene.objects[0], find_material("water", "test"), acquisition_of(params), image.geometry());
  const std::vector<Eigen::Vector3d> peaks = template_peaks(model, image, nullptr, 3);
  ASSERT_FALSE(peaks.empty());
  const VolumeGeometry& g = image.geometry();
  EXPECT_LT((g.patient_to_index(peaks.front()) - g.patient_to_index(truth)).head<2>().cwiseAbs().maxCoeff(), 1.5);
  // One position, no noise: what is left is the image's own 2-spin lattice (measured 0.24 voxel).
  const ArtifactFit f = fit_artifact(model, image, peaks.front());
  EXPECT_LT((g.patient_to_index(f.position_patient_m) - g.patient_to_index(truth)).head<2>().norm(), 0.3);
}

TEST(ArtifactFit, NoObjectExplainsNoise) {
  const mri::SequenceParams params = gre_params(2);
  const mri::BuiltSequence built = mri::build_gre(params);
  Scene scene = water_with_sphere(Eigen::Vector3d::Zero());
  const ArtifactModel model(scene.objects[0], find_material("water", "test"), acquisition_of(params),
                            FastScanner(scene, fast_sequence("gre", built), SpinSampling{}).tissue_image().complex.geometry());
  scene.objects.clear();
  FastScanner empty(scene, fast_sequence("gre", built), SpinSampling{});
  mri::Image img = empty.tissue_image();
  add_complex_noise(img, noise_sigma(std::abs(std::complex<double>(img.complex(24, 24, 0))), 20.0), 5);
  const ArtifactFit f = fit_artifact(model, img.magnitude(), Eigen::Vector3d(1e-3, 2e-3, 0.0));
  EXPECT_LT(f.explained, ArtifactFitOptions{}.min_explained);
}

TEST(ArtifactModel, RefusesObliqueSlices) {
  VolumeGeometry g;
  g.dims = {32, 32, 1};
  g.direction = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Scene scene = water_with_sphere(Eigen::Vector3d::Zero());
  EXPECT_THROW(ArtifactModel(scene.objects[0], find_material("water", "test"), ArtifactAcquisition{}, g), Error);
}

}  // namespace
}  // namespace mrnav::sim

namespace mrnav::sim {
namespace {

// The navigation frame of the parcours (tests/testing/parcours_frame.hpp) of a capsule moving
// during the acquisition: the fit with the motion gives the position at the k-space centre line.
TEST(ArtifactFit, MovingCapsuleAtTheKSpaceCentre) {
  MRNAV_SKIP_UNDER_ASAN("moving-object fast-model images");
  const mri::SequenceParams p = testing::parcours_frame_params();
  const mri::BuiltSequence built = mri::build_gre(p);
  const FastSequence fast = fast_sequence("gre", built);
  const std::string text = R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [400, 400, 400], "center_mm": [0, 0, 0], "material": "water"}],
    "objects": [{"shape": "sphere", "radius_mm": 1.8842, "center_mm": [0, -20, 0], "material": "ferrofluid"}]})";
  const Scene scene = read_scene(json::Json::parse(text), "test");
  FastScanner scanner(scene, fast, SpinSampling{2, 3, 2.0, 1.0, 3});
  ArtifactAcquisition a = acquisition_of(p);
  const VolumeGeometry g = scanner.tissue_image().complex.geometry();
  a.slice_offset_m = (Eigen::Vector3d(0, -0.020, 0) - g.origin_m).dot(g.slice_normal());
  const ArtifactModel model(scene.objects[0], find_material("water", "test"), a, g);
  const double first = fast.line_time_s.front(), last = fast.line_time_s.back();
  const double centre_s = fast.line_time_s[32];
  // The parcours' speeds: 22 mm/s along read or phase, or both.
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(0.022, 0, 0), Eigen::Vector3d(-0.022, 0, 0), Eigen::Vector3d(0, 0, 0.022),
                                  Eigen::Vector3d(-0.02, 0, 0.015)}) {
    const Eigen::Vector3d start(0.016, -0.020, -0.090);  // where the parcours' first leg runs
    auto at = [&](double t) { return std::vector<Eigen::Vector3d>{start + v * (t - centre_s)}; };
    mri::Image img = scanner.image_during(at, 64);
    add_complex_noise(img, noise_sigma(std::abs(std::complex<double>(scanner.tissue_image().complex(32, 32, 0))), 40.0), 9);
    ArtifactFitOptions o;
    o.fit_motion = true;
    const ArtifactFit f = fit_artifact(model, img.magnitude(), start + Eigen::Vector3d(4e-3, 0, -3e-3), nullptr, o);
    ASSERT_TRUE(f.valid);
    const Eigen::Vector3d err = f.position_patient_m - start;
    const ArtifactFit s = fit_artifact(model, img.magnitude(), start + Eigen::Vector3d(4e-3, 0, -3e-3));
    // Measured: 0.1-0.35 mm with the motion (4.4-5.1 of the true 4.5-5.0 voxels), 0.1-2.3 mm without.
    EXPECT_LT(err.norm(), 0.5e-3) << "moved " << (v * (last - first) * 1e3).transpose() << " mm; fitted motion "
                                  << f.motion_vox.transpose() << " voxels; static fit off by " << ((s.position_patient_m - start) * 1e3).transpose();
    EXPECT_NEAR(f.motion_vox.norm(), v.norm() * (last - first) / 5e-3, 0.6);
    // A prior of the motion (the loop's track) is a second start, not a constraint: the true one
    // or its opposite, the fit is as good (the whole-voxel search picks the better start; the
    // opposite prior ended 0.0025 lower in explained variance, measured, in another minimum as close).
    for (const double sign : {1.0, -1.0}) {
      Eigen::Vector3d prior;
      for (int k = 0; k < 3; ++k) prior[k] = sign * g.direction.col(k).dot(v * (last - first)) / g.spacing_m[k];
      o.motion_prior_vox = prior;
      const ArtifactFit pf = fit_artifact(model, img.magnitude(), start + Eigen::Vector3d(4e-3, 0, -3e-3), nullptr, o);
      ASSERT_TRUE(pf.valid);
      EXPECT_LT((pf.position_patient_m - start).norm(), 0.5e-3) << "prior " << prior.transpose();
      EXPECT_GE(pf.explained, f.explained - 0.01);
    }
    o.motion_prior_vox.reset();
  }
}

TEST(ArtifactFit, CapsuleBelowTheWaterSurfaceIn3d) {
  MRNAV_SKIP_UNDER_ASAN("fast-model 3D images");
  // rise-3d's frames: coronal 3D GRE 24 x 24 x 8 of 5 x 5 x 10 mm, 3 T, TE 3 ms, TR 12 ms, 15 deg,
  // 400 Hz/px; the water surface at y = -30 mm (up is -y), air above; the capsule's core 35 to 16 mm
  // below it. The model knows no surface, and the region of interest leaves the air out: the
  // surface's cut of the artifact alone does not bias the fit (measured 0.12-0.24 mm along y, 0.8 mm
  // at 13 mm below it), so rise-3d's larger errors near the surface (docs/navigation.md) come from
  // what the loop adds.
  mri::SequenceParams p;
  p.encoding.plane = mri::Plane::kCoronal;
  p.encoding.matrix = {24, 24, 8};
  p.encoding.fov_m = {0.12, 0.12, 0.08};
  p.encoding.slice_thickness_m = 0.01;
  p.te_s = 0.003;
  p.tr_s = 0.012;
  p.flip_rad = 15.0 * kPi / 180.0;
  p.bandwidth_Hz_per_px = 400.0;
  const FastSequence fast = fast_sequence("gre", mri::build_gre(p));
  const std::string text = R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [100, 70, 100], "center_mm": [0, 5, 0], "material": "water"}],
    "objects": [{"shape": "sphere", "radius_mm": 1.8842, "center_mm": [0, 0, 0], "material": "ferrofluid"}]})";
  const Scene scene = read_scene(json::Json::parse(text), "test");
  FastScanner scanner(scene, fast, SpinSampling{2, 3, 2.0, 1.0, 3});
  const VolumeGeometry g = scanner.tissue_image().complex.geometry();
  const ArtifactModel model(scene.objects[0], find_material("water", "test"), acquisition_of(p), g);
  Volume<std::uint8_t> roi(g);  // voxels whose centre lies in the water
  for (std::size_t k = 0; k < g.dims[2]; ++k)
    for (std::size_t j = 0; j < g.dims[1]; ++j)
      for (std::size_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d q = g.index_to_patient(Eigen::Vector3d(double(i), double(j), double(k)));
        roi(i, j, k) = std::abs(q.x()) < 0.05 && std::abs(q.z()) < 0.05 && q.y() > -0.030 && q.y() < 0.040;
      }
  for (const double y_mm : {5.0, -8.1, -11.5, -14.1}) {
    const Eigen::Vector3d truth(-9.5e-3, y_mm * 1e-3, -8.3e-3);
    scanner.set_object_center(0, truth);
    mri::Image img = scanner.full_image();
    add_complex_noise(img, noise_sigma(std::abs(std::complex<double>(scanner.tissue_image().complex(4, 12, 4))), 40.0), 9);
    const ArtifactFit f = fit_artifact(model, img.magnitude(), truth + Eigen::Vector3d(3e-3, 4e-3, -2e-3), &roi);
    ASSERT_TRUE(f.valid);
    EXPECT_LT((f.position_patient_m - truth).norm(), 0.5e-3) << "at y = " << y_mm << " mm";
  }
}

}  // namespace
}  // namespace mrnav::sim
