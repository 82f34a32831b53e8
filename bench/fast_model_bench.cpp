// The fast artifact model's frame rate (sim/fast_model.hpp) for the
// navigation loop: a 2D 256x256 GRE and a 3D 128x128x32 GRE of a water
// phantom holding the thesis' ferrofluid capsule, cold (tissue image and
// object region from scratch) and per frame with the tissue cache while the
// capsule moves. Peer: the exact Bloch engine on the same scene, sequence and
// spins; the full matrices would take it hours, so both run at a reduced
// matrix (same FOV, same pixel bandwidth) for the speed-up ratio, printed
// beside the NRMSE between their magnitude images over the phantom.
// Usage: fast_model_bench [frames (default 20)] [exact 2D matrix (64)] [exact 3D matrix (32)]

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <tuple>

#include "core/constants.hpp"
#include "mri/sequence_builders.hpp"
#include "sim/fast_model.hpp"
#include "sim/scan.hpp"

using namespace mrnav;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

sim::Scene capsule_scene() {
  const std::string text = R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [200, 200, 200], "center_mm": [0, 0, 0], "material": "water"}],
    "objects": [{"shape": "capsule", "radius_mm": 3, "length_mm": 12, "axis": [1, 0, 0], "core_radius_mm": 2,
                 "core_length_mm": 5, "center_mm": [10, -20, 0.5]}]})";
  return sim::read_scene(json::Json::parse(text), "bench");
}

mri::BuiltSequence gre(std::size_t nx, std::size_t nz, bool hard) {
  mri::SequenceParams p;
  p.encoding.plane = mri::Plane::kAxial;
  p.encoding.matrix = {nx, nx, nz};
  p.encoding.fov_m = {0.256, 0.256, nz > 1 ? 0.064 : 0.005};
  p.encoding.slice_thickness_m = nz > 1 ? 0.064 / static_cast<double>(nz) : 0.005;
  p.te_s = 0.010;
  p.tr_s = 0.030;
  p.flip_rad = 30.0 * kPi / 180.0;
  p.bandwidth_Hz_per_px = 260.0;
  p.dummy_scans = 40;
  if (hard) {  // as the validation tests: the exact engine then needs no slice resolution
    p.rf_shape = mri::RfShape::kHard;
    p.rf_duration_s = 1e-4;
  }
  return mri::build_gre(p);
}

sim::SpinSampling sampling(bool hard = true) {
  sim::SpinSampling s;
  s.jitter = 0.0;
  s.slab_factor = hard ? 1.0 : 2.0;  // sinc: spins over twice the slice (profile, dB/Gz bending)
  s.per_slice = 3;
  return s;
}

struct Rates {
  double cold_s = 0.0, frame_s = 0.0;
  std::size_t spins = 0, region = 0;
  mri::Image last;  // the last frame
  Eigen::Vector3d last_center_m = Eigen::Vector3d::Zero();
};

Rates fast_rates(const sim::Scene& scene, const mri::BuiltSequence& built, int frames, bool table, bool kernel = false) {
  Rates r;
  const double t0 = now_s();
  sim::FastOptions opt;
  opt.field_table = table;
  opt.translation_kernel = kernel;
  sim::FastScanner scanner(scene, sim::fast_sequence("gre", built), sampling(false), opt);
  scanner.image();
  r.cold_s = now_s() - t0;
  r.spins = scanner.spin_count();
  const Eigen::Vector3d start = scene.objects[0].shape.center_m;
  const double t1 = now_s();
  for (int f = 0; f < frames; ++f) {
    r.last_center_m = start + Eigen::Vector3d(0.0005 * f, 0.0003 * f, 0.0);
    scanner.set_object_center(0, r.last_center_m);
    r.last = scanner.image();
    r.region += scanner.last_frame().region_spins;
  }
  r.frame_s = (now_s() - t1) / frames;
  r.region /= static_cast<std::size_t>(frames);
  return r;
}

