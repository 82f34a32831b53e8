// k-space trajectory: the JEMRIS exports (read with the Pulseq reader) reproduce the grid their
// README states, kx_i = (i - (N-1)/2)/FOV and kz = (line - N/2)/FOV, with the spin-echo 180
// recognised by its flip angle; built sequences carry labels that match their ky, and flip angles
// as requested.

#include "mri/kspace_trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "core/constants.hpp"
#include "mri/pulseq_reader.hpp"
#include "mri/sequence_builders.hpp"
#include "tests/testing/test_paths.hpp"

namespace mrnav::mri {
namespace {

TEST(KSpaceTrajectory, JemrisExportsFollowTheirStatedGrid) {
  struct Case {
    const char* name;
    std::size_t n;
    double te_s;
  };
  for (const Case c : {Case{"gre_disc", 48, 8e-3}, Case{"gre_sphere", 48, 8e-3}, Case{"se_sphere", 48, 20e-3},
                       Case{"bssfp_offres", 48, 2.5e-3}, Case{"timing_gre64", 64, 0.0}}) {
    SCOPED_TRACE(c.name);
    MRNAV_REQUIRE_SHARED(file, std::string("jemris/") + c.name + "/sequence.seq");
    const Sequence s = read_pulseq(file);
    std::istringstream fov_text(s.definitions.at("FOV"));
    double fov[3];
    fov_text >> fov[0] >> fov[1] >> fov[2];
    const KSpaceTrajectory t = kspace_trajectory(s);
    ASSERT_EQ(t.samples.size(), c.n * c.n);
    const double dk = 1.0 / fov[0];
    double worst = 0.0;
    for (const KSpaceSample& k : t.samples) {
      const double kx = (static_cast<double>(k.sample) - (static_cast<double>(c.n) - 1) / 2) / fov[0];
      const double kz = (static_cast<double>(k.readout) - static_cast<double>(c.n / 2)) / fov[2];
      worst = std::max({worst, std::abs(k.k_per_m.x() - kx), std::abs(k.k_per_m.z() - kz), std::abs(k.k_per_m.y())});
    }
    // JEMRIS prints gradient amplitudes with 7 significant digits: relative 5e-7 of moments up to
    // ~2 kmax gives < 1e-4 of a k step; 1e-3 of a step leaves margin.
    EXPECT_LT(worst, 1e-3 * dk) << "worst k error " << worst / dk << " steps";
    // TE: the readout centre (between samples N/2 - 1 and N/2 of the centre line) te_s after the RF centre.
    if (c.te_s > 0.0) {
      const std::size_t centre_line = c.n / 2;
      const KSpaceSample& a = t.samples[centre_line * c.n + c.n / 2 - 1];
      const KSpaceSample& b = t.samples[centre_line * c.n + c.n / 2];
      EXPECT_NEAR(0.5 * (a.since_excitation_s + b.since_excitation_s), c.te_s, 1e-9);
    }
  }
}

TEST(KSpaceTrajectory, BuiltSequencesLabelTheirLines) {
  SequenceParams p;
  p.encoding.matrix = {32, 24, 4};
  p.encoding.fov_m = {0.16, 0.12, 0.04};
  p.encoding.plane = Plane::kSagittal;
  const BuiltSequence b = build_gre(p);
  const KSpaceTrajectory t = kspace_trajectory(b.sequence);
  const PlaneAxes axes = plane_axes(p.encoding.plane);
  ASSERT_EQ(t.labels.size(), 24u * 4u);
  for (const KSpaceSample& k : t.samples) {
    const auto& l = t.labels[k.readout];
    EXPECT_NEAR(k.k_per_m.dot(axes.phase), (l.at("LIN") - 12) / 0.12, 1e-6);
    EXPECT_NEAR(k.k_per_m.dot(axes.slice), (l.at("PAR") - 2) / 0.04, 1e-6);
    EXPECT_NEAR(k.k_per_m.dot(axes.read), (static_cast<double>(k.sample) - 16) / 0.16, 1e-6);
  }
}

TEST(KSpaceTrajectory, FlipAnglesAndRoles) {
  for (RfShape shape : {RfShape::kSinc, RfShape::kHard}) {
    SequenceParams p;
    p.rf_shape = shape;
    p.encoding.matrix = {16, 8, 1};
    p.te_s = 0.0;
    const BuiltSequence se = build_spin_echo(p);
    const RfPulse& ex = *se.sequence.blocks[0].rf;
    EXPECT_NEAR(flip_angle_rad(ex), kPi / 2, 1e-9);
    for (const Block& b : se.sequence.blocks)
      if (b.rf && b.rf->use == 'r') {
        EXPECT_NEAR(flip_angle_rad(*b.rf), kPi, 1e-9);
        RfPulse unknown = *b.rf;
        unknown.use = 'u';
        EXPECT_EQ(rf_role(unknown), 'r');
      }
    RfPulse unknown = ex;
    unknown.use = 'u';
    EXPECT_EQ(rf_role(unknown), 'e');  // 90 deg is below 90.01
  }
  // Label increments accumulate.
  Sequence s;
  Block b;
  b.adc = Adc{4, 1e-5, 0.0, 0.0, 0.0};
  b.duration_s = 1e-4;
  b.labels = {{Label::Op::kSet, "LIN", 3}};
  s.blocks.push_back(b);
  b.labels = {{Label::Op::kInc, "LIN", 2}};
  s.blocks.push_back(b);
  s.blocks.push_back(b);
  const KSpaceTrajectory t = kspace_trajectory(s);
  ASSERT_EQ(t.labels.size(), 3u);
  EXPECT_EQ(t.labels[0].at("LIN"), 3);
  EXPECT_EQ(t.labels[1].at("LIN"), 5);
  EXPECT_EQ(t.labels[2].at("LIN"), 7);
}

}  // namespace
}  // namespace mrnav::mri
