#include "register/scan_reader.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "core/opencv_adapt.hpp"
#include "core/text.hpp"
#include "register/gwy_reader.hpp"
#include "register/nanoscope_reader.hpp"
#include "register/sem_tiff_reader.hpp"
#include "register/tiff_tags.hpp"

namespace mrnav::reg {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

Scan pick_channel(std::vector<Scan> channels, const std::string& wanted, const std::filesystem::path& path) {
  if (!wanted.empty()) {
    for (auto& c : channels)
      if (c.channel == wanted) return std::move(c);
    if (std::all_of(wanted.begin(), wanted.end(), [](unsigned char c) { return std::isdigit(c); })) {
      const std::size_t i = std::stoul(wanted);
      if (i < channels.size()) return std::move(channels[i]);
    }
    const std::string titles = join(channels, ", ", [](const auto& c) { return c.channel; });
    throw Error(ErrorCode::kInvalidInput, path.string() + ": no channel '" + wanted + "' (has: " + titles + ")");
  }
  for (auto& c : channels) {
    const std::string t = lower(c.channel);
    if (t.find("height") != std::string::npos || t.find("topo") != std::string::npos || t == "z") return std::move(c);
  }
  return std::move(channels.front());
}

void apply_pixel_size(Scan& scan, double pixel_size_m) {
  if (scan.image.geometry.pixel_width_m <= 0 && pixel_size_m > 0) {
    scan.image.geometry.pixel_width_m = pixel_size_m;
    scan.image.geometry.pixel_height_m = pixel_size_m;
  }
}

bool looks_like_text_table(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char buf[256] = {};
  in.read(buf, sizeof buf);
  const auto n = in.gcount();
  if (n == 0) return false;
  for (std::streamsize i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(buf[i]);
    if (!(std::isdigit(c) || std::isspace(c) || c == ',' || c == ';' || c == '.' || c == '-' || c == '+' ||
          c == 'e' || c == 'E' || c == '#' || std::isalpha(c)))
      return false;
  }
  return true;
}

}  // namespace

Scan read_height_csv(const std::filesystem::path& path, double pixel_size_m) {
  std::ifstream in(path);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  std::vector<std::vector<float>> rows;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::replace_if(line.begin(), line.end(), [](char c) { return c == ',' || c == ';' || c == '\t' || c == '\r'; }, ' ');
    std::istringstream cells(line);
    std::vector<float> row;
    for (std::string cell; cells >> cell;) {
      try {
        std::size_t used = 0;
        row.push_back(std::stof(cell, &used));
        if (used != cell.size()) throw std::invalid_argument(cell);
      } catch (const std::exception&) {
        throw Error(ErrorCode::kInvalidInput, path.string() + ":" + std::to_string(line_no) + ": not a number: '" + cell + "'");
      }
    }
    if (row.empty()) continue;
    if (!rows.empty() && row.size() != rows.front().size())
      throw Error(ErrorCode::kInvalidInput, path.string() + ":" + std::to_string(line_no) + ": " + std::to_string(row.size()) +
                                                " values, the first row has " + std::to_string(rows.front().size()));
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw Error(ErrorCode::kInvalidInput, path.string() + ": CSV holds no numbers");
  Scan scan;
  scan.modality = Modality::kAfm;
  scan.channel = "CSV";
  scan.image.pixels.create(static_cast<int>(rows.size()), static_cast<int>(rows.front().size()), CV_32F);
  for (int r = 0; r < scan.image.pixels.rows; ++r)
    std::copy(rows[static_cast<std::size_t>(r)].begin(), rows[static_cast<std::size_t>(r)].end(), scan.image.pixels.ptr<float>(r));
  apply_pixel_size(scan, pixel_size_m);
  return scan;
}

Scan read_scan(const std::filesystem::path& path, const ScanReadOptions& options) {
  if (!std::filesystem::is_regular_file(path)) throw Error(ErrorCode::kNotFound, path.string() + ": no such file");
  Scan scan;
  if (looks_like_gwy(path)) {
    scan = pick_channel(read_gwy(path), options.channel, path);
  } else if (looks_like_nanoscope(path)) {
    scan = read_nanoscope_height(path);
  } else if (looks_like_tiff(path)) {
    const TiffDirectory tags = read_tiff_directory(path);
    const TiffTag* bits = tags.find(258);
    const bool deep = bits != nullptr && bits->first_uint().value_or(8) > 8;
    const TiffTag* width = tags.find(256);
    if (sem_metadata(tags, static_cast<int>(width != nullptr ? width->first_uint().value_or(0) : 0)).vendor != SemVendor::kNone) {
      scan = read_sem_tiff(path);
    } else {
      const cv::Mat raw = read_image_file(path, deep ? cv::IMREAD_UNCHANGED : cv::IMREAD_GRAYSCALE);
      if (raw.empty()) throw Error(ErrorCode::kDataLoss, path.string() + ": cannot decode the TIFF image (truncated or unsupported)");
      if (raw.channels() != 1) throw Error(ErrorCode::kInvalidInput, path.string() + ": a height TIFF must have one channel, has " + std::to_string(raw.channels()));
      raw.convertTo(scan.image.pixels, CV_32F);
      scan.modality = deep ? Modality::kAfm : Modality::kImage;
      scan.channel = deep ? "TIFF height" : "TIFF";
    }
  } else if (lower(path.extension().string()) == ".csv" || looks_like_text_table(path)) {
    scan = read_height_csv(path, options.pixel_size_m);
  } else {
    const cv::Mat raw = read_image_file(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
    if (raw.empty()) throw Error(ErrorCode::kInvalidInput, path.string() + ": not a readable scan or image (gwy, NanoScope, TIFF, CSV, PNG, PPM, JPEG)");
    raw.convertTo(scan.image.pixels, CV_32F);
    scan.channel = "image";
  }
  apply_pixel_size(scan, options.pixel_size_m);
  if (scan.image.pixels.rows < 16 || scan.image.pixels.cols < 16)
    throw Error(ErrorCode::kInvalidInput, path.string() + ": image of " + std::to_string(scan.image.pixels.cols) + "x" +
                                              std::to_string(scan.image.pixels.rows) + " pixels is too small to register (16x16 at least)");
  return scan;
}

const char* to_string(Modality modality) {
  switch (modality) {
    case Modality::kAfm: return "afm";
    case Modality::kSem: return "sem";
    case Modality::kImage: return "image";
  }
  return "image";
}

}  // namespace mrnav::reg
