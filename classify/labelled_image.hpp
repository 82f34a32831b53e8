#pragma once
// A labelled 2D image folder: the training and test data of the 2D presets
// (cnt-sem, oocyte-om), written by the scene generators and read by
// `mrnav train --preset P --data DIR`. Per image NAME:
//   NAME.png   16-bit grey (the image's [min, max] or, with value_range, that
//              range mapped to 0..65535), or 8-bit RGB for a colour image;
//   NAME.json  {"pixel_size_m": 0 | s, "value_range": [lo, hi],
//               "objects": [{"class": "cnt", "centroid_px": [x, y],
//                            "bbox_px": [x0, y0, x1, y1], "extra": {...}}, ...]}
// x is the column, y the row; bbox corners inclusive.

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "classify/color_image.hpp"
#include "classify/connected_components.hpp"
#include "classify/picture.hpp"  // image_plane_geometry: the grid of every image here
#include "core/json.hpp"
#include "core/volume.hpp"

namespace mrnav::classify {

struct LabelledObject {
  std::string class_name;               // "cnt", "debris", "viable", "defect", ...
  std::array<double, 2> centroid_px{};  // x (column), y (row)
  std::array<int, 4> bbox_px{};         // x0, y0, x1, y1 inclusive
  json::Json extra;                     // further ground truth (length_m, endpoints_px, ...); null when none
};

struct LabelledImage {
  std::string name;                  // the file stem
  Volume<float> grey;                // one slice; spacing = pixel size (1 mm when unknown)
  std::optional<ColorImage> rgb;     // planes in [0, 1] when the image is colour
  double pixel_size_m = 0.0;         // 0: unknown
  std::vector<LabelledObject> objects;
  // Grey PNG: this range maps to 0..65535 (default: the image's min..max); [0, 1] keeps a
  // stream's frames on one scale that image-sequence readers take as they are.
  std::optional<std::array<double, 2>> value_range;
};

// Writes NAME.png and NAME.json into `dir` (created), each staged: nothing half-written.
void write_labelled_image(const LabelledImage& image, const std::filesystem::path& dir);

// Every NAME.json with its NAME.png in `dir`, sorted by name. The grey image
// of a colour PNG is its mean of R, G and B. Throws mrnav::Error(kInvalidInput)
// naming the file for a missing or unreadable image, bad JSON, or an object
// outside the image; kNotFound when `dir` holds no labelled image.
std::vector<LabelledImage> read_labelled_images(const std::filesystem::path& dir);

// The label of each component: the labelled object whose centroid pixel lies
// in it (the nearest centroid to the component's when several do); else the
// object whose bbox holds the component's centroid; "" when none.
std::vector<std::string> match_labels(const ComponentSet& components, const std::vector<LabelledObject>& objects);

}  // namespace mrnav::classify
