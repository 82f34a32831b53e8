// The fast artifact model (sim/fast_model.hpp) against its own pieces and
// against the exact Bloch engine on the same scene, sequence and spins:
// the band-limited deposition equals the Dirichlet response of N samples,
// images agree within a stated NRMSE over the phantom for a steel sphere and
// a ferrofluid capsule in GRE and SE, axial and coronal, with the void volume
// within 10 % and its centroid within one voxel; the tissue cache plus the
// re-simulated object region stays within a stated bound of the full
// recomputation.

#include <gtest/gtest.h>

#include <chrono>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "mri/sequence_builders.hpp"
#include "mri/sequence_kind.hpp"
#include "sim/band_limited_grid.hpp"
#include "sim/fast_model.hpp"
#include "sim/image_noise.hpp"
#include "mri/kspace_trajectory.hpp"
#include "sim/scan.hpp"
#include "tests/testing/sanitizers.hpp"

namespace mrnav::sim {
namespace {

TEST(BandLimitedGrid, EqualsTheDirichletResponseOfTheAcquiredSamples) {
  for (int dims : {1, 2, 3}) {  // 1: one phase line, the projections' readout
    mri::Encoding enc;
    enc.plane = mri::Plane::kCoronal;
    enc.matrix = {16, dims == 1 ? std::size_t(1) : std::size_t(12), dims == 3 ? std::size_t(6) : std::size_t(1)};
    enc.fov_m = {0.032, 0.024, 0.012};
    enc.center_m = {0.001, -0.002, 0.003};
    enc.slice_thickness_m = dims == 3 ? 0.002 : 0.004;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    std::vector<std::pair<Eigen::Vector3d, std::complex<double>>> points;
    for (int i = 0; i < 20; ++i)  // some beyond the FOV: they alias, as the exact Dirichlet sum does
      points.push_back({Eigen::Vector3d(1.3 * u(rng) * enc.fov_m[0], u(rng) * enc.fov_m[1], u(rng) * enc.fov_m[2]),
                        std::complex<double>(u(rng), u(rng))});
    for (int width : {4, 6}) {
      BandLimitedGrid grid(enc, {2.0, width});
      for (const auto& [p, v] : points) grid.deposit(p, v);
      const mri::Image img = grid.image(grid.take_kspace());
      double err = 0.0, peak = 0.0;
      const std::size_t nz = enc.matrix[2];
      for (std::size_t c = 0; c < nz; ++c)
        for (std::size_t b = 0; b < enc.matrix[1]; ++b)
          for (std::size_t a = 0; a < enc.matrix[0]; ++a) {
            const std::size_t q[3] = {a, b, c};
            std::complex<double> direct = 0.0;
            for (const auto& [p, v] : points) {
              std::complex<double> r = v;
              for (int ax = 0; ax < dims; ++ax) {
                const double n = static_cast<double>(enc.matrix[ax]), h = std::floor(n / 2);
                const double x = (static_cast<double>(q[ax]) - h) * enc.fov_m[ax] / n;
                std::complex<double> s = 0.0;
                for (int k = 0; k < static_cast<int>(n); ++k)
                  s += std::polar(1.0, 2.0 * kPi * (k - h) / enc.fov_m[ax] * (x - p[ax]));
                r *= s / n;
              }
              direct += r;
            }
            err = std::max(err, std::abs(direct - std::complex<double>(img.complex(a, b, c))));
            peak = std::max(peak, std::abs(direct));
          }
      // Kaiser-Bessel gridding at 2x: ~1e-3 of the peak at width 4, ~1e-5 at width 6 (float output).
      EXPECT_LT(err / peak, width == 4 ? 3e-3 : 1e-4) << dims << "D, width " << width;
    }
  }
}

mri::SequenceParams small_params(const std::string& name, mri::Plane plane) {
  mri::SequenceParams p;
  p.encoding.plane = plane;
  p.encoding.matrix = {48, 48, 1};
  p.encoding.fov_m = {0.072, 0.072, 0.003};  // 1.5 mm pixels
  p.encoding.slice_thickness_m = 0.003;
  p.te_s = name == "gre" ? 0.010 : name == "se" ? 0.020 : 0.0;  // ssfse: the minimum ESP; bssfp: TR/2
  p.tr_s = name == "gre" ? 0.030 : name == "se" ? 0.300 : 0.0;
  p.flip_rad = name == "gre" ? 30.0 * kPi / 180.0 : 0.0;
  p.bandwidth_Hz_per_px = 260.0;
  // The fast model is the steady state: 40 dummy TRs take Mz there ((cos 30 deg exp(-TR/T1))^40 ~ 2e-3).
  // bSSFP approaches its steady state with the rate ~ cos^2(a/2)/T1 + sin^2(a/2)/T2 (3.7/s for the
  // 40 deg default in kBssfpWater): 400 TRs of ~5.5 ms are 8 of those time constants (3e-4).
  p.dummy_scans = name == "gre" ? 40 : name == "bssfp" ? 400 : 0;
  // Hard pulses over a 3 mm slab of spins, as tests/sim/artifact_trends_test.cpp: 100 us pulses
  // excite and refocus the off-resonance near the object as broadly as a sinc's bandwidth.
  p.rf_shape = mri::RfShape::kHard;
  p.rf_duration_s = 1e-4;
  p.refocus_duration_s = 1e-4;
  return p;
}

// Every row of the sequence table has its model: a new builder without one fails here.
TEST(FastModel, EveryBuilderKindHasItsModel) {
  for (const mri::SequenceKindInfo& k : mri::sequence_kinds()) {
    EXPECT_EQ(fast_model_unsupported_reason(k.name), "") << k.name;
    const FastSequence f = fast_sequence(k.name, mri::build_sequence(k.name, small_params(k.name, mri::Plane::kAxial)));
    EXPECT_EQ(f.kind == FastSequence::Kind::kBalancedSsfp, !k.ideally_spoiled) << k.name;
  }
  EXPECT_NE(fast_model_unsupported_reason("a.seq"), "");
}

// The GRE of small_params, or a 32 x 32 x 8 partition-encoded one for dims == 3.
mri::SequenceParams small_gre_params(int dims, mri::Plane plane) {
  mri::SequenceParams p = small_params("gre", plane);
  if (dims == 3) {
    p.encoding.matrix = {32, 32, 8};
    p.encoding.fov_m = {0.064, 0.064, 0.016};
  }
  return p;
}

// A regular lattice over a one-slice slab: ideal spoiling leaves no spoiler moment to alias on it.
SpinSampling lattice_sampling() {
  SpinSampling sampling;
  sampling.jitter = 0.0;
  sampling.slab_factor = 1.0;
  return sampling;
}

// Water with a T1 short enough for the exact bSSFP to reach its steady state in 400 TRs.
const char* kBssfpWater = R"({"base": "water", "t1_ms": 400})";

Scene phantom_with(const std::string& object_json, const std::string& material_json = "\"water\"") {
  const std::string text = R"({"b0_T": 3.0, "susceptibility_field": false,
    "bodies": [{"shape": "box", "size_mm": [60, 60, 60], "center_mm": [0, 0, 0], "material": )" + material_json + R"(}],
    "objects": [)" + object_json + "]}";
  return read_scene(json::Json::parse(text), "test");
}

