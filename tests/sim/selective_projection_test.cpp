// Off-resonance-selective projections (sim/selective_projection.hpp) and the
// position fit along them (sim/projection_fit.hpp): the lobes sit at the object
// plus the band's misregistration, silent tissue without an object, and the
// fit of the uniform-medium prediction to projections of a water phantom in
// air (its own susceptibility field, walls, a water surface, receiver noise).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "mri/sequence.hpp"
#include "sim/bloch_engine.hpp"
#include "sim/projection_fit.hpp"
#include "sim/rf_table.hpp"
#include "sim/sequence_program.hpp"
#include "sim/selective_projection.hpp"

namespace mrnav::sim {
namespace {

Scene phantom_with(const std::string& object_json, bool body_field, double box_top_mm = 50.0) {
  // A 100 mm water box in air whose top face (+y) may be brought near the object: a water surface.
  const double h = 50.0 + box_top_mm;
  const std::string text = std::string(R"({"b0_T": 3.0, "susceptibility_field": )") + (body_field ? "true" : "false") +
                           R"(, "field_grid_mm": 2.0, "bodies": [{"shape": "box", "size_mm": [100, )" + std::to_string(h) +
                           R"(, 100], "center_mm": [0, )" + std::to_string(0.5 * (box_top_mm - 50.0)) +
                           R"(, 0], "material": "water"}], "objects": [)" + object_json + "]}";
  return read_scene(json::Json::parse(text), "test");
}

const std::vector<Eigen::Vector3d> kAxes = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()};  // across and along B0

const char* kSteelSphere = R"({"shape": "sphere", "radius_mm": 0.35, "center_mm": [0, 0, 0], "material": "chrome_steel"})";

ProjectionAcquisition along(const Eigen::Vector3d& axis) {
  ProjectionAcquisition a;
  a.axis = axis;
  a.samples = 64;
  a.fov_m = 0.128;  // 2 mm samples
  a.bandwidth_Hz_per_px = 260.0;  // a lobe spans several samples (at 1000 Hz/px the phantom's bias of
                                  // 0.04 sample is 7 sigma of a noisy fit here: a bench figure, not this test's)
  return a;
}

// The projection's acquisition as a sequence for the exact Bloch engine: per TR the selective sinc, a
// readout prephaser and the readout along `axis` (N samples centred on k = 0 at sample N/2), ideal
// spoiling before each excitation; `dummies` TRs without ADC first. Returns the sequence and sets
// `acq.te_s` to its echo time (the pulse centre to sample N/2).
mri::Sequence projection_sequence(ProjectionAcquisition& acq, std::size_t dummies) {
  const std::size_t n = acq.samples;
  const double g = acq.bandwidth_Hz_per_px * static_cast<double>(n) / acq.fov_m;  // Hz/m
  const double dwell = 1.0 / (acq.bandwidth_Hz_per_px * static_cast<double>(n));
  const double ramp = 2e-4;
  mri::Gradient ro;
  ro.amplitude_Hz_per_m = g;
  ro.rise_s = ro.fall_s = ramp;
  ro.flat_s = dwell * static_cast<double>(n);
  // k at sample i = prephaser + ramp area + g (i + 0.5) dwell = (i - N/2) g dwell.
  const double pre_area = -0.5 * g * ramp - g * dwell * (static_cast<double>(n / 2) + 0.5);
  mri::Gradient pre;
  pre.rise_s = pre.fall_s = ramp;
  pre.flat_s = 4e-4;
  pre.amplitude_Hz_per_m = pre_area / (pre.flat_s + ramp);
  auto on_axis = [&](mri::Block& b, const mri::Gradient& gr) {
    for (int a = 0; a < 3; ++a)
      if (std::abs(acq.axis[a]) > 0.5) {
        b.gradient(a) = gr;
        b.gradient(a)->amplitude_Hz_per_m *= acq.axis[a];
      }
  };
  mri::Block excite;
  excite.rf = selective_excitation(acq);
  excite.duration_s = acq.pulse_s;
  mri::Block prephase;
  on_axis(prephase, pre);
  prephase.duration_s = pre.flat_s + 2 * ramp;
  mri::Block readout;
  on_axis(readout, ro);
  readout.duration_s = ro.flat_s + 2 * ramp;
  mri::Adc adc;
  adc.num_samples = n;
  adc.dwell_s = dwell;
  adc.delay_s = ramp;
  acq.te_s = 0.5 * acq.pulse_s + prephase.duration_s + ramp + (static_cast<double>(n / 2) + 0.5) * dwell;
  mri::Block rest;
  rest.duration_s = acq.tr_s - acq.pulse_s - prephase.duration_s - readout.duration_s;
  mri::Sequence seq;
  for (std::size_t tr = 0; tr <= dummies; ++tr) {
    seq.blocks.push_back(excite);
    seq.blocks.push_back(prephase);
    seq.blocks.push_back(readout);
    if (tr == dummies) seq.blocks.back().adc = adc;
    seq.blocks.push_back(rest);
  }
  return seq;
}

// The steel sphere off the lattice's grid in the water box, without the box's own field.
SelectiveProjector steel_sphere_projector(const ProjectionAcquisition& acq) {
  SelectiveProjector projector(phantom_with(kSteelSphere, false), acq);
  projector.set_object_center(0, Eigen::Vector3d(0.0031, -0.0017, 0.0024));
  return projector;
}

// The sequence played by the exact engine on the projector's spins, ideally spoiled.
mri::RawData exact_engine(const mri::Sequence& seq, const SelectiveProjector& projector) {
  CompileOptions compile;
  compile.ideal_spoiling = true;
  return simulate(compile_program(seq, compile), projector.spins());
}

// Against the exact Bloch engine on the same spins (SelectiveProjector::spins()): the engine plays the
// sinc sample by sample, precesses every spin through the prephaser and the readout (its
// misregistration comes from that) and relaxes it throughout, from equilibrium through 1500 dummy TRs
// of 10 ms: the band's edges, flipped little, approach their steady state at about 1/T1 (60 TRs left
// 30 % NRMSE; 15 s = 7.5 T1 leaves 5e-4). The model's differences: its tabulated pulse (steps of
// 1 / (10 T)), no relaxation during the pulse and the readout. Measured 1.5 % NRMSE over the complex
// samples along either axis (1.4-1.7 % at TR 10 s from equilibrium); bound 5 %.
TEST(SelectiveProjection, AgreesWithTheExactBlochEngine) {
  for (const Eigen::Vector3d& axis : kAxes) {
    ProjectionAcquisition acq = along(axis);
    const mri::Sequence seq = projection_sequence(acq, 1500);
    SelectiveProjector projector = steel_sphere_projector(acq);
    const mri::RawData raw = exact_engine(seq, projector);
    ASSERT_EQ(raw.readouts.size(), 1u);
    const std::vector<std::complex<double>> exact = raw.readouts[0].samples, model = projector.kspace();
    ASSERT_EQ(exact.size(), model.size());
    double se = 0.0, sr = 0.0;
    for (std::size_t i = 0; i < model.size(); ++i) {
      se += std::norm(model[i] - exact[i]);
      sr += std::norm(exact[i]);
    }
    std::printf("axis %s: %zu spins, NRMSE model vs exact engine %.4f\n", axis.x() > 0 ? "x" : "z", projector.spins().size(),
                std::sqrt(se / sr));
    EXPECT_GT(sr, 0.0);
    EXPECT_LT(std::sqrt(se / sr), 0.05);
  }
}

// The tissue's own history (SelectiveProjector::acquire) against the exact engine from equilibrium:
// four projections, ADC in each, the third after a 0.5 s pause (T1 recovery of the saturated spins).
// The first sees relaxed water (Mz = 1), the next the pulses' saturation. Differences as above (the
// tabulated pulse, no relaxation during pulse and readout); measured 1.3-1.7 % NRMSE per projection; bound 5 %.
// Then the steady state is the transient's fixed point: 1500 projections at TR converge to kspace().
TEST(SelectiveProjection, TissueHistoryAgreesWithTheExactBlochEngine) {
  const double pause_s = 0.5;
  for (const Eigen::Vector3d& axis : kAxes) {
    ProjectionAcquisition acq = along(axis);
    const mri::Sequence one = projection_sequence(acq, 0);  // excite, prephase, readout + ADC, rest
    mri::Sequence seq;
    std::vector<double> excited_s;
    double t = 0.0;
    for (int k = 0; k < 4; ++k) {
      for (const mri::Block& b : one.blocks) seq.blocks.push_back(b);
      if (k == 1) seq.blocks.back().duration_s += pause_s;
      excited_s.push_back(t + 0.5 * acq.pulse_s);
      t += acq.tr_s + (k == 1 ? pause_s : 0.0);
    }
    SelectiveProjector projector = steel_sphere_projector(acq);
    const mri::RawData raw = exact_engine(seq, projector);
    ASSERT_EQ(raw.readouts.size(), 4u);
    double first_peak = 0.0, last_peak = 0.0;
    for (std::size_t k = 0; k < 4; ++k) {
      const std::vector<std::complex<double>> exact = projection_from_kspace(raw.readouts[k].samples);
      const std::vector<std::complex<double>> model = projector.acquire(excited_s[k]);
      double se = 0.0, sr = 0.0, peak = 0.0;
      for (std::size_t i = 0; i < model.size(); ++i) {
        se += std::norm(model[i] - exact[i]);
        sr += std::norm(exact[i]);
        peak = std::max(peak, std::abs(exact[i]));
      }
      std::printf("axis %s, projection %zu: NRMSE %.4f, peak %.4f\n", axis.x() > 0 ? "x" : "z", k, std::sqrt(se / sr), peak);
      EXPECT_LT(std::sqrt(se / sr), 0.05);
      (k == 0 ? first_peak : last_peak) = peak;
    }
    EXPECT_GT(first_peak, 1.2 * last_peak);  // saturation is remembered
    EXPECT_THROW(projector.acquire(0.0), Error);  // before the last
  }
  ProjectionAcquisition acq = along(Eigen::Vector3d::UnitX());
  SelectiveProjector projector(phantom_with(kSteelSphere, false), acq);
  std::vector<std::complex<double>> last;
  for (int k = 0; k < 1500; ++k) last = projector.acquire(k * acq.tr_s);
  const std::vector<std::complex<double>> steady = projector.project();
  double worst = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < steady.size(); ++i) {
    worst = std::max(worst, std::abs(last[i] - steady[i]));
    peak = std::max(peak, std::abs(steady[i]));
  }
  EXPECT_LT(worst, 2e-3 * peak);  // 1500 TRs = 7.5 T1: exp(-7.5) left at the band's edges
}

