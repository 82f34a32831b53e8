#pragma once
// A message on one line: control characters (a newline in a DICOM value or a JSON key) as \xNN,
// everything else as it is. The CLI prints every error through it (issue 25: the fuzzers found
// refusals that quoted a file's newline). Defined in core/error.cpp beside quote_found.

#include <string>
#include <string_view>

namespace mrnav {

std::string single_line(std::string_view message);

}  // namespace mrnav