const char* kSteelSphere = R"({"shape": "sphere", "radius_mm": 0.35, "center_mm": [4, -3, 0.4], "material": "chrome_steel"})";
const char* kCube = R"({"shape": "cube", "size_mm": 0.6, "center_mm": [-2, 5, -0.2], "material": "chrome_steel"})";
const char* kCapsule =
    R"({"shape": "capsule", "radius_mm": 3, "length_mm": 12, "axis": [1, 0, 0], "core_radius_mm": 2,
        "core_length_mm": 5, "center_mm": [-3, 2, 0.3]})";

struct Compared {
  double nrmse = 0.0, void_exact_m3 = 0.0, void_fast_m3 = 0.0, centroid_distance_px = 0.0;
};

// Inside the box with a 3 mm margin (the box edge's own Gibbs ringing is the same in both).
bool in_phantom(const Eigen::Vector3d& p) { return p.cwiseAbs().maxCoeff() < 0.027; }

// The exact engine and the fast model on one scene, sequence and spin set.
Compared compare_built(const Scene& scene, const std::string& name, const mri::SequenceParams& params,
                       const SpinSampling& sampling);

// tr_s > 0 replaces small_params' TR.
Compared compare(const Scene& scene, const std::string& name, mri::Plane plane, double tr_s = 0.0) {
  mri::SequenceParams params = small_params(name, plane);
  if (tr_s > 0.0) params.tr_s = tr_s;
  SpinSampling sampling = lattice_sampling();
  const mri::BuiltSequence built = mri::build_sequence(name, params);
  sampling.per_slice = std::max(3, crusher_resolving_per_slice(built.sequence, built.encoding));
  // SE: 3 x 3 spins per voxel keep the exact engine's void count (threshold crossings in the ripple
  // described at expect_agreement) steady.
  sampling.per_voxel_inplane = name == "se" ? 3 : 2;
  return compare_built(scene, name, params, sampling);
}

