#include "sim/training_volumes.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"
#include "core/text.hpp"
#include "mri/sequence_kind.hpp"
#include "sim/fast_model.hpp"
#include "sim/image_noise.hpp"

namespace mrnav::sim {
namespace {

constexpr double kMm = 1e-3;
constexpr double kDeg = kPi / 180.0;

// The fast model's spins on the lattice (the model's spoiling is ideal, so a lattice does not alias a
// spoiler's moment).
SpinSampling training_sampling(const TrainingAcquisition& a) { return SpinSampling{a.spins_inplane, a.spins_per_slice, 2.0, 0.0, 1}; }

// A bound of an object's or structure's extent from its centre.
double reach_m(const Shape& s) {
  switch (s.kind) {
    case Shape::Kind::kSphere: return s.radius_m;
    case Shape::Kind::kCapsule: return 0.5 * s.length_m;
    default: return 0.5 * (s.max_corner_m() - s.min_corner_m()).norm();
  }
}

struct Layout {
  Eigen::Vector3d axis[3];   // read, phase, slice (LPS unit vectors, each a coordinate axis)
  Eigen::Vector3d half_m;    // the imaged region's half extent along read, phase, slice
};

Eigen::Vector3d along(const Layout& l, double r, double p, double s) { return r * l.axis[0] + p * l.axis[1] + s * l.axis[2]; }

// Half extents in LPS of a region given along read, phase, slice (the axes are a permutation of x, y, z).
Eigen::Vector3d lps_extent(const Layout& l, const Eigen::Vector3d& rps) {
  return (rps[0] * l.axis[0] + rps[1] * l.axis[1] + rps[2] * l.axis[2]).cwiseAbs();
}

}  // namespace

std::string acquisition_kind_name(TrainingAcquisition::Kind kind) {
  switch (kind) {
    case TrainingAcquisition::Kind::kGre3d: return "gre3d";
    case TrainingAcquisition::Kind::kGre2dMultislice: return "gre2d";
    case TrainingAcquisition::Kind::kSe2dMultislice: return "se2d";
    case TrainingAcquisition::Kind::kSsfse2dMultislice: return "ssfse2d";
    case TrainingAcquisition::Kind::kBssfp3d: return "bssfp3d";
  }
  return "?";
}

std::string sequence_type(TrainingAcquisition::Kind kind) {
  const auto name = [](mri::SequenceKind k) { return mri::sequence_kind(k).name; };
  switch (kind) {
    case TrainingAcquisition::Kind::kGre3d:
    case TrainingAcquisition::Kind::kGre2dMultislice: return name(mri::SequenceKind::kGradientEcho);
    case TrainingAcquisition::Kind::kSe2dMultislice: return name(mri::SequenceKind::kSpinEcho);
    case TrainingAcquisition::Kind::kSsfse2dMultislice: return name(mri::SequenceKind::kSingleShotFastSpinEcho);
    case TrainingAcquisition::Kind::kBssfp3d: return name(mri::SequenceKind::kBalancedSsfp);
  }
  throw Error(ErrorCode::kInternal, "training volumes: an acquisition without its sequence type");
}

const std::vector<std::string>& sequence_types() {
  static const std::vector<std::string> types = [] {
    std::vector<std::string> t;
    for (const mri::SequenceKindInfo& k : mri::sequence_kinds()) t.push_back(k.name);
    return t;
  }();
  return types;
}

bool is_3d(TrainingAcquisition::Kind kind) {
  return kind == TrainingAcquisition::Kind::kGre3d || kind == TrainingAcquisition::Kind::kBssfp3d;
}

TrainingAcquisition::Kind acquisition_kind_from_name(const std::string& name) {
  using K = TrainingAcquisition::Kind;
  for (K k : {K::kGre3d, K::kGre2dMultislice, K::kSe2dMultislice, K::kSsfse2dMultislice, K::kBssfp3d})
    if (acquisition_kind_name(k) == name) return k;
  throw Error(ErrorCode::kInvalidInput,
              "acquisition kind \"" + name + "\": expected gre3d, gre2d, se2d, ssfse2d or bssfp3d");
}

std::vector<TrainingAcquisition::Kind> acquisition_kinds_from_list(const std::string& list) {
  std::vector<TrainingAcquisition::Kind> kinds;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = list.find(',', start);
    const std::string name = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (name.empty()) throw Error(ErrorCode::kInvalidInput, "acquisition kinds \"" + list + "\": empty entry (expected gre3d, gre2d, se2d, ssfse2d or bssfp3d, comma-separated)");
    kinds.push_back(acquisition_kind_from_name(name));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return kinds;
}

MagneticObject steel_sphere(const Eigen::Vector3d& center_m, double radius_m) {
  MagneticObject o;
  o.name = "steel_sphere";
  o.shape.kind = Shape::Kind::kSphere;
  o.shape.center_m = center_m;
  o.shape.radius_m = radius_m;
  o.material = find_material("chrome_steel", "training volumes");
  return o;
}

MagneticObject ferrofluid_sphere(const Eigen::Vector3d& center_m, double radius_m) {
  MagneticObject o = steel_sphere(center_m, radius_m);
  o.name = "ferrofluid_sphere";
  o.material = find_material("ferrofluid", "training volumes");
  return o;
}

MagneticObject ferrofluid_capsule(const Eigen::Vector3d& center_m, double radius_m, double length_m,
                                  const Eigen::Vector3d& axis) {
  if (!(length_m > 2.0 * radius_m)) throw Error(ErrorCode::kInvalidInput, "training capsule: length must exceed the diameter");
  MagneticObject o;
  o.name = "ferrofluid_capsule";
  o.shape.kind = Shape::Kind::kCapsule;
  o.shape.center_m = center_m;
  o.shape.radius_m = radius_m;
  o.shape.length_m = length_m;
  o.shape.axis = axis.normalized();
  Shape core;  // as scene.cpp builds a capsule's default core: 0.75 of the radius, the cylindrical part's length
  core.kind = Shape::Kind::kCylinder;
  core.center_m = center_m;
  core.axis = o.shape.axis;
  core.radius_m = 0.75 * radius_m;
  core.length_m = length_m - 2.0 * radius_m;
  o.core = core;
  o.material = find_material("ferrofluid", "training volumes");
  o.shell_material = find_material("acrylic", "training volumes");
  return o;
}

Scene phantom_box(const Eigen::Vector3d& size_m, const std::string& material) {
  Scene s;
  Body b;
  b.shape.kind = Shape::Kind::kBox;
  b.shape.size_m = size_m;
  b.material = find_material(material, "training volumes");
  s.bodies.push_back(b);
  return s;
}

TrainingAcquisition training_acquisition(TrainingAcquisition::Kind kind, mri::Plane plane, std::size_t matrix,
                                         double voxel_m, std::size_t partitions_or_slices, double slice_m, double te_s,
                                         double tr_s, double flip_rad, double bandwidth_Hz_per_px) {
  TrainingAcquisition a;
  a.kind = kind;
  const bool three_d = is_3d(kind);
  a.request.sequence = sequence_type(kind);
  mri::SequenceParams& p = a.request.params;
  p.encoding.plane = plane;
  p.encoding.matrix = {matrix, matrix, three_d ? partitions_or_slices : 1};
  p.encoding.fov_m = {matrix * voxel_m, matrix * voxel_m, three_d ? partitions_or_slices * slice_m : slice_m};
  p.encoding.slice_thickness_m = slice_m;
  p.te_s = te_s;
  p.tr_s = tr_s;
  p.flip_rad = flip_rad;
  p.bandwidth_Hz_per_px = bandwidth_Hz_per_px;
  a.slices = three_d ? 1 : partitions_or_slices;
  return a;
}

TrainingScene random_training_scene(std::uint64_t seed, std::size_t index, const TrainingSetOptions& options) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), static_cast<std::uint32_t>(index)};
  std::mt19937_64 rng(seq);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  const auto pick = [&](std::size_t n) { return static_cast<std::size_t>(std::min<double>(double(n) - 1, std::floor(u01(rng) * double(n)))); };

  std::vector<TrainingAcquisition::Kind> kinds = options.kinds;
  if (kinds.empty())
    kinds = {TrainingAcquisition::Kind::kGre3d, TrainingAcquisition::Kind::kGre2dMultislice, TrainingAcquisition::Kind::kSe2dMultislice};
  const TrainingAcquisition::Kind kind = kinds[index % kinds.size()];
  const std::size_t object_count =
      options.objects >= 0 ? static_cast<std::size_t>(options.objects) : (index / kinds.size()) % (options.max_objects + 1);

  // Acquisition: plane, voxel size, contrast, bandwidth.
  const mri::Plane plane = std::array{mri::Plane::kAxial, mri::Plane::kCoronal, mri::Plane::kSagittal}[pick(3)];
  const double voxel_m = std::array{1.0, 1.25, 1.5}[pick(3)] * kMm;
  const double bw = std::array{200.0, 260.0, 400.0}[pick(3)];
  const std::size_t matrix = 64;
  TrainingAcquisition acq;
  if (kind == TrainingAcquisition::Kind::kSsfse2dMultislice) {
    // Single-shot FSE as used for abdominal and fetal T2 imaging: thick slices (4-5 mm), a high readout
    // bandwidth and 1 ms pulses for the minimum echo spacing (4.2-5.2 ms here), and a reduced phase matrix
    // (40 lines over the same FOV, phase pixels 1.6 x the read pixels, as clinical SSFSE runs 50-70 %
    // phase resolution), so that the centre line (echo 21 of 40, linear order) falls at an effective TE
    // of ~90-110 ms. The full train is one shot per slice.
    const double ssfse_bw = std::array{500.0, 650.0, 800.0}[pick(3)];
    acq = training_acquisition(kind, plane, matrix, voxel_m, 12, std::array{4.0, 5.0}[pick(2)] * kMm, 0.0, 0.0,
                               90.0 * kDeg, ssfse_bw);
    acq.request.params.encoding.matrix[1] = 40;
    acq.request.params.rf_duration_s = 1e-3;
    acq.request.params.refocus_duration_s = 1e-3;
  } else if (kind == TrainingAcquisition::Kind::kBssfp3d) {
    // 3D balanced SSFP (TrueFISP/FIESTA) at its minimum TR (TE = TR/2), flip 30-60 deg, the high
    // bandwidths it is run with to keep TR short (banding).
    const double flip = std::array{30.0, 45.0, 60.0}[pick(3)] * kDeg;
    const double bssfp_bw = std::array{400.0, 600.0, 800.0}[pick(3)];
    const double slice = voxel_m * std::array{1.0, 1.5}[pick(2)];
    acq = training_acquisition(kind, plane, matrix, voxel_m, 20, slice, 0.0, 0.0, flip, bssfp_bw);
    acq.request.params.rf_duration_s = 1e-3;
  } else if (kind == TrainingAcquisition::Kind::kSe2dMultislice) {
    const double te = std::array{15.0, 25.0, 40.0}[pick(3)] * kMm;
    acq = training_acquisition(kind, plane, matrix, voxel_m, 12, std::array{2.0, 3.0}[pick(2)] * kMm, te,
                               std::array{400.0, 600.0}[pick(2)] * kMm, 90.0 * kDeg, bw);
  } else {
    const double te = std::array{5.0, 7.0, 10.0}[pick(3)] * kMm;
    const double flip = std::array{10.0, 20.0, 30.0, 40.0}[pick(4)] * kDeg;
    const bool three_d = kind == TrainingAcquisition::Kind::kGre3d;
    const double slice = three_d ? voxel_m * std::array{1.0, 1.5}[pick(2)] : std::array{2.0, 3.0}[pick(2)] * kMm;
    acq = training_acquisition(kind, plane, matrix, voxel_m, three_d ? 20 : 12, slice, te, te + 15.0 * kMm, flip, bw);
  }
  acq.snr = std::array{25.0, 40.0, 60.0}[pick(3)];

  Layout l;
  const mri::PlaneAxes ax = mri::plane_axes(plane);
  l.axis[0] = ax.read, l.axis[1] = ax.phase, l.axis[2] = ax.slice;
  const mri::Encoding& enc = acq.request.params.encoding;
  const double stack_m = acq.slices > 1 ? double(acq.slices) * enc.slice_thickness_m : enc.fov_m[2];
  l.half_m = Eigen::Vector3d(0.5 * enc.fov_m[0], 0.5 * enc.fov_m[1], 0.5 * stack_m);

  // Phantom: a box, a cylinder along the slice axis or an ellipsoid of water, agarose or muscle, inside
  // the field of view with air around it in plane and reaching beyond the imaged stack or slab along the slice
  // axis (as a body does; a phantom ending inside the stack joins every artifact near it to the air through
  // the dark partial-volume slice of its end face).
  TrainingScene ts;
  Scene& s = ts.scene;
  const std::string main_material = std::array<const char*, 3>{"water", "agarose", "muscle"}[pick(3)];
  Body body;
  body.material = find_material(main_material, "training volumes");
  const Eigen::Vector3d half(uniform(0.28, 0.4) * 2.0 * l.half_m[0], uniform(0.28, 0.4) * 2.0 * l.half_m[1],
                             uniform(1.3, 1.6) * l.half_m[2]);
  const std::size_t body_kind = pick(3);
  if (body_kind == 0) {
    body.shape.kind = Shape::Kind::kBox;
    body.shape.size_m = 2.0 * lps_extent(l, half);
  } else if (body_kind == 1) {
    body.shape.kind = Shape::Kind::kCylinder;
    body.shape.radius_m = std::min(half[0], half[1]);
    body.shape.length_m = 2.0 * half[2];
    body.shape.axis = l.axis[2];
  } else {
    body.shape.kind = Shape::Kind::kEllipsoid;
    body.shape.size_m = lps_extent(l, half + Eigen::Vector3d(0, 0, 0.5 * l.half_m[2]));
  }
  s.bodies.push_back(body);
  // Inner half extents along read, phase, slice where shapes may go (inscribed in every body kind).
  const double inscribe = body_kind == 0 ? 1.0 : body_kind == 1 ? 1.0 / std::sqrt(2.0) : 1.0 / std::sqrt(3.0);
  Eigen::Vector3d inner(half[0] * inscribe, half[1] * inscribe,
                        std::min(half[2] * (body_kind == 2 ? inscribe * 1.4 : 1.0), l.half_m[2]));
  if (body_kind == 1) inner[0] = inner[1] = std::min(half[0], half[1]) / std::sqrt(2.0);
  const auto inner_point = [&](double margin_m) {
    // Along the slice axis the body reaches beyond the stack: half the margin, at most half the stack.
    return along(l, uniform(-1, 1) * std::max(0.0, inner[0] - margin_m), uniform(-1, 1) * std::max(0.0, inner[1] - margin_m),
                 uniform(-1, 1) * std::max(0.0, inner[2] - std::min(0.5 * margin_m, 0.5 * inner[2])));
  };

  std::vector<std::pair<Eigen::Vector3d, double>> taken;  // centre, reach
  // Magnetic objects first (so that they find room): steel spheres, ferrofluid spheres or capsules, away from each other
  // (sized so that their artifacts at 3 T span ~5-20 mm; two objects are kept 30 mm apart, 15 mm inside the body so that the artifact does not reach the air).
  std::vector<Eigen::Vector3d> placed;
  for (std::size_t n = 0; n < object_count; ++n) {
    const std::size_t what = pick(3);
    MagneticObject o;
    if (what == 0) {
      o = steel_sphere(Eigen::Vector3d::Zero(), uniform(0.1, 0.2) * kMm);
    } else if (what == 1) {
      o = ferrofluid_sphere(Eigen::Vector3d::Zero(), uniform(0.35, 0.75) * kMm);
    } else {
      const double r = uniform(0.6, 1.0) * kMm;
      const Eigen::Vector3d axis(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
      o = ferrofluid_capsule(Eigen::Vector3d::Zero(), r, 2.0 * r + uniform(1.0, 2.0) * kMm,
                             axis.norm() > 0.1 ? axis : Eigen::Vector3d::UnitX());
    }
    const double r = reach_m(o.shape);
    for (int attempt = 0; attempt < 200; ++attempt) {
      const Eigen::Vector3d c = inner_point(r + 15.0 * kMm);
      bool free = true;
      for (const auto& p : placed) free = free && (c - p).norm() > 30 * kMm;
      if (!free) continue;
      o.shape.center_m = c;
      if (o.core) o.core->center_m = c;
      o.name += "_" + std::to_string(n);
      s.objects.push_back(o);
      placed.push_back(c);
      taken.emplace_back(c, r + 2.0 * kMm);  // structures keep 4 mm off the object (2 mm here, 2 mm there)
      break;
    }
  }
  // Then tissue-like structures (the negatives), away from the objects and each other: fat, muscle or water ellipsoids, air bubbles, acrylic rods.
  const std::size_t structures = 1 + pick(3);
  for (std::size_t n = 0; n < structures; ++n) {
    Body b;
    const std::size_t what = pick(4);
    if (what == 0 || what == 1) {
      const char* m = what == 0 ? "fat" : (main_material == std::string("muscle") ? "water" : "muscle");
      b.material = find_material(m, "training volumes");
      b.shape.kind = Shape::Kind::kEllipsoid;
      b.shape.size_m = Eigen::Vector3d(uniform(3, 10), uniform(3, 10), uniform(3, 10)) * kMm;
    } else if (what == 2) {
      b.material = find_material("air", "training volumes");
      b.shape.kind = Shape::Kind::kSphere;
      b.shape.radius_m = uniform(1.5, 4.0) * kMm;
    } else {
      b.material = find_material("acrylic", "training volumes");
      b.shape.kind = Shape::Kind::kCylinder;
      b.shape.radius_m = uniform(1.5, 3.0) * kMm;
      b.shape.length_m = uniform(10, 25) * kMm;
      b.shape.axis = l.axis[pick(3)];
    }
    const double r = reach_m(b.shape);
    for (int attempt = 0; attempt < 50; ++attempt) {
      const Eigen::Vector3d c = inner_point(std::min(r, 0.8 * inner.minCoeff()));
      bool free = true;
      for (const auto& [tc, tr] : taken) free = free && (c - tc).norm() > r + tr + 2 * kMm;
      if (!free) continue;
      b.shape.center_m = c;
      s.bodies.push_back(b);
      taken.emplace_back(c, r);
      break;
    }
  }

  ts.acquisition = acq;
  return ts;
}

