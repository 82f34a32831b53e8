#include "core/fft.hpp"

#include <fftw3.h>

#include <algorithm>
#include <mutex>
#include <thread>

#include "core/error.hpp"

namespace mrnav::fft {
namespace {

std::mutex& planner_mutex() {  // FFTW's planner is not thread-safe; execution is.
  static std::mutex m;
  return m;
}

// Threads for a transform of n points: a second core pays from ~32k points on (the fast model's
// oversampled grids and volumes); smaller ones stay on the caller's thread. Call under the mutex.
int plan_threads(std::size_t n) {
  static const bool ready = fftw_init_threads() != 0;
  const int cores = static_cast<int>(std::min(4u, std::max(1u, std::thread::hardware_concurrency())));
  return ready && n >= 32768 ? cores : 1;
}

void circular_shift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims, bool forward) {
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  std::vector<std::complex<double>> out(data.size());
  const std::size_t sx = forward ? nx / 2 : (nx + 1) / 2;
  const std::size_t sy = forward ? ny / 2 : (ny + 1) / 2;
  const std::size_t sz = forward ? nz / 2 : (nz + 1) / 2;
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i)
        out[(i + sx) % nx + nx * (((j + sy) % ny) + ny * ((k + sz) % nz))] = data[i + nx * (j + ny * k)];
  data.swap(out);
}

}  // namespace

void transform(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims, Direction direction) {
  if (data.size() != dims[0] * dims[1] * dims[2] || data.empty())
    throw Error(ErrorCode::kInternal, "fft::transform: data size does not match the dimensions");
  auto* p = reinterpret_cast<fftw_complex*>(data.data());
  const int sign = direction == Direction::kForward ? FFTW_FORWARD : FFTW_BACKWARD;
  fftw_plan plan;
  {
    std::lock_guard lock(planner_mutex());
    fftw_plan_with_nthreads(plan_threads(data.size()));
    // FFTW's dims are row-major (slowest first): z, y, x for our x-fastest layout.
    plan = fftw_plan_dft_3d(static_cast<int>(dims[2]), static_cast<int>(dims[1]), static_cast<int>(dims[0]), p, p, sign,
                            FFTW_ESTIMATE);
  }
  fftw_execute(plan);
  std::lock_guard lock(planner_mutex());
  fftw_destroy_plan(plan);
}

void shift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims) {
  circular_shift(data, dims, true);
}
void unshift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims) {
  circular_shift(data, dims, false);
}

}  // namespace mrnav::fft