Compared compare_built(const Scene& scene, const std::string& name, const mri::SequenceParams& params,
                       const SpinSampling& sampling) {
  const mri::Plane plane = params.encoding.plane;
  const mri::BuiltSequence built = mri::build_sequence(name, params);
  CompileOptions compile;
  compile.ideal_spoiling = name != "bssfp";  // balanced: nothing is spoiled
  const auto t0 = std::chrono::steady_clock::now();
  const Volume<float> exact = run_scan(scene, built.sequence, built.encoding, sampling, {}, compile).image.magnitude();
  const auto t1 = std::chrono::steady_clock::now();
  FastScanner fast_scanner(scene, fast_sequence(name, built), sampling);
  const Volume<float> fast = fast_scanner.image().magnitude();
  const auto t2 = std::chrono::steady_clock::now();
  EXPECT_EQ(exact.geometry().dims, fast.geometry().dims);
  EXPECT_LT((exact.geometry().origin_m - fast.geometry().origin_m).norm(), 1e-12);
  const Volume<float> tissue = fast_scanner.tissue_image().magnitude();
  double undisturbed = 0.0;  // the tissue level at the FOV centre
  undisturbed = tissue(24, 24, 0);
  const auto& g = exact.geometry();
  double se = 0, sr = 0;
  Compared c;
  Eigen::Vector3d ce = Eigen::Vector3d::Zero(), cf = Eigen::Vector3d::Zero();
  double ne = 0, nf = 0;
  for (std::size_t j = 0; j < g.dims[1]; ++j)
    for (std::size_t i = 0; i < g.dims[0]; ++i) {
      const Eigen::Vector3d p = g.index_to_patient(Eigen::Vector3d(i, j, 0));
      if (!in_phantom(p)) continue;
      const double e = exact(i, j, 0), f = fast(i, j, 0);
      se += (e - f) * (e - f);
      sr += e * e;
      if (e < 0.5 * undisturbed) {
        ce += Eigen::Vector3d(i, j, 0);
        ++ne;
      }
      if (f < 0.5 * undisturbed) {
        cf += Eigen::Vector3d(i, j, 0);
        ++nf;
      }
    }
  c.nrmse = std::sqrt(se / sr);
  const double voxel = g.spacing_m.prod();
  c.void_exact_m3 = ne * voxel;
  c.void_fast_m3 = nf * voxel;
  c.centroid_distance_px = ne > 0 && nf > 0 ? (ce / ne - cf / nf).norm() : 1e9;
  std::printf("%s %s: NRMSE %.4f, void exact %.1f mm^3 fast %.1f mm^3, centroid distance %.3f px (exact %.2f s, fast %.2f s)\n",
              name.c_str(), mri::plane_name(plane).c_str(), c.nrmse, c.void_exact_m3 * 1e9, c.void_fast_m3 * 1e9,
              c.centroid_distance_px, std::chrono::duration<double>(t1 - t0).count(),
              std::chrono::duration<double>(t2 - t1).count());
  return c;
}

// GRE reaches the issue's 5 % (measured 0.9-4 %). SE reaches 9-12 %: near the object the exact engine's
// 100 us hard refocusing pulse is far off resonance, and the coherence pathways it leaves besides the
// echo (crushed only partly there) show as a +-4 % pattern alternating along phase encoding in the read
// columns where those spins land. The fast model keeps the echo pathway alone (what continuous spins
// and a slice-selective refocusing pulse leave); verified not to be the spin lattice (3 x 3 spins give
// the same pattern). The cause is stimulated echoes between TRs (see SeAtLongTr below).
void expect_agreement(const Compared& c, double nrmse_bound) {
  EXPECT_LT(c.nrmse, nrmse_bound);
  EXPECT_GT(c.void_exact_m3, 0.0);
  EXPECT_NEAR(c.void_fast_m3, c.void_exact_m3, 0.10 * c.void_exact_m3);
  EXPECT_LT(c.centroid_distance_px, 1.0);
}