SimulatedVolume image_training_scene(const TrainingScene& ts, const std::string& name, std::uint64_t noise_seed) {
  const TrainingAcquisition& a = ts.acquisition;
  SimulatedVolume out;
  out.source = ts;
  out.labelled.name = name;
  for (const MagneticObject& o : ts.scene.objects) out.labelled.capsule_centers_patient_m.push_back(o.shape.center_m);
  const mri::PlaneAxes ax = mri::plane_axes(a.request.params.encoding.plane);
  out.read_axis = ax.read;

  // Each slice (one for 3D) is its own fast-model acquisition; the noise is set once for the stack
  // from the brightest tissue (99th percentile of the object-free images), as FrameImager does per frame.
  std::vector<mri::Image> images, tissue;
  const std::size_t slices = is_3d(a.kind) ? 1 : a.slices;
  for (std::size_t k = 0; k < slices; ++k) {
    mri::SequenceParams p = a.request.params;
    const double offset_m = (static_cast<double>(k) - 0.5 * static_cast<double>(slices - 1)) * p.encoding.slice_thickness_m;
    p.encoding.center_m += offset_m * ax.slice;
    const mri::BuiltSequence built = mri::build_sequence(a.request.sequence, p);
    if (k == 0) {
      out.bandwidth_Hz_per_px = built.bandwidth_Hz_per_px;
      out.te_s = built.te_s;
      out.tr_s = built.tr_s;
    }
    FastScanner scanner(ts.scene, fast_sequence(a.request.sequence, built), training_sampling(a));
    out.flip_rad = fast_sequence(a.request.sequence, built).flip_rad;
    tissue.push_back(scanner.tissue_image());
    images.push_back(scanner.image());
  }
  std::vector<float> levels;
  for (const mri::Image& t : tissue)
    for (const auto& v : t.complex.voxels()) levels.push_back(std::abs(v));
  const auto q = levels.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(levels.size() - 1));
  std::nth_element(levels.begin(), q, levels.end());
  const double sigma = a.snr > 0.0 ? noise_sigma(*q, a.snr) : 0.0;
  for (std::size_t k = 0; k < images.size(); ++k)
    if (sigma > 0.0) add_complex_noise(images[k], sigma, noise_seed * 1000003u + k);

  if (images.size() == 1) {
    out.labelled.volume = images[0].magnitude();
    return out;
  }
  // Stack the slices along the geometry's third axis (the slice normal, either sign).
  VolumeGeometry g = images[0].complex.geometry();
  const double step = (images[1].complex.geometry().origin_m - g.origin_m).dot(g.direction.col(2));
  if (!(std::abs(std::abs(step) - a.request.params.encoding.slice_thickness_m) < 1e-6))
    throw Error(ErrorCode::kInternal, "training volumes: slice images are not " +
                                          std::to_string(a.request.params.encoding.slice_thickness_m * 1e3) + " mm apart");
  if (step < 0.0) std::reverse(images.begin(), images.end());
  g = images[0].complex.geometry();
  g.dims[2] = images.size();
  g.spacing_m[2] = a.request.params.encoding.slice_thickness_m;
  Volume<float> v(g, 0.0f);
  for (std::size_t k = 0; k < images.size(); ++k) {
    const Volume<float> m = images[k].magnitude();
    for (std::size_t j = 0; j < g.dims[1]; ++j)
      for (std::size_t i = 0; i < g.dims[0]; ++i) v(i, j, k) = m(i, j, 0);
  }
  out.labelled.volume = std::move(v);
  return out;
}

