#include "register/sem_tiff_reader.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "core/opencv_adapt.hpp"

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

std::string_view skip_spaces(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

// The finite number at the start of `s` (after spaces); `rest` is what follows it.
// Vendors' metadata is text the file decides: no std::stod (it throws) or
// std::regex (its matcher recurses per character).
std::optional<double> leading_number(std::string_view s, std::string_view* rest = nullptr) {
  s = skip_spaces(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || !std::isfinite(v)) return std::nullopt;
  if (rest != nullptr) *rest = s.substr(static_cast<std::size_t>(end - s.data()));
  return v;
}

std::optional<double> to_double(const std::optional<std::string>& s) {
  if (!s) return std::nullopt;
  return leading_number(*s);
}

// A pixel count of the metadata: 0 when it is not a whole number in [1, 2^20].
int pixel_count(std::optional<double> v) {
  return v && *v >= 1.0 && *v <= double(1 << 20) && *v == std::floor(*v) ? static_cast<int>(*v) : 0;
}

// "5.965 um" / "2.677 mm" / "5.965 \xB5m": a length with a unit prefix, in metres.
std::optional<double> zeiss_length_m(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) return std::nullopt;
  std::string_view rest;
  const auto value = leading_number(std::string_view(text).substr(eq + 1), &rest);
  if (!value) return std::nullopt;
  const double v = *value;
  rest = skip_spaces(rest);
  const std::string unit(rest.substr(0, rest.find_first_of(" \t")));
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
  m.image_rows = pixel_count(to_double(ini_value(text, "Image", "ResolutionY")));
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
  // "Store resolution = 1024 * 768": the stored columns and rows.
  if (const auto store = zeiss_entry(lines, "DP_IMAGE_STORE")) {
    const auto star = store->find('*');
    if (star != std::string::npos) {
      const auto eq = store->rfind('=', star);
      const std::size_t from = eq == std::string::npos ? 0 : eq + 1;
      const int stored_columns = pixel_count(leading_number(std::string_view(*store).substr(from, star - from)));
      if (stored_columns == columns) m.image_rows = pixel_count(leading_number(std::string_view(*store).substr(star + 1)));
    }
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
  const cv::Mat raw = read_image_file(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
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
