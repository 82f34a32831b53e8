#pragma once
// Text from files as valid UTF-8: what a JSON record or a terminal can hold.

#include <string>
#include <string_view>

namespace mrnav {

// `text` where it is valid UTF-8; each byte of an invalid sequence is read as
// ISO 8859-1 (the commonest character set of DICOM files that do not declare
// theirs), so no byte is lost and the result is always valid UTF-8.
std::string valid_utf8(std::string_view text);

}  // namespace mrnav
