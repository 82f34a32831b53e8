#include "core/parallel.hpp"

#include <algorithm>

namespace mrnav {

unsigned worker_threads(unsigned requested, std::size_t work) {
  const unsigned n = requested != 0 ? requested : std::max(1u, std::thread::hardware_concurrency());
  return static_cast<unsigned>(std::min<std::size_t>(n, std::max<std::size_t>(work, 1)));
}

void run_workers(unsigned threads, const std::function<void(unsigned)>& worker) {
  std::vector<std::thread> pool;
  pool.reserve(threads > 1 ? threads - 1 : 0);
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& t : pool) t.join();
}

void parallel_ranges(std::size_t n, unsigned threads, const std::function<void(std::size_t, std::size_t)>& work) {
  if (threads <= 1) return work(0, n);
  const std::size_t chunk = (n + threads - 1) / threads;
  FirstFailure failure;
  run_workers(threads, [&](unsigned t) {
    const std::size_t begin = std::min(n, t * chunk), end = std::min(n, (t + 1) * chunk);
    failure.run([&] { work(begin, end); });
  });
  failure.rethrow();
}

}  // namespace mrnav
