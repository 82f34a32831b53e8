#pragma once
// Gwyddion native files (.gwy, "GWYP" serialisation): every data channel
// (/N/data, a GwyDataField) with its title, real size, offsets and units.

#include <filesystem>
#include <string>
#include <vector>

#include "register/scan.hpp"

namespace mrnav::reg {

// All channels in channel-number order. Pixel sizes are set when the lateral
// unit is metres (xreal/xres); values are in the z unit of the file
// (value_unit, "m" for height). Throws mrnav::Error naming the path for a file
// that is not GWY, truncated, or holds no channel.
std::vector<Scan> read_gwy(const std::filesystem::path& path);
// The same from the file's bytes; `where` names it in errors (the fuzz target's entry).
std::vector<Scan> parse_gwy(const std::vector<char>& bytes, const std::string& where);
bool looks_like_gwy(const std::filesystem::path& path);

}  // namespace mrnav::reg
