#include "classify/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>
#include <variant>

#include "classify/border_detach.hpp"
#include "classify/color_space.hpp"
#include "classify/edges.hpp"
#include "classify/filters.hpp"
#include "classify/ground_plane.hpp"
#include "classify/histogram.hpp"
#include "classify/preset_cnt_sem.hpp"
#include "classify/preset_oocyte_om.hpp"
#include "classify/threshold.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

constexpr int kPipelineVersion = 1;

struct InputParams {};
struct GaussianParams {
  double sigma_mm = 1.0;
  double sigma_voxels = 0.0;  // > 0: sigma in voxels instead of sigma_mm
};
struct MedianParams {
  std::size_t radius_voxels = 1;
};
struct ThresholdParams {
  std::string method = "otsu";
  double value = 0.0;
  std::size_t bins = 256;
  std::string foreground = "above";
  double min_contrast_sigmas = 0.0;  // > 0: the threshold at least this many robust sigmas from the median
  double max_contrast_sigmas = 0.0;  // > 0: the threshold at most this many robust sigmas from the median
};
struct EmParams {
  GmmOptions gmm;
  std::size_t bins = 1024;
  std::string mask = "outliers";
  std::string reference = "heaviest";
  double separation_sigmas = 4.0;
  // < 1: a uniform-init fit whose heaviest class holds more than this fraction of the voxels is
  // refitted from quantiles (run_em says why); 1: never.
  double degenerate_weight = 1.0;
  // When separation_sigmas below the reference mean reach the darkest class's mean, and that class lies
  // more than separation_sigmas of its own sigma below the reference, also mask the bins below the
  // reference mean that a darker class (air, voids) explains best: a reference class as wide as its
  // distance from the air (thick-slice SSFSE, bSSFP) otherwise keeps the voids (run_em says why).
  bool darker_classes_masked = false;
};
struct ComponentParams {
  Connectivity connectivity = Connectivity::k26;
  std::size_t min_voxels = 1;
  double min_volume_mm3 = 0.0;
  int detach_border_voxels = 0;  // classify/border_detach.hpp; 0: plain labelling
};
struct FillParams {
  Connectivity connectivity = Connectivity::k26;
};
struct FeatureParams {
  std::vector<std::string> features;
  double magnification = 1.0;
  double bending_smoothing = 0.8;
  GlcmOptions glcm;
  std::vector<double> scales;  // per feature (features order), 1 when not named
};
struct SvmParams {
  std::vector<std::pair<std::string, int>> classes;  // name -> model label; empty: labels are their own names
};
struct HsvChannelParams {
  std::size_t channel = 2;  // h, s, v
};
struct GroundPlaneParams {
  int order = 2;
  bool fit_outside_mask = true;
};
struct RunningBackgroundParams {
  double alpha = 0.05;
  double level = 0.0;
};
struct CannyParams {
  CannyOptions options;
};
struct CalibratedThresholdParams {
  double value = 0.0;
  std::string roi = "tube";
  std::array<std::size_t, 4> roi_px{0, 0, 0, 0};
  std::size_t margin_px = 8;
};

using Params = std::variant<InputParams, GaussianParams, MedianParams, ThresholdParams, EmParams, ComponentParams,
                            FillParams, FeatureParams, SvmParams, HsvChannelParams, GroundPlaneParams,
                            RunningBackgroundParams, CannyParams, CalibratedThresholdParams>;

struct PortSpec {
  std::string name;
  PortType type;
  bool optional = false;
};

struct OpSpec {
  std::string name;
  std::vector<PortSpec> inputs;
  PortType output;
};

const std::vector<OpSpec>& op_specs() {
  static const std::vector<OpSpec> specs{
      {"input", {}, PortType::kImage},
      {"gaussian", {{"image", PortType::kImage}}, PortType::kImage},
      {"median", {{"image", PortType::kImage}}, PortType::kImage},
      {"threshold", {{"image", PortType::kImage}}, PortType::kMask},
      {"em_segment", {{"image", PortType::kImage}}, PortType::kMask},
      {"fill_holes", {{"mask", PortType::kMask}}, PortType::kMask},
      {"connected_components", {{"mask", PortType::kMask}}, PortType::kObjects},
      {"features", {{"objects", PortType::kObjects}, {"image", PortType::kImage}, {"hsv", PortType::kHsv, true}}, PortType::kFeatures},
      {"svm", {{"features", PortType::kFeatures}}, PortType::kDetections},
      {"rgb_input", {}, PortType::kRgb},
      {"hsv", {{"rgb", PortType::kRgb}}, PortType::kHsv},
      {"hsv_channel", {{"hsv", PortType::kHsv}}, PortType::kImage},
      {"ground_plane", {{"image", PortType::kImage}, {"mask", PortType::kMask, true}}, PortType::kImage},
      {"running_background", {{"image", PortType::kImage}}, PortType::kImage},
      {"canny", {{"image", PortType::kImage}}, PortType::kMask},
      {"calibrated_threshold", {{"image", PortType::kImage}}, PortType::kMask},
  };
  return specs;
}

