#include "classify/synthetic_sem_scene.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

constexpr double kEdgeFactorCap = 4.0;  // 1 / cos(tilt) at ~75 degrees: the rim of a tube or sphere

struct AxisPoint {
  double t = 0.0;         // 0..1 along the segment
  double distance = 0.0;  // from the axis point
};

AxisPoint nearest_on_axis(const SemCapsule& c, const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = c.second_m - c.first_m;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - c.first_m).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return {t, (p - (c.first_m + t * ab)).norm()};
}

double radius_at(const SemCapsule& c, double t) { return c.radius_first_m + t * (c.radius_second_m - c.radius_first_m); }

double blur_at(const SemCapsule& c, double t) {
  if (c.blur_at_tip_m <= 0.0 || t <= c.rise_from || c.rise_from >= 1.0) return 0.0;
  return c.blur_at_tip_m * (t - c.rise_from) / (1.0 - c.rise_from);
}

// The outer reach of the capsule's visible profile at t (radius widened by blur).
double reach_at(const SemCapsule& c, double t) {
  const double r = radius_at(c, t), s = blur_at(c, t);
  return std::sqrt(r * r + 4.0 * s * s);
}

// Yield at p relative to the substrate (1 outside the capsule).
double capsule_yield(const SemCapsule& c, const Eigen::Vector2d& p) {
  const AxisPoint a = nearest_on_axis(c, p);
  const double r = radius_at(c, a.t), s = blur_at(c, a.t);
  const double reach = std::sqrt(r * r + 4.0 * s * s);
  if (a.distance >= reach) return 1.0;
  const double u = a.distance / reach;
  const double edge = std::min(kEdgeFactorCap, 1.0 / std::sqrt(std::max(1e-12, 1.0 - u * u)));
  const double focused_excess = c.yield * (1.0 + c.edge_gain * (edge - 1.0)) - 1.0;
  if (s <= 0.0) return 1.0 + focused_excess;
  // Blurred: the same integrated signal over the wider reach, the edge
  // brightening fading into a smooth (projected thickness) profile.
  const double w = std::min(1.0, s / r);
  const double smooth_excess = (c.yield - 1.0) * std::sqrt(1.0 - u * u);
  return 1.0 + (r / reach) * ((1.0 - w) * focused_excess + w * smooth_excess);
}

double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Distance between two segments (0 when they intersect).
double segments_distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
  const double d1 = cross2(b - a, c - a), d2 = cross2(b - a, d - a), d3 = cross2(d - c, a - c), d4 = cross2(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 0.0;
  return std::min({segment_distance(a, c, d), segment_distance(b, c, d), segment_distance(c, a, b), segment_distance(d, a, b)});
}

double max_reach(const SemCapsule& c) { return std::max(reach_at(c, 0.0), reach_at(c, 1.0)); }

// Gap between two objects' capsules (conservative: the largest reach of each).
double object_gap(const SemObject& a, const SemObject& b) {
  double gap = std::numeric_limits<double>::infinity();
  for (const SemCapsule& p : a.parts) {
    for (const SemCapsule& q : b.parts) {
      gap = std::min(gap, segments_distance(p.first_m, p.second_m, q.first_m, q.second_m) - max_reach(p) - max_reach(q));
    }
  }
  return gap;
}

bool inside_frame(const SemObject& o, const SemImaging& im, double margin_m) {
  const double px = im.pixel_size_m();
  const double w = (static_cast<double>(im.width_px) - 1.0) * px, h = (static_cast<double>(im.height_px) - 1.0) * px;
  for (const SemCapsule& c : o.parts) {
    const double r = max_reach(c) + margin_m;
    for (const Eigen::Vector2d& p : {c.first_m, c.second_m}) {
      if (p.x() - r < 0.0 || p.y() - r < 0.0 || p.x() + r > w || p.y() + r > h) return false;
    }
  }
  return true;
}

