#pragma once
// Bruker / Digital Instruments NanoScope files (.spm, .001, .002, ...): the
// text header ("\*File list" ... "\*File list end") and the Height image of its
// "\*Ciao image list" sections, scaled to metres.

#include <filesystem>
#include <string>
#include <vector>

#include "register/scan.hpp"

namespace mrnav::reg {

// The first image whose "Image Data" is [Height]. Height (m) = raw *
// (Z scale full range V / 2^(8*bytes per pixel)) * Sens. Zscan (m/V); lateral
// pixel size from "Scan size". Rows are stored bottom line first and returned
// top line first (as Gwyddion shows them; not verified against Gwyddion here).
// Throws mrnav::Error naming the path and the missing or bad header field.
Scan read_nanoscope_height(const std::filesystem::path& path);
// The same from the file's bytes; `where` names it in errors (the fuzz target's entry).
Scan parse_nanoscope_height(const std::vector<char>& bytes, const std::string& where);
bool looks_like_nanoscope(const std::filesystem::path& path);

}  // namespace mrnav::reg
