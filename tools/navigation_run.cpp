#include "tools/navigation_run.hpp"

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <random>

#include "classify/background_subtraction.hpp"
#include "classify/pipeline.hpp"
#include "classify/region_of_interest.hpp"
#include "control/scheduler.hpp"
#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/wall_clock.hpp"
#include "mri/localizer_calibration.hpp"
#include "sim/artifact_fit.hpp"
#include "sim/calibration_frames.hpp"
#include "sim/field_model.hpp"
#include "sim/projection_fit.hpp"
#include "sim/slab_projection.hpp"
#include "sim/world_scene.hpp"

namespace mrnav::tools {

// The request as the loop plays it with no propulsion (the lobe's time, zero amplitude): the contrast
// of the loop's frames, and the one model build the loop and the calibration share.
mri::ImagingRequest loop_request(const Scenario& s) {
  const control::NavigatorConfig& n = s.navigator;
  const control::Scheduler scheduler(n.imaging, control::parse_scheduling(n.scheduling), n.duty_cycle, n.limits);
  control::GradientLimiter limiter(n.limits);
  return scheduler.request(scheduler.shape(limiter, Eigen::Vector3d::Zero(), 0.0));
}

namespace {

// Random rest positions of every capsule in the fluid, clear of the container walls and obstacles by
// its radius plus `clearance_m` (the artifact of a capsule against a wall is cut by the ROI); floating
// capsules at the surface; in a 2D frame the capsule stays at its start height along the slice normal.
std::vector<Eigen::Vector3d> random_places(const sim::World& w, const mri::ImagingRequest& imaging, double clearance_m,
                                           std::mt19937_64& rng) {
  const Eigen::Vector3d up = w.up();
  const bool planar = !imaging.params.encoding.is_3d();
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < w.capsules.size(); ++i) {
    const double margin = w.capsules[i].radius_m + clearance_m;
    Eigen::Vector3d lo = w.container.min_m.array() + margin, hi = w.container.max_m.array() - margin;
    // Stay inside the imaged field of view (read, phase, and the slab of a 3D frame).
    const mri::Encoding& e = imaging.params.encoding;
    const mri::PlaneAxes ax = mri::plane_axes(e.plane);
    const Eigen::Vector3d logical[3] = {ax.read, ax.phase, ax.slice};
    for (int l = 0; l < (planar ? 2 : 3); ++l)
      for (int a = 0; a < 3; ++a)
        if (std::abs(logical[l][a]) > 0.5) {
          lo[a] = std::max(lo[a], e.center_m[a] - 0.5 * e.fov_m[l] + margin);
          hi[a] = std::min(hi[a], e.center_m[a] + 0.5 * e.fov_m[l] - margin);
        }
    Eigen::Vector3d p;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 10000) throw Error(ErrorCode::kInvalidInput, "localizer calibration: no free place for capsule " + std::to_string(i));
      for (int a = 0; a < 3; ++a) p[a] = std::uniform_real_distribution<double>(lo[a], std::max(lo[a], hi[a]))(rng);
      if (w.capsules[i].floating) p += (w.container.water_surface_m - p.dot(up)) * up;
      else if (planar) p += (w.start_positions_m[i].dot(up) - p.dot(up)) * up;
      bool free = true;
      for (const sim::Obstacle& o : w.obstacles) free = free && (o.nearest_point_m(p) - p).norm() > margin;
      if (free) break;
    }
    out.push_back(p);
  }
  return out;
}

// What the localiser sees of a frame: the empty-phantom reference subtracted (flat where nothing
// changed) and everything outside the fluid's region of interest set to the tissue level.
struct Preprocessing {
  Volume<std::uint8_t> roi;
  std::optional<Volume<float>> reference;
  float level = 0.0f;

  Volume<float> operator()(const Volume<float>& frame) const {
    Volume<float> out = frame;
    if (reference) classify::subtract_background(out, *reference, level);
    classify::fill_outside_roi(out, roi);
    return out;
  }
};

std::vector<Eigen::Vector3d> out_of_view(const sim::World& w) {
  return std::vector<Eigen::Vector3d>(w.capsules.size(), Eigen::Vector3d(0.0, 0.0, 100.0));  // 100 m away
}