TEST(SelectiveProjection, WaterAloneIsSilent) {
  // The phantom's own field (its faces in air, shimmed) stays far below the 2-3 kHz band: without an
  // object nothing is excited.
  Scene scene = phantom_with(kSteelSphere, true);
  scene.objects.clear();
  const SelectiveProjector projector(scene, along(Eigen::Vector3d::UnitX()));
  for (const auto& v : projector.project()) EXPECT_EQ(std::abs(v), 0.0);
}

// The fit of the uniform-medium prediction to the phantom's projections at sub-sample positions (and
// off the axis, where the projection cannot tell): the body field and the walls 40+ mm away bias it by
// a few hundredths of a sample; with noise of 1/20 of the peak per real and imaginary part, the error
// stays within the fit's own uncertainty (3 sigma).
TEST(ProjectionFit, FindsSubSamplePositionsInAPhantom) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (const Eigen::Vector3d& axis : kAxes) {
    const Scene scene = phantom_with(kSteelSphere, true);
    const ProjectionAcquisition acq = along(axis);
    SelectiveProjector projector(scene, acq);
    const ProjectionTemplate model(scene.objects[0], scene.bodies[0].material, scene.b0_T, acq);
    double worst_clean = 0.0, worst_sigma = 0.0;
    for (int trial = 0; trial < 6; ++trial) {
      const Eigen::Vector3d at(u(rng), u(rng), u(rng));
      projector.set_object_center(0, at);
      std::vector<std::complex<double>> p = projector.project();
      const ProjectionFix clean = model.fit(p);
      worst_clean = std::max(worst_clean, std::abs(clean.offset_m - at.dot(axis)));
      EXPECT_GT(clean.explained, 0.99);
      double peak = 0.0;
      for (const auto& v : p) peak = std::max(peak, std::abs(v));
      for (auto& v : p) v += std::complex<double>(gauss(rng), gauss(rng)) * (peak / 20.0);
      const ProjectionFix noisy = model.fit(p);
      const double err = std::abs(noisy.offset_m - at.dot(axis));
      worst_sigma = std::max(worst_sigma, err / noisy.uncertainty_m);
      EXPECT_LT(err, 3.0 * noisy.uncertainty_m + 0.05 * acq.sample_spacing_m());
      EXPECT_LT(noisy.uncertainty_m, 0.25 * acq.sample_spacing_m());
    }
    std::printf("axis %s: worst error noise-free %.4f samples; with noise %.2f sigma\n", axis.x() > 0 ? "x" : "z",
                worst_clean / acq.sample_spacing_m(), worst_sigma);
    EXPECT_LT(worst_clean, 0.05 * acq.sample_spacing_m());
  }
}

