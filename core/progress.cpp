#include "core/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace mrnav {

Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)), total_(total), enabled_(isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() {
  if (enabled_ && last_draw_ns_.load() != 0) std::fprintf(stderr, "\n");
}

void Progress::advance(std::size_t n) {
  const std::size_t now_done = done_.fetch_add(n) + n;
  if (!enabled_) return;
  // Redraw at most every 100 ms (and at the end) so progress costs nothing.
  const long long now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now().time_since_epoch())
                               .count();
  long long last = last_draw_ns_.load();
  if (now_done < total_ && now_ns - last < 100'000'000) return;
  if (!last_draw_ns_.compare_exchange_strong(last, now_ns)) return;
  draw(now_done);
}

void Progress::draw(std::size_t now_done) {
  std::fprintf(stderr, "\r%s: %zu/%zu", label_.c_str(), now_done, total_);
  std::fflush(stderr);
}

}  // namespace mrnav