bool is_tube(const SemObject& o) { return o.kind.find("tube") != std::string::npos || o.kind == "fragment"; }

// Renders one capsule's yield into `yield` (max with what is there) and its
// pixel-centre footprint into `labels`.
void render_capsule(const SemCapsule& c, std::int32_t label, const SemImaging& im, std::vector<double>& yield,
                    std::vector<std::int32_t>& labels) {
  const double px = im.pixel_size_m();
  const double reach = max_reach(c);
  const auto lo = [&](double v) { return static_cast<std::ptrdiff_t>(std::floor((v - reach) / px)) - 1; };
  const auto hi = [&](double v) { return static_cast<std::ptrdiff_t>(std::ceil((v + reach) / px)) + 1; };
  const std::ptrdiff_t W = static_cast<std::ptrdiff_t>(im.width_px), H = static_cast<std::ptrdiff_t>(im.height_px);
  const std::ptrdiff_t x0 = std::max<std::ptrdiff_t>(0, lo(std::min(c.first_m.x(), c.second_m.x())));
  const std::ptrdiff_t x1 = std::min(W - 1, hi(std::max(c.first_m.x(), c.second_m.x())));
  const std::ptrdiff_t y0 = std::max<std::ptrdiff_t>(0, lo(std::min(c.first_m.y(), c.second_m.y())));
  const std::ptrdiff_t y1 = std::min(H - 1, hi(std::max(c.first_m.y(), c.second_m.y())));
  for (std::ptrdiff_t y = y0; y <= y1; ++y) {
    for (std::ptrdiff_t x = x0; x <= x1; ++x) {
      const Eigen::Vector2d p(static_cast<double>(x) * px, static_cast<double>(y) * px);
      const AxisPoint a = nearest_on_axis(c, p);
      const double r_here = reach_at(c, a.t);
      if (a.distance > r_here + px) continue;
      const std::size_t idx = static_cast<std::size_t>(y * W + x);
      if (a.distance < radius_at(c, a.t)) labels[idx] = label;
      double value;
      if (std::abs(a.distance - r_here) < px) {  // near the edge: 3 x 3 subsamples for the partial pixel
        value = 0.0;
        for (int sy = -1; sy <= 1; ++sy) {
          for (int sx = -1; sx <= 1; ++sx) value += capsule_yield(c, p + Eigen::Vector2d(sx, sy) * (px / 3.0));
        }
        value /= 9.0;
      } else {
        value = capsule_yield(c, p);
      }
      yield[idx] = std::max(yield[idx], value);
    }
  }
}

// Tips of a tube's axis extended by the end radii [m].
std::array<Eigen::Vector2d, 2> tube_tips(const SemCapsule& c) {
  const Eigen::Vector2d ab = c.second_m - c.first_m;
  const Eigen::Vector2d u = ab.norm() > 0.0 ? Eigen::Vector2d(ab.normalized()) : Eigen::Vector2d::UnitX();
  return {c.first_m - c.radius_first_m * u, c.second_m + c.radius_second_m * u};
}

// A Poisson sample: inversion of the CDF for small means (a few steps, no
// per-pixel set-up), the library's sampler above.
int poisson(double mean, std::mt19937& rng) {
  if (mean >= 40.0) return std::poisson_distribution<int>(mean)(rng);
  const double u = std::generate_canonical<double, 53>(rng);
  double p = std::exp(-mean), cdf = p;
  int k = 0;
  while (u > cdf && k < 200) {
    ++k;
    p *= mean / k;
    cdf += p;
  }
  return k;
}

}  // namespace

double sem_pixel_size_m(double magnification, std::size_t width_px) {
  if (!(magnification > 0.0) || width_px == 0) {
    throw Error(ErrorCode::kInvalidInput, "sem pixel size: magnification must be > 0 and the width at least one pixel");
  }
  return kSemFieldWidthAtUnitMagnification_m / (magnification * static_cast<double>(width_px));
}