const OpSpec* find_op(const std::string& name) {
  for (const auto& s : op_specs()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

template <typename T>
void one_of(const T& value, std::initializer_list<T> allowed, const std::string& where) {
  if (std::find(allowed.begin(), allowed.end(), value) != allowed.end()) return;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
  throw Error(ErrorCode::kInvalidInput, where + ": \"" + std::string(value) + "\" is not one of " + list);
}

Params parse_params(const std::string& op, const json::Json& params, const std::string& where) {
  json::ObjectReader r(params, where);
  Params out;
  if (op == "input") {
    out = InputParams{};
  } else if (op == "gaussian") {
    GaussianParams p;
    r.optional("sigma_mm", p.sigma_mm);
    r.optional("sigma_voxels", p.sigma_voxels);
    if (!(p.sigma_mm >= 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".sigma_mm: must be >= 0");
    if (!(p.sigma_voxels >= 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".sigma_voxels: must be >= 0");
    if (r.has("sigma_mm") && r.has("sigma_voxels")) throw Error(ErrorCode::kInvalidInput, where + ": give sigma_mm or sigma_voxels, not both");
    out = p;
  } else if (op == "median") {
    MedianParams p;
    r.optional("radius_voxels", p.radius_voxels);
    out = p;
  } else if (op == "threshold") {
    ThresholdParams p;
    r.optional("method", p.method);
    r.optional("value", p.value);
    r.optional("bins", p.bins);
    r.optional("foreground", p.foreground);
    r.optional("min_contrast_sigmas", p.min_contrast_sigmas);
    r.optional("max_contrast_sigmas", p.max_contrast_sigmas);
    one_of<std::string>(p.method, {"fixed", "otsu", "kapur"}, where + ".method");
    if (!(p.min_contrast_sigmas >= 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".min_contrast_sigmas: must be >= 0");
    if (!(p.max_contrast_sigmas >= 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".max_contrast_sigmas: must be >= 0");
    if (p.max_contrast_sigmas > 0.0 && p.max_contrast_sigmas < p.min_contrast_sigmas) {
      throw Error(ErrorCode::kInvalidInput, where + ": max_contrast_sigmas must be >= min_contrast_sigmas");
    }
    one_of<std::string>(p.foreground, {"above", "below"}, where + ".foreground");
    if (p.method == "fixed" && !r.has("value")) throw Error(ErrorCode::kInvalidInput, where + ": method fixed needs \"value\"");
    out = p;
  } else if (op == "em_segment") {
    EmParams p;
    std::string init = "uniform";
    r.optional("classes", p.gmm.classes);
    r.optional("bins", p.bins);
    r.optional("init", init);
    r.optional("max_iterations", p.gmm.max_iterations);
    r.optional("mask", p.mask);
    r.optional("reference", p.reference);
    r.optional("separation_sigmas", p.separation_sigmas);
    r.optional("degenerate_weight", p.degenerate_weight);
    r.optional("darker_classes_masked", p.darker_classes_masked);
    if (!(p.degenerate_weight > 0.5 && p.degenerate_weight <= 1.0))
      throw Error(ErrorCode::kInvalidInput, where + ".degenerate_weight: must be in (0.5, 1]");
    one_of<std::string>(init, {"uniform", "quantiles"}, where + ".init");
    one_of<std::string>(p.mask, {"outliers", "below", "above"}, where + ".mask");
    one_of<std::string>(p.reference, {"heaviest", "heaviest_signal"}, where + ".reference");
    p.gmm.init = init == "uniform" ? GmmInit::kUniform : GmmInit::kQuantiles;
    if (p.gmm.classes < 2) throw Error(ErrorCode::kInvalidInput, where + ".classes: need >= 2 classes");
    if (!(p.separation_sigmas >= 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".separation_sigmas: must be >= 0");
    out = p;
  } else if (op == "connected_components") {
    ComponentParams p;
    int neighbours = 26;
    r.optional("connectivity", neighbours);
    r.optional("min_voxels", p.min_voxels);
    r.optional("min_volume_mm3", p.min_volume_mm3);
    r.optional("detach_border_voxels", p.detach_border_voxels);
    if (p.detach_border_voxels < 0 || p.detach_border_voxels > 8)
      throw Error(ErrorCode::kInvalidInput, where + ".detach_border_voxels: must be 0..8");
    p.connectivity = connectivity_from_int(neighbours);
    out = p;
  } else if (op == "fill_holes") {
    FillParams p;
    int neighbours = 26;
    r.optional("connectivity", neighbours);
    p.connectivity = connectivity_from_int(neighbours);
    out = p;
  } else if (op == "features") {
    FeatureParams p;
    p.features = r.required<std::vector<std::string>>("features");
    check_feature_names(p.features, where + ".features");
    r.optional("magnification", p.magnification);
    r.optional("bending_smoothing", p.bending_smoothing);
    r.optional("glcm_levels", p.glcm.levels);
    std::vector<std::vector<int>> offsets;
    if (r.has("glcm_offsets")) {
      r.optional("glcm_offsets", offsets);
      p.glcm.offsets.clear();
      for (const auto& o : offsets) {
        if ((o.size() != 2 && o.size() != 3) || std::all_of(o.begin(), o.end(), [](int v) { return v == 0; })) {
          throw Error(ErrorCode::kInvalidInput, where + ".glcm_offsets: each offset is a nonzero [dx, dy] or [dx, dy, dz]");
        }
        p.glcm.offsets.push_back({o[0], o[1], o.size() == 3 ? o[2] : 0});
      }
      if (p.glcm.offsets.empty()) throw Error(ErrorCode::kInvalidInput, where + ".glcm_offsets: no offsets");
    }
    if (!(p.magnification > 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".magnification: must be > 0");
    if (!(p.bending_smoothing > 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".bending_smoothing: must be > 0");
    if (p.glcm.levels < 2 || p.glcm.levels > 256) throw Error(ErrorCode::kInvalidInput, where + ".glcm_levels: must be 2..256");
    std::map<std::string, double> scales;
    r.optional("scales", scales);
    p.scales.assign(p.features.size(), 1.0);
    for (const auto& [name, factor] : scales) {
      const auto at = std::find(p.features.begin(), p.features.end(), name);
      if (at == p.features.end()) throw Error(ErrorCode::kInvalidInput, where + ".scales: \"" + name + "\" is not in the feature list");
      if (!(std::isfinite(factor) && factor != 0.0)) throw Error(ErrorCode::kInvalidInput, where + ".scales." + name + ": must be finite and nonzero");
      p.scales[static_cast<std::size_t>(at - p.features.begin())] = factor;
    }
    out = p;
  } else if (op == "rgb_input") {
    out = InputParams{};
  } else if (op == "hsv") {
    out = InputParams{};
  } else if (op == "hsv_channel") {
    HsvChannelParams p;
    std::string channel = "v";
    r.optional("channel", channel);
    one_of<std::string>(channel, {"h", "s", "v"}, where + ".channel");
    p.channel = channel == "h" ? 0 : channel == "s" ? 1 : 2;
    out = p;
  } else if (op == "ground_plane") {
    GroundPlaneParams p;
    std::string fit = "outside_mask";
    r.optional("order", p.order);
    r.optional("fit", fit);
    if (p.order != 1 && p.order != 2) throw Error(ErrorCode::kInvalidInput, where + ".order: must be 1 or 2");
    one_of<std::string>(fit, {"outside_mask", "inside_mask"}, where + ".fit");
    p.fit_outside_mask = fit == "outside_mask";
    out = p;
  } else if (op == "running_background") {
    RunningBackgroundParams p;
    r.optional("alpha", p.alpha);
    r.optional("level", p.level);
    if (!(p.alpha > 0.0 && p.alpha <= 1.0)) throw Error(ErrorCode::kInvalidInput, where + ".alpha: must be in (0, 1]");
    out = p;
  } else if (op == "canny") {
    CannyParams p;
    p.options.low = r.required<double>("low");
    p.options.high = r.required<double>("high");
    r.optional("l2_gradient", p.options.l2_gradient);
    if (!(p.options.low >= 0.0 && p.options.high >= p.options.low)) {
      throw Error(ErrorCode::kInvalidInput, where + ": need 0 <= low <= high");
    }
    out = p;
  } else if (op == "calibrated_threshold") {
    CalibratedThresholdParams p;
    p.value = r.required<double>("value");
    r.optional("roi", p.roi);
    r.optional("margin_px", p.margin_px);
    one_of<std::string>(p.roi, {"tube", "rect", "all"}, where + ".roi");
    if (r.has("roi_px")) {
      std::vector<std::size_t> rect;
      r.optional("roi_px", rect);
      if (rect.size() != 4 || rect[0] > rect[2] || rect[1] > rect[3]) {
        throw Error(ErrorCode::kInvalidInput, where + ".roi_px: expected [x0, y0, x1, y1] with x0 <= x1, y0 <= y1");
      }
      std::copy(rect.begin(), rect.end(), p.roi_px.begin());
    }
    if ((p.roi == "rect") != r.has("roi_px")) throw Error(ErrorCode::kInvalidInput, where + ": roi_px goes with roi \"rect\" (and only with it)");
    if (!std::isfinite(p.value)) throw Error(ErrorCode::kInvalidInput, where + ".value: must be finite");
    out = p;
  } else {
    SvmParams p;
    if (r.has("classes")) {
      const json::Json& c = r.child("classes");
      if (!c.is_object() || c.empty()) throw Error(ErrorCode::kInvalidInput, where + ".classes: expected an object {name: label}");
      for (auto it = c.begin(); it != c.end(); ++it) {
        if (!it.value().is_number_integer()) throw Error(ErrorCode::kInvalidInput, where + ".classes." + it.key() + ": expected an integer label");
        const int label = it.value().get<int>();
        for (const auto& [other, l] : p.classes)
          if (l == label) throw Error(ErrorCode::kInvalidInput, where + ".classes: \"" + other + "\" and \"" + it.key() + "\" share label " + std::to_string(label));
        p.classes.emplace_back(it.key(), label);
      }
    }
    out = p;
  }
  r.finish();
  return out;
}

struct Node {
  std::string name;
  std::string op;
  std::vector<std::pair<std::string, std::string>> inputs;  // port -> producing node, in the op's port order
  json::Json params_json;                                   // as given (for saving)
  Params params;
};

// Values flowing along the edges.
struct MaskValue {
  Mask mask;
  SegmentationSummary summary;
};
struct ObjectsValue {
  ComponentSet components;
  SegmentationSummary summary;
};
struct FeaturesValue {
  PipelineResult result;
};
// Images are shared, not copied: the input is borrowed from the caller. The
// input's range is known once checked, which saves segmentation a pass.
struct ImageValue {
  std::shared_ptr<const Volume<float>> image;
  std::optional<std::pair<float, float>> range;
};

IntensityHistogram histogram_of(const ImageValue& in, std::size_t bins, const std::string& where) {
  if (!in.range) return make_histogram(in.image->voxels(), bins, where);
  if (bins < 2) throw Error(ErrorCode::kInvalidInput, where + ": histogram needs at least 2 bins, got " + std::to_string(bins));
  return make_histogram_in_range(in.image->voxels(), bins, in.range->first, in.range->second);
}
// Colour planes: RGB from the caller (borrowed) or HSV made by a node.
struct ColorValue {
  std::shared_ptr<const ColorImage> planes;
};
using Value = std::variant<ImageValue, MaskValue, ObjectsValue, FeaturesValue, ColorValue>;

MaskValue run_canny(const Volume<float>& image, const CannyParams& p) {
  MaskValue out{canny_edges(image, p.options), {}};
  out.summary.method = "canny";
  double outside_sum = 0.0;
  for (std::size_t i = 0; i < image.voxels().size(); ++i) {
    out.summary.masked_voxels += out.mask.voxels()[i];
    outside_sum += out.mask.voxels()[i] ? 0.0 : image.voxels()[i];
  }
  const std::size_t outside = image.voxels().size() - out.summary.masked_voxels;
  out.summary.reference_intensity = outside ? outside_sum / static_cast<double>(outside) : 0.0;
  return out;
}

// Float keys ordered as the values are (for bisection over floats).
std::uint32_t ordered_key(float f) {
  std::uint32_t u = 0;
  std::memcpy(&u, &f, sizeof u);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}
float from_ordered_key(std::uint32_t k) {
  const std::uint32_t u = (k & 0x80000000u) ? (k & 0x7fffffffu) : ~k;
  float f = 0.0f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// Sets mask voxel i to masked_bin[bin of voxel i]; the summary gets the
// count and the mean of the unmasked voxels (the reference intensity).
void apply_bin_mask(const Volume<float>& image, const IntensityHistogram& h, const std::vector<std::uint8_t>& masked_bin,
                    Mask& mask, SegmentationSummary& summary) {
  const IntensityHistogram::Binner bin(h);
  const float* v = image.voxels().data();
  std::uint8_t* m = mask.voxels().data();
  const std::size_t n = image.voxels().size();
  double outside_sum = 0.0;
  std::size_t masked = 0;
  // The usual mask (EM outliers, below or above the reference class) leaves one run of bins
  // [first, last] unmasked. A voxel's bin grows monotonically with its value, so that run is
  // the value interval [lo, hi] between the run's first and last float (found by bisection
  // with the same binner): compare values instead of binning each voxel (vectorises; the
  // same mask bit for bit), and sum in independent lanes (no chain of dependent adds).
  const auto first = std::find(masked_bin.begin(), masked_bin.end(), std::uint8_t{0});
  const auto last = std::find(masked_bin.rbegin(), masked_bin.rend(), std::uint8_t{0});
  const bool one_run = first != masked_bin.end() && std::all_of(masked_bin.begin(), first, [](std::uint8_t b) { return b != 0; }) &&
                       std::all_of(masked_bin.rbegin(), last, [](std::uint8_t b) { return b != 0; }) &&
                       std::all_of(first, last.base(), [](std::uint8_t b) { return b == 0; });
  if (one_run) {
    const auto b_first = static_cast<std::size_t>(first - masked_bin.begin());
    const auto b_last = static_cast<std::size_t>(last.base() - masked_bin.begin()) - 1;
    const std::uint32_t k_min = ordered_key(h.min_value), k_max = ordered_key(h.max_value);
    float lo = -std::numeric_limits<float>::infinity(), hi = std::numeric_limits<float>::infinity();
    if (b_first > 0) {  // the smallest float of the range whose bin is >= b_first
      std::uint32_t a = k_min, b = k_max;
      while (a < b) {
        const std::uint32_t mid = a + (b - a) / 2;
        if (bin(from_ordered_key(mid)) >= b_first) b = mid;
        else a = mid + 1;
      }
      lo = from_ordered_key(a);
    }
    if (b_last + 1 < h.bins()) {  // the largest float of the range whose bin is <= b_last
      std::uint32_t a = k_min, b = k_max;
      while (a < b) {
        const std::uint32_t mid = a + (b - a + 1) / 2;
        if (bin(from_ordered_key(mid)) <= b_last) a = mid;
        else b = mid - 1;
      }
      hi = from_ordered_key(a);
    }
    constexpr std::size_t kLanes = 8;
    double lane_sum[kLanes] = {};
    std::size_t i = 0;
    for (; i + kLanes <= n; i += kLanes) {
      for (std::size_t l = 0; l < kLanes; ++l) {
        const float x = v[i + l];
        const bool out = x < lo || x > hi;
        m[i + l] = out;
        masked += out;
        lane_sum[l] += out ? 0.0 : double(x);
      }
    }
    for (; i < n; ++i) {
      const bool out = v[i] < lo || v[i] > hi;
      m[i] = out;
      masked += out;
      outside_sum += out ? 0.0 : double(v[i]);
    }
    for (const double s : lane_sum) outside_sum += s;
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t flag = masked_bin[bin(v[i])];
      m[i] = flag;
      masked += flag;
      outside_sum += flag ? 0.0 : v[i];
    }
  }
  summary.masked_voxels = masked;
  const std::size_t outside = image.voxels().size() - masked;
  summary.reference_intensity = outside ? outside_sum / static_cast<double>(outside) : 0.0;
}

MaskValue run_threshold(const ImageValue& in, const ThresholdParams& p, const std::string& where) {
  const Volume<float>& image = *in.image;
  // A fixed threshold needs no histogram, so it also takes a constant image
  // (a running_background's first frame is flat at its level).
  ThresholdResult t;
  if (p.method == "fixed") {
    for (float v : image.voxels()) {
      if (!std::isfinite(v)) throw Error(ErrorCode::kInvalidInput, where + ": the image holds a non-finite value");
    }
    t.threshold = p.value;
  } else {
    const IntensityHistogram h = histogram_of(in, p.bins, where);
    t = p.method == "otsu" ? otsu_threshold(h) : kapur_threshold(h);
    if (p.min_contrast_sigmas > 0.0 || p.max_contrast_sigmas > 0.0) {
      const RobustLevel level = robust_level(h);
      const double side = p.foreground == "above" ? 1.0 : -1.0;
      // The ceiling: a split pulled far out by bright objects (large debris)
      // comes back to max_contrast_sigmas, so faint objects stay above it.
      if (p.max_contrast_sigmas > 0.0) {
        const double ceiling = level.median + side * p.max_contrast_sigmas * level.sigma;
        t.threshold = side > 0.0 ? std::min(t.threshold, ceiling) : std::max(t.threshold, ceiling);
      }
      // The noise floor: a split inside the substrate's noise (an image of
      // bare substrate) moves out to min_contrast_sigmas robust sigmas.
      if (p.min_contrast_sigmas > 0.0) {
        const double floor = level.median + side * p.min_contrast_sigmas * level.sigma;
        t.threshold = side > 0.0 ? std::max(t.threshold, floor) : std::min(t.threshold, floor);
      }
    }
  }
  MaskValue out{Mask(image.geometry(), 0), {}};
  out.summary.method = p.method;
  out.summary.threshold = t.threshold;
  // Branch-free in float (vectorises): for a float v, v > t exactly when v >
  // the largest float <= t. Eight partial sums of the background, in double.
  auto cut = static_cast<float>(t.threshold);
  if (static_cast<double>(cut) > t.threshold) cut = std::nextafter(cut, -std::numeric_limits<float>::infinity());
  const std::uint8_t above = p.foreground == "above" ? 1 : 0;
  const float* v = image.voxels().data();
  std::uint8_t* m = out.mask.voxels().data();
  const std::size_t n = image.voxels().size();
  constexpr std::size_t kLanes = 8;
  double outside[kLanes] = {};
  std::size_t masked = 0, i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    for (std::size_t l = 0; l < kLanes; ++l) {
      const std::uint8_t fg = static_cast<std::uint8_t>((v[i + l] > cut) == (above != 0));
      m[i + l] = fg;
      masked += fg;
      outside[l] += fg ? 0.0 : static_cast<double>(v[i + l]);
    }
  }
  for (; i < n; ++i) {
    const std::uint8_t fg = static_cast<std::uint8_t>((v[i] > cut) == (above != 0));
    m[i] = fg;
    masked += fg;
    outside[0] += fg ? 0.0 : static_cast<double>(v[i]);
  }
  double outside_sum = 0.0;
  for (const double s : outside) outside_sum += s;
  out.summary.masked_voxels = masked;
  const std::size_t background = n - masked;
  out.summary.reference_intensity = background ? outside_sum / static_cast<double>(background) : 0.0;
  return out;
}

MaskValue run_em(const ImageValue& in, const EmParams& p, const std::string& where) {
  const Volume<float>& image = *in.image;
  const IntensityHistogram h = histogram_of(in, p.bins, where);
  GmmFit fit = fit_gaussian_mixture(h, p.gmm);
  if (p.degenerate_weight < 1.0 && p.gmm.init == GmmInit::kUniform) {
    // One class holding nearly every voxel: from means spread evenly over the range, EM can settle
    // with one class over air and tissue together and the others on a small bright structure (fat in
    // GRE); the reference is then that structure and nearly the whole volume is masked. Refit from
    // the quantiles, which start a class in each of the populous intensity ranges.
    const auto heaviest = [](const GmmFit& f) {
      double w = 0.0;
      for (const GaussianClass& c : f.classes) w = std::max(w, c.weight);
      return w;
    };
    if (heaviest(fit) > p.degenerate_weight) {
      GmmOptions quantiles = p.gmm;
      quantiles.init = GmmInit::kQuantiles;
      GmmFit refit = fit_gaussian_mixture(h, quantiles);
      if (heaviest(refit) < heaviest(fit)) fit = std::move(refit);
    }
  }
  const std::size_t k = fit.classes.size();
  // The reference class: the heaviest, or the heaviest above the lowest
  // (MRI: air and voids form the lowest class and may outweigh the tissue).
  const std::size_t first = p.reference == "heaviest_signal" ? 1 : 0;
  std::size_t reference = first;
  for (std::size_t c = first; c < k; ++c) {
    if (fit.classes[c].weight > fit.classes[reference].weight) reference = c;
  }
  const GaussianClass& ref = fit.classes[reference];
  const double reach = p.separation_sigmas * ref.sigma;
  MaskValue out{Mask(image.geometry(), 0), {}};
  out.summary.method = "em";
  out.summary.reference_class = reference;
  // Per bin: beyond separation_sigmas of the reference class on the chosen
  // side. The other classes keep the reference fit clean of the outliers;
  // which of them explains a masked voxel does not matter (EM may spend a
  // class on a dark structure and leave the bright rim to a tail).
  std::vector<std::uint8_t> bin_masked(h.bins(), 0);
  for (std::size_t b = 0; b < h.bins(); ++b) {
    const double offset = h.bin_center(b) - ref.mean;
    bin_masked[b] = p.mask == "outliers" ? std::abs(offset) > reach : p.mask == "below" ? offset < -reach : offset > reach;
  }
  const GaussianClass& darkest = fit.classes[0];
  if (p.darker_classes_masked && p.mask != "above" && reference > 0 && ref.mean - reach <= darkest.mean &&
      ref.mean - darkest.mean > p.separation_sigmas * darkest.sigma) {
    // The reference class is so wide against its distance from the darkest class (its spread is the
    // tissue's texture, not noise: T2 blurring along an SSFSE echo train, bSSFP's mix of fluid and
    // tissue) that separation_sigmas below its mean reach the air, while the air's own, narrow class
    // lies far below the tissue: no void is masked. The Bayes split between the classes still holds,
    // so a bin below the reference mean that a darker class explains better is masked. Only then: a
    // fit that separates the air keeps its mask bit for bit, and classes that split one level between
    // them (a phantom that fills the field of view) are left alone.
    const std::vector<std::size_t> winner = fit.bin_classes(h);
    for (std::size_t b = 0; b < h.bins(); ++b) {
      if (h.bin_center(b) < ref.mean && winner[b] < reference) bin_masked[b] = 1;
    }
  }
  apply_bin_mask(image, h, bin_masked, out.mask, out.summary);
  out.summary.gmm = fit;
  return out;
}

}  // namespace

std::string to_string(PortType type) {
  switch (type) {
    case PortType::kImage: return "image";
    case PortType::kMask: return "mask";
    case PortType::kObjects: return "objects";
    case PortType::kFeatures: return "features";
    case PortType::kDetections: return "detections";
    case PortType::kRgb: return "rgb";
    case PortType::kHsv: return "hsv";
  }
  return "?";
}

struct Pipeline::Graph {
  std::string name;
  std::vector<Node> nodes;  // topological order
  std::vector<std::string> feature_names;
  bool has_svm = false;
  bool color_input = false;  // rgb_input instead of input
  std::vector<std::pair<std::string, int>> classes;  // of the svm node
};

Pipeline Pipeline::from_json(const json::Json& graph, std::string_view where_view) {
  const std::string where(where_view);
  json::ObjectReader r(graph, where);
  auto g = std::make_shared<Graph>();
  g->name = r.required<std::string>("pipeline");
  if (const int v = r.required<int>("version"); v != kPipelineVersion) {
    throw Error(ErrorCode::kInvalidInput, where + ": pipeline version " + std::to_string(v) + ", this mrnav reads " +
                                              std::to_string(kPipelineVersion));
  }
  const json::Json& nodes_json = r.child("nodes");
  r.finish();
  if (!nodes_json.is_array() || nodes_json.empty()) throw Error(ErrorCode::kInvalidInput, where + ".nodes: expected a non-empty array");

  std::vector<Node> nodes;
  std::map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < nodes_json.size(); ++i) {
    const std::string nw = where + ".nodes[" + std::to_string(i) + "]";
    json::ObjectReader nr(nodes_json[i], nw);
    Node n;
    n.name = nr.required<std::string>("name");
    n.op = nr.required<std::string>("op");
    const std::string node_where = where + ": node \"" + n.name + "\"";
    const OpSpec* spec = find_op(n.op);
    if (!spec) {
      std::string known;
      for (const auto& s : op_specs()) known += (known.empty() ? "" : ", ") + s.name;
      throw Error(ErrorCode::kInvalidInput, node_where + ": unknown op \"" + n.op + "\" (known: " + known + ")");
    }
    std::map<std::string, std::string> given;
    nr.optional("inputs", given);
    n.params_json = json::Json::object();
    nr.optional("params", n.params_json);
    nr.finish();
    for (const PortSpec& port : spec->inputs) {
      auto it = given.find(port.name);
      if (it == given.end()) {
        if (port.optional) continue;
        throw Error(ErrorCode::kInvalidInput, node_where + ": missing input \"" + port.name + "\" (" + to_string(port.type) + ")");
      }
      n.inputs.emplace_back(port.name, it->second);
      given.erase(it);
    }
    if (!given.empty()) {
      throw Error(ErrorCode::kInvalidInput, node_where + ": op " + n.op + " has no input \"" + given.begin()->first + "\"");
    }
    n.params = parse_params(n.op, n.params_json, node_where + ".params");
    if (n.op == "features") {
      const bool has_hsv = std::any_of(n.inputs.begin(), n.inputs.end(), [](const auto& in) { return in.first == "hsv"; });
      for (const auto& f : std::get<FeatureParams>(n.params).features) {
        if (is_color_feature(f) && !has_hsv) {
          throw Error(ErrorCode::kInvalidInput, node_where + ": feature \"" + f + "\" needs the \"hsv\" input (an hsv node)");
        }
      }
    }
    if (!by_name.emplace(n.name, nodes.size()).second) throw Error(ErrorCode::kInvalidInput, node_where + ": duplicate node name");
    nodes.push_back(std::move(n));
  }
  // Edges: every input names a known node of the right output type.
  std::size_t inputs = 0, features = 0, svms = 0;
  for (const Node& n : nodes) {
    const OpSpec& spec = *find_op(n.op);
    inputs += n.op == "input" || n.op == "rgb_input";
    features += n.op == "features";
    svms += n.op == "svm";
    for (const auto& [port, source] : n.inputs) {
      auto it = by_name.find(source);
      if (it == by_name.end()) {
        throw Error(ErrorCode::kInvalidInput, where + ": node \"" + n.name + "\" input \"" + port + "\" names unknown node \"" + source + "\"");
      }
      const PortType wanted = std::find_if(spec.inputs.begin(), spec.inputs.end(), [&](const PortSpec& ps) { return ps.name == port; })->type;
      const PortType produced = find_op(nodes[it->second].op)->output;
      if (produced != wanted) {
        throw Error(ErrorCode::kInvalidInput, where + ": node \"" + n.name + "\" input \"" + port + "\" wants " +
                                                  to_string(wanted) + " but node \"" + source + "\" gives " + to_string(produced));
      }
    }
  }
  if (inputs != 1) {
    throw Error(ErrorCode::kInvalidInput, where + ": a pipeline has exactly one input or rgb_input node, this one has " + std::to_string(inputs));
  }
  if (features > 1 || svms > 1) throw Error(ErrorCode::kInvalidInput, where + ": at most one features node and one svm node");
  if (svms == 1 && features == 0) throw Error(ErrorCode::kInvalidInput, where + ": a svm node needs a features node");
  // Kahn's algorithm: a node whose inputs are all placed comes next; what is left is a cycle.
  std::vector<bool> placed(nodes.size(), false);
  std::set<std::string> done;
  while (g->nodes.size() < nodes.size()) {
    bool progress = false;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (placed[i]) continue;
      const bool ready = std::all_of(nodes[i].inputs.begin(), nodes[i].inputs.end(), [&](const auto& in) { return done.count(in.second) > 0; });
      if (!ready) continue;
      placed[i] = true;
      done.insert(nodes[i].name);
      g->nodes.push_back(nodes[i]);
      progress = true;
    }
    if (!progress) {
      std::string cycle;
      for (std::size_t i = 0; i < nodes.size(); ++i) {
        if (!placed[i]) cycle += (cycle.empty() ? "" : ", ") + nodes[i].name;
      }
      throw Error(ErrorCode::kInvalidInput, where + ": the graph has a cycle through nodes " + cycle);
    }
  }
  for (const Node& n : g->nodes) {
    if (n.op == "features") g->feature_names = std::get<FeatureParams>(n.params).features;
    if (n.op == "svm") {
      g->has_svm = true;
      g->classes = std::get<SvmParams>(n.params).classes;
    }
    if (n.op == "rgb_input") g->color_input = true;
  }
  return Pipeline(std::move(g));
}

Pipeline Pipeline::load(const std::filesystem::path& path) { return from_json(json::parse_file(path), path.string()); }

json::Json Pipeline::to_json() const {
  json::Json nodes = json::Json::array();
  for (const Node& n : graph_->nodes) {
    json::Json j{{"name", n.name}, {"op", n.op}};
    if (!n.inputs.empty()) {
      json::Json in = json::Json::object();
      for (const auto& [port, source] : n.inputs) in[port] = source;
      j["inputs"] = in;
    }
    if (!n.params_json.empty()) j["params"] = n.params_json;
    nodes.push_back(j);
  }
  return {{"pipeline", graph_->name}, {"version", kPipelineVersion}, {"nodes", nodes}};
}

const std::string& Pipeline::name() const { return graph_->name; }
const std::vector<std::string>& Pipeline::feature_names() const { return graph_->feature_names; }
bool Pipeline::has_classifier() const { return graph_->has_svm; }
bool Pipeline::reads_color() const { return graph_->color_input; }

const std::vector<std::pair<std::string, int>>& Pipeline::classes() const { return graph_->classes; }

std::string Pipeline::class_name(int label) const {
  for (const auto& [name, l] : graph_->classes)
    if (l == label) return name;
  return std::to_string(label);
}

int Pipeline::class_label(std::string_view name) const {
  for (const auto& [n, l] : graph_->classes)
    if (n == name) return l;
  std::string known;
  for (const auto& c : graph_->classes) known += (known.empty() ? "" : ", ") + c.first;
  throw Error(ErrorCode::kInvalidInput, "pipeline " + graph_->name + ": no class \"" + std::string(name) + "\"" +
                                            (known.empty() ? std::string(" (its svm node names none)") : " (it has " + known + ")"));
}

PipelineResult Pipeline::run(const Volume<float>& image, const SvmClassifier* model, PipelineState* state) const {
  if (graph_->color_input) {
    throw Error(ErrorCode::kInvalidInput, "pipeline " + graph_->name + ": reads a colour image (rgb_input), given a grey one");
  }
  return run_graph(&image, nullptr, model, state);
}

PipelineResult Pipeline::run(const ColorImage& rgb, const SvmClassifier* model, PipelineState* state) const {
  if (!graph_->color_input) {
    throw Error(ErrorCode::kInvalidInput, "pipeline " + graph_->name + ": reads a grey image (input), given a colour one");
  }
  return run_graph(nullptr, &rgb, model, state);
}

PipelineResult Pipeline::run_graph(const Volume<float>* grey, const ColorImage* rgb, const SvmClassifier* model, PipelineState* state) const {
  const std::string where = "pipeline " + graph_->name;
  if (grey && grey->voxels().empty()) throw Error(ErrorCode::kInvalidInput, where + ": empty image (no voxels)");
  if (model && graph_->has_svm) model->require_features(graph_->feature_names, where);
  std::map<std::string, Value> values;
  PipelineResult result;
  auto source = [](const Node& n, std::string_view port) -> const std::string* {
    for (const auto& in : n.inputs) {
      if (in.first == port) return &in.second;
    }
    return nullptr;
  };
  auto input = [&](const Node& n, std::string_view port) -> Value& { return values.at(*source(n, port)); };
  auto image_in = [&](const Node& n, std::string_view port) -> const Volume<float>& { return *std::get<ImageValue>(input(n, port)).image; };
  for (const Node& n : graph_->nodes) {
    const std::string node_where = where + ": node \"" + n.name + "\"";
    if (n.op == "input") {
      // Refuses empty, constant and non-finite images.
      const auto range = require_segmentable(grey->voxels(), node_where);
      values.emplace(n.name, ImageValue{std::shared_ptr<const Volume<float>>(grey, [](const Volume<float>*) {}), range});
    } else if (n.op == "rgb_input") {
      const auto& d = rgb->planes[0].dims();
      if (rgb->planes[0].voxels().empty()) throw Error(ErrorCode::kInvalidInput, node_where + ": empty image (no pixels)");
      for (const auto& plane : rgb->planes) {
        if (plane.dims() != d) throw Error(ErrorCode::kInvalidInput, node_where + ": the R, G, B planes differ in size");
        for (float v : plane.voxels()) {
          if (!(v >= 0.0f && v <= 1.0f)) throw Error(ErrorCode::kInvalidInput, node_where + ": a colour value outside [0, 1] (or NaN)");
        }
      }
      values.emplace(n.name, ColorValue{std::shared_ptr<const ColorImage>(rgb, [](const ColorImage*) {})});
    } else if (n.op == "hsv") {
      values.emplace(n.name, ColorValue{std::make_shared<const ColorImage>(rgb_to_hsv(*std::get<ColorValue>(input(n, "rgb")).planes))});
    } else if (n.op == "hsv_channel") {
      const ColorImage& hsv = *std::get<ColorValue>(input(n, "hsv")).planes;
      values.emplace(n.name, ImageValue{std::make_shared<const Volume<float>>(hsv.planes[std::get<HsvChannelParams>(n.params).channel]),
                                        std::nullopt});
    } else if (n.op == "ground_plane") {
      const auto& p = std::get<GroundPlaneParams>(n.params);
      const Volume<float>& img = image_in(n, "image");
      std::optional<Mask> fit;
      if (source(n, "mask")) {
        const Mask& m = std::get<MaskValue>(input(n, "mask")).mask;
        if (m.dims() != img.dims()) throw Error(ErrorCode::kInvalidInput, node_where + ": mask and image grids differ");
        fit = m;
        for (auto& v : fit->voxels()) v = (v != 0) != p.fit_outside_mask ? 1 : 0;
      }
      const GroundPlane plane = fit_ground_plane(img, p.order, fit ? &*fit : nullptr);
      values.emplace(n.name, ImageValue{std::make_shared<const Volume<float>>(subtract_ground_plane(img, plane)), std::nullopt});
    } else if (n.op == "running_background") {
      if (!state) throw Error(ErrorCode::kInvalidInput, node_where + ": running_background keeps frames between runs: run() needs a PipelineState");
      const auto& p = std::get<RunningBackgroundParams>(n.params);
      auto it = state->running_backgrounds.try_emplace(n.name, p.alpha).first;
      const Volume<float>& img = image_in(n, "image");
      if (!it->second.empty() && it->second.background().dims() != img.dims()) {
        throw Error(ErrorCode::kInvalidInput, node_where + ": the frame's dims differ from the earlier frames'");
      }
      values.emplace(n.name, ImageValue{std::make_shared<const Volume<float>>(it->second.subtract_and_update(img, static_cast<float>(p.level))),
                                        std::nullopt});
    } else if (n.op == "canny") {
      values.emplace(n.name, run_canny(image_in(n, "image"), std::get<CannyParams>(n.params)));
    } else if (n.op == "calibrated_threshold") {
      if (!state || !state->calibration) {
        throw Error(ErrorCode::kInvalidInput, node_where + ": calibrated_threshold needs a calibration image of the empty scene (PipelineState::set_calibration)");
      }
      const auto& p = std::get<CalibratedThresholdParams>(n.params);
      auto it = state->calibrated_backgrounds.find(n.name);
      if (it == state->calibrated_backgrounds.end()) {
        const Volume<float>& b = *state->calibration;
        if (b.dims()[2] != 1) throw Error(ErrorCode::kInvalidInput, node_where + ": the calibration image must be 2D");
        PixelRect roi{0, 0, b.dims()[0] - 1, b.dims()[1] - 1};
        if (p.roi == "tube") roi = find_tube_lumen(b, p.margin_px);
        if (p.roi == "rect") roi = {p.roi_px[0], p.roi_px[1], p.roi_px[2], p.roi_px[3]};
        it = state->calibrated_backgrounds.emplace(n.name, CalibratedBackground(b, roi)).first;
      }
      const Volume<float>& img = image_in(n, "image");
      MaskValue out{Mask{}, {}};
      try {
        out.mask = it->second.threshold(img, p.value, &out.summary.masked_voxels);
      } catch (const Error& e) {
        throw Error(e.code(), node_where + ": " + e.what());
      }
      out.summary.method = "fixed";
      out.summary.threshold = p.value;
      out.summary.roi_voxels = it->second.roi().pixels();
      out.summary.reference_intensity = it->second.level();
      values.emplace(n.name, std::move(out));
    } else if (n.op == "gaussian") {
      const auto& p = std::get<GaussianParams>(n.params);
      values.emplace(n.name, ImageValue{std::make_shared<const Volume<float>>(
                                            p.sigma_voxels > 0.0 ? gaussian_filter_voxels(image_in(n, "image"), p.sigma_voxels)
                                                                 : gaussian_filter(image_in(n, "image"), p.sigma_mm * 1e-3)),
                                        std::nullopt});
    } else if (n.op == "median") {
      values.emplace(n.name, ImageValue{std::make_shared<const Volume<float>>(
                                            median_filter(image_in(n, "image"), std::get<MedianParams>(n.params).radius_voxels)),
                                        std::nullopt});
    } else if (n.op == "threshold") {
      values.emplace(n.name, run_threshold(std::get<ImageValue>(input(n, "image")), std::get<ThresholdParams>(n.params), node_where));
    } else if (n.op == "em_segment") {
      values.emplace(n.name, run_em(std::get<ImageValue>(input(n, "image")), std::get<EmParams>(n.params), node_where));
    } else if (n.op == "fill_holes") {
      const MaskValue& m = std::get<MaskValue>(input(n, "mask"));
      MaskValue filled{fill_holes(m.mask, std::get<FillParams>(n.params).connectivity), m.summary};
      filled.summary.masked_voxels = static_cast<std::size_t>(std::count(filled.mask.voxels().begin(), filled.mask.voxels().end(), 1));
      values.emplace(n.name, std::move(filled));
    } else if (n.op == "connected_components") {
      const auto& p = std::get<ComponentParams>(n.params);
      const MaskValue& m = std::get<MaskValue>(input(n, "mask"));
      const VolumeGeometry& g = m.mask.geometry();
      const double cell_mm = g.dims[2] == 1 ? g.spacing_m[0] * g.spacing_m[1] * 1e6 : g.spacing_m.prod() * 1e9;
      const auto by_volume = static_cast<std::size_t>(std::ceil(p.min_volume_mm3 / cell_mm - 1e-9));
      values.emplace(n.name, ObjectsValue{label_components_detached(m.mask, p.connectivity, std::max(p.min_voxels, by_volume),
                                                                    p.detach_border_voxels),
                                          m.summary});
    } else if (n.op == "features") {
      // The only features node is the only consumer of its objects: take them.
      ObjectsValue& o = std::get<ObjectsValue>(input(n, "objects"));
      const Volume<float>& img = image_in(n, "image");
      if (img.dims() != o.components.geometry.dims) throw Error(ErrorCode::kInvalidInput, node_where + ": objects and image grids differ");
      FeaturesValue fv;
      fv.result.segmentation = o.summary;
      const FeatureParams& fp = std::get<FeatureParams>(n.params);
      const auto& wanted = fp.features;
      const auto wants = [&](auto pred) { return std::any_of(wanted.begin(), wanted.end(), pred); };
      FeatureOptions options;
      options.entropy = wants([](const std::string& f) { return f == "entropy_bits"; });
      options.bending_energy = wants([](const std::string& f) { return f == "bending_energy_per_mm2"; });
      options.bending_smoothing = fp.bending_smoothing;
      options.magnification = fp.magnification;
      options.width_excess = wants([](const std::string& f) { return f == "width_excess"; });
      if (wants([](const std::string& f) { return is_texture_feature(f); })) options.glcm = fp.glcm;
      if (source(n, "hsv")) {
        options.hsv = std::get<ColorValue>(input(n, "hsv")).planes.get();
        if (options.hsv->planes[0].dims() != o.components.geometry.dims) {
          throw Error(ErrorCode::kInvalidInput, node_where + ": objects and hsv grids differ");
        }
      }
      fv.result.objects = compute_object_features(o.components, img, options);
      fv.result.components = std::move(o.components);
      fv.result.feature_names = std::get<FeatureParams>(n.params).features;
      for (auto& f : fv.result.objects) {
        f.reference_intensity = o.summary.reference_intensity;
        f.roi_voxels = o.summary.roi_voxels ? o.summary.roi_voxels : img.voxels().size();
        std::vector<double> row;
        for (std::size_t i = 0; i < fv.result.feature_names.size(); ++i) {
          row.push_back(feature_value(f, fv.result.feature_names[i]) * fp.scales[i]);
        }
        fv.result.feature_rows.push_back(std::move(row));
      }
      values.emplace(n.name, std::move(fv));
    } else if (n.op == "svm") {
      if (!model) continue;
      FeaturesValue fv = std::move(std::get<FeaturesValue>(input(n, "features")));  // the svm node is its only consumer
      for (const auto& row : fv.result.feature_rows) fv.result.predictions.push_back(model->predict(row));
      values.emplace(n.name, std::move(fv));
    }
  }
  for (auto it = graph_->nodes.rbegin(); it != graph_->nodes.rend(); ++it) {
    auto v = values.find(it->name);
    if (v != values.end() && std::holds_alternative<FeaturesValue>(v->second)) return std::get<FeaturesValue>(std::move(v->second)).result;
  }
  return result;
}

std::vector<std::string> preset_names() { return {"capsule-mri", "cnt-sem", "oocyte-om"}; }

json::Json preset_pipeline_json(std::string_view name) {
  if (name == "oocyte-om") return oocyte_om_pipeline_json();
  if (name == "capsule-mri") {
    // Thesis 6.3.3: EM on the raw values (3 classes: air and signal voids,
    // tissue, bright misregistration peaks), 26-connected objects, artifact
    // volume and mean intensity (relative to the tissue level) into an SVM.
    // Two guards the thesis' agar containers did not need (docs/classify.md
    // "GRE detection"): a fit with one class over nearly every voxel (air and
    // tissue together) is refitted from quantiles; a tissue class so wide that
    // 4 sigmas below it reach the air (SSFSE, bSSFP: "Bright-fluid and
    // thick-slice contrasts") masks what the darker classes explain; an artifact joined to
    // the air at the edge of the field of view through a neck of 1-2 voxels
    // is cut off it (classify/border_detach.hpp).
    return json::parse_text(R"({
      "pipeline": "capsule-mri", "version": 1,
      "nodes": [
        {"name": "volume", "op": "input"},
        {"name": "segment", "op": "em_segment", "inputs": {"image": "volume"},
         "params": {"classes": 3, "bins": 1024, "init": "uniform", "mask": "outliers", "reference": "heaviest_signal",
                    "separation_sigmas": 4.0, "degenerate_weight": 0.9, "darker_classes_masked": true}},
        {"name": "objects", "op": "connected_components", "inputs": {"mask": "segment"},
         "params": {"connectivity": 26, "min_volume_mm3": 4.0, "detach_border_voxels": 1}},
        {"name": "features", "op": "features", "inputs": {"objects": "objects", "image": "volume"},
         "params": {"features": ["log10_volume_mm3", "mean_intensity_rel"]}},
        {"name": "classify", "op": "svm", "inputs": {"features": "features"}, "params": {"classes": {"capsule": 1, "other": -1}}}
      ]})",
                            "preset capsule-mri");
  }
  if (name == "cnt-sem") return cnt_sem_pipeline_json();
  std::string known;
  for (const auto& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw Error(ErrorCode::kInvalidInput, "pipeline \"" + std::string(name) + "\": not a preset (" + known + ") nor a .json file");
}

Pipeline pipeline_from_name_or_file(const std::string& name_or_path) {
  const auto presets = preset_names();
  if (std::find(presets.begin(), presets.end(), name_or_path) != presets.end()) {
    return Pipeline::from_json(preset_pipeline_json(name_or_path), "preset " + name_or_path);
  }
  if (std::filesystem::path(name_or_path).extension() == ".json") return Pipeline::load(name_or_path);
  preset_pipeline_json(name_or_path);  // throws, listing the presets
  return Pipeline::from_json(json::Json{}, name_or_path);
}

}  // namespace mrnav::classify
