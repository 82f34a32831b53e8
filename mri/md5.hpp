#pragma once
// MD5 (RFC 1321) of a byte string, as lowercase hex. Pulseq files carry an
// md5 [SIGNATURE]; this is the only use, so no crypto library is pulled in.
// Not for security: MD5 is broken for that; it is a checksum here.

#include <string>
#include <string_view>

namespace mrnav::mri {

std::string md5_hex(std::string_view bytes);

}  // namespace mrnav::mri