SemRender render_sem_scene(const SemScene& scene, unsigned noise_seed) {
  const SemImaging& im = scene.imaging;
  if (im.width_px < 2 || im.height_px < 2 || !(im.dwell_time_s > 0.0) || !(im.substrate_electrons_per_s > 0.0)) {
    throw Error(ErrorCode::kInvalidInput, "sem scene: needs at least 2 x 2 pixels and a positive dwell time and electron rate");
  }
  const double px = im.pixel_size_m();
  const std::size_t W = im.width_px, H = im.height_px, n = W * H;
  std::vector<double> yield(n, 1.0);
  std::vector<std::int32_t> labels(n, 0);
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    for (const SemCapsule& c : scene.objects[o].parts) render_capsule(c, static_cast<std::int32_t>(o + 1), im, yield, labels);
  }

  VolumeGeometry g;
  g.dims = {W, H, 1};
  g.spacing_m = Eigen::Vector3d(px, px, px);
  SemRender out{Volume<float>(g, 0.0f), Volume<std::int32_t>(g, 0), {}};
  out.truth_labels.voxels() = labels;
  std::mt19937 rng(noise_seed);
  const double electrons = im.substrate_electrons_per_s * im.dwell_time_s;
  for (std::size_t y = 0; y < H; ++y) {
    const double row = static_cast<double>(y) / static_cast<double>(H - 1);
    const double contrast = im.contrast_grey_per_electron * (1.0 + im.contrast_drift * row);
    const double brightness = im.brightness_grey + im.brightness_drift_grey * row;
    for (std::size_t x = 0; x < W; ++x) {
      const double tilt = 1.0 + im.substrate_tilt * (static_cast<double>(x) / static_cast<double>(W - 1) - 0.5);
      const double mean = std::max(1e-9, yield[y * W + x] * tilt * electrons);
      const double grey = std::round(contrast * poisson(mean, rng) + brightness);
      out.image.voxels()[y * W + x] = static_cast<float>(std::clamp(grey, 0.0, 255.0));
    }
  }

  // Ground truth from the footprint and the geometry.
  const std::size_t m = scene.objects.size();
  std::vector<Eigen::Vector2d> sum(m, Eigen::Vector2d::Zero());
  std::vector<Eigen::Matrix2d> outer(m, Eigen::Matrix2d::Zero());
  std::vector<std::size_t> count(m, 0);
  std::vector<std::array<int, 4>> bbox(m, {std::numeric_limits<int>::max(), std::numeric_limits<int>::max(), -1, -1});
  for (std::size_t y = 0; y < H; ++y) {
    for (std::size_t x = 0; x < W; ++x) {
      const std::int32_t l = labels[y * W + x];
      if (l == 0) continue;
      const std::size_t o = static_cast<std::size_t>(l - 1);
      const Eigen::Vector2d p(static_cast<double>(x), static_cast<double>(y));
      sum[o] += p;
      outer[o] += p * p.transpose();
      ++count[o];
      bbox[o] = {std::min(bbox[o][0], int(x)), std::min(bbox[o][1], int(y)), std::max(bbox[o][2], int(x)), std::max(bbox[o][3], int(y))};
    }
  }
  for (std::size_t o = 0; o < m; ++o) {
    const SemObject& obj = scene.objects[o];
    SemObjectTruth t;
    t.class_name = obj.class_name;
    t.kind = obj.kind;
    t.crossing = obj.crossing;
    t.isolated = obj.isolated;
    t.pixel_count = count[o];
    Eigen::Vector2d centroid = obj.parts.empty() ? Eigen::Vector2d::Zero() : Eigen::Vector2d(obj.parts[0].first_m / px);
    if (count[o] > 0) {
      centroid = sum[o] / static_cast<double>(count[o]);
      t.bbox_px = bbox[o];
    } else {
      t.bbox_px = {int(std::lround(centroid.x())), int(std::lround(centroid.y())), int(std::lround(centroid.x())), int(std::lround(centroid.y()))};
    }
    t.centroid_px = {centroid.x(), centroid.y()};
    std::array<Eigen::Vector2d, 2> ends{centroid, centroid};
    if (is_tube(obj) && !obj.parts.empty()) {
      const auto tips = tube_tips(obj.parts[0]);
      ends = {tips[0] / px, tips[1] / px};
    } else if (count[o] > 1) {
      // The extremes of the footprint along its principal axis.
      const Eigen::Matrix2d scatter = outer[o] - static_cast<double>(count[o]) * centroid * centroid.transpose();
      const Eigen::Vector2d axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvectors().col(1);
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int y = bbox[o][1]; y <= bbox[o][3]; ++y) {
        for (int x = bbox[o][0]; x <= bbox[o][2]; ++x) {
          if (labels[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] != static_cast<std::int32_t>(o + 1)) continue;
          const double s = axis.dot(Eigen::Vector2d(x, y) - centroid);
          lo = std::min(lo, s);
          hi = std::max(hi, s);
        }
      }
      ends = {centroid + lo * axis, centroid + hi * axis};
    }
    t.endpoints_px = {{{ends[0].x(), ends[0].y()}, {ends[1].x(), ends[1].y()}}};
    t.length_m = (ends[1] - ends[0]).norm() * px;
    out.objects.push_back(t);
  }
  return out;
}

