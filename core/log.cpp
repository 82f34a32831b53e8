#include "core/log.hpp"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace mrnav::log {
namespace {
std::atomic<Level> g_level{Level::kWarning};
std::mutex g_write_mutex;

const char* tag(Level level) {
  switch (level) {
    case Level::kError: return "error";
    case Level::kWarning: return "warning";
    case Level::kInfo: return "info";
    case Level::kDebug: return "debug";
  }
  return "log";
}
}  // namespace

void set_level(Level lvl) { g_level.store(lvl); }
Level level() { return g_level.load(); }

void write(Level lvl, const std::string& message) {
  std::lock_guard lock(g_write_mutex);
  std::fprintf(stderr, "mrnav %s: %s\n", tag(lvl), message.c_str());
}

}  // namespace mrnav::log
