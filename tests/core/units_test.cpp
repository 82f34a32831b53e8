#include "core/units.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace mrnav {
namespace {

TEST(Units, BoundaryConversions) {
  EXPECT_DOUBLE_EQ(units::mm_to_m(2.5), 2.5e-3);
  EXPECT_DOUBLE_EQ(units::m_to_mm(units::mm_to_m(123.456)), 123.456);
  EXPECT_DOUBLE_EQ(units::ms_to_s(20.0), 0.02);
  EXPECT_DOUBLE_EQ(units::deg_to_rad(180.0), kPi);
  EXPECT_DOUBLE_EQ(units::rad_to_deg(kPi / 2), 90.0);
  EXPECT_DOUBLE_EQ(units::mT_per_m_to_T_per_m(20.0), 0.02);
  EXPECT_DOUBLE_EQ(units::ppm_to_fraction(-9.05), -9.05e-6);
}

TEST(Constants, GammaBarIsGammaOverTwoPi) {
  // CODATA values given separately must agree to their printed digits (8).
  EXPECT_NEAR(kGammaProton_rad_per_s_T / (2 * kPi), kGammaBarProton_Hz_per_T, 1.0);
}

TEST(Error, ExitStatusIsTwoForBadInput) {
  EXPECT_EQ(exit_status(ErrorCode::kInvalidInput), 2);
  EXPECT_EQ(exit_status(ErrorCode::kNotFound), 2);
  EXPECT_EQ(exit_status(ErrorCode::kDataLoss), 2);
  EXPECT_EQ(exit_status(ErrorCode::kInternal), 1);
  EXPECT_EQ(Error(ErrorCode::kNotFound, "x").code(), ErrorCode::kNotFound);
}

}  // namespace
}  // namespace mrnav