TEST(FastModelVsExact, SteelSphereGreAxial) { expect_agreement(compare(phantom_with(kSteelSphere), "gre", mri::Plane::kAxial), 0.05); }
TEST(FastModelVsExact, SteelSphereGreCoronal) { expect_agreement(compare(phantom_with(kSteelSphere), "gre", mri::Plane::kCoronal), 0.05); }
TEST(FastModelVsExact, SteelSphereSeAxial) {
  MRNAV_SKIP_UNDER_ASAN("the exact SE scan runs 50-80 s; the GRE comparisons cover the code");
  expect_agreement(compare(phantom_with(kSteelSphere), "se", mri::Plane::kAxial), 0.13);
}
TEST(FastModelVsExact, CapsuleGreAxial) { expect_agreement(compare(phantom_with(kCapsule), "gre", mri::Plane::kAxial), 0.05); }
TEST(FastModelVsExact, CapsuleGreCoronal) { expect_agreement(compare(phantom_with(kCapsule), "gre", mri::Plane::kCoronal), 0.05); }
TEST(FastModelVsExact, SteelCubeGreCoronal) { expect_agreement(compare(phantom_with(kCube), "gre", mri::Plane::kCoronal), 0.05); }
TEST(FastModelVsExact, CapsuleSeCoronal) {
  MRNAV_SKIP_UNDER_ASAN("the exact SE scan runs 50-80 s; the GRE comparisons cover the code");
  expect_agreement(compare(phantom_with(kCapsule), "se", mri::Plane::kCoronal), 0.13);
}
// The SE difference above is the exact engine's stimulated echoes between TRs: ideal spoiling zeroes Mxy
// before each excitation but keeps the longitudinal states the crushers and the off-resonance hard 180
// leave dephased across the slab, and at TR 300 ms (T1 2 s) they come back in later TRs. The model
// assumes them spoiled too. At TR 3 s they have decayed by exp(-1.5) per TR: the 5 % target holds
// (measured 0.8 % for the sphere; 20 s gives 0.5 %).
struct LongTrCase {
  const char* name;
  const char* object;
  mri::Plane plane;
};
void PrintTo(const LongTrCase& c, std::ostream* os) { *os << c.name; }
class SeAtLongTr : public ::testing::TestWithParam<LongTrCase> {};
TEST_P(SeAtLongTr, AgreesWithTheExactEngine) {
  MRNAV_SKIP_UNDER_ASAN("the exact SE scan runs a minute under ASan; the GRE comparisons cover the code");
  expect_agreement(compare(phantom_with(GetParam().object), "se", GetParam().plane, 3.0), 0.05);
}
// The issue's matrix: sphere, capsule and cube, axial and coronal.
INSTANTIATE_TEST_SUITE_P(FastModelVsExact, SeAtLongTr,
                         ::testing::Values(LongTrCase{"SteelSphereAxial", kSteelSphere, mri::Plane::kAxial},
                                           LongTrCase{"SteelSphereCoronal", kSteelSphere, mri::Plane::kCoronal},
                                           LongTrCase{"CapsuleAxial", kCapsule, mri::Plane::kAxial},
                                           LongTrCase{"CapsuleCoronal", kCapsule, mri::Plane::kCoronal},
                                           LongTrCase{"SteelCubeAxial", kCube, mri::Plane::kAxial},
                                           LongTrCase{"SteelCubeCoronal", kCube, mri::Plane::kCoronal}),
                         [](const ::testing::TestParamInfo<LongTrCase>& tested) { return std::string(tested.param.name); });
