#pragma once
// Range checks of configuration values shared by the control/ files; the
// message names the key and the value (STYLE.md, Errors). Not for other modules.

#include <cmath>
#include <sstream>
#include <string>

#include "core/error.hpp"

namespace mrnav::control::detail {

inline std::string format_number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

[[noreturn]] inline void bad_value(const std::string& key, const std::string& what) {
  throw Error(ErrorCode::kInvalidInput, key + ": " + what);
}

inline void require_positive(double v, const std::string& key) {
  if (!std::isfinite(v) || v <= 0.0) bad_value(key, format_number(v) + " must be positive and finite");
}

inline void require_non_negative(double v, const std::string& key) {
  if (!std::isfinite(v) || v < 0.0) bad_value(key, format_number(v) + " must be >= 0 and finite");
}

}  // namespace mrnav::control::detail
