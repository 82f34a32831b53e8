#include "core/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace mrnav {

namespace {

std::atomic<bool> silenced_{false};

long long now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

void Progress::silence() { silenced_ = true; }
bool Progress::silenced() { return silenced_; }

// The first line after 0.5 s: work that ends sooner shows nothing.
Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)), total_(total), last_draw_ns_(now_ns() + 400'000'000), enabled_(isatty(STDERR_FILENO) == 1 && !silenced_) {}

Progress::~Progress() {
  if (!drawn_) return;
  draw(done_.load());  // the final count
  std::fprintf(stderr, "\n");
}

void Progress::advance(std::size_t n) {
  const std::size_t now_done = done_.fetch_add(n) + n;
  if (!enabled_) return;
  // Redraw at most every 100 ms so progress costs nothing.
  const long long now = now_ns();
  long long last = last_draw_ns_.load();
  if (now - last < 100'000'000) return;
  if (!last_draw_ns_.compare_exchange_strong(last, now)) return;
  drawn_ = true;
  draw(now_done);
}

void Progress::draw(std::size_t now_done) {
  std::fprintf(stderr, "\r%s: %zu/%zu", label_.c_str(), now_done, total_);
  std::fflush(stderr);
}

}  // namespace mrnav
