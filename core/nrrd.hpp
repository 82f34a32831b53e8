#pragma once
// NRRD (teem) files for 3D Slicer: a text header with the patient geometry
// (space left-posterior-superior, directions and origin in mm) and raw
// little-endian voxels. The reader accepts what the writer writes plus the
// common variants (types float/short/ushort/uchar, raw or gzip encoding).

#include <filesystem>

#include "core/volume.hpp"

namespace mrnav {

// Writes atomically (temporary name, then rename).
void write_nrrd(const Volume<float>& volume, const std::filesystem::path& path);

Volume<float> read_nrrd(const std::filesystem::path& path);

}  // namespace mrnav
