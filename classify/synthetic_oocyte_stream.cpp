#include "classify/synthetic_oocyte_stream.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr int kSubsamples = 2;         // per pixel along x, for the motion blur integral
constexpr std::size_t kNoiseTable = std::size_t{1} << 20;  // unit normals, indexed from a per-frame offset
constexpr double kRimDepth = 0.2;      // the refracting rim darkens the cell edge by up to this share
constexpr double kRimWidthPx = 3.0;
constexpr double kPoleEdgePx = 1.5;    // the pole boundary's blur (logistic scale)
constexpr double kShadowDepth = 0.35;  // of the wall shadow beside a passing object
constexpr double kShadowReachPx = 5.0; // how far a shadow reaches into the tube past the inner wall
constexpr double kDamagedRoundness = 0.88;  // most R2D of a damaged oocyte's or a fragment's outline

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double unit(std::uint64_t h) { return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53; }

// atan2 to about 1e-5 rad (a minimax polynomial on [0, 1] and octant
// folding), several times faster than std::atan2: the renderer calls it per sample.
double fast_atan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double hi = std::max(ax, ay), lo = std::min(ax, ay);
  if (hi == 0.0) return 0.0;
  const double a = lo / hi, s = a * a;
  double r = ((((-0.0134804 * s + 0.0574773) * s - 0.1212390) * s + 0.1956359) * s - 0.3329946) * s * a + 0.9999956 * a;
  if (ay > ax) r = std::numbers::pi / 2.0 - r;
  if (x < 0.0) r = std::numbers::pi - r;
  return y < 0.0 ? -r : r;
}

double wrap_angle(double a) {
  a = std::fmod(a + std::numbers::pi, kTwoPi);
  return a < 0.0 ? a + std::numbers::pi : a - std::numbers::pi;
}

// Where the object is at time t (mid-exposure): centre, rotation, pole direction.
struct Pose {
  double x = 0.0, y = 0.0, rotation = 0.0, pole_angle = 0.0;
  double pole_cos = 1.0, pole_sin = 0.0;
};

double max_gain(const SyntheticOocyte& o) { return *std::max_element(o.outline_gain.begin(), o.outline_gain.end()); }

Pose pose_at(const SyntheticOocyte& o, double t) {
  const double rx = o.radius_px * max_gain(o);
  Pose p;
  p.x = -0.5 - rx + (t - o.entry_time_s) * o.speed_px_per_s;
  p.y = o.y_px + (t - o.entry_time_s) * o.drift_y_px_per_s;
  p.rotation = o.pole_spin_rad_per_s * (t - o.entry_time_s);
  p.pole_angle = o.pole_angle_rad + p.rotation;
  p.pole_cos = std::cos(p.pole_angle);
  p.pole_sin = std::sin(p.pole_angle);
  return p;
}

// The object at offset (u, v) from its centre: signed distance to the outline
// (> 0 inside, in pixels of the unsquashed frame) and the pole coordinate
// (> 0 on the dark side).
struct Sample {
  double inside_px = 0.0;
  double pole_px = 0.0;
};

Sample sample(const SyntheticOocyte& o, const Pose& p, double u, double v, double outer_radius_px) {
  const double qx = u, qy = v / o.squash;
  const double r = std::sqrt(qx * qx + qy * qy);
  if (r > outer_radius_px + 1.0) return {outer_radius_px - r, 0.0};  // outside every outline sample: no atan2
  const double phi = wrap_angle(fast_atan2(qy, qx) - p.rotation);
  const auto n = static_cast<double>(SyntheticOocyte::kOutlineSamples);
  const double f = (phi + std::numbers::pi) / kTwoPi * n;
  const auto i0 = static_cast<std::size_t>(std::floor(f)) % SyntheticOocyte::kOutlineSamples;
  const std::size_t i1 = (i0 + 1) % SyntheticOocyte::kOutlineSamples;
  const double w = f - std::floor(f);
  const double gain = (1.0 - w) * o.outline_gain[i0] + w * o.outline_gain[i1];
  Sample s;
  s.inside_px = o.radius_px * gain - r;
  s.pole_px = u * p.pole_cos + v * p.pole_sin - o.pole_offset * o.radius_px;
  return s;
}

