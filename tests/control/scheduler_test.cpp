#include "control/scheduler.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "mri/sequence_builders.hpp"

namespace mrnav::control {
namespace {

mri::ImagingRequest small_gre() {
  mri::ImagingRequest r;
  r.sequence = "gre";
  r.params.encoding.plane = mri::Plane::kCoronal;
  r.params.encoding.matrix = {32, 24, 1};
  r.params.encoding.fov_m = {0.3, 0.3, 0.01};
  r.params.encoding.slice_thickness_m = 0.01;
  r.params.tr_s = 0.02;
  r.params.dummy_scans = 2;
  return r;
}

TEST(Scheduler, InterleavedTimingFollowsTheDutyCycleFormula) {
  const double d = 0.4;
  const mri::BuiltSequence built = mri::build_sequence("gre", small_gre().params);
  const Scheduler s(small_gre(), Scheduling::kInterleaved, d, PropulsionLimits{});
  const CycleTiming& t = s.timing();
  EXPECT_EQ(t.repetitions, 24u + 2u);  // lines and dummy scans
  EXPECT_DOUBLE_EQ(t.imaging_tr_s, built.tr_s);
  EXPECT_NEAR(t.lobe_s, built.tr_s * d / (1.0 - d), 1e-15);
  EXPECT_NEAR(t.played_tr_s, built.tr_s / (1.0 - d), 1e-15);
  EXPECT_NEAR(t.frame_s, 26.0 * built.tr_s / (1.0 - d), 1e-12);
  EXPECT_EQ(t.propulsion_block_s, 0.0);
  EXPECT_NEAR(t.imaging_rate_Hz, (1.0 - d) / (26.0 * built.tr_s), 1e-9);
  // The fraction of time spent propelling is d.
  EXPECT_NEAR(26.0 * t.lobe_s / t.cycle_s, d, 1e-12);

  GradientLimiter limiter(PropulsionLimits{});
  const LimitedGradient g = s.shape(limiter, Eigen::Vector3d(0.01, 0.0, 0.0), 5.0);
  EXPECT_EQ(g.count(), 26u);
  EXPECT_NEAR(g.t_start_s(), 5.0 + built.tr_s, 1e-12);  // after the first imaging block
  EXPECT_NEAR(g.t_end_s(), 5.0 + t.frame_s, 1e-12);
  const mri::ImagingRequest r = s.request(g);
  ASSERT_TRUE(r.propulsion_per_tr.has_value());
  EXPECT_NEAR(r.propulsion_per_tr->duration_s(), t.lobe_s, 1e-15);
  EXPECT_FALSE(s.block(g).has_value());
}

TEST(Scheduler, BlockwiseTimingFollowsTheDutyCycleFormula) {
  const double d = 0.25;
  const mri::BuiltSequence built = mri::build_sequence("gre", small_gre().params);
  const Scheduler s(small_gre(), Scheduling::kBlockwise, d, PropulsionLimits{});
  const CycleTiming& t = s.timing();
  EXPECT_NEAR(t.frame_s, 26.0 * built.tr_s, 1e-12);
  EXPECT_NEAR(t.propulsion_block_s, t.frame_s * d / (1.0 - d), 1e-12);
  EXPECT_NEAR(t.cycle_s, t.frame_s / (1.0 - d), 1e-12);
  EXPECT_NEAR(t.imaging_rate_Hz, 1.0 / t.cycle_s, 1e-12);
  GradientLimiter limiter(PropulsionLimits{});
  const LimitedGradient g = s.shape(limiter, Eigen::Vector3d(0.0, 0.0, 0.01), 2.0);
  EXPECT_EQ(g.count(), 1u);
  EXPECT_NEAR(g.t_start_s(), 2.0, 1e-15);
  EXPECT_NEAR(g.lobe_s(), t.propulsion_block_s, 1e-12);
  EXPECT_FALSE(s.request(g).propulsion_per_tr.has_value());
  ASSERT_TRUE(s.block(g).has_value());
  EXPECT_NEAR(s.block(g)->duration_s(), t.propulsion_block_s, 1e-12);
}

TEST(Scheduler, RejectsDutyOutsideTheOpenIntervalAndLobesShorterThanTheirRamps) {
  for (double d : {0.0, 1.0, -0.1, 1.5}) {
    try {
      Scheduler(small_gre(), Scheduling::kInterleaved, d, PropulsionLimits{});
      ADD_FAILURE() << d;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("duty_cycle"), std::string::npos);
    }
  }
  PropulsionLimits slow;
  slow.max_slew_T_per_m_per_s = 1.0;  // 20 ms ramps, longer than a 2 ms lobe
  EXPECT_THROW(Scheduler(small_gre(), Scheduling::kInterleaved, 0.1, slow), Error);
  EXPECT_THROW(parse_scheduling("sometimes"), Error);
  EXPECT_EQ(parse_scheduling("blockwise"), Scheduling::kBlockwise);
}

}  // namespace
}  // namespace mrnav::control