Preprocessing make_preprocessing(const Scenario& s, sim::SimulatedScanner& scanner) {
  Preprocessing p;
  p.roi = scanner.imager().material_roi("water", s.localizer.roi_margin_voxels);
  if (s.localizer.reference_frames == 0) return p;
  std::vector<Volume<float>> empty;
  for (std::size_t n = 0; n < s.localizer.reference_frames; ++n) empty.push_back(scanner.imager().image_at(out_of_view(s.world)));
  p.reference = classify::average_frames(empty);
  std::vector<float> inside;
  for (std::size_t i = 0; i < p.roi.voxels().size(); ++i)
    if (p.roi.voxels()[i]) inside.push_back(p.reference->voxels()[i]);
  if (inside.empty()) throw Error(ErrorCode::kInvalidInput, "localizer.roi_margin_voxels: no voxel of the frame is left in the fluid");
  std::nth_element(inside.begin(), inside.begin() + static_cast<std::ptrdiff_t>(inside.size() / 2), inside.end());
  p.level = inside[inside.size() / 2];
  return p;
}

mri::CapsuleLocalizer make_localizer(const Scenario& s, sim::SimulatedScanner& scanner, const Preprocessing& preprocess,
                                     json::Json& report) {
  const classify::Pipeline pipeline = classify::pipeline_from_name_or_file("capsule-mri");
  // The model method fits every candidate, whatever its class: no classifier to calibrate.
  if (s.localizer.model == "builtin" || (s.localizer.method == "model" && s.localizer.model == "calibrate")) {
    report = {{"model", "builtin"}};
    return mri::CapsuleLocalizer::with_default_model();
  }
  if (s.localizer.model != "calibrate") {
    report = {{"model", s.localizer.model}};
    return mri::CapsuleLocalizer(pipeline, classify::SvmClassifier::load(s.localizer.model));
  }
  const mri::ImagingRequest still = loop_request(s);
  std::vector<mri::LabelledVolume> frames = sim::calibration_frames(
      scanner.imager(), still,
      [&](std::mt19937_64& rng) { return random_places(s.world, still, 0.015, rng); },
      s.localizer.calibration_frames, s.scanner.seed + 1000);
  for (mri::LabelledVolume& f : frames) f.volume = preprocess(f.volume);
  // After preprocessing there may be nothing but capsule artifacts; the phantom's own structures
  // (walls, the air beyond them), imaged as they are without capsules, are the negatives the
  // classifier learns to reject.
  for (std::size_t n = 0; n < std::max<std::size_t>(2, frames.size() / 10); ++n)
    frames.push_back({"phantom_" + std::to_string(n), scanner.imager().image_at(out_of_view(s.world)), {}});
  mri::CalibrationOptions options;
  options.match_radius_m = s.localizer.match_radius_m;
  options.training.grid.log2_c_step = 4;  // a coarse grid: C 2^-5..2^15, gamma 2^-15..2^1 in steps of 16x
  options.training.grid.log2_gamma_step = 4;
  mri::LocalizerCalibration cal = mri::calibrate_capsule_localizer(pipeline, frames, options);
  report = cal.report;
  report["model"] = "calibrate";
  return std::move(cal.localizer);
}

}  // namespace

std::unique_ptr<sim::SimulatedScanner> make_simulated_scanner(const Scenario& s) {
  sim::SimulatedScannerOptions so;
  so.b0_T = s.scanner.b0_T;
  so.field_grid_mm = s.scanner.field_grid_mm;
  so.reconstruction_s = s.scanner.reconstruction_s;
  so.imaging.snr = s.scanner.snr;
  so.imaging.motion_segments = s.scanner.motion_segments;
  so.imaging.sampling.per_voxel_inplane = s.scanner.spins_per_voxel;
  so.imaging.sampling.per_slice = s.scanner.spins_per_slice;
  so.imaging.seed = s.scanner.seed;
  so.imaging.fast.translation_kernel = s.scanner.translation_kernel;
  auto scanner = std::make_unique<sim::SimulatedScanner>(s.world, so);
  const control::Navigator validated(s.navigator);  // nothing is prepared for a configuration that cannot run
  scanner->imager().prepare(loop_request(s));  // the susceptibility field and tissue cache, once
  return scanner;
}