// Transmission of the object at a sample (1 outside).
double transmission(const SyntheticOocyte& o, const Sample& s) {
  const double coverage = std::clamp(s.inside_px + 0.5, 0.0, 1.0);
  if (coverage <= 0.0) return 1.0;
  const double z = s.pole_px / kPoleEdgePx;
  const double dark_share = z > 12.0 ? 1.0 : z < -12.0 ? 0.0 : 1.0 / (1.0 + std::exp(-z));
  double t = o.bright_transmission + (o.dark_transmission - o.bright_transmission) * dark_share;
  if (s.inside_px < 8.0 * kRimWidthPx) t *= 1.0 - kRimDepth * std::exp(-std::max(0.0, s.inside_px) / kRimWidthPx);
  return 1.0 - coverage * (1.0 - t);
}

std::vector<double> outline(std::mt19937& rng, int k_max, double amp_lo, double amp_hi, int notches, double depth_lo,
                            double depth_hi) {
  std::uniform_real_distribution<double> amp(amp_lo, amp_hi), phase(0.0, kTwoPi), depth(depth_lo, depth_hi),
      width(0.45, 0.9);
  std::vector<std::pair<double, double>> harmonics;  // amplitude, phase for k = 2..k_max
  for (int k = 2; k <= k_max; ++k) harmonics.emplace_back(amp(rng) / (k - 1), phase(rng));
  struct Notch {
    double angle, depth, width;
  };
  std::vector<Notch> cuts;
  for (int c = 0; c < notches; ++c) cuts.push_back({phase(rng) - std::numbers::pi, depth(rng), width(rng)});
  std::vector<double> gain(SyntheticOocyte::kOutlineSamples);
  for (std::size_t i = 0; i < gain.size(); ++i) {
    const double phi = -std::numbers::pi + kTwoPi * static_cast<double>(i) / static_cast<double>(gain.size());
    double g = 1.0;
    for (std::size_t h = 0; h < harmonics.size(); ++h) g += harmonics[h].first * std::cos(static_cast<double>(h + 2) * phi + harmonics[h].second);
    for (const Notch& n : cuts) {
      const double d = wrap_angle(phi - n.angle) / n.width;
      g -= n.depth * std::exp(-d * d);
    }
    gain[i] = std::max(0.15, g);
  }
  return gain;
}

// R2D = 4 pi A / P^2 of the outline (polar samples, squashed in y).
double outline_roundness(const std::vector<double>& gain, double squash) {
  const std::size_t n = gain.size();
  double area = 0.0, perimeter = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double a0 = kTwoPi * static_cast<double>(i) / static_cast<double>(n), a1 = kTwoPi * static_cast<double>(i + 1) / static_cast<double>(n);
    const double x0 = gain[i] * std::cos(a0), y0 = squash * gain[i] * std::sin(a0);
    const double x1 = gain[(i + 1) % n] * std::cos(a1), y1 = squash * gain[(i + 1) % n] * std::sin(a1);
    area += 0.5 * (x0 * y1 - x1 * y0);
    perimeter += std::hypot(x1 - x0, y1 - y0);
  }
  return 4.0 * std::numbers::pi * area / (perimeter * perimeter);
}

}  // namespace

std::string to_string(OocyteKind kind) {
  switch (kind) {
    case OocyteKind::kViable: return "oocyte";
    case OocyteKind::kDamaged: return "damaged";
    case OocyteKind::kFragment: return "fragment";
  }
  return "?";
}

std::string class_name_of(OocyteKind kind) { return kind == OocyteKind::kViable ? "viable" : "defect"; }

