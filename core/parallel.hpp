#pragma once
// The project's one parallel loop (STYLE.md: one of each utility). Work is
// split over plain std::threads, the caller's among them; the first
// exception stops the other workers taking work and is rethrown once all
// have joined. Results written per index (or per range) do not depend on
// the thread count.

#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace mrnav {

// The threads to use: `requested` (0: the hardware's, at least 1), no more than `work` (at least 1).
unsigned worker_threads(unsigned requested, std::size_t work);

// The first exception of the workers, rethrown after they joined.
class FirstFailure {
 public:
  template <typename Fn>
  bool run(Fn&& fn) {  // false once any worker failed
    if (failed_.load()) return false;
    try {
      fn();
      return true;
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!failure_) failure_ = std::current_exception();
      failed_ = true;
      return false;
    }
  }
  void rethrow() const {
    if (failure_) std::rethrow_exception(failure_);
  }

 private:
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  std::exception_ptr failure_;
};

// Runs `worker(t)` for t in [0, threads): t = 0 on the calling thread.
void run_workers(unsigned threads, const std::function<void(unsigned)>& worker);

// body(i) for every i in [0, n) on `threads` threads, indices handed out one at a time (uneven work
// balances itself).
template <typename Body>
void parallel_for(std::size_t n, unsigned threads, Body&& body) {
  std::atomic<std::size_t> next{0};
  FirstFailure failure;
  run_workers(threads, [&](unsigned) {
    for (std::size_t i = next++; i < n; i = next++)
      if (!failure.run([&] { body(i); })) break;
  });
  failure.rethrow();
}

// work(begin, end) once per thread on contiguous ranges of [0, n) (thread t: [t c, (t + 1) c), c = ceil(n /
// threads)): for loops too cheap per index to hand out one by one.
void parallel_ranges(std::size_t n, unsigned threads, const std::function<void(std::size_t, std::size_t)>& work);

}  // namespace mrnav
