#pragma once
// One 2D scan of a sample surface as the registration sees it: values on a
// pixel grid with the physical pixel size, whatever instrument made it.

#include <string>
#include <vector>

#include "core/opencv_adapt.hpp"

// `register` is a C++ keyword, so the module namespace is mrnav::reg.
namespace mrnav::reg {

enum class Modality { kAfm, kSem, kImage };

struct Scan {
  Modality modality = Modality::kImage;
  std::string channel;     // e.g. "Height", the Gwyddion channel title, "SE"
  std::string value_unit;  // SI unit of the values ("m" for AFM height), empty when unitless/unknown
  // CV_32F, rows = y (top row first), values in value_unit; geometry pixel sizes
  // in metres, 0 where the file does not say.
  Image2D image;
  double x_offset_m = 0.0;  // position of the top-left corner, where the file gives one
  double y_offset_m = 0.0;
  std::size_t cropped_rows = 0;  // rows of an SEM data bar removed at the bottom
};

const char* to_string(Modality modality);

}  // namespace mrnav::reg
