#pragma once
// Test helper: two sequences hold the same blocks to the precision a Pulseq file prints.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "mri/sequence.hpp"

namespace mrnav::mri {

inline void expect_near_rel(double a, double b, double rel, const char* what) {
  EXPECT_LE(std::abs(a - b), rel * std::max(std::abs(a), std::abs(b)) + 1e-300) << what << ": " << a << " vs " << b;
}

// Tolerances: amplitudes are printed with 12 significant digits (relative 1e-11); times are in us
// rounded to 1e-6 us (1e-12 s); shape samples carry the 1e-7 quantisation of the compression, plus
// 9-digit printing of uncompressed samples (relative 1e-8).
inline void expect_same_sequence(const Sequence& a, const Sequence& b, bool compare_first_last) {
  constexpr double kAmpRel = 1e-11, kTime = 1.01e-12, kShape = 1e-7, kShapeRel = 1e-8;
  ASSERT_EQ(a.blocks.size(), b.blocks.size());
  EXPECT_NEAR(a.duration_s(), b.duration_s(), 1e-9);
  auto same_shape = [&](const std::vector<double>& x, const std::vector<double>& y, const char* what) {
    ASSERT_EQ(x.size(), y.size()) << what;
    for (std::size_t i = 0; i < x.size(); ++i)
      EXPECT_LE(std::abs(x[i] - y[i]), kShape + kShapeRel * std::abs(x[i])) << what << "[" << i << "]";
  };
  for (std::size_t i = 0; i < a.blocks.size(); ++i) {
    SCOPED_TRACE("block " + std::to_string(i + 1));
    const Block &x = a.blocks[i], &y = b.blocks[i];
    EXPECT_NEAR(x.duration_s, y.duration_s, 1e-12);
    ASSERT_EQ(x.rf.has_value(), y.rf.has_value());
    if (x.rf) {
      expect_near_rel(x.rf->amplitude_Hz, y.rf->amplitude_Hz, kAmpRel, "RF amplitude");
      same_shape(x.rf->magnitude, y.rf->magnitude, "RF magnitude");
      same_shape(x.rf->phase_rad, y.rf->phase_rad, "RF phase");
      ASSERT_EQ(x.rf->t_s.size(), y.rf->t_s.size());
      for (std::size_t k = 0; k < x.rf->t_s.size(); ++k) EXPECT_NEAR(x.rf->t_s[k], y.rf->t_s[k], kTime);
      EXPECT_NEAR(x.rf->shape_duration_s, y.rf->shape_duration_s, kTime);
      EXPECT_NEAR(x.rf->delay_s, y.rf->delay_s, kTime);
      EXPECT_EQ(x.rf->time_shaped, y.rf->time_shaped);
      expect_near_rel(x.rf->freq_offset_Hz, y.rf->freq_offset_Hz, kAmpRel, "RF frequency");
      expect_near_rel(x.rf->phase_offset_rad, y.rf->phase_offset_rad, kAmpRel, "RF phase offset");
      if (compare_first_last) {
        EXPECT_NEAR(x.rf->center_s, y.rf->center_s, 1e-6);  // 1.4 derives it from the shape peak
        if (b.version_minor >= 5 && a.version_minor >= 5) {
          EXPECT_EQ(x.rf->use, y.rf->use);
        }
      }
    }
    for (int ax = 0; ax < 3; ++ax) {
      const auto &g = x.gradient(ax), &h = y.gradient(ax);
      ASSERT_EQ(g.has_value(), h.has_value()) << "axis " << ax;
      if (!g) continue;
      ASSERT_EQ(g->kind, h->kind);
      expect_near_rel(g->amplitude_Hz_per_m, h->amplitude_Hz_per_m, kAmpRel, "gradient amplitude");
      EXPECT_NEAR(g->delay_s, h->delay_s, kTime);
      EXPECT_NEAR(g->duration_s(), h->duration_s(), 3 * kTime);
      if (g->kind == Gradient::Kind::kArbitrary) {
        same_shape(g->waveform, h->waveform, "gradient waveform");
        ASSERT_EQ(g->t_s.size(), h->t_s.size());
        for (std::size_t k = 0; k < g->t_s.size(); ++k) EXPECT_NEAR(g->t_s[k], h->t_s[k], kTime);
        if (compare_first_last) {
          EXPECT_NEAR(g->first, h->first, 1e-9) << "first";
          EXPECT_NEAR(g->last, h->last, 1e-9) << "last";
        }
      } else {
        EXPECT_NEAR(g->rise_s, h->rise_s, kTime);
        EXPECT_NEAR(g->flat_s, h->flat_s, kTime);
        EXPECT_NEAR(g->fall_s, h->fall_s, kTime);
      }
    }
    ASSERT_EQ(x.adc.has_value(), y.adc.has_value());
    if (x.adc) {
      EXPECT_EQ(x.adc->num_samples, y.adc->num_samples);
      EXPECT_NEAR(x.adc->dwell_s, y.adc->dwell_s, 1e-15);
      EXPECT_NEAR(x.adc->delay_s, y.adc->delay_s, kTime);
      expect_near_rel(x.adc->phase_offset_rad, y.adc->phase_offset_rad, kAmpRel, "ADC phase");
      expect_near_rel(x.adc->freq_offset_Hz, y.adc->freq_offset_Hz, kAmpRel, "ADC frequency");
    }
    ASSERT_EQ(x.labels.size(), y.labels.size());
    for (std::size_t k = 0; k < x.labels.size(); ++k) {
      EXPECT_EQ(x.labels[k].op, y.labels[k].op);
      EXPECT_EQ(x.labels[k].name, y.labels[k].name);
      EXPECT_EQ(x.labels[k].value, y.labels[k].value);
    }
  }
}

}  // namespace mrnav::mri
