#include "register/nanoscope_reader.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <vector>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

using Section = std::map<std::string, std::string>;  // "\Key: value" lines of one "\*Section"

struct Header {
  std::vector<std::pair<std::string, Section>> sections;
  const Section* first(const std::string& name) const {
    for (const auto& [n, s] : sections)
      if (n == name) return &s;
    return nullptr;
  }
};

[[noreturn]] void bad(const std::filesystem::path& path, const std::string& what) {
  throw Error(ErrorCode::kInvalidInput, path.string() + ": NanoScope header: " + what);
}

// NanoScope's header lines are under 200 characters; the bound also keeps
// std::regex (whose matcher recurses per character) off hostile lines.
constexpr std::size_t kMaxHeaderLine = 4096;
// Larger than any NanoScope scan (5120 x 5120 at most).
constexpr double kMaxImageSide = 1 << 15;

Header parse_header(const std::string& text, const std::filesystem::path& path) {
  Header h;
  std::istringstream in(text);
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (line.size() > kMaxHeaderLine)
      bad(path, "line " + std::to_string(number) + " is longer than " + std::to_string(kMaxHeaderLine) + " characters");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.rfind("\\*", 0) == 0) {
      if (line == "\\*File list end") break;
      h.sections.emplace_back(line.substr(2), Section{});
      continue;
    }
    if (line.rfind("\\", 0) != 0 || h.sections.empty()) continue;
    // "\@2:Z scale: V ..." : the key runs to the first ": " (it may hold a colon itself).
    auto colon = line.find(": ");
    if (colon == std::string::npos) colon = line.back() == ':' ? line.size() - 1 : std::string::npos;
    if (colon == std::string::npos) continue;
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(' '));
    h.sections.back().second[line.substr(1, colon - 1)] = value;
  }
  return h;
}

// Metres per unit for the unit prefixes NanoScope writes ("~m" is micrometre).
std::optional<double> length_unit_m(const std::string& unit) {
  if (unit == "nm") return 1e-9;
  if (unit == "~m" || unit == "um") return 1e-6;
  if (unit == "mm") return 1e-3;
  if (unit == "pm") return 1e-12;
  if (unit == "m") return 1.0;
  return std::nullopt;
}

std::string field(const Section& s, const std::string& key, const std::filesystem::path& path) {
  const auto it = s.find(key);
  if (it == s.end()) bad(path, "missing \\" + key);
  return it->second;
}

double number(const std::string& text, const std::string& key, const std::filesystem::path& path) {
  try {
    const double v = std::stod(text);
    if (std::isfinite(v)) return v;
  } catch (const std::exception&) {  // invalid_argument, out_of_range: said below
  }
  bad(path, "\\" + key + " is not a finite number: '" + quote_found(text) + "'");
}

// A count or byte offset: a whole number in [lo, hi], checked before it sizes a read.
std::size_t whole_number(const Section& s, const std::string& key, double lo, double hi, const std::filesystem::path& path) {
  const double v = number(field(s, key, path), key, path);
  if (v < lo || v > hi || v != std::floor(v))
    bad(path, "\\" + key + " is " + quote_found(field(s, key, path)) + ", expected a whole number in [" +
                  std::to_string(static_cast<long long>(lo)) + ", " + std::to_string(static_cast<long long>(hi)) + "]");
  return static_cast<std::size_t>(v);
}

}  // namespace

bool looks_like_nanoscope(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char head[12] = {};
  return in.read(head, 11) && std::strncmp(head, "\\*File list", 11) == 0;
}

Scan read_nanoscope_height(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  const std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return parse_nanoscope_height(bytes, path.string());
}

