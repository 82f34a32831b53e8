#include "core/fft.hpp"

#include <fftw3.h>

#include <algorithm>
#include <array>
#include <compare>
#include <map>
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

struct PlanKey {
  int rank;
  std::array<int, 5> shape;  // nx, ny, nz, row pitch, plane pitch
  int sign, alignment;
  auto operator<=>(const PlanKey&) const = default;
};
constexpr std::size_t kMaxPlans = 256;

// Under planner_mutex(). Executing a kept plan while another thread makes a new one is safe
// (FFTW: only the planner is not thread-safe); kept plans live until the process exits.
struct PlanCache {
  std::map<PlanKey, fftw_plan> plans;
  PlanCache() = default;
  PlanCache(const PlanCache&) = delete;
  PlanCache& operator=(const PlanCache&) = delete;
  ~PlanCache() {
    for (auto& [key, plan] : plans) fftw_destroy_plan(plan);
  }
};

std::map<PlanKey, fftw_plan>& plan_cache() {
  static PlanCache cache;
  return cache.plans;
}

}  // namespace

std::size_t padded_pitch(std::size_t n) { return n + 1; }

void transform_pitched(std::complex<double>* data, const std::array<std::size_t, 3>& dims, std::size_t row_pitch,
                       std::size_t plane_rows, Direction direction) {
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  if (nx == 0 || ny == 0 || nz == 0 || row_pitch < nx || (nz > 1 && plane_rows < ny))
    throw Error(ErrorCode::kInternal, "fft::transform_pitched: pitches smaller than the dimensions");
  auto* p = reinterpret_cast<fftw_complex*>(data);
  const int sign = direction == Direction::kForward ? FFTW_FORWARD : FFTW_BACKWARD;
  // FFTW's dims are row-major (slowest first): z, y, x for our x-fastest layout.
  const int plane = static_cast<int>(row_pitch * plane_rows);
  const fftw_iodim axes[3] = {{static_cast<int>(nz), plane, plane},
                              {static_cast<int>(ny), static_cast<int>(row_pitch), static_cast<int>(row_pitch)},
                              {static_cast<int>(nx), 1, 1}};
  const int rank = nz > 1 ? 3 : ny > 1 ? 2 : 1;
  // Plans are kept by shape, pitches, direction and the array's alignment (FFTW's condition for
  // executing a plan on another array): making one costs more than running a small transform
  // (the model localiser's 24 x 24 patches, hundreds per frame).
  const PlanKey key{rank, {static_cast<int>(nx), static_cast<int>(ny), static_cast<int>(nz), static_cast<int>(row_pitch), plane},
                    sign, fftw_alignment_of(reinterpret_cast<double*>(p))};
  fftw_plan plan = nullptr;
  bool kept = true;
  {
    std::lock_guard lock(planner_mutex());
    std::map<PlanKey, fftw_plan>& plans = plan_cache();
    if (const auto it = plans.find(key); it != plans.end()) {
      plan = it->second;
    } else {
      fftw_plan_with_nthreads(plan_threads(nx * ny * nz));
      plan = fftw_plan_guru_dft(rank, axes + (3 - rank), 0, nullptr, p, p, sign, FFTW_ESTIMATE);
      if (!plan) throw Error(ErrorCode::kInternal, "fft: FFTW made no plan");
      // Bounded: past kMaxPlans shapes a plan is made for the call and destroyed after it (a kept plan
      // may be running in another thread, so none is ever destroyed).
      kept = plans.size() < kMaxPlans;
      if (kept) plans.emplace(key, plan);
    }
  }
  fftw_execute_dft(plan, p, p);
  if (!kept) {
    std::lock_guard lock(planner_mutex());
    fftw_destroy_plan(plan);
  }
}

void transform(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims, Direction direction) {
  if (data.size() != dims[0] * dims[1] * dims[2] || data.empty())
    throw Error(ErrorCode::kInternal, "fft::transform: data size does not match the dimensions");
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  const std::size_t px = padded_pitch(nx), py = nz > 1 ? padded_pitch(ny) : ny;
  // Up to 8M points the transform runs in a copy with padded pitches (header: 10x at 512 x 512), kept per
  // thread: fresh pages cost ~18 us each on this machine (a new 64 MB buffer ~300 ms). Beyond, and in 1D, in place.
  constexpr std::size_t kLargestCopy = std::size_t{1} << 23;
  if (ny == 1 || px * py * nz > kLargestCopy) {
    transform_pitched(data.data(), dims, nx, ny, direction);
    return;
  }
  thread_local std::vector<std::complex<double>> padded;
  if (padded.size() < px * py * nz) padded.resize(px * py * nz);
  auto row = [&](std::size_t j, std::size_t k) { return padded.data() + px * (j + py * k); };
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j) std::copy_n(data.data() + nx * (j + ny * k), nx, row(j, k));
  transform_pitched(padded.data(), dims, px, py, direction);
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j) std::copy_n(row(j, k), nx, data.data() + nx * (j + ny * k));
}

void shift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims) {
  circular_shift(data, dims, true);
}
void unshift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims) {
  circular_shift(data, dims, false);
}

}  // namespace mrnav::fft
