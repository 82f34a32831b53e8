#include "classify/labelled_image.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "classify/color_space.hpp"
#include "core/error.hpp"
#include "core/opencv_adapt.hpp"
#include "core/staged_output.hpp"

namespace mrnav::classify {
namespace fs = std::filesystem;
namespace {

json::Json object_json(const LabelledObject& o) {
  json::Json j{{"class", o.class_name},
               {"centroid_px", {o.centroid_px[0], o.centroid_px[1]}},
               {"bbox_px", {o.bbox_px[0], o.bbox_px[1], o.bbox_px[2], o.bbox_px[3]}}};
  if (!o.extra.is_null()) j["extra"] = o.extra;
  return j;
}

LabelledObject read_object(const json::Json& j, const std::string& where, int width, int height) {
  json::ObjectReader r(j, where);
  LabelledObject o;
  o.class_name = r.required<std::string>("class");
  o.centroid_px = r.required<std::array<double, 2>>("centroid_px");
  o.bbox_px = r.required<std::array<int, 4>>("bbox_px");
  if (r.has("extra")) o.extra = r.child("extra");
  r.finish();
  if (o.class_name.empty()) throw Error(ErrorCode::kInvalidInput, where + ".class: empty");
  const auto& b = o.bbox_px;
  if (b[0] < 0 || b[1] < 0 || b[2] >= width || b[3] >= height || b[0] > b[2] || b[1] > b[3])
    throw Error(ErrorCode::kInvalidInput, where + ".bbox_px: not inside the " + std::to_string(width) + "x" + std::to_string(height) + " image");
  if (!(o.centroid_px[0] >= -0.5 && o.centroid_px[0] < width - 0.5 && o.centroid_px[1] >= -0.5 && o.centroid_px[1] < height - 0.5))
    throw Error(ErrorCode::kInvalidInput, where + ".centroid_px: outside the image");
  return o;
}

}  // namespace

void write_labelled_image(const LabelledImage& image, const fs::path& dir) {
  const auto& d = image.grey.dims();
  if (image.name.empty() || d[0] == 0 || d[1] == 0 || d[2] != 1)
    throw Error(ErrorCode::kInvalidInput, "labelled image \"" + image.name + "\": needs a name and one non-empty slice");
  cv::Mat png;
  json::Json meta{{"pixel_size_m", image.pixel_size_m}};
  if (image.rgb) {
    png = color_image_to_bgr8(*image.rgb).pixels;
  } else {
    const auto [lo_it, hi_it] = std::minmax_element(image.grey.voxels().begin(), image.grey.voxels().end());
    double lo = *lo_it, hi = *hi_it > *lo_it ? *hi_it : *lo_it + 1.0;
    if (image.value_range) {
      lo = (*image.value_range)[0];
      hi = (*image.value_range)[1];
      if (!(hi > lo)) throw Error(ErrorCode::kInvalidInput, "labelled image \"" + image.name + "\": value_range needs low < high");
    }
    png = window_to_u16(slice_image(image.grey, 0).pixels, lo, hi);
    meta["value_range"] = {lo, hi};
  }
  json::Json objects = json::Json::array();
  for (const auto& o : image.objects) objects.push_back(object_json(o));
  meta["objects"] = objects;
  fs::create_directories(dir);
  StagedPath png_path(dir / (image.name + ".png"), StagedPath::Kind::kFile);
  // The staging name may not end in .png: encode, then write the bytes.
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", png, bytes)) throw Error(ErrorCode::kDataLoss, png_path.final_path().string() + ": PNG encoding failed");
  std::ofstream(png_path.staging(), std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  StagedPath json_path(dir / (image.name + ".json"), StagedPath::Kind::kFile);
  std::ofstream(json_path.staging()) << meta.dump(1) << "\n";
  png_path.commit();
  json_path.commit();
}

std::vector<LabelledImage> read_labelled_images(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw Error(ErrorCode::kInvalidInput, dir.string() + ": not a folder");
  std::vector<fs::path> labels;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".json" && fs::exists(fs::path(e.path()).replace_extension(".png"))) labels.push_back(e.path());
  if (labels.empty()) throw Error(ErrorCode::kNotFound, dir.string() + ": no labelled image (NAME.png with NAME.json)");
  std::sort(labels.begin(), labels.end());
  std::vector<LabelledImage> out;
  for (const fs::path& label_path : labels) {
    const fs::path png_path = fs::path(label_path).replace_extension(".png");
    const cv::Mat png = read_image_file(png_path, cv::IMREAD_UNCHANGED);
    if (png.empty() || png.dims != 2) throw Error(ErrorCode::kInvalidInput, png_path.string() + ": not a readable 2D image");
    const json::Json meta = json::parse_file(label_path);
    const std::string where = label_path.string();
    json::ObjectReader r(meta, where);
    LabelledImage im;
    im.name = label_path.stem().string();
    r.optional("pixel_size_m", im.pixel_size_m);
    if (!(im.pixel_size_m >= 0) || !std::isfinite(im.pixel_size_m)) throw Error(ErrorCode::kInvalidInput, where + ".pixel_size_m: must be >= 0");
    std::array<double, 2> range{0.0, 1.0};
    const bool has_range = r.has("value_range");
    r.optional("value_range", range);
    const json::Json& objects = r.child("objects");
    r.finish();
    if (png.depth() != CV_16U && png.depth() != CV_8U) throw Error(ErrorCode::kInvalidInput, png_path.string() + ": 8- or 16-bit images only");
    Picture picture = picture_from_image(Image2D{png, {im.pixel_size_m, im.pixel_size_m}}, png_path.string());
    im.grey = std::move(picture.grey);
    im.rgb = std::move(picture.rgb);
    if (!im.rgb && has_range) {  // the stored range back from 0..1
      const float lo = static_cast<float>(range[0]), span = static_cast<float>(range[1] - range[0]);
      for (float& v : im.grey.voxels()) v = lo + span * v;
    }
    if (!objects.is_array()) throw Error(ErrorCode::kInvalidInput, where + ".objects: expected an array");
    for (std::size_t i = 0; i < objects.size(); ++i)
      im.objects.push_back(read_object(objects[i], where + ".objects[" + std::to_string(i) + "]", png.cols, png.rows));
    out.push_back(std::move(im));
  }
  return out;
}

std::vector<std::string> match_labels(const ComponentSet& components, const std::vector<LabelledObject>& objects) {
  const std::size_t nx = components.geometry.dims[0], ny = components.geometry.dims[1];
  std::vector<std::string> out(components.components.size());
  std::vector<std::array<double, 2>> centre(components.components.size(), {0.0, 0.0});
  for (std::size_t c = 0; c < components.components.size(); ++c) {
    double sx = 0, sy = 0, n = 0;
    for (const VoxelRun& run : components.components[c].runs) {
      const std::size_t x0 = run.start % nx, y = (run.start / nx) % ny;
      const double len = static_cast<double>(run.length);
      sx += len * (static_cast<double>(x0) + 0.5 * (len - 1));
      sy += len * static_cast<double>(y);
      n += len;
    }
    if (n > 0) centre[c] = {sx / n, sy / n};
  }
  auto distance2 = [&](std::size_t c, const LabelledObject& o) {
    const double dx = centre[c][0] - o.centroid_px[0], dy = centre[c][1] - o.centroid_px[1];
    return dx * dx + dy * dy;
  };
  // First the objects whose centroid pixel lies in a component.
  std::vector<double> best(out.size(), std::numeric_limits<double>::infinity());
  for (const LabelledObject& o : objects) {
    const long x = std::lround(o.centroid_px[0]), y = std::lround(o.centroid_px[1]);
    if (x < 0 || y < 0 || x >= static_cast<long>(nx) || y >= static_cast<long>(ny)) continue;
    const int c = components.component_at(static_cast<std::size_t>(x), static_cast<std::size_t>(y), 0);
    if (c < 0) continue;
    const auto ci = static_cast<std::size_t>(c);
    if (const double d2 = distance2(ci, o); d2 < best[ci]) {
      best[ci] = d2;
      out[ci] = o.class_name;
    }
  }
  // Then components still unlabelled whose centre lies in an object's box (a curved or hollow object).
  for (std::size_t c = 0; c < out.size(); ++c) {
    if (!out[c].empty()) continue;
    for (const LabelledObject& o : objects) {
      const auto& b = o.bbox_px;
      if (centre[c][0] >= b[0] - 0.5 && centre[c][0] <= b[2] + 0.5 && centre[c][1] >= b[1] - 0.5 && centre[c][1] <= b[3] + 0.5 &&
          distance2(c, o) < best[c]) {
        best[c] = distance2(c, o);
        out[c] = o.class_name;
      }
    }
  }
  return out;
}

}  // namespace mrnav::classify