std::vector<SimulatedVolume> simulated_training_set(std::size_t count, std::uint64_t seed, const TrainingSetOptions& options) {
  // The scenes first (cheap): a set without any object is refused before seconds of imaging.
  std::vector<TrainingScene> scenes;
  for (std::size_t n = 0; n < count; ++n) scenes.push_back(random_training_scene(seed, n, options));
  if (std::all_of(scenes.begin(), scenes.end(), [](const TrainingScene& ts) { return ts.scene.objects.empty(); }))
    throw Error(ErrorCode::kInvalidInput, "simulated training set: none of the " + std::to_string(count) + " scenes of seed " +
                                              std::to_string(seed) +
                                              " holds an object (each holds 0-2): nothing to learn a capsule from; use more volumes");
  std::vector<SimulatedVolume> out;
  Progress progress("simulating training volumes", count);  // about 1.5 s each
  for (std::size_t n = 0; n < count; ++n, progress.advance()) {
    const TrainingScene& ts = scenes[n];
    out.push_back(image_training_scene(ts, "sim_" + std::to_string(n) + "_" + acquisition_kind_name(ts.acquisition.kind),
                                       seed * 7919u + n));
  }
  return out;
}

json::Json localization_errors(const mri::CapsuleLocalizer& localizer, const std::vector<SimulatedVolume>& volumes,
                               double match_radius_m) {
  struct Group {
    std::size_t objects = 0, detected = 0, false_detections = 0;
    std::vector<double> error_m, read_m, read_px, read_hz;
  };
  std::map<std::string, Group> groups;
  for (const SimulatedVolume& v : volumes) {
    std::vector<mri::CapsuleDetection> found;
    for (mri::CapsuleDetection& d : localizer.localize(v.labelled.volume))
      if (d.object_class == "capsule") found.push_back(std::move(d));
    const VolumeGeometry& g = v.labelled.volume.geometry();
    double read_voxel_m = 0.0;  // the voxel axis along the readout
    for (int a = 0; a < 3; ++a)
      if (std::abs(g.direction.col(a).dot(v.read_axis)) > 0.5) read_voxel_m = g.spacing_m[a];
    Group& kind = groups[acquisition_kind_name(v.source.acquisition.kind)];
    Group& type = groups[sequence_type(v.source.acquisition.kind)];
    std::vector<bool> used(found.size(), false);
    for (const Eigen::Vector3d& c : v.labelled.capsule_centers_patient_m) {
      std::size_t best = found.size();
      double best_m = match_radius_m;
      for (std::size_t i = 0; i < found.size(); ++i)
        if (!used[i] && (found[i].centroid_patient_m - c).norm() <= best_m) best = i, best_m = (found[i].centroid_patient_m - c).norm();
      for (Group* gr : {&kind, &type}) ++gr->objects;
      if (best == found.size()) continue;
      used[best] = true;
      const double read_m = (found[best].centroid_patient_m - c).dot(v.read_axis);
      for (Group* gr : {&kind, &type}) {
        ++gr->detected;
        gr->error_m.push_back(best_m);
        gr->read_m.push_back(read_m);
        gr->read_px.push_back(read_m / read_voxel_m);
        gr->read_hz.push_back(read_m / read_voxel_m * v.bandwidth_Hz_per_px);
      }
    }
    const auto extra = static_cast<std::size_t>(std::count(used.begin(), used.end(), false));
    kind.false_detections += extra;
    type.false_detections += extra;
  }
  const auto mean = [](const std::vector<double>& x) {
    return x.empty() ? 0.0 : std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
  };
  const auto sd = [&](const std::vector<double>& x) {
    if (x.size() < 2) return 0.0;
    const double m = mean(x);
    double s2 = 0.0;
    for (double e : x) s2 += (e - m) * (e - m);
    return std::sqrt(s2 / static_cast<double>(x.size() - 1));
  };
  // The median: a few large artifacts shift by several hundred Hz*px and pull the mean (docs/classify.md).
  const auto median = [](std::vector<double> x) {
    if (x.empty()) return 0.0;
    std::sort(x.begin(), x.end());
    const std::size_t n = x.size();
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
  };
  // The distinct bandwidths of the hits (Hz*px / px), rounded to 1 Hz/px.
  const auto bandwidths = [](const std::vector<double>& px, const std::vector<double>& hz) {
    std::vector<long> bw;
    for (std::size_t i = 0; i < px.size(); ++i)
      if (px[i] != 0.0) bw.push_back(std::lround(hz[i] / px[i]));
    std::sort(bw.begin(), bw.end());
    bw.erase(std::unique(bw.begin(), bw.end()), bw.end());
    return json::Json(bw);
  };
  json::Json out = json::Json::object();
  for (const auto& [name, gr] : groups)
    out[name] = {{"objects", gr.objects},
                 {"detected", gr.detected},
                 {"false_detections", gr.false_detections},
                 {"error_mean_mm", mean(gr.error_m) / kMm},
                 {"error_max_mm", gr.error_m.empty() ? 0.0 : *std::max_element(gr.error_m.begin(), gr.error_m.end()) / kMm},
                 {"read_bias_mm", mean(gr.read_m) / kMm},
                 {"read_bias_sd_mm", sd(gr.read_m) / kMm},
                 {"read_bias_px", mean(gr.read_px)},
                 {"read_bias_sd_px", sd(gr.read_px)},
                 {"read_bias_hz", median(gr.read_hz)},
                 {"read_bias_hz_mean", mean(gr.read_hz)},
                 {"read_bandwidths_Hz_per_px", bandwidths(gr.read_px, gr.read_hz)}};
  return out;
}

