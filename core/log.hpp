#pragma once
// Logging to stderr with levels; quiet by default (warnings and errors only).
// Libraries log here and never print to stdout.

#include <sstream>
#include <string>

namespace mrnav::log {

enum class Level { kError = 0, kWarning = 1, kInfo = 2, kDebug = 3 };

void set_level(Level level);
Level level();
void write(Level level, const std::string& message);

template <typename... Parts>
void emit(Level lvl, const Parts&... parts) {
  if (lvl > level()) return;
  std::ostringstream s;
  (s << ... << parts);
  write(lvl, s.str());
}

template <typename... Parts>
void warning(const Parts&... parts) { emit(Level::kWarning, parts...); }
template <typename... Parts>
void info(const Parts&... parts) { emit(Level::kInfo, parts...); }
template <typename... Parts>
void debug(const Parts&... parts) { emit(Level::kDebug, parts...); }

}  // namespace mrnav::log