Scan parse_nanoscope_height(const std::vector<char>& bytes, const std::string& where) {
  const std::filesystem::path path(where);  // as the messages name it
  if (bytes.size() < 11 || std::strncmp(bytes.data(), "\\*File list", 11) != 0)
    throw Error(ErrorCode::kInvalidInput, where + ": not a NanoScope file (no \\*File list)");
  const std::string text(bytes.begin(), bytes.end());
  const auto end = text.find("\\*File list end");
  if (end == std::string::npos) throw Error(ErrorCode::kDataLoss, path.string() + ": NanoScope header has no \\*File list end");
  const Header header = parse_header(text.substr(0, end + 16), path);

  // The Z sensitivity (length per volt) of the scanner, from the global "@Sens. Zscan: V 15.068 nm/V".
  std::optional<double> sens_m_per_V;
  static const std::regex sens_re(R"(^V\s+([-+0-9.eE]+)\s+(\S+)/V)");
  for (const auto& [name, s] : header.sections) {
    const auto it = s.find("@Sens. Zscan");
    std::smatch m;
    if (it != s.end() && std::regex_search(it->second, m, sens_re)) {
      const auto unit = length_unit_m(m[2].str());
      if (!unit) bad(path, "unknown unit in \\@Sens. Zscan: " + quote_found(it->second));
      sens_m_per_V = number(m[1].str(), "@Sens. Zscan", path) * *unit;
      break;
    }
  }
  if (!sens_m_per_V) bad(path, "missing \\@Sens. Zscan");

  static const std::regex image_re(R"(\[([^\]]+)\])");
  static const std::regex zscale_re(R"(\)\s*([-+0-9.eE]+)\s*V)");
  for (const auto& [name, s] : header.sections) {
    if (name != "Ciao image list") continue;
    std::string image_data;
    std::string z_scale;
    for (const auto& [k, v] : s) {
      if (k.find("Image Data") != std::string::npos) image_data = v;
      if (k.find("Z scale") != std::string::npos && k.find(':') != std::string::npos) z_scale = v;  // "@2:Z scale"
    }
    std::smatch m;
    if (!std::regex_search(image_data, m, image_re) || m[1].str() != "Height") continue;
    const std::size_t offset = whole_number(s, "Data offset", 0, static_cast<double>(bytes.size()), path);
    const int bpp = static_cast<int>(whole_number(s, "Bytes/pixel", 1, 8, path));
    const int cols = static_cast<int>(whole_number(s, "Samps/line", 1, kMaxImageSide, path));
    const int rows = static_cast<int>(whole_number(s, "Number of lines", 1, kMaxImageSide, path));
    if (bpp != 2 && bpp != 4)
      bad(path, "unsupported image layout " + std::to_string(cols) + "x" + std::to_string(rows) + " with " + std::to_string(bpp) + " bytes/pixel");
    std::smatch zm;
    if (!std::regex_search(z_scale, zm, zscale_re)) bad(path, "cannot read the Height Z scale '" + quote_found(z_scale) + "'");
    const double full_scale_V = number(zm[1].str(), "Z scale", path);
    const double m_per_lsb = full_scale_V / std::pow(2.0, 8.0 * bpp) * *sens_m_per_V;

    const std::size_t need = offset + static_cast<std::size_t>(bpp) * static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows);
    if (need > bytes.size())
      throw Error(ErrorCode::kDataLoss, path.string() + ": NanoScope Height data needs " + std::to_string(need) + " bytes, file has " + std::to_string(bytes.size()));

    Scan scan;
    scan.modality = Modality::kAfm;
    scan.channel = "Height";
    scan.value_unit = "m";
    scan.image.pixels.create(rows, cols, CV_32F);
    for (int r = 0; r < rows; ++r) {
      float* out = scan.image.pixels.ptr<float>(rows - 1 - r);  // stored bottom line first
      for (int c = 0; c < cols; ++c) {
        const std::size_t at = offset + static_cast<std::size_t>(bpp) * (static_cast<std::size_t>(r) * cols + c);
        double raw = 0;
        if (bpp == 2) {
          std::int16_t v;
          std::memcpy(&v, bytes.data() + at, 2);
          raw = v;
        } else {
          std::int32_t v;
          std::memcpy(&v, bytes.data() + at, 4);
          raw = v;
        }
        out[c] = static_cast<float>(raw * m_per_lsb);
      }
    }
    // "\Scan size: 15 15 ~m" (x y unit) or "15000 nm" (square).
    std::istringstream size(field(s, "Scan size", path));
    std::vector<std::string> parts;
    for (std::string p; size >> p;) parts.push_back(p);
    if (parts.size() < 2) bad(path, "cannot read \\Scan size");
    const auto unit = length_unit_m(parts.back());
    if (!unit) bad(path, "unknown unit in \\Scan size: " + quote_found(parts.back()));
    const double sx = number(parts[0], "Scan size", path) * *unit;
    const double sy = parts.size() >= 3 ? number(parts[1], "Scan size", path) * *unit : sx * rows / cols;
    if (!(sx > 0.0) || !(sy > 0.0)) bad(path, "\\Scan size must be positive, got " + quote_found(field(s, "Scan size", path)));
    scan.image.geometry.pixel_width_m = sx / cols;
    scan.image.geometry.pixel_height_m = sy / rows;
    return scan;
  }
  bad(path, "no \\*Ciao image list with Image Data [Height]");
}

}  // namespace mrnav::reg