namespace {

class SceneBuilder {
 public:
  SceneBuilder(const SemSceneOptions& o, std::mt19937& rng) : o_(o), rng_(rng) {}

  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  double log_uniform(double a, double b) { return std::exp(uniform(std::log(a), std::log(b))); }
  std::size_t count(std::size_t max) { return std::uniform_int_distribution<std::size_t>(0, max)(rng_); }
  Eigen::Vector2d direction() {
    const double a = uniform(0.0, 2.0 * std::numbers::pi);
    return {std::cos(a), std::sin(a)};
  }

  SemImaging imaging() {
    SemImaging im;
    im.width_px = o_.width_px;
    im.height_px = o_.height_px;
    im.magnification = log_uniform(o_.magnification_min, o_.magnification_max);
    im.dwell_time_s = log_uniform(o_.dwell_min_s, o_.dwell_max_s);
    // The SEM's automatic brightness/contrast puts the substrate near grey 45.
    im.contrast_grey_per_electron = 35.0 / (im.substrate_electrons_per_s * im.dwell_time_s) * uniform(0.8, 1.2);
    im.brightness_grey = uniform(5.0, 20.0);
    if (o_.drift) {
      im.contrast_drift = uniform(-0.15, 0.15);
      im.brightness_drift_grey = uniform(-8.0, 8.0);
      im.substrate_tilt = uniform(-0.1, 0.1);
    }
    return im;
  }

  // A random point of the frame [m].
  Eigen::Vector2d anywhere(const SemImaging& im) {
    const double px = im.pixel_size_m();
    return {uniform(0.0, static_cast<double>(im.width_px - 1) * px), uniform(0.0, static_cast<double>(im.height_px - 1) * px)};
  }

  SemCapsule tube_axis(const Eigen::Vector2d& centre, const Eigen::Vector2d& dir, double length, double diameter) {
    SemCapsule c;
    c.radius_first_m = c.radius_second_m = diameter / 2.0;
    const double half = length / 2.0 - c.radius_first_m;  // tip to tip = length
    c.first_m = centre - half * dir;
    c.second_m = centre + half * dir;
    c.yield = uniform(2.5, 4.0);
    c.edge_gain = uniform(0.3, 0.8);
    return c;
  }

