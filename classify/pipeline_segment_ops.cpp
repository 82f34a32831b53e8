// The pipeline's segmentation ops, image to mask and mask to objects:
// threshold, em_segment, canny, calibrated_threshold, fill_holes,
// connected_components.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "classify/border_detach.hpp"
#include "classify/histogram.hpp"
#include "classify/internal/pipeline_graph.hpp"
#include "classify/threshold.hpp"
#include "core/error.hpp"

// The kinds below are written with designated initializers that name only what each needs.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace mrnav::classify::detail {
namespace {

IntensityHistogram histogram_of(const ImageValue& in, std::size_t bins, const std::string& where) {
  if (!in.range) return make_histogram(in.image->voxels(), bins, where);
  if (bins < 2) throw Error(ErrorCode::kInvalidInput, where + ": histogram needs at least 2 bins, got " + std::to_string(bins));
  return make_histogram_in_range(in.image->voxels(), bins, in.range->first, in.range->second);
}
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

MaskValue run_calibrated_threshold(const CalibratedThresholdParams& p, NodeRun& run) {
  if (!run.state || !run.state->calibration) {
    throw Error(ErrorCode::kInvalidInput, run.where + ": calibrated_threshold needs a calibration image of the empty scene (PipelineState::set_calibration)");
  }
  auto it = run.state->calibrated_backgrounds.find(run.node.name);
  if (it == run.state->calibrated_backgrounds.end()) {
    const Volume<float>& b = *run.state->calibration;
    if (b.dims()[2] != 1) throw Error(ErrorCode::kInvalidInput, run.where + ": the calibration image must be 2D");
    PixelRect roi{0, 0, b.dims()[0] - 1, b.dims()[1] - 1};
    if (p.roi == "tube") roi = find_tube_lumen(b, p.margin_px);
    if (p.roi == "rect") roi = {p.roi_px[0], p.roi_px[1], p.roi_px[2], p.roi_px[3]};
    it = run.state->calibrated_backgrounds.emplace(run.node.name, CalibratedBackground(b, roi)).first;
  }
  const Volume<float>& img = run.image("image");
  MaskValue out{Mask{}, {}};
  try {
    out.mask = it->second.threshold(img, p.value, &out.summary.masked_voxels);
  } catch (const Error& e) {
    throw Error(e.code(), run.where + ": " + e.what());
  }
  out.summary.method = "fixed";
  out.summary.threshold = p.value;
  out.summary.roi_voxels = it->second.roi().pixels();
  out.summary.reference_intensity = it->second.level();
  return out;
}

const std::vector<std::string> kConnectivities{"4", "8", "6", "18", "26"};

}  // namespace

NodeOp threshold_op() {
  return make_op<ThresholdParams>(
      {.name = "threshold", .inputs = {{"image", PortType::kImage}}, .output = PortType::kMask,
       .params = {{.name = "method", .type = ParamType::kString, .default_value = "otsu", .choices = {"fixed", "otsu", "kapur"},
                   .doc = "fixed (at value) or the histogram split of Otsu or Kapur"},
                  {.name = "value", .type = ParamType::kNumber, .doc = "the threshold of method fixed (required there)"},
                  {.name = "bins", .type = ParamType::kInteger, .default_value = 256, .range = {.min = 2.0}, .doc = "histogram bins"},
                  {.name = "foreground", .type = ParamType::kString, .default_value = "above", .choices = {"above", "below"},
                   .doc = "which side of the threshold is the object"},
                  {.name = "min_contrast_sigmas", .type = ParamType::kNumber, .default_value = 0.0, .unit = "robust sigmas",
                   .range = {.min = 0.0},
                   .doc = "otsu/kapur: the threshold at least this far beyond the median (threshold.hpp robust_level); 0: off"},
                  {.name = "max_contrast_sigmas", .type = ParamType::kNumber, .default_value = 0.0, .unit = "robust sigmas",
                   .range = {.min = 0.0}, .doc = "otsu/kapur: the threshold at most this far beyond the median; 0: off"}},
       .doc = "a mask of the voxels beyond a threshold"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        ThresholdParams p;
        p.method = r.get<std::string>("method");
        p.value = r.get<double>("value");
        p.bins = r.get<std::size_t>("bins");
        p.foreground = r.get<std::string>("foreground");
        p.min_contrast_sigmas = r.get<double>("min_contrast_sigmas");
        p.max_contrast_sigmas = r.get<double>("max_contrast_sigmas");
        if (p.max_contrast_sigmas > 0.0 && p.max_contrast_sigmas < p.min_contrast_sigmas) {
          throw Error(ErrorCode::kInvalidInput, r.where() + ": max_contrast_sigmas must be >= min_contrast_sigmas");
        }
        if (p.method == "fixed" && !r.given("value")) throw Error(ErrorCode::kInvalidInput, r.where() + ": method fixed needs \"value\"");
        return p;
      },
      [](const ThresholdParams& p, NodeRun& run) -> std::optional<Value> {
        return run_threshold(std::get<ImageValue>(run.input("image")), p, run.where);
      });
}

