// core/fft.hpp's transform (run in a copy with rows and planes one element
// longer) beside FFTW planned the plain way on the contiguous array (estimate,
// as the project did before), and on an array kept with padded pitches: the sizes the fast model transforms every frame
// (2x oversampled grids of 256x256 and 128x128x32, their reconstructions) and
// the training volumes. Prints the median of several runs and the ratio.
// Usage: fft_bench [repetitions (default 20)]

#include <fftw3.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <vector>

#include "core/fft.hpp"

using namespace mrnav;

namespace {

double median_ms(int reps, const std::function<void()>& f) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// The peer: one estimated plan on the contiguous array per call, as fft::transform did before.
void plain_fftw(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& n) {
  auto* p = reinterpret_cast<fftw_complex*>(data.data());
  fftw_plan_with_nthreads(data.size() >= 32768 ? 2 : 1);
  fftw_plan plan = fftw_plan_dft_3d(static_cast<int>(n[2]), static_cast<int>(n[1]), static_cast<int>(n[0]), p, p,
                                    FFTW_FORWARD, FFTW_ESTIMATE);
  fftw_execute(plan);
  fftw_destroy_plan(plan);
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::max(3, std::atoi(argv[1])) : 20;
  fftw_init_threads();
  for (const std::array<std::size_t, 3> n : {std::array<std::size_t, 3>{512, 512, 1}, {256, 256, 1}, {256, 256, 64},
                                             {128, 128, 32}, {64, 64, 20}}) {
    std::vector<std::complex<double>> data(n[0] * n[1] * n[2], std::complex<double>(1.0, 0.5));
    const int r = n[2] > 32 ? std::max(3, reps / 4) : reps;
    const double ours = median_ms(r, [&] { fft::transform(data, n, fft::Direction::kForward); });
    const double peer = median_ms(r, [&] { plain_fftw(data, n); });
    // Kept padded by its owner (sim/band_limited_grid.cpp): no copies.
    const std::size_t px = fft::padded_pitch(n[0]), py = n[2] > 1 ? fft::padded_pitch(n[1]) : n[1];
    std::vector<std::complex<double>> padded(px * py * n[2], std::complex<double>(1.0, 0.5));
    const double pitched = median_ms(r, [&] { fft::transform_pitched(padded.data(), n, px, py, fft::Direction::kForward); });
    std::printf("%zux%zux%zu: mrnav fft %.2f ms (padded array, no copies: %.2f ms), plain FFTW estimate %.2f ms, ratio "
                "%.2f (%.2f)\n", n[0], n[1], n[2], ours, pitched, peer, ours / peer, pitched / peer);
  }
  return 0;
}