json::Json readout_bias_from_errors(const json::Json& errors) {
  json::Json bias = json::Json::object();
  for (const std::string& type : sequence_types()) {
    if (!errors.contains(type) || errors[type]["detected"].get<std::size_t>() == 0) continue;
    const json::Json& e = errors[type];
    json::Json entry{{"px", e["read_bias_px"]},
                     {"sd_px", e["read_bias_sd_px"]},
                     {"mm", e["read_bias_mm"]},
                     {"hits", e["detected"]}};
    if (e.contains("read_bias_hz")) {
      const std::string bws = join(e["read_bandwidths_Hz_per_px"], "/", [](const json::Json& b) { return std::to_string(b.get<long>()); });
      entry["hz"] = e["read_bias_hz"];
      entry["hz_mean"] = e["read_bias_hz_mean"];
      entry["hz_note"] = "median over the hits of the offset along the readout in pixels times the pixel bandwidth (" + bws +
                         " Hz/px); hz_mean is the mean, which outliers pull";
    }
    bias[type] = entry;
  }
  return bias;
}

json::Json SimulatedVolume::description() const {
  const TrainingAcquisition& a = source.acquisition;
  const mri::Encoding& e = a.request.params.encoding;
  const VolumeGeometry& g = labelled.volume.geometry();
  json::Json objects = json::Json::array();
  for (const MagneticObject& o : source.scene.objects) {
    const Eigen::Vector3d c = o.shape.center_m / kMm;
    json::Json j{{"name", o.name}, {"material", o.material.name}, {"shape", shape_name(o.shape.kind)},
                 {"radius_mm", o.shape.radius_m / kMm}, {"center_mm", {c.x(), c.y(), c.z()}}};
    if (o.shape.kind == Shape::Kind::kCapsule) j["length_mm"] = o.shape.length_m / kMm;
    objects.push_back(j);
  }
  json::Json bodies = json::Json::array();
  for (const Body& b : source.scene.bodies) bodies.push_back({{"shape", shape_name(b.shape.kind)}, {"material", b.material.name}});
  return {{"kind", acquisition_kind_name(a.kind)},
          {"sequence", a.request.sequence},
          {"plane", mri::plane_name(e.plane)},
          {"read_axis", {read_axis.x(), read_axis.y(), read_axis.z()}},
          {"voxel_mm", {g.spacing_m.x() / kMm, g.spacing_m.y() / kMm, g.spacing_m.z() / kMm}},
          {"dims", {g.dims[0], g.dims[1], g.dims[2]}},
          {"te_ms", te_s / kMm},
          {"tr_ms", tr_s / kMm},
          {"flip_deg", flip_rad / kDeg},
          {"bandwidth_Hz_per_px", bandwidth_Hz_per_px},
          {"snr", a.snr},
          {"objects", objects},
          {"bodies", bodies}};
}

}  // namespace mrnav::sim
