// Model-based localisation (issue 20 targets): static series of a steel sphere in water at random
// sub-voxel positions, imaged by the fast model on its own jittered full-FOV spin lattice (the
// localiser's templates use a regular lattice on a patch) for GRE and SE, 2D multi-slice (7 slices
// of 3 mm, 1.5 mm pixels) and 3D GRE (1.5 x 1.5 x 2 mm), at 1.5, 3 and 7 T, for two spheres whose
// moments (and artifact volumes) differ 10x. Prints the mean error in voxels beside the targets
// (< 0.2 at SNR 40, < 0.3 at SNR 20), and the fit's wall time on a 64 x 64 frame (target < 50 ms)
// with and without the motion parameters, beside the fast model's own frame time.
//
// usage: model_localize_bench [POSITIONS=4]

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "bench/machine_line.hpp"
#include "core/constants.hpp"
#include "core/wall_clock.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/artifact_fit.hpp"
#include "sim/fast_model.hpp"
#include "sim/image_noise.hpp"
#include "tests/testing/parcours_frame.hpp"

namespace mrnav::sim {
namespace {

Scene sphere_in_water(double b0_T, double radius_mm) {
  const std::string text = R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [200, 200, 200], "material": "water"}],
    "objects": [{"shape": "sphere", "radius_mm": )" + std::to_string(radius_mm) + R"(, "material": "chrome_steel"}]})";
  Scene s = read_scene(json::Json::parse(text), "bench");
  s.b0_T = b0_T;
  return s;
}

struct Case {
  std::string sequence;
  bool is_3d;
  double b0_T, radius_mm;
};

mri::SequenceParams params_of(const Case& c, double slice_z_m) {
  mri::SequenceParams p;
  p.encoding.plane = mri::Plane::kAxial;
  p.encoding.matrix = {48, 48, c.is_3d ? std::size_t(24) : std::size_t(1)};
  p.encoding.fov_m = {0.072, 0.072, c.is_3d ? 0.048 : 0.003};
  p.encoding.slice_thickness_m = c.is_3d ? 0.002 : 0.003;
  p.encoding.center_m = {0.0, 0.0, slice_z_m};
  p.te_s = c.sequence == "gre" ? 0.006 : 0.020;
  p.tr_s = c.sequence == "gre" ? 0.030 : 0.500;
  p.flip_rad = c.sequence == "gre" ? 20.0 * kPi / 180.0 : 0.0;
  p.bandwidth_Hz_per_px = 300.0;
  return p;
}

// Mean fit error (voxels) over `n` random sub-voxel positions at each SNR.
std::pair<double, double> run_case(const Case& c, int n, double& model_s) {
  constexpr int kSlices = 7;
  constexpr double kSliceSpacing_m = 0.003;
  Scene scene = sphere_in_water(c.b0_T, c.radius_mm);
  std::vector<std::unique_ptr<FastScanner>> scanners;
  for (int k = 0; k < (c.is_3d ? 1 : kSlices); ++k) {
    const mri::SequenceParams p = params_of(c, c.is_3d ? 0.0 : (k - kSlices / 2) * kSliceSpacing_m);
    scanners.push_back(std::make_unique<FastScanner>(scene, fast_sequence(c.sequence, mri::build_sequence(c.sequence, p)),
                                                     SpinSampling{2, 3, 2.0, 1.0, 5}));
  }
  VolumeGeometry g = scanners.front()->tissue_image().complex.geometry();
  if (!c.is_3d) {
    g.dims[2] = kSlices;
    g.spacing_m[2] = kSliceSpacing_m;
  }
  const ArtifactAcquisition a = artifact_acquisition(c.sequence, params_of(c, 0.0), c.b0_T);
  const auto t0 = std::chrono::steady_clock::now();
  const ArtifactModel model(scene.objects[0], find_material("water", "bench"), a, g);
  model_s = seconds_since(t0);
  const double level = std::abs(std::complex<double>(scanners.front()->tissue_image().complex(24, 24, 0)));
  std::mt19937_64 rng(static_cast<std::uint64_t>(c.b0_T * 10 + c.radius_mm * 100));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double sum40 = 0.0, sum20 = 0.0;
  for (int t = 0; t < n; ++t) {
    const Eigen::Vector3d truth(1.5e-3 * u(rng), 1.5e-3 * u(rng), (c.is_3d ? 2e-3 : 1.5e-3) * u(rng));
    std::vector<mri::Image> slices;
    for (auto& s : scanners) {
      s->set_object_center(0, truth);
      slices.push_back(s->full_image());
    }
    for (double snr : {40.0, 20.0}) {
      Volume<float> v(g);
      for (std::size_t k = 0; k < slices.size(); ++k) {
        mri::Image img = slices[k];
        add_complex_noise(img, noise_sigma(level, snr), 1000 + 10 * static_cast<std::uint64_t>(t) + k);
        const Volume<float> m = img.magnitude();
        std::copy(m.voxels().begin(), m.voxels().end(), v.voxels().begin() + static_cast<std::ptrdiff_t>(k * m.voxels().size()));
      }
      const Eigen::Vector3d start = truth + Eigen::Vector3d(1.8e-3, -1.2e-3, 1.4e-3);
      const ArtifactFit f = fit_artifact(model, v, start);
      const double err = f.valid ? (g.patient_to_index(f.position_patient_m) - g.patient_to_index(truth)).norm() : 99.0;
      (snr > 30 ? sum40 : sum20) += err / n;
    }
  }
  return {sum40, sum20};
}