// The builders' default slice-selective pulses (2 ms sinc, time-bandwidth 4) over a 5 mm slice: GRE TE
// 8 ms, TR 50 ms, 20 deg in water of T1 2 s with the 0.7 mm steel sphere (a 2 mm one voids the whole
// slice in GRE). Above the Ernst angle (12.8 deg) the profile's flanks, excited less, give more signal
// than the nominal flip: with an ideal rectangular profile the fast model was 29.6-29.7 % (GRE) and 56-57 %
// (SE) off the exact engine; with the played pulses' profiles, measured 0.7-1.0 % (GRE) and 3.2-3.3 %
// (SE, 32 spins per slice and 3 x 3 in plane). The SE figure falls with more spins (16 per slice and
// 2 x 2: 4-5.7 %; 48 and 3 x 3: 2.9-3.2 %), the exact engine's sampling of the crushed pathways; GRE
// needs no more than 16 and 2 x 2. bSSFP (40 deg, the minimum TR, water of T1 400 ms and 400 dummy TRs
// as above): 29.6 % with the rectangular profile (axial), 0.30 % and 0.52 % with the played one.
// Bound 5 %, the issue's target. The spins cover two slice thicknesses (the profile's tails). SE at
// TR 3 s (the stimulated echoes of SeAtLongTr decayed), its sinc 180 under its own slice gradient.
mri::SequenceParams default_pulse_params(const std::string& name, mri::Plane plane) {
  mri::SequenceParams p = small_params(name, plane);
  p.rf_shape = mri::RfShape::kSinc;
  p.rf_duration_s = 2e-3;
  p.refocus_duration_s = 2e-3;
  p.encoding.slice_thickness_m = p.encoding.fov_m[2] = 0.005;
  if (name == "gre") {
    p.te_s = 0.008;
    p.tr_s = 0.050;
    p.flip_rad = 20.0 * kPi / 180.0;
    p.dummy_scans = 80;  // (cos 20 deg exp(-50/2000))^80 ~ 1e-3
  } else if (name == "bssfp") {
    p.dummy_scans = 400;  // as small_params
  } else {
    p.tr_s = 3.0;
  }
  return p;
}
Compared compare_default_pulses(const std::string& name, mri::Plane plane) {
  const mri::SequenceParams params = default_pulse_params(name, plane);
  const mri::BuiltSequence built = mri::build_sequence(name, params);
  SpinSampling sampling = lattice_sampling();
  sampling.slab_factor = 2.0;
  sampling.per_slice = std::max(name == "se" ? 32 : 16, crusher_resolving_per_slice(built.sequence, built.encoding));
  sampling.per_voxel_inplane = name == "se" ? 3 : 2;
  return compare_built(phantom_with(kSteelSphere, name == "bssfp" ? kBssfpWater : R"({"base": "water", "t1_ms": 2000})"), name,
                       params, sampling);
}
TEST(FastModelVsExact, SincSliceProfileGreAxial) { expect_agreement(compare_default_pulses("gre", mri::Plane::kAxial), 0.05); }
TEST(FastModelVsExact, SincSliceProfileGreCoronal) {
  expect_agreement(compare_default_pulses("gre", mri::Plane::kCoronal), 0.05);
}
TEST(FastModelVsExact, SincSliceProfileBssfpAxial) {
  MRNAV_SKIP_UNDER_ASAN("400 exact bSSFP TRs with shaped pulses run minutes under ASan; the GRE comparisons cover the code");
  expect_agreement(compare_default_pulses("bssfp", mri::Plane::kAxial), 0.05);
}
TEST(FastModelVsExact, SincSliceProfileBssfpCoronal) {
  MRNAV_SKIP_UNDER_ASAN("400 exact bSSFP TRs with shaped pulses run minutes under ASan; the GRE comparisons cover the code");
  expect_agreement(compare_default_pulses("bssfp", mri::Plane::kCoronal), 0.05);
}
TEST(FastModelVsExact, SincSliceProfileSeAxial) {
  MRNAV_SKIP_UNDER_ASAN("the exact SE scan with shaped pulses runs minutes under ASan; the GRE comparisons cover the code");
  expect_agreement(compare_default_pulses("se", mri::Plane::kAxial), 0.05);
}
TEST(FastModelVsExact, SincSliceProfileSeCoronal) {
  MRNAV_SKIP_UNDER_ASAN("the exact SE scan with shaped pulses runs minutes under ASan; the GRE comparisons cover the code");
  expect_agreement(compare_default_pulses("se", mri::Plane::kCoronal), 0.05);
}
TEST(FastModelVsExact, SteelCubeGreAxial) { expect_agreement(compare(phantom_with(kCube), "gre", mri::Plane::kAxial), 0.05); }
TEST(FastModelVsExact, SteelSphereBssfpAxial) {
  expect_agreement(compare(phantom_with(kSteelSphere, kBssfpWater), "bssfp", mri::Plane::kAxial), 0.05);
}
TEST(FastModelVsExact, SteelSphereBssfpCoronal) {
  expect_agreement(compare(phantom_with(kSteelSphere, kBssfpWater), "bssfp", mri::Plane::kCoronal), 0.05);
}
TEST(FastModelVsExact, CapsuleBssfpCoronal) {
  expect_agreement(compare(phantom_with(kCapsule, kBssfpWater), "bssfp", mri::Plane::kCoronal), 0.05);
}
TEST(FastModelVsExact, SteelSphereSsfseAxial) {
  MRNAV_SKIP_UNDER_ASAN("the exact SSFSE and the fast model's per-spin phase graphs run minutes under ASan; the bSSFP "
                        "comparisons and tests/sim/echo_signal_test.cpp cover the code");
  expect_agreement(compare(phantom_with(kSteelSphere), "ssfse", mri::Plane::kAxial), 0.05);
}
TEST(FastModelVsExact, CapsuleSsfseCoronal) {
  MRNAV_SKIP_UNDER_ASAN("the exact SSFSE and the fast model's per-spin phase graphs run minutes under ASan; the bSSFP "
                        "comparisons and tests/sim/echo_signal_test.cpp cover the code");
  expect_agreement(compare(phantom_with(kCapsule), "ssfse", mri::Plane::kCoronal), 0.05);
}