  SemObject cnt(const SemImaging& im, const std::string& kind) {
    SemObject o;
    o.class_name = "cnt";
    o.kind = kind;
    const double length = uniform(o_.tube_length_min_m, o_.tube_length_max_m);
    const double diameter = uniform(o_.tube_diameter_min_m, o_.tube_diameter_max_m);
    const Eigen::Vector2d dir = direction();
    SemCapsule axis = tube_axis(anywhere(im), dir, length, diameter);
    if (kind == "conical_tube") axis.radius_second_m = axis.radius_first_m * uniform(0.35, 0.7);
    if (kind == "rising_tube") {
      axis.rise_from = uniform(0.4, 0.8);
      axis.blur_at_tip_m = uniform(0.1e-6, 0.4e-6);
    }
    o.parts.push_back(axis);
    if (kind == "tube_with_material") {
      const std::size_t blobs = 1 + count(2);
      const Eigen::Vector2d normal(-dir.y(), dir.x());
      for (std::size_t b = 0; b < blobs; ++b) {
        SemCapsule m;
        const double r = axis.radius_first_m;
        m.first_m = m.second_m = axis.first_m + uniform(0.1, 0.9) * (axis.second_m - axis.first_m) + uniform(-1.0, 1.0) * r * normal;
        m.radius_first_m = m.radius_second_m = r * uniform(1.5, 4.0);
        m.yield = uniform(1.8, 3.5);
        m.edge_gain = uniform(0.2, 0.6);
        o.parts.push_back(m);
      }
    }
    return o;
  }

  SemObject fragment(const SemImaging& im) {
    SemObject o;
    o.class_name = "debris";
    o.kind = "fragment";
    o.parts.push_back(tube_axis(anywhere(im), direction(), uniform(o_.fragment_length_min_m, o_.fragment_length_max_m),
                                uniform(o_.tube_diameter_min_m, o_.tube_diameter_max_m)));
    return o;
  }

  SemObject sphere(const Eigen::Vector2d& centre, double radius) {
    SemObject o;
    o.class_name = "debris";
    o.kind = "sphere";
    SemCapsule c;
    c.first_m = c.second_m = centre;
    c.radius_first_m = c.radius_second_m = radius;
    c.yield = uniform(1.8, 4.0);
    c.edge_gain = uniform(0.3, 0.8);
    o.parts.push_back(c);
    return o;
  }

  // A cluster of 3-8 blobs and short rods around `centre` with spread `spread`.
  SemObject chaotic(const Eigen::Vector2d& centre, double spread) {
    SemObject o;
    o.class_name = "debris";
    o.kind = "chaotic";
    std::normal_distribution<double> offset(0.0, spread);
    const std::size_t parts = 3 + count(5);
    Eigen::Vector2d at = centre;
    for (std::size_t b = 0; b < parts; ++b) {
      SemCapsule c;
      const double r = uniform(0.25, 0.6) * spread + 0.1e-6;
      c.first_m = at;
      c.second_m = at + uniform(0.0, 1.5) * spread * direction();
      c.radius_first_m = r;
      c.radius_second_m = r * uniform(0.5, 1.2);
      c.yield = uniform(1.5, 3.5);
      c.edge_gain = uniform(0.1, 0.5);
      o.parts.push_back(c);
      // The next part starts on this one, so the cluster stays one object.
      at = c.first_m + uniform(0.0, 1.0) * (c.second_m - c.first_m) + 0.5 * r * direction();
    }
    return o;
  }

  // Places `group` (one or more objects moved together) apart from what is
  // placed and inside the frame; `make` draws a fresh candidate each try.
  template <typename Make>
  void place(SemScene& scene, Make make) {
    const double margin = 4.0 * scene.imaging.pixel_size_m();
    for (int attempt = 0; attempt < 400; ++attempt) {
      std::vector<SemObject> group = make();
      bool ok = true;
      for (const SemObject& g : group) {
        ok = ok && inside_frame(g, scene.imaging, margin);
        for (const SemObject& p : scene.objects) ok = ok && object_gap(g, p) > o_.min_gap_m;
        if (!ok) break;
      }
      if (!ok) continue;
      for (SemObject& g : group) scene.objects.push_back(std::move(g));
      return;
    }
  }

