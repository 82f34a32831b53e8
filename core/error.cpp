#include "core/error.hpp"

#include <cstdio>

#include "core/single_line.hpp"

namespace mrnav {

std::string_view to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidInput: return "invalid input";
    case ErrorCode::kNotFound: return "not found";
    case ErrorCode::kDataLoss: return "data loss";
    case ErrorCode::kUnavailable: return "unavailable";
    case ErrorCode::kInternal: return "internal error";
  }
  return "unknown error";
}

Error::Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}

namespace {

// The bytes of `text` that `keep` accepts as they are, the others as \xNN, up to `max_chars`
// characters of output (then "...").
template <typename Keep>
std::string escaped(std::string_view text, Keep keep, std::size_t max_chars) {
  std::string out;
  for (const char c : text) {
    if (out.size() >= max_chars) return out + "...";
    const auto byte = static_cast<unsigned char>(c);
    if (keep(byte)) {
      out += c;
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", byte);
      out += hex;
    }
  }
  return out;
}

}  // namespace

std::string quote_found(std::string_view found, std::size_t max_chars) {
  return escaped(found, [](unsigned char b) { return b >= 0x20 && b < 0x7f; }, max_chars);  // printable ASCII only
}

std::string single_line(std::string_view message) {
  // UTF-8 text stays; only control characters are escaped.
  return escaped(message, [](unsigned char b) { return b >= 0x20 && b != 0x7f; }, std::string::npos);
}

int exit_status(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidInput:
    case ErrorCode::kNotFound:
    case ErrorCode::kDataLoss:
      return 2;
    case ErrorCode::kUnavailable:
    case ErrorCode::kInternal:
      return 1;
  }
  return 1;
}

}  // namespace mrnav
