#pragma once
// The tags of a TIFF file's first image (IFD 0), read without decoding pixels:
// vendor metadata of SEMs lives in private tags that image libraries drop.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mrnav::reg {

struct TiffTag {
  std::uint16_t type = 0;   // TIFF field type (1 BYTE, 2 ASCII, 3 SHORT, 4 LONG, 7 UNDEFINED, ...)
  std::uint32_t count = 0;
  std::vector<std::uint8_t> bytes;  // raw value bytes in file byte order
  bool little_endian = true;
  // The first value as an unsigned integer (SHORT/LONG), if the tag is one.
  std::optional<std::uint32_t> first_uint() const;
  std::string text() const { return {bytes.begin(), bytes.end()}; }
};

struct TiffDirectory {
  std::map<std::uint16_t, TiffTag> tags;
  const TiffTag* find(std::uint16_t tag) const;
};

// Reads IFD 0; throws mrnav::Error (kInvalidInput / kDataLoss) for a file that
// is not a TIFF or is truncated, naming the path.
TiffDirectory read_tiff_directory(const std::filesystem::path& path);
bool looks_like_tiff(const std::filesystem::path& path);

}  // namespace mrnav::reg
