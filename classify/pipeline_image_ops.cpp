// The pipeline's sources and image-to-image ops: input, rgb_input, hsv,
// hsv_channel, gaussian, median, ground_plane, running_background.

#include "classify/color_space.hpp"
#include "classify/filters.hpp"
#include "classify/ground_plane.hpp"
#include "classify/histogram.hpp"
#include "classify/internal/pipeline_graph.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

// The kinds below are written with designated initializers that name only what each needs.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace mrnav::classify::detail {
namespace {

ImageValue made(Volume<float> image) { return {std::make_shared<const Volume<float>>(std::move(image)), std::nullopt}; }

Params no_params(ParamReader&, const std::vector<std::string>&) { return InputParams{}; }

}  // namespace

NodeOp input_op() {
  return make_op<InputParams>(
      {.name = "input", .inputs = {}, .output = PortType::kImage, .params = {}, .role = NodeRole::kGreyInput,
       .doc = "the grey image or volume given to run()"},
      no_params, [](const InputParams&, NodeRun& run) -> std::optional<Value> {
        // Refuses empty, constant and non-finite images.
        const auto range = require_segmentable(run.grey->voxels(), run.where);
        return ImageValue{std::shared_ptr<const Volume<float>>(run.grey, [](const Volume<float>*) {}), range};
      });
}

NodeOp rgb_input_op() {
  return make_op<InputParams>(
      {.name = "rgb_input", .inputs = {}, .output = PortType::kRgb, .params = {}, .role = NodeRole::kColorInput,
       .doc = "the R, G, B planes in [0, 1] given to run() as a ColorImage"},
      no_params, [](const InputParams&, NodeRun& run) -> std::optional<Value> {
        const ColorImage& rgb = *run.rgb;
        const auto& d = rgb.planes[0].dims();
        if (rgb.planes[0].voxels().empty()) throw Error(ErrorCode::kInvalidInput, run.where + ": empty image (no pixels)");
        for (const auto& plane : rgb.planes) {
          if (plane.dims() != d) throw Error(ErrorCode::kInvalidInput, run.where + ": the R, G, B planes differ in size");
          for (float v : plane.voxels()) {
            if (!(v >= 0.0f && v <= 1.0f)) throw Error(ErrorCode::kInvalidInput, run.where + ": a colour value outside [0, 1] (or NaN)");
          }
        }
        return ColorValue{std::shared_ptr<const ColorImage>(&rgb, [](const ColorImage*) {})};
      });
}

NodeOp hsv_op() {
  return make_op<InputParams>(
      {.name = "hsv", .inputs = {{"rgb", PortType::kRgb}}, .output = PortType::kHsv, .params = {},
       .doc = "OpenCV's HSV (color_space.hpp): H in degrees, S, V"},
      no_params, [](const InputParams&, NodeRun& run) -> std::optional<Value> {
        return ColorValue{std::make_shared<const ColorImage>(rgb_to_hsv(*std::get<ColorValue>(run.input("rgb")).planes))};
      });
}

NodeOp hsv_channel_op() {
  return make_op<HsvChannelParams>(
      {.name = "hsv_channel", .inputs = {{"hsv", PortType::kHsv}}, .output = PortType::kImage,
       .params = {{.name = "channel", .type = ParamType::kString, .default_value = "v", .choices = {"h", "s", "v"},
                   .doc = "hue, saturation or value"}},
       .doc = "one plane of an HSV image"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        const std::string channel = r.get<std::string>("channel");
        return HsvChannelParams{channel == "h" ? 0u : channel == "s" ? 1u : 2u};
      },
      [](const HsvChannelParams& p, NodeRun& run) -> std::optional<Value> {
        return made(std::get<ColorValue>(run.input("hsv")).planes->planes[p.channel]);
      });
}