// A water surface 2 mm above the object cuts its lobes (air carries no signal): the amplitude drops,
// the lobes stay symmetric along axes in the surface's plane, and the fit still finds the object.
TEST(ProjectionFit, ObjectUnderAWaterSurface) {
  const Scene deep = phantom_with(kSteelSphere, false);
  const Scene shallow = phantom_with(kSteelSphere, false, 2.0);  // the box's top 2 mm above y = 0
  for (const Eigen::Vector3d& axis : kAxes) {
    const ProjectionAcquisition acq = along(axis);
    const ProjectionTemplate model(deep.objects[0], deep.bodies[0].material, deep.b0_T, acq);
    SelectiveProjector projector(shallow, acq);
    const Eigen::Vector3d at(0.0013, 0.0, -0.0021);
    projector.set_object_center(0, at);
    const ProjectionFix fix = model.fit(projector.project());
    std::printf("axis %s under the surface: amplitude %.3f, error %.4f samples\n", axis.x() > 0 ? "x" : "z", fix.amplitude,
                (fix.offset_m - at.dot(axis)) / acq.sample_spacing_m());
    EXPECT_LT(fix.amplitude, 0.8);
    EXPECT_GT(fix.amplitude, 0.2);
    EXPECT_LT(std::abs(fix.offset_m - at.dot(axis)), 0.1 * acq.sample_spacing_m());
  }
}