TEST(FastScanner, TissueCacheAndObjectRegionMatchTheFullRecomputation) {
  // A moving steel sphere: the cached tissue image plus the re-simulated region against every spin
  // recomputed in the full field (magnitude, what the navigation sees). The spins left out have |dB| below
  // 0.05 of a pixel bandwidth and of 1/TE: each is misplaced by < 0.05 px and its phase is off by
  // < 2 pi 0.05 = 0.31 rad, smoothly over many voxels far from the object, so the magnitude hardly
  // changes: measured <= 2e-3 (3D; 0 in 2D where the region is the whole slice), bound 1 %.
  for (int dims : {2, 3}) {
    const mri::BuiltSequence built = mri::build_gre(small_gre_params(dims, mri::Plane::kAxial));
    const SpinSampling sampling = lattice_sampling();
    const Scene scene = phantom_with(kSteelSphere);
    FastScanner scanner(scene, fast_sequence("gre", built), sampling);
    const Eigen::Vector3d start = scene.objects[0].shape.center_m;
    for (int frame = 0; frame < 3; ++frame) {
      scanner.set_object_center(0, start + Eigen::Vector3d(0.004 * frame, -0.003 * frame, 0.0002 * frame));
      const mri::Image cached = scanner.image();
      const std::size_t region = scanner.last_frame().region_spins;
      const mri::Image full = scanner.full_image();
      const double err = mri::magnitude_nrmse(cached, full);
      std::printf("%dD frame %d: region %zu of %zu spins (%zu removed), NRMSE vs full %.2e, tissue vs full %.3f\n",
                  dims, frame, region, scanner.spin_count(), scanner.last_frame().removed_spins, err,
                  mri::magnitude_nrmse(scanner.tissue_image(), full));
      EXPECT_LT(err, 0.01);
      EXPECT_GT(region, 0u);  // (a 1.7 T sphere reaches the cut-off 5 Hz some 5 cm away: most of this small FOV)
      EXPECT_GT(mri::magnitude_nrmse(scanner.tissue_image(), full), 10 * err);  // the object does matter
    }
  }
}