void compare_exact(const char* label, const sim::Scene& scene, const mri::BuiltSequence& built) {
  sim::CompileOptions compile;
  compile.ideal_spoiling = true;
  double t0 = now_s();
  const Volume<float> exact = sim::run_scan(scene, built.sequence, built.encoding, sampling(), {}, compile).image.magnitude();
  const double exact_s = now_s() - t0;
  t0 = now_s();
  sim::FastScanner scanner(scene, sim::fast_sequence("gre", built), sampling());
  const Volume<float> fast = scanner.image().magnitude();
  const double fast_s = now_s() - t0;
  double e = 0, r = 0;
  const auto& g = exact.geometry();
  for (std::size_t k = 0; k < g.dims[2]; ++k)
    for (std::size_t j = 0; j < g.dims[1]; ++j)
      for (std::size_t i = 0; i < g.dims[0]; ++i) {
        const Eigen::Vector3d p = g.index_to_patient(Eigen::Vector3d(i, j, k));
        if (p.cwiseAbs().maxCoeff() > 0.097) continue;  // inside the phantom, 3 mm from its faces
        e += std::pow(exact(i, j, k) - fast(i, j, k), 2);
        r += std::pow(exact(i, j, k), 2);
      }
  const auto& m = built.encoding.matrix;
  std::printf("%s at %zux%zux%zu: exact %.2f s, fast cold %.3f s: speed-up %.0fx (per cached frame: see above), "
              "NRMSE %.4f\n", label, m[0], m[1], m[2], exact_s, fast_s, exact_s / fast_s, std::sqrt(e / r));
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 20;
  const std::size_t exact2d = argc > 2 ? static_cast<std::size_t>(std::atoi(argv[2])) : 64;
  const std::size_t exact3d = argc > 3 ? static_cast<std::size_t>(std::atoi(argv[3])) : 32;
  const sim::Scene scene = capsule_scene();
  for (bool table : {false, true}) {
    const char* t = table ? "field table" : "direct field";
    const Rates r2 = fast_rates(scene, gre(256, 1, false), frames, table);
    std::printf("2D 256x256 GRE (sinc, %s), %zu spins: cold %.3f s; cached %.1f ms/frame = %.1f frames/s (target "
                "100), region %zu spins\n", t, r2.spins, r2.cold_s, r2.frame_s * 1e3, 1.0 / r2.frame_s, r2.region);
    const Rates r3 = fast_rates(scene, gre(128, 32, false), std::max(1, frames / 4), table);
    std::printf("3D 128x128x32 GRE (%s), %zu spins: cold %.3f s; cached %.1f ms/volume = %.2f volumes/s (target 5), "
                "region %zu spins\n", t, r3.spins, r3.cold_s, r3.frame_s * 1e3, 1.0 / r3.frame_s, r3.region);
  }
  // The translation kernel (uniform water around the capsule, motion in the axial plane): the region
  // once, then one reconstruction per frame.
  const Rates k2 = fast_rates(scene, gre(256, 1, false), frames, false, true);
  std::printf("2D 256x256 GRE (translation kernel): cold %.3f s; %.1f ms/frame = %.1f frames/s (target 100)\n", k2.cold_s,
              k2.frame_s * 1e3, 1.0 / k2.frame_s);
  const Rates k3 = fast_rates(scene, gre(128, 32, false), std::max(1, frames / 4), false, true);
  std::printf("3D 128x128x32 GRE (translation kernel): cold %.3f s; %.1f ms/volume = %.2f volumes/s (target 5)\n",
              k3.cold_s, k3.frame_s * 1e3, 1.0 / k3.frame_s);
  // What the kernel costs in accuracy: its last frame against the region re-simulated there (the phantom's
  // edge lies inside the capsule's region: the kernel's corrections there are what keep it right).
  for (const auto& [label, k, built] : {std::tuple{"2D", &k2, gre(256, 1, false)}, std::tuple{"3D", &k3, gre(128, 32, false)}}) {
    sim::FastScanner region(scene, sim::fast_sequence("gre", built), sampling(false));
    region.set_object_center(0, k->last_center_m);
    const double shift_mm = 1e3 * (k->last_center_m - scene.objects[0].shape.center_m).norm();
    std::printf("%s translation kernel after %.1f mm: magnitude NRMSE against the re-simulated region %.4f\n", label,
                shift_mm, mri::magnitude_nrmse(k->last, region.image()));
  }
  compare_exact("2D GRE", scene, gre(exact2d, 1, true));
  compare_exact("3D GRE", scene, gre(exact3d, std::max<std::size_t>(2, exact3d / 4), true));
  return 0;
}