NodeOp gaussian_op() {
  return make_op<GaussianParams>(
      {.name = "gaussian", .inputs = {{"image", PortType::kImage}}, .output = PortType::kImage,
       .params = {{.name = "sigma_mm", .type = ParamType::kNumber, .default_value = 1.0, .unit = "mm", .range = {.min = 0.0},
                   .doc = "the kernel's standard deviation"},
                  {.name = "sigma_voxels", .type = ParamType::kNumber, .unit = "voxels", .range = {.min = 0.0},
                   .doc = "instead of sigma_mm: per axis, in-plane in 2D (absent or 0: sigma_mm)"}},
       .doc = "Gaussian smoothing"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        if (r.given("sigma_mm") && r.given("sigma_voxels"))
          throw Error(ErrorCode::kInvalidInput, r.where() + ": give sigma_mm or sigma_voxels, not both");
        return GaussianParams{r.get<double>("sigma_mm"), r.get<double>("sigma_voxels")};
      },
      [](const GaussianParams& p, NodeRun& run) -> std::optional<Value> {
        const Volume<float>& in = run.image("image");
        return made(p.sigma_voxels > 0.0 ? gaussian_filter_voxels(in, p.sigma_voxels) : gaussian_filter(in, units::mm_to_m(p.sigma_mm)));
      });
}

NodeOp median_op() {
  return make_op<MedianParams>(
      {.name = "median", .inputs = {{"image", PortType::kImage}}, .output = PortType::kImage,
       .params = {{.name = "radius_voxels", .type = ParamType::kInteger, .default_value = 1, .unit = "voxels", .range = {.min = 0.0},
                   .doc = "half the window's width"}},
       .doc = "median filter"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params { return MedianParams{r.get<std::size_t>("radius_voxels")}; },
      [](const MedianParams& p, NodeRun& run) -> std::optional<Value> { return made(median_filter(run.image("image"), p.radius_voxels)); });
}

NodeOp ground_plane_op() {
  return make_op<GroundPlaneParams>(
      {.name = "ground_plane", .inputs = {{"image", PortType::kImage}, {"mask", PortType::kMask, true}}, .output = PortType::kImage,
       .params = {{.name = "order", .type = ParamType::kInteger, .default_value = 2, .range = {.min = 1.0, .max = 2.0},
                   .doc = "the polynomial's order"},
                  {.name = "fit", .type = ParamType::kString, .default_value = "outside_mask", .choices = {"outside_mask", "inside_mask"},
                   .doc = "outside_mask: the mask marks objects, the fit uses the rest; no mask: all voxels"}},
       .doc = "subtracts a fitted polynomial background"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        return GroundPlaneParams{r.get<int>("order"), r.get<std::string>("fit") == "outside_mask"};
      },
      [](const GroundPlaneParams& p, NodeRun& run) -> std::optional<Value> {
        const Volume<float>& img = run.image("image");
        std::optional<Mask> fit;
        if (run.connected("mask")) {
          const Mask& m = std::get<MaskValue>(run.input("mask")).mask;
          if (m.dims() != img.dims()) throw Error(ErrorCode::kInvalidInput, run.where + ": mask and image grids differ");
          fit = m;
          for (auto& v : fit->voxels()) v = (v != 0) != p.fit_outside_mask ? 1 : 0;
        }
        const GroundPlane plane = fit_ground_plane(img, p.order, fit ? &*fit : nullptr);
        return made(subtract_ground_plane(img, plane));
      });
}

NodeOp running_background_op() {
  return make_op<RunningBackgroundParams>(
      {.name = "running_background", .inputs = {{"image", PortType::kImage}}, .output = PortType::kImage,
       .params = {{.name = "alpha", .type = ParamType::kNumber, .default_value = 0.05, .range = {.min = 0.0, .max = 1.0, .min_open = true},
                   .doc = "the running average's weight of the new frame"},
                  {.name = "level", .type = ParamType::kNumber, .default_value = 0.0, .doc = "added to frame - average"}},
       .doc = "frame - running average + level; the average lives in the PipelineState"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        return RunningBackgroundParams{r.get<double>("alpha"), r.get<double>("level")};
      },
      [](const RunningBackgroundParams& p, NodeRun& run) -> std::optional<Value> {
        if (!run.state)
          throw Error(ErrorCode::kInvalidInput, run.where + ": running_background keeps frames between runs: run() needs a PipelineState");
        auto it = run.state->running_backgrounds.try_emplace(run.node.name, p.alpha).first;
        const Volume<float>& img = run.image("image");
        if (!it->second.empty() && it->second.background().dims() != img.dims()) {
          throw Error(ErrorCode::kInvalidInput, run.where + ": the frame's dims differ from the earlier frames'");
        }
        return made(it->second.subtract_and_update(img, static_cast<float>(p.level)));
      });
}

}  // namespace mrnav::classify::detail