namespace {

// Frames whose geometry agrees to this are the same frame grid: the wire carries float32 mm, which
// rounds a 160 mm coordinate at 2e-5 mm; a moved plane moves by whole voxels (mm).
constexpr double kSameGeometry_m = 1e-5;

bool same_grid(const VolumeGeometry& a, const VolumeGeometry& b) {
  return a.dims == b.dims && (a.spacing_m - b.spacing_m).cwiseAbs().maxCoeff() < kSameGeometry_m &&
         (a.direction - b.direction).cwiseAbs().maxCoeff() < 1e-6 && (a.origin_m - b.origin_m).cwiseAbs().maxCoeff() < kSameGeometry_m;
}

}  // namespace

struct NavigationLocalizer::Impl {
  Scenario scenario;
  sim::SimulatedScanner* world = nullptr;
  Preprocessing preprocess;
  std::vector<Preprocessing> moved;  // of frames on a moved plane, by their ROI's geometry
  std::size_t moved_built = 0;
  std::optional<mri::CapsuleLocalizer> localizer;
  std::optional<sim::ArtifactModel> model;  // method "model": the first capsule's, on the frame's grid
  std::optional<sim::FieldModel> phantom_field;  // the phantom's own field (its field map), for the model's readout shift
  std::unique_ptr<sim::PhantomProjectionModel> projection_model;  // scenario "tracking", off-resonance
  std::unique_ptr<sim::SlabProjectionModel> slab_model;             // scenario "tracking", slab
  double lines_s = 0.0;  // a frame's first k-space line to its last, as the loop plays it

  const Preprocessing& for_frame(const VolumeGeometry& g) {
    if (same_grid(g, preprocess.roi.geometry())) return preprocess;
    for (const Preprocessing& p : moved)
      if (same_grid(g, p.roi.geometry())) return p;
    // The frame's centre by the fast model's convention (sim/band_limited_grid.cpp: the centre is voxel n/2).
    Eigen::Vector3d center = g.origin_m;
    for (int a = 0; a < 3; ++a)
      center += static_cast<double>(g.dims[static_cast<std::size_t>(a)] / 2) * g.spacing_m[a] * g.direction.col(a);
    mri::ImagingRequest request = loop_request(scenario);
    mri::Encoding& e = request.params.encoding;
    const VolumeGeometry& calibrated = preprocess.roi.geometry();
    if ((g.direction - calibrated.direction).cwiseAbs().maxCoeff() > 1e-6 || g.dims != calibrated.dims)
      throw Error(ErrorCode::kInvalidInput, "localiser: a frame of another orientation or size than the calibration's " +
                                                mri::plane_name(e.plane) + " plane");
    e.center_m = (center * 1e6).array().round() / 1e6;  // to the micrometre: a stable model key
    world->imager().prepare(request);
    Preprocessing p = make_preprocessing(scenario, *world);
    if (!same_grid(g, p.roi.geometry()))
      throw Error(ErrorCode::kInvalidInput, "localiser: the model does not reproduce the frame's geometry (a centre off the voxel convention)");
    if (moved.size() >= 64) moved.clear();  // bounded: a plane that wanders everywhere rebuilds, never grows without end
    moved.push_back(std::move(p));
    ++moved_built;
    return moved.back();
  }
};

