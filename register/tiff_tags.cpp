#include "register/tiff_tags.hpp"

#include <array>
#include <fstream>
#include <iterator>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

std::uint32_t read_u(const std::vector<std::uint8_t>& b, std::size_t at, int bytes, bool little) {
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) {
    const std::uint32_t byte = b[at + static_cast<std::size_t>(little ? i : bytes - 1 - i)];
    v |= byte << (8 * i);
  }
  return v;
}

int type_size(std::uint16_t type) {
  switch (type) {
    case 1: case 2: case 6: case 7: return 1;
    case 3: case 8: return 2;
    case 4: case 9: case 11: case 13: return 4;
    case 5: case 10: case 12: return 8;
    default: return 0;
  }
}

}  // namespace

std::optional<std::uint32_t> TiffTag::first_uint() const {
  if (type == 3 && bytes.size() >= 2) return read_u(bytes, 0, 2, little_endian);
  if ((type == 4 || type == 13) && bytes.size() >= 4) return read_u(bytes, 0, 4, little_endian);
  if (type == 1 && !bytes.empty()) return bytes[0];
  return std::nullopt;
}

const TiffTag* TiffDirectory::find(std::uint16_t tag) const {
  const auto it = tags.find(tag);
  return it == tags.end() ? nullptr : &it->second;
}

bool looks_like_tiff(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 4> magic{};
  if (!in.read(magic.data(), 4)) return false;
  return (magic[0] == 'I' && magic[1] == 'I' && magic[2] == 42 && magic[3] == 0) ||
         (magic[0] == 'M' && magic[1] == 'M' && magic[2] == 0 && magic[3] == 42);
}

TiffDirectory read_tiff_directory(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  const std::vector<std::uint8_t> b{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (b.size() < 8 || !looks_like_tiff(path)) throw Error(ErrorCode::kInvalidInput, path.string() + ": not a TIFF file");
  const bool little = b[0] == 'I';
  const std::uint32_t ifd = read_u(b, 4, 4, little);
  if (static_cast<std::size_t>(ifd) + 2 > b.size()) throw Error(ErrorCode::kDataLoss, path.string() + ": TIFF directory beyond end of file");
  const std::uint32_t n = read_u(b, ifd, 2, little);
  if (static_cast<std::size_t>(ifd) + 2 + 12 * n > b.size()) throw Error(ErrorCode::kDataLoss, path.string() + ": truncated TIFF directory");
  TiffDirectory dir;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::size_t e = ifd + 2 + 12 * static_cast<std::size_t>(i);
    TiffTag tag;
    const auto id = static_cast<std::uint16_t>(read_u(b, e, 2, little));
    tag.type = static_cast<std::uint16_t>(read_u(b, e + 2, 2, little));
    tag.count = read_u(b, e + 4, 4, little);
    tag.little_endian = little;
    const std::size_t size = static_cast<std::size_t>(type_size(tag.type)) * tag.count;
    std::size_t at = e + 8;
    if (size > 4) at = read_u(b, e + 8, 4, little);
    if (at + size > b.size()) throw Error(ErrorCode::kDataLoss, path.string() + ": TIFF tag " + std::to_string(id) + " beyond end of file");
    tag.bytes.assign(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at + size));
    dir.tags.emplace(id, std::move(tag));
  }
  return dir;
}

}  // namespace mrnav::reg
