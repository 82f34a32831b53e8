#include "control/gradient_limiter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/error.hpp"

namespace mrnav::control {
namespace {

// Everything played, on the absolute scanner clock, with the cumulative |G|^2 integral at each
// breakpoint: an account of the duty independent of the limiter's own bookkeeping.
class PlayedRecord {
 public:
  void add(const mri::GradientWaveform& w, double t0_s) {
    for (std::size_t i = 0; i < w.time_s.size(); ++i) {
      const double t = t0_s + w.time_s[i];
      if (!time_.empty()) {
        ASSERT_GE(t, time_.back() - 1e-12);
        const double dt = t - time_.back();
        const Eigen::Vector3d& a = g_.back();
        cumulative_.push_back(cumulative_.back() + dt * (a.dot(a) + a.dot(w.gradient_T_per_m[i]) +
                                                         w.gradient_T_per_m[i].dot(w.gradient_T_per_m[i])) / 3.0);
      } else {
        cumulative_.push_back(0.0);
      }
      time_.push_back(t);
      g_.push_back(w.gradient_T_per_m[i]);
    }
  }
  // Integral of |G|^2 from the first breakpoint to t (between lobes G = 0).
  double cumulative(double t) const {
    if (time_.empty() || t <= time_.front()) return 0.0;
    if (t >= time_.back()) return cumulative_.back();
    const std::size_t i = static_cast<std::size_t>(std::upper_bound(time_.begin(), time_.end(), t) - time_.begin()) - 1;
    const double span = time_[i + 1] - time_[i], s = t - time_[i];
    const Eigen::Vector3d a = g_[i], c = span > 0.0 ? Eigen::Vector3d((g_[i + 1] - a) / span) : Eigen::Vector3d::Zero();
    return cumulative_[i] + a.dot(a) * s + a.dot(c) * s * s + c.dot(c) * s * s * s / 3.0;
  }
  double duty(double t, const PropulsionLimits& l) const {
    return (cumulative(t) - cumulative(t - l.duty_window_s)) / (l.max_amplitude_T_per_m * l.max_amplitude_T_per_m * l.duty_window_s);
  }
  const std::vector<double>& times() const { return time_; }

 private:
  std::vector<double> time_, cumulative_;
  std::vector<Eigen::Vector3d> g_;
};

TEST(GradientLimiter, RandomCommandStreamsNeverExceedAmplitudeSlewOrDuty) {
  PropulsionLimits limits;
  limits.max_amplitude_T_per_m = 20e-3;
  limits.max_slew_T_per_m_per_s = 100.0;
  limits.max_duty_cycle = 0.3;
  limits.duty_window_s = 1.0;  // short, so the budget binds often
  for (unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0), signed_unit(-1.0, 1.0);
    GradientLimiter limiter(limits);
    PlayedRecord played;
    double t = 0.0;
    int duty_scaled = 0;
    for (int n = 0; n < 3000; ++n) {
      const Eigen::Vector3d request = Eigen::Vector3d(signed_unit(rng), signed_unit(rng), signed_unit(rng)) * 40e-3 * unit(rng);
      const double flat = 20e-3 * unit(rng);
      const std::size_t count = 1 + static_cast<std::size_t>(unit(rng) * 16);
      const double period = flat + 2.0 * limits.ramp_s() + 5e-3 * unit(rng);
      const double start = t + (unit(rng) < 0.5 ? 0.0 : 30e-3 * unit(rng));
      const LimitedGradient g = limiter.shape(request, flat, count, period, start);
      const mri::GradientWaveform w = g.waveform();
      // Amplitude and slew: exact by construction (clip, ramps of Gmax / slew); 1e-12 relative for rounding.
      ASSERT_LE(w.peak_T_per_m().norm(), limits.max_amplitude_T_per_m * (1.0 + 1e-12));
      ASSERT_LE(w.max_slew_T_per_m_per_s(), limits.max_slew_T_per_m_per_s * (1.0 + 1e-9));
      ASSERT_LE(g.scale(), 1.0 + 1e-12);
      if (request.norm() <= limits.max_amplitude_T_per_m && g.scale() < 1.0) ++duty_scaled;
      played.add(w, g.t_start_s());
      t = g.t_end_s();
    }
    // Duty over every window ending at a breakpoint or starting at one (where the sliding
    // integral has its extremes), plus random windows.
    double worst = 0.0;
    for (double tb : played.times()) {
      worst = std::max({worst, played.duty(tb, limits), played.duty(tb + limits.duty_window_s, limits)});
    }
    for (int k = 0; k < 20000; ++k) worst = std::max(worst, played.duty(unit(rng) * t, limits));
    EXPECT_LE(worst, limits.max_duty_cycle * (1.0 + 1e-9)) << "seed " << seed;
    // Not a vacuous pass: the budget was reached and did scale commands down.
    EXPECT_GT(worst, 0.9 * limits.max_duty_cycle) << "seed " << seed;
    EXPECT_GT(duty_scaled, 100) << "seed " << seed;
    // The limiter's own account agrees with the independent one (it keeps the last two windows).
    for (double probe : {t - 0.5 * limits.duty_window_s, t - 0.1, t})
      EXPECT_NEAR(limiter.duty_used(probe), played.duty(probe, limits), 1e-9);
  }
}

TEST(GradientLimiter, ClipsToTheAmplitudeKeepingTheDirection) {
  GradientLimiter limiter(PropulsionLimits{});
  const LimitedGradient g = limiter.shape(Eigen::Vector3d(0.03, 0.0, 0.04), 5e-3, 1, 1.0, 0.0);  // 50 mT/m asked
  EXPECT_NEAR(g.amplitude_T_per_m().norm(), 20e-3, 1e-15);
  EXPECT_NEAR(g.amplitude_T_per_m().x() / g.amplitude_T_per_m().z(), 0.75, 1e-12);
  EXPECT_NEAR(g.scale(), 0.4, 1e-12);
  EXPECT_NEAR(g.lobe_s(), 5e-3 + 2.0 * 20e-3 / 100.0, 1e-15);
}

TEST(GradientLimiter, RejectsContradictoryLimitsAndTimingNamingTheField) {
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PropulsionLimits l;
  l.max_duty_cycle = 1.5;
  EXPECT_NE(message([&] { GradientLimiter{l}; }).find("max_duty_cycle"), std::string::npos);
  l = {};
  l.max_slew_T_per_m_per_s = 0.0;
  EXPECT_NE(message([&] { GradientLimiter{l}; }).find("max_slew_T_per_m_per_s"), std::string::npos);
  l = {};
  l.duty_window_s = -1.0;
  EXPECT_NE(message([&] { GradientLimiter{l}; }).find("duty_window_s"), std::string::npos);
  GradientLimiter limiter(PropulsionLimits{});
  EXPECT_NE(message([&] { limiter.shape(Eigen::Vector3d::Zero(), 1e-3, 2, 1e-3, 0.0); }).find("period_s"), std::string::npos);
  EXPECT_NE(message([&] { limiter.shape(Eigen::Vector3d::Zero(), -1e-3, 1, 1.0, 0.0); }).find("lobe_flat_s"), std::string::npos);
  limiter.shape(Eigen::Vector3d::Zero(), 1e-3, 1, 1.0, 1.0);
  EXPECT_NE(message([&] { limiter.shape(Eigen::Vector3d::Zero(), 1e-3, 1, 1.0, 0.5); }).find("t_start_s"), std::string::npos);
}

}  // namespace
}  // namespace mrnav::control
