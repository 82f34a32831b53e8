// core/fft.hpp against the DFT written out: every rank, power-of-two and odd
// sizes (the transform runs in a copy with longer rows and planes), both
// directions, and the shifts.

#include "core/fft.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/constants.hpp"
#include "core/error.hpp"

namespace mrnav::fft {
namespace {

std::vector<std::complex<double>> direct_dft(const std::vector<std::complex<double>>& x, const std::array<std::size_t, 3>& n,
                                             double sign) {
  std::vector<std::complex<double>> y(x.size());
  for (std::size_t c = 0; c < n[2]; ++c)
    for (std::size_t b = 0; b < n[1]; ++b)
      for (std::size_t a = 0; a < n[0]; ++a) {
        std::complex<double> sum = 0.0;
        for (std::size_t k = 0; k < n[2]; ++k)
          for (std::size_t j = 0; j < n[1]; ++j)
            for (std::size_t i = 0; i < n[0]; ++i) {
              const double phase = static_cast<double>(a * i) / n[0] + static_cast<double>(b * j) / n[1] +
                                   static_cast<double>(c * k) / n[2];
              sum += x[i + n[0] * (j + n[1] * k)] * std::polar(1.0, sign * 2.0 * kPi * phase);
            }
        y[a + n[0] * (b + n[1] * c)] = sum;
      }
  return y;
}

TEST(Fft, EqualsTheDirectDftInEveryRankAndDirection) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (const std::array<std::size_t, 3> n : {std::array<std::size_t, 3>{16, 1, 1}, {7, 1, 1}, {16, 8, 1}, {5, 3, 1},
                                             {8, 4, 4}, {4, 6, 3}, {1, 8, 1}}) {
    std::vector<std::complex<double>> x(n[0] * n[1] * n[2]);
    for (auto& v : x) v = {g(rng), g(rng)};
    for (const Direction d : {Direction::kForward, Direction::kBackward}) {
      std::vector<std::complex<double>> y = x;
      transform(y, n, d);
      const std::vector<std::complex<double>> ref = direct_dft(x, n, d == Direction::kForward ? -1.0 : 1.0);
      double err = 0.0;
      for (std::size_t i = 0; i < y.size(); ++i) err = std::max(err, std::abs(y[i] - ref[i]));
      // The direct sum of N terms of unit size rounds to ~N * 1e-16; 1e-10 leaves room and catches any index slip.
      EXPECT_LT(err, 1e-10) << n[0] << "x" << n[1] << "x" << n[2];
    }
  }
}

TEST(Fft, ShiftMovesIndexZeroToTheCentreAndUnshiftUndoesIt) {
  const std::array<std::size_t, 3> n{5, 4, 1};
  std::vector<std::complex<double>> x(20);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  std::vector<std::complex<double>> y = x;
  shift(y, n);
  EXPECT_EQ(y[2 + 5 * 2], x[0]);  // (0, 0) -> (N/2, N/2) = (2, 2)
  unshift(y, n);
  EXPECT_EQ(y, x);
}

TEST(Fft, RefusesAMismatchedSize) {
  std::vector<std::complex<double>> x(10);
  EXPECT_THROW(transform(x, {4, 2, 1}, Direction::kForward), Error);
}

}  // namespace
}  // namespace mrnav::fft
