#pragma once
// A decoded 2D picture (cv::imread of a PNG, JPEG or TIFF) as the classify
// pipelines take it: a grey one-slice volume and, for colour pictures, the
// R, G, B planes, all on one grid (image_plane_geometry). Every 2D reader
// (labelled folders, frame sources, `mrnav classify`) goes through here, so a
// colour picture's grey image and its planes never land on different grids.

#include <optional>
#include <string>

#include "classify/color_image.hpp"
#include "core/opencv_adapt.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

// The grid of a 2D image: one slice of width x height pixels of side pixel_size_m (1 mm when <= 0,
// unknown), origin 0, identity direction; the slice is as thick as a pixel is wide.
VolumeGeometry image_plane_geometry(int width, int height, double pixel_size_m);

struct Picture {
  Volume<float> grey;            // 8-bit / 255, 16-bit / 65535, float as given; colour: mean of R, G, B
  std::optional<ColorImage> rgb; // colour pictures: planes in [0, 1]
};

// `image.pixels` of 1, 3 (BGR) or 4 (BGRA, alpha dropped) channels of 8 or 16 bits or float, on
// image_plane_geometry with `image.geometry.pixel_width_m`. Throws mrnav::Error(kInvalidInput)
// naming `where` for an empty image, another channel count or depth, or colour floats outside [0, 1].
Picture picture_from_image(const Image2D& image, const std::string& where);

}  // namespace mrnav::classify