NavigationLocalizer::NavigationLocalizer(const Scenario& s, sim::SimulatedScanner& world_scanner) : impl_(std::make_shared<Impl>()) {
  impl_->scenario = s;
  impl_->world = &world_scanner;
  auto t0 = std::chrono::steady_clock::now();
  impl_->preprocess = make_preprocessing(s, world_scanner);
  preprocessing_wall_s_ = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  impl_->localizer.emplace(make_localizer(s, world_scanner, impl_->preprocess, report_));
  if (s.localizer.method == "model") {
    impl_->model.emplace(artifact_model(s, world_scanner, impl_->preprocess.roi.geometry()));
    const sim::PlayedSequence& played = world_scanner.imager().prepare(loop_request(s));
    impl_->lines_s = played.duration_s - played.repetition_s;
    impl_->phantom_field.emplace(sim::without_objects(world_scanner.imager().scene()));
  }
  const control::ProjectionTracking& tracking = s.navigator.tracking;
  if (tracking.enabled() && tracking.protocol.excitation == mri::ProjectionExcitation::kSlab) {
    std::vector<std::size_t> axes = tracking.axes;
    for (std::size_t a = 0; a < 3; ++a)
      if (tracking.axes.empty() && s.navigator.controlled_axes[a]) axes.push_back(a);
    for (std::size_t a : axes) {
      try {
        (void)sim::slab_image_axis(loop_request(s).params.encoding.plane, Eigen::Vector3d::Unit(static_cast<Eigen::Index>(a)));
      } catch (const Error& e) {
        throw Error(ErrorCode::kInvalidInput, "tracking.axes: " + std::string(e.what()));
      }
    }
    // Its own spins, a jittered 2 x 2 x 3 lattice, not the world's (sim/simulated_scanner.cpp): the
    // prediction is made another way.
    const sim::SpinSampling sampling{2, 3, 2.0, 1.0, 7};
    impl_->slab_model = std::make_unique<sim::SlabProjectionModel>(world_scanner.imager().scene(), s.navigator.target, tracking.protocol,
                                                                   loop_request(s).params.encoding, sampling);
  } else if (tracking.enabled()) {
    impl_->projection_model = std::make_unique<sim::PhantomProjectionModel>(world_scanner.imager().scene(), s.navigator.target,
                                                                           sim::ProjectionAcquisition(tracking.protocol));
  }
  report_["method"] = s.localizer.method;
  calibration_wall_s_ = seconds_since(t0);
}

sim::ArtifactModel NavigationLocalizer::artifact_model(const Scenario& s, sim::SimulatedScanner& world,
                                                       const VolumeGeometry& frame) {
  const mri::ImagingRequest request = loop_request(s);
  const sim::PlayedSequence& played = world.imager().prepare(request);
  sim::ArtifactAcquisition a = sim::artifact_acquisition(request.sequence, request.params, s.scanner.b0_T);
  a.te_s = played.built.te_s;  // as built and played (TR with the propulsion lobe)
  a.tr_s = played.repetition_s;
  a.bandwidth_Hz_per_px = played.built.bandwidth_Hz_per_px;
  // A 2D frame cannot tell the capsule's height: it stays where it started (floating, or on the floor
  // of a planar scenario).
  a.slice_offset_m = (s.world.start_positions_m.front() - frame.origin_m).dot(frame.slice_normal());
  a.slice_offset_known = true;
  const sim::Scene scene = sim::world_scene(s.world, s.scanner.b0_T, s.scanner.field_grid_mm);
  // The water surface at a floating capsule's centre (half its field lies in the air); a capsule that
  // rises and sinks has no fixed surface beside it.
  std::optional<sim::MediumSurface> surface;
  if (s.world.capsules.front().floating)
    surface = sim::MediumSurface{s.world.up(), s.world.container.water_surface_m - s.world.start_positions_m.front().dot(s.world.up())};
  return sim::ArtifactModel(scene.objects.front(), sim::find_material(sim::PhantomMaterials{}.fluid, "localizer"), a, frame, surface);
}

std::vector<mri::CapsuleDetection> NavigationLocalizer::operator()(const Volume<float>& frame,
                                                                   const control::FrameExpectation& expected) const {
  const Preprocessing& p = impl_->for_frame(frame.geometry());
  const Volume<float> seen = p(frame);
  if (impl_->model) {
    sim::ModelLocalizeOptions options;
    options.fit.fit_motion = true;  // the capsule moves during the frame: its position at the k-space centre
    if (expected.tracking) {  // the track's velocity over the frame's lines, on the volume's axes
      const VolumeGeometry& g = frame.geometry();
      options.fit.motion_prior_vox = g.patient_to_index(g.origin_m + expected.target_velocity_m_per_s * impl_->lines_s);
    }
    options.max_candidates = 8;     // the best-matching candidates: the lobes of one artifact and few capsules
    const sim::FieldModel& field = *impl_->phantom_field;
    options.background_Hz = [&field](const Eigen::Vector3d& at) { return kGammaBarProton_Hz_per_T * field.background_dbz_T(at); };
    return sim::localize_by_model(*impl_->localizer, *impl_->model, seen, &p.roi, options);
  }
  return impl_->localizer->localize(seen);
}