// The loop's frame (coronal 64 x 64 of 5 mm, the navigation capsule's core 12 mm below a 10 mm slice).
void time_frame_fit() {
  const mri::SequenceParams p = testing::parcours_frame_params();
  const std::string text = R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [400, 400, 400], "material": "water"}],
    "objects": [{"shape": "sphere", "radius_mm": 1.8842, "center_mm": [20, -20, -30], "material": "ferrofluid"}]})";
  const Scene scene = read_scene(json::Json::parse(text), "bench");
  FastScanner scanner(scene, fast_sequence("gre", mri::build_gre(p)), SpinSampling{2, 3, 2.0, 1.0, 3});
  mri::Image img = scanner.full_image();
  add_complex_noise(img, noise_sigma(std::abs(std::complex<double>(scanner.tissue_image().complex(32, 32, 0))), 40.0), 3);
  const Volume<float> frame = img.magnitude();
  ArtifactAcquisition a = artifact_acquisition("gre", p, 3.0);
  a.slice_offset_m = -0.012;
  auto t0 = std::chrono::steady_clock::now();
  const ArtifactModel model(scene.objects[0], find_material("water", "bench"), a, frame.geometry());
  const double build_s = seconds_since(t0);
  constexpr int kRuns = 20;
  for (bool motion : {false, true}) {
    ArtifactFitOptions o;
    o.fit_motion = motion;
    t0 = std::chrono::steady_clock::now();
    ArtifactFit f;
    for (int r = 0; r < kRuns; ++r) f = fit_artifact(model, frame, Eigen::Vector3d(0.024, -0.020, -0.027), nullptr, o);
    const double fit_s = seconds_since(t0) / kRuns;
    std::printf("64x64 frame fit%s: %.1f ms (target < 50 ms: ratio %.2f), %d LM steps, error %.2f mm; model built once in %.0f ms\n",
                motion ? " with motion" : "            ", fit_s * 1e3, fit_s / 0.050, f.iterations,
                (f.position_patient_m - Eigen::Vector3d(0.020, -0.020, -0.030)).norm() * 1e3, build_s * 1e3);
  }
  t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < kRuns; ++r) img = scanner.image();
  std::printf("(the fast model images that frame in %.1f ms)\n", seconds_since(t0) / kRuns * 1e3);
}

}  // namespace
}  // namespace mrnav::sim

int main(int argc, char** argv) {
  using namespace mrnav::sim;
  const int n = argc > 1 ? std::max(1, std::atoi(argv[1])) : 4;
  std::printf("model_localize_bench: %s, %d positions per case\n", mrnav::bench::machine_line().c_str(), n);
  std::printf("%-5s %-3s %5s %10s %12s %12s %10s\n", "seq", "dim", "B0 T", "sphere mm", "err@SNR40", "err@SNR20", "model s");
  double worst40 = 0.0, worst20 = 0.0;
  for (const char* seq : {"gre", "se"})
    for (bool is_3d : {false, true}) {
      if (is_3d && std::string(seq) == "se") continue;  // SE is 2D (mri/sequence_builders.hpp)
      for (double b0 : {1.5, 3.0, 7.0})
        for (double radius : {0.25, 0.54}) {  // moments 10x apart
          double model_s = 0.0;
          const auto [e40, e20] = run_case({seq, is_3d, b0, radius}, n, model_s);
          worst40 = std::max(worst40, e40);
          worst20 = std::max(worst20, e20);
          std::printf("%-5s %-3s %5.1f %10.2f %12.3f %12.3f %10.2f\n", seq, is_3d ? "3D" : "2D", b0, 2 * radius, e40, e20, model_s);
        }
    }
  std::printf("worst mean error: %.3f voxel at SNR 40 (target < 0.2: ratio %.2f), %.3f at SNR 20 (target < 0.3: ratio %.2f)\n",
              worst40, worst40 / 0.2, worst20, worst20 / 0.3);
  time_frame_fit();
  return 0;
}
