#pragma once
// One entry point for every scan file the registration reads, chosen by
// content (magic bytes), not by the file name:
//   Gwyddion .gwy, Bruker NanoScope, SEM TIFF with a vendor tag, plain 16/32-bit
//   TIFF height maps, CSV height tables, and ordinary images (PNG, PPM, JPEG, 8-bit TIFF).

#include <filesystem>
#include <string>

#include "register/scan.hpp"

namespace mrnav::reg {

struct ScanReadOptions {
  // Pixel size for files that carry none (CSV, plain TIFF, PNG); 0 leaves it
  // unknown. A file's own pixel size wins over this one.
  double pixel_size_m = 0.0;
  // Gwyddion channel: its title or its 0-based position; empty picks the
  // first channel titled like height ("Height", "Topography", "Z"), else the first.
  std::string channel;
};

Scan read_scan(const std::filesystem::path& path, const ScanReadOptions& options = {});

// A CSV / whitespace table of numbers, one image row per line ('#' comments);
// values kept as they are (value_unit empty).
Scan read_height_csv(const std::filesystem::path& path, double pixel_size_m);

}  // namespace mrnav::reg