SyntheticOocyteStream::SyntheticOocyteStream(const OocyteStreamOptions& options) : options_(options) {
  const auto& o = options_;
  {
    // Box-Muller on splitmix: unit normals, the same on every platform (std::normal_distribution is not).
    noise_.resize(kNoiseTable);
    const std::uint64_t base = splitmix(o.seed ^ 0x6E6F697365ull);
    for (std::size_t i = 0; i < kNoiseTable; i += 2) {
      const std::uint64_t hh = splitmix(base + i);
      const double r = std::sqrt(-2.0 * std::log(unit(hh))), a = kTwoPi * unit(splitmix(hh));
      noise_[i] = static_cast<float>(r * std::cos(a));
      noise_[i + 1] = static_cast<float>(r * std::sin(a));
    }
  }
  if (o.width_px < 64 || o.height_px < 64 || !(o.field_width_m > 0.0) || !(o.fps > 0.0) || !(o.exposure_s >= 0.0) ||
      !(o.mean_speed_m_s > 0.0) || !(o.oocyte_diameter_m > 0.0) || !(o.tube_inner_diameter_m > o.oocyte_diameter_m)) {
    throw Error(ErrorCode::kInvalidInput, "synthetic oocyte stream: sizes, rates and speeds must be positive and the tube wider than an oocyte");
  }
  if (o.tube_inner_diameter_m + 2.0 * o.tube_wall_m > pixel_size_m() * static_cast<double>(o.height_px)) {
    throw Error(ErrorCode::kInvalidInput, "synthetic oocyte stream: the tube does not fit the frame's height");
  }
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double px = pixel_size_m();
  const double duration_s = static_cast<double>(o.frames) / o.fps;
  const double width = static_cast<double>(o.width_px);
  const auto inner = tube_inner_rows_px();
  double entry = -0.3 * width / (o.mean_speed_m_s / px) * u01(rng);  // the stream is already flowing at t = 0
  const SyntheticOocyte* previous = nullptr;
  for (int id = 1;; ++id) {
    SyntheticOocyte ob;
    ob.track_id = id;
    const double roll = u01(rng);
    ob.kind = roll < o.viable_fraction ? OocyteKind::kViable
              : u01(rng) < o.fragment_fraction ? OocyteKind::kFragment
                                              : OocyteKind::kDamaged;
    const double r_oocyte = 0.5 * o.oocyte_diameter_m / px;
    std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
    switch (ob.kind) {
      case OocyteKind::kViable:
        ob.radius_px = r_oocyte * (0.94 + 0.12 * u01(rng));
        ob.squash = 0.93 + 0.05 * u01(rng);
        ob.outline_gain = outline(rng, 5, 0.0, 0.012, 0, 0.0, 0.0);
        ob.dark_transmission = 0.18 + 0.1 * u01(rng);
        ob.bright_transmission = 0.6 + 0.1 * u01(rng);
        ob.pole_offset = -0.15 + 0.3 * u01(rng);
        break;
      case OocyteKind::kDamaged:
        ob.radius_px = r_oocyte * (0.85 + 0.2 * u01(rng));
        ob.squash = 0.88 + 0.1 * u01(rng);
        // Damage that shows in the outline (the only kind the thesis' check can see):
        // drawn until the outline's own R2D is at most kDamagedRoundness.
        do {
          ob.outline_gain = outline(rng, 7, 0.05, 0.12, 1 + static_cast<int>(2.0 * u01(rng)), 0.35, 0.6);
        } while (outline_roundness(ob.outline_gain, ob.squash) > kDamagedRoundness);
        ob.dark_transmission = 0.2 + 0.15 * u01(rng);
        ob.bright_transmission = 0.55 + 0.15 * u01(rng);
        ob.pole_offset = -0.3 + 0.6 * u01(rng);
        break;
      case OocyteKind::kFragment:
        ob.radius_px = r_oocyte * (0.08 + 0.5 * u01(rng));
        ob.squash = 0.55 + 0.4 * u01(rng);
        do {  // particles of blasted oocytes are irregular (thesis fig. 6.9)
          ob.outline_gain = outline(rng, 6, 0.1, 0.25, static_cast<int>(2.0 * u01(rng)), 0.15, 0.4);
        } while (outline_roundness(ob.outline_gain, ob.squash) > kDamagedRoundness);
        ob.dark_transmission = 0.25 + 0.3 * u01(rng);
        ob.bright_transmission = std::min(0.8, ob.dark_transmission + 0.3 * u01(rng));
        ob.pole_offset = -0.8 + 1.6 * u01(rng);
        break;
    }
    ob.pole_angle_rad = angle(rng);
    ob.pole_spin_rad_per_s = (u01(rng) - 0.5) * 1.5;
    ob.speed_px_per_s = o.mean_speed_m_s / px * (1.0 + o.speed_spread * (2.0 * u01(rng) - 1.0));
    const double ry = ob.radius_px * max_gain(ob) * ob.squash;
    const double room = (inner[1] - inner[0]) / 2.0 - ry - 12.0;  // stays clear of the walls' shadows
    const double centre = (inner[0] + inner[1]) / 2.0;
    ob.y_px = centre + std::max(0.0, room) * 0.8 * (2.0 * u01(rng) - 1.0);
    ob.drift_y_px_per_s = std::max(0.0, room) * 0.2 * (2.0 * u01(rng) - 1.0);  // within the room over ~1 s in view
    if (previous) {
      // Its leading edge stays gap_m behind the previous object's trailing edge while both are in view.
      const double rx_p = previous->radius_px * max_gain(*previous), v_p = previous->speed_px_per_s, v_n = ob.speed_px_per_s;
      const double lead_gap = 2.0 * rx_p + o.gap_m / px;
      const double te_p = previous->entry_time_s;
      const double t_exit = te_p + (width + 1.0 + 2.0 * rx_p) / v_p;
      entry = std::max(te_p + lead_gap / v_p, t_exit - ((t_exit - te_p) * v_p - lead_gap) / v_n);
      entry += 0.5 * width / (o.mean_speed_m_s / px) * u01(rng);
    }
    ob.entry_time_s = entry;
    if (entry > duration_s) break;
    objects_.push_back(std::move(ob));
    previous = &objects_.back();
  }
}