NodeOp em_segment_op() {
  return make_op<EmParams>(
      {.name = "em_segment", .inputs = {{"image", PortType::kImage}}, .output = PortType::kMask,
       .params = {{.name = "classes", .type = ParamType::kInteger, .default_value = 3, .range = {.min = 2.0}, .doc = "mixture classes"},
                  {.name = "bins", .type = ParamType::kInteger, .default_value = 1024, .range = {.min = 2.0}, .doc = "histogram bins"},
                  {.name = "init", .type = ParamType::kString, .default_value = "uniform", .choices = {"uniform", "quantiles"},
                   .doc = "the classes' starting means: spread evenly over the range, or at the quantiles"},
                  {.name = "max_iterations", .type = ParamType::kInteger, .default_value = 500, .range = {.min = 1.0}, .doc = "EM iterations"},
                  {.name = "mask", .type = ParamType::kString, .default_value = "outliers", .choices = {"outliers", "below", "above"},
                   .doc = "which side of the reference class is masked"},
                  {.name = "reference", .type = ParamType::kString, .default_value = "heaviest", .choices = {"heaviest", "heaviest_signal"},
                   .doc = "the reference class: the heaviest, or the heaviest above the lowest (MRI: air may outweigh tissue)"},
                  {.name = "separation_sigmas", .type = ParamType::kNumber, .default_value = 4.0, .unit = "sigmas", .range = {.min = 0.0},
                   .doc = "masked beyond this many reference sigmas from the reference mean"},
                  {.name = "degenerate_weight", .type = ParamType::kNumber, .default_value = 1.0,
                   .range = {.min = 0.5, .max = 1.0, .min_open = true},
                   .doc = "a uniform-init fit whose heaviest class holds more than this fraction is refitted from quantiles; 1: never"},
                  {.name = "darker_classes_masked", .type = ParamType::kBoolean, .default_value = false,
                   .doc = "also mask what a darker class explains when the reference class reaches the air"}},
       .doc = "a Gaussian mixture of the histogram; masks what the reference class (the tissue) does not explain"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        EmParams p;
        p.gmm.classes = r.get<std::size_t>("classes");
        p.bins = r.get<std::size_t>("bins");
        p.gmm.init = r.get<std::string>("init") == "uniform" ? GmmInit::kUniform : GmmInit::kQuantiles;
        p.gmm.max_iterations = r.get<decltype(p.gmm.max_iterations)>("max_iterations");
        p.mask = r.get<std::string>("mask");
        p.reference = r.get<std::string>("reference");
        p.separation_sigmas = r.get<double>("separation_sigmas");
        p.degenerate_weight = r.get<double>("degenerate_weight");
        p.darker_classes_masked = r.get<bool>("darker_classes_masked");
        return p;
      },
      [](const EmParams& p, NodeRun& run) -> std::optional<Value> { return run_em(std::get<ImageValue>(run.input("image")), p, run.where); });
}

NodeOp canny_op() {
  return make_op<CannyParams>(
      {.name = "canny", .inputs = {{"image", PortType::kImage}}, .output = PortType::kMask,
       .params = {{.name = "low", .type = ParamType::kNumber, .required = true, .unit = "Sobel units", .range = {.min = 0.0},
                   .doc = "hysteresis: edges continue above this (edges.hpp)"},
                  {.name = "high", .type = ParamType::kNumber, .required = true, .unit = "Sobel units", .range = {.min = 0.0},
                   .doc = "hysteresis: edges start above this"},
                  {.name = "l2_gradient", .type = ParamType::kBoolean, .default_value = true, .doc = "the gradient's L2 norm (else L1)"}},
       .doc = "Canny edges"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        CannyParams p;
        p.options.low = r.get<double>("low");
        p.options.high = r.get<double>("high");
        p.options.l2_gradient = r.get<bool>("l2_gradient");
        if (!(p.options.high >= p.options.low)) throw Error(ErrorCode::kInvalidInput, r.where() + ": need 0 <= low <= high");
        return p;
      },
      [](const CannyParams& p, NodeRun& run) -> std::optional<Value> { return run_canny(run.image("image"), p); });
}