std::optional<control::ProjectionMeasurement> NavigationLocalizer::locate_projection(const mri::AcquiredProjection& projection) const {
  if (!impl_->projection_model && !impl_->slab_model) throw Error(ErrorCode::kInternal, "localiser: a projection without tracking set up");
  const std::vector<std::complex<double>> measured(projection.profile.begin(), projection.profile.end());
  const double search_m = impl_->scenario.navigator.tracking.search_m;
  // A slab projection is centred on the target's prediction, which its dent is predicted at.
  const sim::ProjectionFix fix =
      impl_->slab_model ? impl_->slab_model->fit(measured, projection.axis, projection.center_m, projection.center_m, search_m)
                        : impl_->projection_model->fit(measured, projection.axis, projection.center_m, search_m);
  if (!(fix.amplitude > 0.0)) return std::nullopt;
  control::ProjectionMeasurement m;
  m.position_m = projection.center_m.dot(projection.axis) + fix.offset_m;
  m.uncertainty_m = fix.uncertainty_m;
  m.residual = fix.residual;
  m.explained = fix.explained;
  m.significance = fix.significance;
  return m;
}

std::size_t NavigationLocalizer::moved_geometries() const { return impl_->moved_built; }

NavigationResult run_navigation_on(const Scenario& s, mri::Scanner& scanner, const NavigationLocalizer& localizer,
                                   const std::function<std::vector<Eigen::Vector3d>()>& truth, bool keep_frames,
                                   const std::function<void(const control::CycleRecord&, const FrameRecord&)>& progress,
                                   const std::function<std::vector<Eigen::Vector3d>()>& projection_truth) {
  NavigationResult result;
  const control::Navigator navigator(s.navigator);
  result.localizer = localizer.report();
  auto observe = [&](const control::CycleRecord& cycle, const mri::AcquiredFrame& frame) {
    FrameRecord f;
    f.cycle = cycle.cycle;
    f.k_center_s = frame.k_center_s;
    f.truth_m = truth();
    if (keep_frames) f.image = frame.image;
    if (progress) progress(cycle, f);
    result.frames.push_back(std::move(f));
  };
  const double start_s = scanner.time_s();
  const auto t0 = std::chrono::steady_clock::now();
  const control::Navigator::LocateProjection locate = [&](const mri::AcquiredProjection& p) {
    if (projection_truth) {  // none from a real scanner
      const std::vector<Eigen::Vector3d> at_echo = projection_truth();
      if (s.navigator.target < at_echo.size()) result.projection_truth_m.emplace_back(p.k_center_s, at_echo[s.navigator.target]);
    }
    return localizer.locate_projection(p);
  };
  result.run = navigator.run(scanner, std::cref(localizer), locate, observe);
  result.wall.loop_s = seconds_since(t0);
  result.simulated_s = scanner.time_s() - start_s;
  return result;
}

NavigationResult run_navigation(const Scenario& s, bool keep_frames,
                                const std::function<void(const control::CycleRecord&, const FrameRecord&)>& progress) {
  auto t0 = std::chrono::steady_clock::now();
  const std::unique_ptr<sim::SimulatedScanner> scanner = make_simulated_scanner(s);
  const NavigationLocalizer localizer(s, *scanner);
  const double setup_s = seconds_since(t0) - localizer.calibration_wall_s();

  NavigationResult result = run_navigation_on(s, *scanner, localizer, [&] { return scanner->truth_at_last_k_center(); },
                                              keep_frames, progress, [&] { return scanner->truth_at_last_projection(); });
  result.wall.setup_s = setup_s;
  result.wall.calibration_s = localizer.calibration_wall_s();
  result.wall.imaging_s = scanner->imaging_wall_s();
  result.wall.dynamics_s = scanner->dynamics_wall_s();
  result.history = scanner->history();
  result.contacts = scanner->dynamics().take_events();
  result.collisions = scanner->dynamics().collisions();
  return result;
}

}  // namespace mrnav::tools