double SyntheticOocyteStream::pixel_size_m() const { return options_.field_width_m / static_cast<double>(options_.width_px); }

VolumeGeometry SyntheticOocyteStream::geometry() const {
  VolumeGeometry g;
  g.dims = {options_.width_px, options_.height_px, 1};
  g.spacing_m = Eigen::Vector3d(pixel_size_m(), pixel_size_m(), pixel_size_m());
  return g;
}

std::array<double, 2> SyntheticOocyteStream::tube_inner_rows_px() const {
  const double c = (static_cast<double>(options_.height_px) - 1.0) / 2.0;
  const double r = 0.5 * options_.tube_inner_diameter_m / pixel_size_m();
  return {c - r, c + r};
}

void SyntheticOocyteStream::render_background(Volume<float>& image, double gain) const {
  const auto& o = options_;
  const double cx = (static_cast<double>(o.width_px) - 1.0) / 2.0, cy = (static_cast<double>(o.height_px) - 1.0) / 2.0;
  const auto inner = tube_inner_rows_px();
  const double wall = o.tube_wall_m / pixel_size_m();
  std::vector<double> row_t(o.height_px);
  for (std::size_t y = 0; y < o.height_px; ++y) {
    const double yy = static_cast<double>(y);
    // Glass walls: dark bands with a brighter core (the glass between its two refracting surfaces).
    const double into_top = inner[0] - yy, into_bottom = yy - inner[1];
    const double d = std::max(into_top, into_bottom);  // > 0 outside the lumen
    double t = 1.0;
    if (d > 0.0 && d < wall) {
      const double s = d / wall;
      t = 0.3 + 0.3 * std::exp(-std::pow((s - 0.5) / 0.2, 2.0));
    } else if (d >= wall) {
      t = 0.9;  // outside the tube: the LED through air only, slightly off the diffuser's centre
    }
    t *= 1.0 - 0.25 * std::exp(-std::pow(std::abs(d) / 1.5, 2.0));  // the inner surface's dark line
    row_t[y] = t;
  }
  for (std::size_t y = 0; y < o.height_px; ++y) {
    float* row = image.slice_data(0) + y * o.width_px;
    for (std::size_t x = 0; x < o.width_px; ++x) {
      const double rx = (static_cast<double>(x) - cx) / cx, ry = (static_cast<double>(y) - cy) / cx;
      const double vignette = 1.0 - 0.08 * (rx * rx + ry * ry);
      row[x] = static_cast<float>(o.background_level * gain * vignette * row_t[y]);
    }
  }
}