NodeOp calibrated_threshold_op() {
  return make_op<CalibratedThresholdParams>(
      {.name = "calibrated_threshold", .inputs = {{"image", PortType::kImage}}, .output = PortType::kMask,
       .params = {{.name = "value", .type = ParamType::kNumber, .required = true,
                   .doc = "fixed threshold on d = (B - F) / mean_roi(B) against the calibration image B (calibrated_background.hpp)"},
                  {.name = "roi", .type = ParamType::kString, .default_value = "tube", .choices = {"tube", "rect", "all"},
                   .doc = "tube: the tube's lumen found in B; rect: roi_px; all: the whole image"},
                  {.name = "roi_px", .type = ParamType::kIntegerLists, .unit = "px", .doc = "[x0, y0, x1, y1] of roi rect"},
                  {.name = "margin_px", .type = ParamType::kInteger, .default_value = 8, .unit = "px", .range = {.min = 0.0},
                   .doc = "tube: inside its walls by this much"}},
       .doc = "a mask against the calibration image of the empty scene; the ROI's pixel count feeds size_half_roi"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        CalibratedThresholdParams p;
        p.value = r.get<double>("value");
        p.roi = r.get<std::string>("roi");
        p.margin_px = r.get<std::size_t>("margin_px");
        if (r.given("roi_px")) {
          const auto rect = r.get<std::vector<std::size_t>>("roi_px");
          if (rect.size() != 4 || rect[0] > rect[2] || rect[1] > rect[3]) {
            throw Error(ErrorCode::kInvalidInput, r.where() + ".roi_px: expected [x0, y0, x1, y1] with x0 <= x1, y0 <= y1");
          }
          std::copy(rect.begin(), rect.end(), p.roi_px.begin());
        }
        if ((p.roi == "rect") != r.given("roi_px"))
          throw Error(ErrorCode::kInvalidInput, r.where() + ": roi_px goes with roi \"rect\" (and only with it)");
        if (!std::isfinite(p.value)) throw Error(ErrorCode::kInvalidInput, r.where() + ".value: must be finite");
        return p;
      },
      [](const CalibratedThresholdParams& p, NodeRun& run) -> std::optional<Value> { return run_calibrated_threshold(p, run); });
}

NodeOp fill_holes_op() {
  return make_op<FillParams>(
      {.name = "fill_holes", .inputs = {{"mask", PortType::kMask}}, .output = PortType::kMask,
       .params = {{.name = "connectivity", .type = ParamType::kInteger, .default_value = 26, .choices = kConnectivities,
                   .doc = "of the objects: 4, 8 (2D) or 6, 18, 26 (3D)"}},
       .doc = "fills the holes of the masked objects"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params { return FillParams{connectivity_from_int(r.get<int>("connectivity"))}; },
      [](const FillParams& p, NodeRun& run) -> std::optional<Value> {
        const MaskValue& m = std::get<MaskValue>(run.input("mask"));
        MaskValue filled{fill_holes(m.mask, p.connectivity), m.summary};
        filled.summary.masked_voxels = static_cast<std::size_t>(std::count(filled.mask.voxels().begin(), filled.mask.voxels().end(), 1));
        return filled;
      });
}

NodeOp connected_components_op() {
  return make_op<ComponentParams>(
      {.name = "connected_components", .inputs = {{"mask", PortType::kMask}}, .output = PortType::kObjects,
       .params = {{.name = "connectivity", .type = ParamType::kInteger, .default_value = 26, .choices = kConnectivities,
                   .doc = "4, 8 (2D) or 6, 18, 26 (3D)"},
                  {.name = "min_voxels", .type = ParamType::kInteger, .default_value = 1, .unit = "voxels", .range = {.min = 0.0},
                   .doc = "smaller objects are dropped"},
                  {.name = "min_volume_mm3", .type = ParamType::kNumber, .default_value = 0.0, .unit = "mm3 (mm2 in 2D)",
                   .range = {.min = 0.0}, .doc = "smaller objects are dropped"},
                  {.name = "detach_border_voxels", .type = ParamType::kInteger, .default_value = 0, .unit = "voxels",
                   .range = {.min = 0.0, .max = 8.0}, .doc = "cuts objects off the air at the border through necks this thin (border_detach.hpp)"}},
       .doc = "labels the connected objects of a mask"},
      [](ParamReader& r, const std::vector<std::string>&) -> Params {
        ComponentParams p;
        p.connectivity = connectivity_from_int(r.get<int>("connectivity"));
        p.min_voxels = r.get<std::size_t>("min_voxels");
        p.min_volume_mm3 = r.get<double>("min_volume_mm3");
        p.detach_border_voxels = r.get<int>("detach_border_voxels");
        return p;
      },
      [](const ComponentParams& p, NodeRun& run) -> std::optional<Value> {
        const MaskValue& m = std::get<MaskValue>(run.input("mask"));
        const VolumeGeometry& g = m.mask.geometry();
        const double cell_mm = g.dims[2] == 1 ? g.spacing_m[0] * g.spacing_m[1] * 1e6 : g.spacing_m.prod() * 1e9;
        const auto by_volume = static_cast<std::size_t>(std::ceil(p.min_volume_mm3 / cell_mm - 1e-9));
        return ObjectsValue{label_components_detached(m.mask, p.connectivity, std::max(p.min_voxels, by_volume), p.detach_border_voxels),
                            m.summary};
      });
}

}  // namespace mrnav::classify::detail
