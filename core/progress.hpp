#pragma once
// Progress of long work on stderr, shown only when stderr is a terminal, so
// logs and CI output stay clean, and only for work that lasts over half a
// second. Safe to advance from several threads.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <string>

namespace mrnav {

class Progress {
 public:
  Progress(std::string label, std::size_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Process-wide: no progress from here on, wherever it would show (`mrnav -q`, any command).
  static void silence();
  static bool silenced();

  void advance(std::size_t n = 1);
  std::size_t done() const { return done_.load(); }

 private:
  void draw(std::size_t done);

  std::string label_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
  std::atomic<long long> last_draw_ns_;
  bool enabled_;
  std::atomic<bool> drawn_{false};
};

}  // namespace mrnav