TEST(FastScanner, ProjectionsMatchTheImageAlongReadAndShiftAlongTheirOwnReadout) {
  // 2D and 3D GRE of the phantom with the steel sphere. Along read, the projection readout is the
  // k-space line through the centre: it equals the image summed over the other axes (to the gridding
  // accuracy and float rounding, bound 1e-3). Along phase (and partition) the projection's own readout
  // moves the sphere's dipole lobes along that axis, so it differs from the image's sum, measurably.
  // The same holds for bSSFP and SSFSE (whose k-space centre line is the train's centre echo, the echo
  // its projection carries).
  for (const std::string name : {"gre", "bssfp", "ssfse"})
  for (int dims : {2, 3}) {
    if (name == "ssfse" && dims == 3) continue;  // 2D only
    mri::SequenceParams params = small_gre_params(dims, mri::Plane::kCoronal);
    if (name != "gre") params.te_s = params.tr_s = params.flip_rad = 0.0;  // their minimum timing, default flip
    const mri::BuiltSequence built = mri::build_sequence(name, params);
    const SpinSampling sampling = lattice_sampling();
    for (bool object : {true, false}) {
      Scene scene = phantom_with(kSteelSphere);
      if (!object) scene.objects.clear();
      FastScanner scanner(scene, fast_sequence(name, built), sampling);
      const mri::Image img = scanner.full_image();
      const auto& d = img.complex.geometry().dims;
      for (int axis = 0; axis < dims; ++axis) {
        const std::vector<std::complex<double>> proj = scanner.projection(axis);
        ASSERT_EQ(proj.size(), d[axis]);
        double err = 0, ref = 0;
        for (std::size_t q = 0; q < d[axis]; ++q) {
          std::complex<double> sum = 0.0;
          for (std::size_t c = 0; c < d[2]; ++c)
            for (std::size_t b = 0; b < d[1]; ++b)
              for (std::size_t a = 0; a < d[0]; ++a) {
                const std::size_t idx[3] = {a, b, c};
                if (idx[axis] == q) sum += std::complex<double>(img.complex(a, b, c));
              }
          err += std::norm(proj[q] - sum);
          ref += std::norm(sum);
        }
        const double nrmse = std::sqrt(err / ref);
        std::printf("%s %dD %s projection along axis %d vs image sum: NRMSE %.2e\n", name.c_str(), dims,
                    object ? "sphere" : "tissue", axis, nrmse);
        if (axis != 0 && name == "ssfse") {
          // Along phase the SSFSE image carries the train's T2 decay from line to line (its blur along
          // phase encoding); a projection readout along that axis is one echo and has none.
          EXPECT_GT(nrmse, 1e-2);
        } else if (axis == 0 || !object) {
          // Without the object only the T2' spread (a few Hz: < 0.02 px) is shifted along that axis.
          EXPECT_LT(nrmse, axis == 0 ? 1e-3 : 1e-2);
        } else {
          EXPECT_GT(nrmse, 1e-2);  // the projection's own readout shift of the dipole lobes along this axis
        }
    }
    }
  }
}

TEST(FastScanner, SphereMovingDuringTheScanMatchesTheExactEngineLineByLine) {
  MRNAV_SKIP_UNDER_ASAN("eight exact scans run 15 s; the static FastModelVsExact GRE tests cover the code");
  // A steel sphere moving at 10 mm/s along read during a 2D axial GRE (48 lines, TR 30 ms: 14 mm over the
  // scan, linear order): the artifact smears along read as its position changes from line to line. Both
  // sides hold the position piecewise constant over 8 windows of 6 lines: the exact engine scans the
  // scene once per window position and each readout is taken from its window's scan, the fast model
  // does the same with its k-space. Bounds as for the static GRE (5 %); and the motion matters: the static
  // image differs from the moving one by far more.
  const std::string name = "gre";
  const mri::BuiltSequence built = mri::build_sequence(name, small_params(name, mri::Plane::kAxial));
  const SpinSampling sampling = lattice_sampling();
  const Scene scene = phantom_with(kSteelSphere);
  const Eigen::Vector3d start = scene.objects[0].shape.center_m + Eigen::Vector3d(-0.007, 0, 0);
  const Eigen::Vector3d velocity(0.010, 0.0, 0.0);
  const FastSequence fs = fast_sequence(name, built);
  const double t0 = *std::min_element(fs.line_time_s.begin(), fs.line_time_s.end());
  auto at = [&](double t) { return start + velocity * (t - t0); };
  const std::size_t segments = 8;
  FastScanner scanner(scene, fs, sampling);
  const mri::Image moving = scanner.image_during([&](double t) { return std::vector<Eigen::Vector3d>{at(t)}; }, segments);
  // The exact engine, window by window.
  const double t1 = *std::max_element(fs.line_time_s.begin(), fs.line_time_s.end());
  const double window = (t1 - t0) / segments;
  CompileOptions compile;
  compile.ideal_spoiling = true;
  mri::RawData raw;
  for (std::size_t seg = 0; seg < segments; ++seg) {
    Scene moved = scene;
    const Eigen::Vector3d c = at(t0 + (seg + 0.5) * window);
    moved.objects[0].shape.center_m = c;
    const mri::RawData r = run_scan(moved, built.sequence, built.encoding, sampling, {}, compile).raw;
    if (raw.readouts.empty()) raw = r;
    for (std::size_t i = 0; i < r.readouts.size(); ++i) {
      const mri::Readout& ro = r.readouts[i];
      const double t = ro.time_s[ro.time_s.size() / 2];
      const std::size_t s = std::min(segments - 1, static_cast<std::size_t>((t - t0 + 1e-6) / window));
      if (s == seg) raw.readouts[i] = ro;
    }
  }
  const Volume<float> exact =
      mri::reconstruct_cartesian(raw, mri::kspace_trajectory(built.sequence), built.encoding).magnitude();
  scanner.set_object_center(0, at(0.5 * (t0 + t1)));
  const Volume<float> fast = moving.magnitude(), still = scanner.image().magnitude();
  double e = 0, r = 0, m = 0;
  const auto& g = exact.geometry();
  for (std::size_t j = 0; j < 48; ++j)
    for (std::size_t i = 0; i < 48; ++i) {
      if (!in_phantom(g.index_to_patient(Eigen::Vector3d(i, j, 0)))) continue;
      e += std::pow(exact(i, j, 0) - fast(i, j, 0), 2);
      m += std::pow(still(i, j, 0) - fast(i, j, 0), 2);
      r += std::pow(exact(i, j, 0), 2);
    }
  std::printf("moving sphere: NRMSE fast vs exact %.4f; static (mid-scan position) vs moving %.4f\n",
              std::sqrt(e / r), std::sqrt(m / r));
  EXPECT_LT(std::sqrt(e / r), 0.05);
  EXPECT_GT(std::sqrt(m / r), 3.0 * std::sqrt(e / r));
}

