#include "register/sem_tiff_reader.hpp"

#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <vector>

#include "core/error.hpp"

namespace mrnav::reg {
namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == '\0')) line.pop_back();
    out.push_back(line);
  }
  return out;
}

// "Key=Value" of an INI-style text, optionally only inside [section].
std::optional<std::string> ini_value(const std::string& text, const std::string& section, const std::string& key) {
  std::string current;
  for (const auto& line : lines_of(text)) {
    if (!line.empty() && line.front() == '[') {
      current = line.substr(1, line.find(']') - 1);
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    if ((section.empty() || current == section) && line.substr(0, eq) == key) return line.substr(eq + 1);
  }
  return std::nullopt;
}

std::optional<double> to_double(const std::optional<std::string>& s) {
  if (!s) return std::nullopt;
  try {
    return std::stod(*s);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// "5.965 um" / "2.677 mm" / "5.965 \xB5m": a length with a unit prefix, in metres.
std::optional<double> zeiss_length_m(const std::string& text) {
  static const std::regex re(R"(=\s*([-+0-9.eE]+)\s*(\S*))");
  std::smatch m;
  if (!std::regex_search(text, m, re)) return std::nullopt;
  const double v = std::stod(m[1].str());
  const std::string unit = m[2].str();
  if (unit.empty()) return std::nullopt;
  const auto first = static_cast<unsigned char>(unit[0]);
  if (unit == "m") return v;
  if (unit == "mm") return v * 1e-3;
  if (unit == "nm") return v * 1e-9;
  if (unit == "pm") return v * 1e-12;
  // micro: "um", Latin-1 0xB5 "m", UTF-8 0xC2 0xB5 "m"
  if (first == 'u' || first == 0xB5 || (first == 0xC2 && unit.size() > 1 && static_cast<unsigned char>(unit[1]) == 0xB5))
    return v * 1e-6;
  return std::nullopt;
}

std::optional<std::string> zeiss_entry(const std::vector<std::string>& lines, const std::string& key) {
  for (std::size_t i = 0; i + 1 < lines.size(); ++i)
    if (lines[i] == key) return lines[i + 1];
  return std::nullopt;
}

SemMetadata fei(const std::string& text) {
  SemMetadata m;
  m.vendor = SemVendor::kFei;
  m.pixel_width_m = to_double(ini_value(text, "Scan", "PixelWidth")).value_or(0.0);
  m.pixel_height_m = to_double(ini_value(text, "Scan", "PixelHeight")).value_or(m.pixel_width_m);
  m.image_rows = static_cast<int>(to_double(ini_value(text, "Image", "ResolutionY")).value_or(0.0));
  return m;
}

SemMetadata zeiss(const std::string& text, int columns) {
  SemMetadata m;
  m.vendor = SemVendor::kZeiss;
  const auto lines = lines_of(text);
  if (const auto w = zeiss_entry(lines, "AP_WIDTH"); w && columns > 0) {
    if (const auto width_m = zeiss_length_m(*w)) m.pixel_width_m = *width_m / columns;
  }
  // Without a usable AP_WIDTH: the rosettasciio rule, the 4th number of the
  // leading block is the pixel size of a 1024-wide frame.
  if (m.pixel_width_m <= 0 && lines.size() > 3 && columns > 0) {
    if (const auto p = to_double(lines[3])) m.pixel_width_m = *p * 1024.0 / columns;
  }
  m.pixel_height_m = m.pixel_width_m;  // SmartSEM pixels are square
  if (const auto store = zeiss_entry(lines, "DP_IMAGE_STORE")) {
    static const std::regex re(R"((\d+)\s*\*\s*(\d+))");
    std::smatch sm;
    if (std::regex_search(*store, sm, re) && std::stoi(sm[1].str()) == columns) m.image_rows = std::stoi(sm[2].str());
  }
  return m;
}

SemMetadata tescan(const std::vector<std::uint8_t>& b, bool little) {
  SemMetadata m;
  m.vendor = SemVendor::kTescan;
  std::size_t at = 0;
  while (at + 6 <= b.size()) {
    std::uint32_t size = 0;
    std::uint16_t type = 0;
    for (int i = 0; i < 4; ++i) size |= static_cast<std::uint32_t>(b[at + static_cast<std::size_t>(little ? i : 3 - i)]) << (8 * i);
    for (int i = 0; i < 2; ++i) type = static_cast<std::uint16_t>(type | (b[at + 4 + static_cast<std::size_t>(little ? i : 1 - i)] << (8 * i)));
    if (type == 0 || size < 2 || at + 4 + size > b.size()) break;
    if (type == 2) {  // MAIN
      const std::string text(b.begin() + static_cast<std::ptrdiff_t>(at + 6), b.begin() + static_cast<std::ptrdiff_t>(at + 4 + size));
      m.pixel_width_m = to_double(ini_value(text, "", "PixelSizeX")).value_or(0.0);
      m.pixel_height_m = to_double(ini_value(text, "", "PixelSizeY")).value_or(m.pixel_width_m);
    }
    at += 4 + size;
  }
  return m;
}

}  // namespace

SemMetadata sem_metadata(const TiffDirectory& tags, int columns) {
  if (const TiffTag* t = tags.find(34682); t != nullptr) return fei(t->text());
  if (const TiffTag* t = tags.find(34680); t != nullptr) return fei(t->text());
  if (const TiffTag* t = tags.find(34118); t != nullptr) return zeiss(t->text(), columns);
  if (const TiffTag* t = tags.find(50431); t != nullptr) return tescan(t->bytes, t->little_endian);
  return {};
}

Scan read_sem_tiff(const std::filesystem::path& path) {
  const TiffDirectory tags = read_tiff_directory(path);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  if (raw.empty()) throw Error(ErrorCode::kDataLoss, path.string() + ": cannot decode the TIFF image (truncated or unsupported)");
  Scan scan;
  scan.modality = Modality::kSem;
  scan.channel = "SEM";
  const SemMetadata meta = sem_metadata(tags, raw.cols);
  cv::Mat kept = raw;
  if (meta.image_rows > 0 && meta.image_rows < raw.rows) {
    kept = raw.rowRange(0, meta.image_rows);
    scan.cropped_rows = static_cast<std::size_t>(raw.rows - meta.image_rows);
  }
  kept.convertTo(scan.image.pixels, CV_32F);
  scan.image.geometry.pixel_width_m = meta.pixel_width_m;
  scan.image.geometry.pixel_height_m = meta.pixel_height_m;
  return scan;
}

int rows_above_in_frame_data_bar(const cv::Mat& image) {
  for (int y = image.rows * 3 / 4; y < image.rows; ++y) {
    int white = 0;
    for (int x = 0; x < image.cols; ++x) white += image.at<float>(y, x) >= 250.0f;
    if (white >= image.cols * 8 / 10) return y;
  }
  return image.rows;
}

}  // namespace mrnav::reg