TEST(ProjectionFit, NoiseAloneIsNotExplained) {
  const Scene scene = phantom_with(kSteelSphere, false);
  const ProjectionAcquisition acq = along(Eigen::Vector3d::UnitX());
  const ProjectionTemplate model(scene.objects[0], scene.bodies[0].material, scene.b0_T, acq);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<std::complex<double>> p(acq.samples);
  for (auto& v : p) v = std::complex<double>(gauss(rng), gauss(rng));
  EXPECT_LT(model.fit(p).explained, 0.5);
  EXPECT_THROW(model.fit(std::vector<std::complex<double>>(10)), Error);
}

TEST(SelectiveProjection, RefusesAcquisitionsNamingTheField) {
  auto message = [](const ProjectionAcquisition& a) {
    try {
      validate_projection_acquisition(a);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  ProjectionAcquisition a;
  a.offset_Hz = 400.0;  // inside half the 1 kHz band: the water itself would be excited
  EXPECT_NE(message(a).find("projection.offset_Hz"), std::string::npos);
  a = {};
  a.axis = Eigen::Vector3d(1, 1, 0);
  EXPECT_NE(message(a).find("projection.axis"), std::string::npos);
  a = {};
  a.te_s = 1e-3;
  EXPECT_NE(message(a).find("projection.te_s"), std::string::npos);
  a = {};
  a.samples = 2;
  EXPECT_NE(message(a).find("projection.samples"), std::string::npos);
  EXPECT_EQ(message(ProjectionAcquisition{}), "");
}

}  // namespace
}  // namespace mrnav::sim