 private:
  const SemSceneOptions& o_;
  std::mt19937& rng_;
};

}  // namespace

SemScene bare_substrate_scene(const SemSceneOptions& options, std::mt19937& rng) {
  SceneBuilder b(options, rng);
  SemScene s;
  s.imaging = b.imaging();
  return s;
}

SemScene random_sem_scene(const SemSceneOptions& options, std::mt19937& rng) {
  SceneBuilder b(options, rng);
  SemScene s;
  s.imaging = b.imaging();
  const std::size_t tubes = b.count(options.tubes_max), pairs = b.count(options.crossing_pairs_max);
  const std::size_t touching = b.count(options.touching_max), spheres = b.count(options.spheres_max);
  const std::size_t chaotic = b.count(options.chaotic_max), fragments = b.count(options.fragments_max);
  static const char* const kKinds[] = {"tube", "conical_tube", "rising_tube", "tube_with_material"};
  for (std::size_t t = 0; t < tubes; ++t) {
    const std::string kind = kKinds[b.count(3)];
    b.place(s, [&] { return std::vector<SemObject>{b.cnt(s.imaging, kind)}; });
  }
  for (std::size_t p = 0; p < pairs; ++p) {
    b.place(s, [&] {
      SemObject first = b.cnt(s.imaging, "tube"), second = b.cnt(s.imaging, "tube");
      // Turn and shift the second so that it crosses the first at 30-90 degrees.
      const SemCapsule& a = first.parts[0];
      SemCapsule& c = second.parts[0];
      const Eigen::Vector2d at = a.first_m + b.uniform(0.25, 0.75) * (a.second_m - a.first_m);
      const Eigen::Vector2d u = (a.second_m - a.first_m).normalized();
      const double turn = b.uniform(std::numbers::pi / 6.0, std::numbers::pi / 2.0) * (b.uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0);
      const Eigen::Vector2d v(std::cos(turn) * u.x() - std::sin(turn) * u.y(), std::sin(turn) * u.x() + std::cos(turn) * u.y());
      const double half = (c.second_m - c.first_m).norm() / 2.0, shift = b.uniform(-0.3, 0.3) * half;
      c.first_m = at + (shift - half) * v;
      c.second_m = at + (shift + half) * v;
      for (SemObject* o : {&first, &second}) {
        o->crossing = true;
        o->isolated = false;
      }
      return std::vector<SemObject>{first, second};
    });
  }
  for (std::size_t t = 0; t < touching; ++t) {
    b.place(s, [&] {
      SemObject tube = b.cnt(s.imaging, "tube");
      const SemCapsule& a = tube.parts[0];
      const Eigen::Vector2d u = (a.second_m - a.first_m).normalized();
      const double radius = b.uniform(0.8e-6, 2.0e-6);
      SemObject blob = b.uniform(0.0, 1.0) < 0.5 ? b.sphere(a.second_m + 0.6 * radius * u, radius)
                                                  : b.chaotic(a.second_m + 0.5 * radius * u, 0.6 * radius);
      tube.isolated = blob.isolated = false;
      return std::vector<SemObject>{tube, blob};
    });
  }
  for (std::size_t d = 0; d < fragments; ++d) b.place(s, [&] { return std::vector<SemObject>{b.fragment(s.imaging)}; });
  for (std::size_t d = 0; d < spheres; ++d) {
    b.place(s, [&] { return std::vector<SemObject>{b.sphere(b.anywhere(s.imaging), b.uniform(0.15e-6, 1.2e-6))}; });
  }
  for (std::size_t d = 0; d < chaotic; ++d) {
    b.place(s, [&] { return std::vector<SemObject>{b.chaotic(b.anywhere(s.imaging), b.uniform(0.3e-6, 1.5e-6))}; });
  }
  return s;
}

}  // namespace mrnav::classify