TEST(ImageNoise, MagnitudeIsRicianAtTheGivenSnr) {
  // A 64 x 64 image, half without signal (Rayleigh: mean sigma sqrt(pi/2), sd sigma sqrt(2 - pi/2)), half
  // at level L with SNR 20 (Rician, nearly Gaussian: mean ~ L + sigma^2 / 2L, sd ~ sigma).
  mri::Encoding enc;
  enc.matrix = {64, 64, 1};
  BandLimitedGrid grid(enc);
  mri::Image img = grid.image(grid.take_kspace());
  const double level = 0.05, sigma = noise_sigma(level, 20.0);
  for (std::size_t j = 32; j < 64; ++j)
    for (std::size_t i = 0; i < 64; ++i) img.complex(i, j, 0) = std::complex<float>(0.0f, float(level));
  add_complex_noise(img, sigma, 7);
  double s[2] = {0, 0}, q[2] = {0, 0};
  for (std::size_t j = 0; j < 64; ++j)
    for (std::size_t i = 0; i < 64; ++i) {
      const double m = std::abs(img.complex(i, j, 0));
      s[j >= 32] += m;
      q[j >= 32] += m * m;
    }
  const double n = 2048, mean0 = s[0] / n, sd0 = std::sqrt(q[0] / n - mean0 * mean0);
  const double mean1 = s[1] / n, sd1 = std::sqrt(q[1] / n - mean1 * mean1);
  // 2048 samples: standard errors ~1.2 % (mean, Rayleigh) and ~1.6 % (sd); bounds 5 %.
  EXPECT_NEAR(mean0, sigma * std::sqrt(kPi / 2.0), 0.05 * sigma * std::sqrt(kPi / 2.0));
  EXPECT_NEAR(sd0, sigma * std::sqrt(2.0 - kPi / 2.0), 0.05 * sigma * std::sqrt(2.0 - kPi / 2.0));
  EXPECT_NEAR(mean1, level + sigma * sigma / (2 * level), 0.1 * sigma);
  EXPECT_NEAR(sd1, sigma, 0.05 * sigma);
}

TEST(FastModel, UnsupportedSequencesAreNamedWithTheReason) {
  EXPECT_TRUE(fast_model_unsupported_reason("gre").empty());
  EXPECT_TRUE(fast_model_unsupported_reason("se").empty());
  EXPECT_TRUE(fast_model_unsupported_reason("ssfse").empty());
  EXPECT_TRUE(fast_model_unsupported_reason("bssfp").empty());
  for (const char* name : {"file.seq", "spiral"}) {
    const std::string why = fast_model_unsupported_reason(name);
    EXPECT_FALSE(why.empty()) << name;
  }
  mri::SequenceParams p = small_params("se", mri::Plane::kAxial);
  const mri::BuiltSequence built = mri::build_spin_echo(p);
  try {
    fast_sequence("scan.seq", built);
    ADD_FAILURE() << "a Pulseq file accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find("Pulseq"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("exact"), std::string::npos);
  }
}

}  // namespace
}  // namespace mrnav::sim
