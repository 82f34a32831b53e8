#pragma once
// mrnav::Error: the one exception type of the project (STYLE.md, Errors).
// The message names the file/field/value and what was expected; the CLI
// prints it on one line and exits 2 for InvalidInput/NotFound/DataLoss.

#include <stdexcept>
#include <string>
#include <string_view>

namespace mrnav {

enum class ErrorCode {
  kInvalidInput,  // bad file content, config, message or argument
  kNotFound,      // a path or named thing that does not exist
  kDataLoss,      // truncated or corrupt data
  kUnavailable,   // a peer, device or codec that is not there
  kInternal,      // a bug: an invariant of mrnav itself broke
};

std::string_view to_string(ErrorCode code);

class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message);
  ErrorCode code() const { return code_; }

 private:
  ErrorCode code_;
};

// A value found in the input, as an error message shows it: on one line,
// non-printable bytes as \xNN, cut to `max_chars` with "..." (a refusal must
// not echo kilobytes of a hostile file).
std::string quote_found(std::string_view found, std::size_t max_chars = 40);

// Exit status of the CLI for an error of this code: 2 for bad input, 1 otherwise.
int exit_status(ErrorCode code);

}  // namespace mrnav
