#include "register/gwy_reader.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>


#include "core/error.hpp"

namespace mrnav::reg {
namespace {

// The subset of the GWY object model the reader needs: scalars, strings,
// objects and double arrays; other arrays are skipped over.
struct GwyObject;
struct GwyValue {
  double number = 0.0;
  std::string text;
  std::shared_ptr<GwyObject> object;
  std::vector<double> doubles;
};
struct GwyObject {
  std::string type;
  std::map<std::string, GwyValue> items;
};

// Gwyddion's own files nest 3-4 objects deep (container, data field, SI
// unit); the parser recurses per object, so the depth is bounded here.
constexpr int kMaxObjectDepth = 32;

class GwyParser {
 public:
  GwyParser(const std::vector<char>& bytes, std::string where) : b_(bytes), where_(std::move(where)) {}

  std::shared_ptr<GwyObject> object(std::size_t& at, int depth = 0) {
    if (depth >= kMaxObjectDepth)
      fail("objects nested deeper than " + std::to_string(kMaxObjectDepth) + " at byte " + std::to_string(at));
    auto obj = std::make_shared<GwyObject>();
    obj->type = cstring(at);
    const std::size_t size = u32(at);
    const std::size_t end = at + size;
    need(end);
    while (at < end) {
      const std::string name = cstring(at);
      need(at + 1);
      const char type = b_[at++];
      obj->items[name] = value(type, at, depth);
    }
    if (at != end) fail("component overruns its object " + quote_found(obj->type));
    return obj;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(ErrorCode::kDataLoss, where_ + ": GWY file corrupt or truncated (" + what + ")");
  }
  void need(std::size_t end) const {
    if (end > b_.size()) fail("data beyond end of file");
  }
  std::string cstring(std::size_t& at) {
    const auto* begin = b_.data() + at;
    const auto* nul = static_cast<const char*>(std::memchr(begin, 0, b_.size() - at));
    if (nul == nullptr) fail("unterminated string");
    std::string s(begin, nul);
    at += s.size() + 1;
    return s;
  }
  std::uint32_t u32(std::size_t& at) {
    need(at + 4);
    std::uint32_t v = 0;
    std::memcpy(&v, b_.data() + at, 4);  // GWY is little-endian, as is every platform mrnav builds on
    at += 4;
    return v;
  }
  template <typename T>
  T scalar(std::size_t& at) {
    need(at + sizeof(T));
    T v{};
    std::memcpy(&v, b_.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  GwyValue value(char type, std::size_t& at, int depth) {
    GwyValue v;
    switch (type) {
      case 'b': case 'c': v.number = static_cast<unsigned char>(scalar<char>(at)); break;
      case 'i': v.number = scalar<std::int32_t>(at); break;
      case 'q': v.number = static_cast<double>(scalar<std::int64_t>(at)); break;
      case 'd': v.number = scalar<double>(at); break;
      case 's': v.text = cstring(at); break;
      case 'o': v.object = object(at, depth + 1); break;
      case 'C': { const std::size_t n = u32(at); need(at + n); at += n; break; }
      case 'I': { const std::size_t n = u32(at); need(at + 4 * n); at += 4 * n; break; }
      case 'Q': { const std::size_t n = u32(at); need(at + 8 * n); at += 8 * n; break; }
      case 'D': {
        const std::size_t n = u32(at);
        need(at + 8 * n);
        v.doubles.resize(n);
        if (n > 0) std::memcpy(v.doubles.data(), b_.data() + at, 8 * n);  // data() of an empty vector may be null
        at += 8 * n;
        break;
      }
      case 'S': { const std::size_t n = u32(at); for (std::size_t i = 0; i < n; ++i) cstring(at); break; }
      case 'O': { const std::size_t n = u32(at); for (std::size_t i = 0; i < n; ++i) object(at, depth + 1); break; }
      default: fail("unknown component type '" + quote_found(std::string_view(&type, 1)) + "' at byte " + std::to_string(at - 1));
    }
    return v;
  }

  const std::vector<char>& b_;
  std::string where_;
};

double number_or(const GwyObject& o, const std::string& key, double fallback) {
  const auto it = o.items.find(key);
  return it == o.items.end() ? fallback : it->second.number;
}

// xres/yres as a pixel count: 0 (refused by the caller) when not a whole number in [1, 2^20].
int resolution(const GwyObject& o, const std::string& key) {
  const double v = number_or(o, key, 0);
  return v >= 1.0 && v <= double(1 << 20) && v == std::floor(v) ? static_cast<int>(v) : 0;
}

std::string unit_of(const GwyObject& o, const std::string& key) {
  const auto it = o.items.find(key);
  if (it == o.items.end() || !it->second.object) return "";
  const auto u = it->second.object->items.find("unitstr");
  return u == it->second.object->items.end() ? "" : u->second.text;
}

// "12" of a channel's key "/12/data"; empty for any other key. (Not std::regex:
// libstdc++'s matcher recurses per character of a key the file decides.)
std::string_view channel_digits(std::string_view key) {
  if (!key.starts_with('/') || !key.ends_with("/data") || key.size() < 7) return {};
  const std::string_view digits = key.substr(1, key.size() - 6);
  for (const char c : digits)
    if (c < '0' || c > '9') return {};
  return digits;
}

}  // namespace

bool looks_like_gwy(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[4] = {};
  return in.read(magic, 4) && std::memcmp(magic, "GWYP", 4) == 0;
}

std::vector<Scan> read_gwy(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  const std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return parse_gwy(bytes, path.string());
}

std::vector<Scan> parse_gwy(const std::vector<char>& bytes, const std::string& where) {
  if (bytes.size() < 4 || std::memcmp(bytes.data(), "GWYP", 4) != 0)
    throw Error(ErrorCode::kInvalidInput, where + ": not a Gwyddion .gwy file (no GWYP magic)");
  GwyParser parser(bytes, where);
  std::size_t at = 4;
  const auto root = parser.object(at);

  std::map<int, Scan> channels;
  for (const auto& [key, value] : root->items) {
    const std::string_view digits = channel_digits(key);
    if (digits.empty() || !value.object || value.object->type != "GwyDataField") continue;
    const GwyObject& field = *value.object;
    const int xres = resolution(field, "xres");
    const int yres = resolution(field, "yres");
    const auto data = field.items.find("data");
    if (xres <= 0 || yres <= 0 || data == field.items.end() ||
        data->second.doubles.size() != static_cast<std::size_t>(xres) * static_cast<std::size_t>(yres))
      throw Error(ErrorCode::kDataLoss, where + ": channel " + quote_found(key) + " has " +
                                            std::to_string(data == field.items.end() ? 0 : data->second.doubles.size()) +
                                            " values for " + std::to_string(xres) + "x" + std::to_string(yres));
    Scan scan;
    scan.modality = Modality::kAfm;
    const auto title = root->items.find(key + "/title");
    scan.channel = title == root->items.end() ? key : title->second.text;
    scan.value_unit = unit_of(field, "si_unit_z");
    cv::Mat values(yres, xres, CV_64F, const_cast<double*>(data->second.doubles.data()));
    values.convertTo(scan.image.pixels, CV_32F);
    if (unit_of(field, "si_unit_xy") == "m") {
      scan.image.geometry.pixel_width_m = number_or(field, "xreal", 0) / xres;
      scan.image.geometry.pixel_height_m = number_or(field, "yreal", 0) / yres;
      scan.x_offset_m = number_or(field, "xoff", 0);
      scan.y_offset_m = number_or(field, "yoff", 0);
    }
    int id = 0;
    if (std::from_chars(digits.data(), digits.data() + digits.size(), id).ec != std::errc())
      throw Error(ErrorCode::kInvalidInput, where + ": channel number " + quote_found(digits) + " is out of range");
    channels.emplace(id, std::move(scan));
  }
  if (channels.empty()) throw Error(ErrorCode::kInvalidInput, where + ": GWY file holds no data channel (/N/data)");
  std::vector<Scan> out;
  for (auto& [id, scan] : channels) out.push_back(std::move(scan));
  return out;
}

}  // namespace mrnav::reg