Volume<float> SyntheticOocyteStream::calibration() const {
  Volume<float> sum(geometry(), 0.0f);
  constexpr int kExposures = 8;
  for (int e = 0; e < kExposures; ++e) {
    const OocyteFrame empty = render(0, true, 1000u + static_cast<unsigned>(e));
    for (std::size_t i = 0; i < sum.voxels().size(); ++i) sum.voxels()[i] += empty.grey.voxels()[i] / kExposures;
  }
  for (float& v : sum.voxels()) v = std::round(v * 255.0f) / 255.0f;
  return sum;
}

OocyteFrame SyntheticOocyteStream::frame(std::size_t index) const {
  if (index >= options_.frames) {
    throw Error(ErrorCode::kInvalidInput, "synthetic oocyte stream: frame " + std::to_string(index) + " of " +
                                              std::to_string(options_.frames));
  }
  return render(index, true, 0);
}

// noise_stream 0: a stream frame with its objects; > 0: an empty exposure of the calibration.
OocyteFrame SyntheticOocyteStream::render(std::size_t index, bool with_noise, unsigned noise_stream) const {
  const auto& o = options_;
  OocyteFrame f;
  f.index = index;
  f.time_s = static_cast<double>(index) / o.fps;
  const bool calibration = noise_stream > 0;
  const double t = calibration ? 0.0 : f.time_s;
  const double gain = 1.0 + o.drift_amplitude * std::sin(kTwoPi * t / o.drift_period_s);
  f.grey = Volume<float>(geometry(), 0.0f);
  render_background(f.grey, gain);
  const long W = static_cast<long>(o.width_px), H = static_cast<long>(o.height_px);
  const auto inner = tube_inner_rows_px();
  const double wall = o.tube_wall_m / pixel_size_m();
  for (const SyntheticOocyte& ob : calibration ? std::vector<SyntheticOocyte>{} : objects_) {
    const Pose p = pose_at(ob, t);
    const double rx = ob.radius_px * max_gain(ob), ry = rx * ob.squash;
    const double blur = ob.speed_px_per_s * o.exposure_s;
    if (p.x + rx + blur < -1.0 || p.x - rx - blur > static_cast<double>(W)) continue;
    // Shadows on the walls beside the object (and just inside the lumen).
    for (long y = 0; y < H; ++y) {
      const double yy = static_cast<double>(y);
      const double d = std::max(inner[0] - yy, yy - inner[1]);
      if (d < -kShadowReachPx || d > wall) continue;
      float* row = f.grey.slice_data(0) + static_cast<std::size_t>(y) * o.width_px;
      for (long x = std::max(0L, static_cast<long>(p.x - 2 * rx)); x < std::min(W, static_cast<long>(p.x + 2 * rx) + 1); ++x) {
        const double a = (static_cast<double>(x) - p.x) / rx;
        const double reach = d < 0.0 ? std::exp(d / 2.0) : 1.0;
        row[x] *= static_cast<float>(1.0 - kShadowDepth * reach * std::exp(-a * a));
      }
    }
    // The object: transmission sampled kSubsamples times per pixel along x,
    // boxcar-averaged over the pixel plus the exposure's displacement.
    const long y0 = std::max(0L, static_cast<long>(std::floor(p.y - ry - 2))), y1 = std::min(H - 1, static_cast<long>(std::ceil(p.y + ry + 2)));
    const long x0 = std::max(0L, static_cast<long>(std::floor(p.x - rx - blur - 2))), x1 = std::min(W - 1, static_cast<long>(std::ceil(p.x + rx + blur + 2)));
    if (y0 > y1 || x0 > x1) continue;
    const double window = 1.0 + blur;  // pixels
    const int half = static_cast<int>(std::ceil(window * kSubsamples / 2.0));
    const long span = (x1 - x0 + 1) * kSubsamples + 2 * half;
    std::vector<double> prefix(static_cast<std::size_t>(span) + 1);
    OocyteTruth truth;
    truth.track_id = ob.track_id;
    truth.kind = ob.kind;
    truth.class_name = class_name_of(ob.kind);
    truth.pole_orientation_deg = p.pole_angle * 180.0 / std::numbers::pi;
    truth.boundary_point_px = {p.x + ob.pole_offset * ob.radius_px * std::cos(p.pole_angle),
                               p.y + ob.pole_offset * ob.radius_px * std::sin(p.pole_angle)};
    truth.bbox_px = {static_cast<int>(W), static_cast<int>(H), -1, -1};
    double sx = 0.0, sy = 0.0;
    for (long y = y0; y <= y1; ++y) {
      const double v = static_cast<double>(y) - p.y;
      prefix[0] = 0.0;
      for (long s = 0; s < span; ++s) {
        const double x = static_cast<double>(x0) - 0.5 + (static_cast<double>(s - half) + 0.5) / kSubsamples;
        prefix[static_cast<std::size_t>(s) + 1] = prefix[static_cast<std::size_t>(s)] + transmission(ob, sample(ob, p, x - p.x, v, rx));
      }
      float* row = f.grey.slice_data(0) + static_cast<std::size_t>(y) * o.width_px;
      const double reach = window * kSubsamples / 2.0;
      for (long x = x0; x <= x1; ++x) {
        const double centre = static_cast<double>((x - x0) * kSubsamples + half) + kSubsamples / 2.0;
        const auto a = static_cast<std::size_t>(std::max(0.0, std::round(centre - reach)));
        const auto b = static_cast<std::size_t>(std::min(static_cast<double>(span), std::round(centre + reach)));
        row[x] *= static_cast<float>((prefix[b] - prefix[a]) / static_cast<double>(b - a));
        // Ground truth at mid-exposure from the unblurred outline.
        const Sample s = sample(ob, p, static_cast<double>(x) - p.x, v, rx);
        if (s.inside_px < 0.0) continue;
        ++truth.area_px;
        sx += static_cast<double>(x);
        sy += static_cast<double>(y);
        (s.pole_px > 0.0 ? truth.dark_area_px : truth.bright_area_px)++;
        truth.bbox_px = {std::min(truth.bbox_px[0], static_cast<int>(x)), std::min(truth.bbox_px[1], static_cast<int>(y)),
                         std::max(truth.bbox_px[2], static_cast<int>(x)), std::max(truth.bbox_px[3], static_cast<int>(y))};
      }
    }
    if (truth.area_px == 0) continue;
    truth.centroid_px = {sx / static_cast<double>(truth.area_px), sy / static_cast<double>(truth.area_px)};
    truth.fully_in_view = p.x - rx > 0.5 && p.x + rx < static_cast<double>(W) - 1.5 && p.y - ry > 0.5 && p.y + ry < static_cast<double>(H) - 1.5;
    f.objects.push_back(truth);
  }
  // Camera noise (the stream's table of unit normals, read on from an offset
  // hashed from seed, frame and exposure) and 8-bit quantisation:
  // saturated background pixels stay at 1.
  const std::uint64_t h = splitmix(splitmix(o.seed) ^ (index * 0x100000001B3ull) ^ (static_cast<std::uint64_t>(noise_stream) << 40));
  const std::size_t offset = h % kNoiseTable;
  const float sigma = with_noise ? static_cast<float>(o.noise_sigma) : 0.0f;
  auto& px = f.grey.voxels();
  for (std::size_t i = 0; i < px.size(); ++i) {
    const float n = sigma * noise_[(offset + i) & (kNoiseTable - 1)];
    px[i] = std::round(std::clamp(px[i] + n, 0.0f, 1.0f) * 255.0f) / 255.0f;
  }
  return f;
}

std::vector<int> SyntheticOocyteStream::fully_seen_tracks() const {
  std::vector<int> ids;
  for (const SyntheticOocyte& ob : objects_) {
    const double rx = ob.radius_px * max_gain(ob);
    // Fully in view at some frame: its centre between rx + 1 and W - rx - 2 at a frame time.
    for (std::size_t k = 0; k < options_.frames; ++k) {
      const double x = pose_at(ob, static_cast<double>(k) / options_.fps).x;
      if (x - rx > 0.5 && x + rx < static_cast<double>(options_.width_px) - 1.5) {
        ids.push_back(ob.track_id);
        break;
      }
    }
  }
  return ids;
}

}  // namespace mrnav::classify
