// mrnav scan: one simulated MRI acquisition of a scene (or of a given spin
// set), written as DICOM + scan.json + a PNG of the central slice (or as the
// raw signal CSV of the JEMRIS reference layout).

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <fstream>
#include <memory>
#include <sstream>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/opencv_adapt.hpp"
#include "core/staged_output.hpp"
#include "core/text.hpp"
#include "core/units.hpp"
#include "mri/acquisition_record.hpp"
#include "mri/cartesian_recon.hpp"
#include "mri/dicom_writer.hpp"
#include "mri/kspace_trajectory.hpp"
#include "mri/pulseq_reader.hpp"
#include "mri/pulseq_writer.hpp"
#include "mri/sequence_builders.hpp"
#include "mri/sequence_kind.hpp"
#include "runs/mpi_pool.hpp"
#include "sim/bloch_engine.hpp"
#include "sim/fast_model.hpp"
#include "sim/scan.hpp"
#include "sim/spin_set.hpp"
#include "tools/commands.hpp"
#include "tools/picture_orientation.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct ScanOptions {
  fs::path scene_file;
  std::string example;
  fs::path spins_csv;
  std::string sequence = "gre";
  double te_ms = -1, tr_ms = -1, flip_deg = -1, slice_mm = 5.0, bandwidth = 260.0;
  std::string matrix = "128x128", fov_mm, plane = "axial", rf = "sinc";
  double max_grad_mT_per_m = 40.0, max_slew_T_per_m_per_s = 150.0;
  int spins_per_voxel = 2, spins_per_slice = 3;
  double jitter = -1.0;  // auto: 0 for ideally spoiled GRE, 0.5 otherwise
  std::uint64_t seed = 1;
  unsigned threads = 0;
  std::size_t dummy_scans = 0;
  fs::path out, raw_out, write_seq;
  bool print_default_config = false;
  std::string spoiling = "auto";
  std::string phase_order = "centric";  // ideal | none | auto (ideal for gre, se, ssfse)
  std::string engine = "auto";          // auto | exact | fast
};

std::vector<double> parse_numbers(const std::string& text, const std::string& flag, std::size_t min_count,
                                  std::size_t max_count) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, 'x')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(part, &used));
      if (used != part.size()) throw std::invalid_argument(part);
    } catch (const std::exception&) {
      throw Error(ErrorCode::kInvalidInput, flag + " " + text + ": expected numbers separated by 'x'");
    }
    if (!(v.back() > 0.0)) throw Error(ErrorCode::kInvalidInput, flag + " " + text + ": values must be positive");
  }
  if (v.size() < min_count || v.size() > max_count)
    throw Error(ErrorCode::kInvalidInput, flag + " " + text + ": expected " + std::to_string(min_count) + " to " +
                                              std::to_string(max_count) + " values separated by 'x'");
  return v;
}

bool is_seq_file(const std::string& s) { return s.size() > 4 && s.substr(s.size() - 4) == ".seq"; }

// Default FOV: the bodies' extent in the image plane, rounded up to 10 mm.
Eigen::Vector2d default_fov_m(const sim::Scene& scene, const mri::PlaneAxes& ax) {
  const Eigen::Vector3d size = scene.max_corner_m() - scene.min_corner_m();
  auto along = [&](const Eigen::Vector3d& a) { return std::ceil(std::abs(size.dot(a)) * 1.05 / 0.01) * 0.01; };
  return {along(ax.read), along(ax.phase)};
}

struct PreparedSequence {
  mri::Sequence sequence;
  mri::Encoding encoding;
  std::string name;
  // The acquisition as built, in its DICOM attributes (mri::record_acquisition: TE, TR, flip,
  // bandwidth, ...); for a .seq file only what the encoding tells (ScanningSequence RM,
  // MRAcquisitionType), the times unknown (NaN).
  mri::DicomMetadata acquisition;
};

PreparedSequence prepare_sequence(const ScanOptions& o, const sim::Scene* scene) {
  PreparedSequence p;
  const mri::GradientLimits limits{o.max_grad_mT_per_m * 1e-3, o.max_slew_T_per_m_per_s};
  if (is_seq_file(o.sequence)) {
    p.name = fs::path(o.sequence).filename().string();
    p.sequence = mri::read_pulseq(o.sequence);
    mri::check_gradient_limits(p.sequence, limits);
    p.encoding = mri::infer_encoding(p.sequence, mri::kspace_trajectory(p.sequence));
    p.acquisition.scanning_sequence = "RM";
    p.acquisition.sequence_name = p.name;
    p.acquisition.acquisition_type = p.encoding.is_3d() ? "3D" : "2D";
    return p;
  }
  p.name = o.sequence;
  mri::SequenceParams sp;
  sp.limits = limits;
  sp.encoding.plane = mri::parse_plane(o.plane);
  const std::vector<double> m = parse_numbers(o.matrix, "--matrix", 2, 3);
  for (double v : m)
    if (v != std::floor(v) || v > 1024) throw Error(ErrorCode::kInvalidInput, "--matrix " + o.matrix + ": integers up to 1024");
  sp.encoding.matrix = {std::size_t(m[0]), std::size_t(m[1]), m.size() == 3 ? std::size_t(m[2]) : 1};
  if (o.slice_mm <= 0.0) throw Error(ErrorCode::kInvalidInput, "--slice-mm: must be positive");
  sp.encoding.slice_thickness_m = o.slice_mm * 1e-3;
  Eigen::Vector3d fov;
  if (!o.fov_mm.empty()) {
    const std::vector<double> f = parse_numbers(o.fov_mm, "--fov-mm", 1, 3);
    fov = {f[0], f.size() > 1 ? f[1] : f[0], f.size() > 2 ? f[2] : o.slice_mm * sp.encoding.matrix[2]};
    fov *= 1e-3;
  } else {
    const Eigen::Vector2d f = default_fov_m(*scene, mri::plane_axes(sp.encoding.plane));
    fov = {f[0], f[1], o.slice_mm * 1e-3 * static_cast<double>(sp.encoding.matrix[2])};
  }
  sp.encoding.fov_m = fov;
  if (sp.encoding.is_3d()) sp.encoding.slice_thickness_m = fov[2] / static_cast<double>(sp.encoding.matrix[2]);
  // The kind's defaults where a flag is not given (mri/sequence_kind.hpp: those of the thesis' experiments).
  const mri::SequenceKindInfo& kind = mri::sequence_kind(o.sequence, "sequence", " (or a .seq file)");
  sp.te_s = o.te_ms >= 0 ? o.te_ms * 1e-3 : kind.default_te_s;
  sp.tr_s = o.tr_ms >= 0 ? o.tr_ms * 1e-3 : kind.default_tr_s;
  sp.flip_rad = o.flip_deg >= 0 ? units::deg_to_rad(o.flip_deg) : kind.default_flip_deg > 0 ? units::deg_to_rad(kind.default_flip_deg) : 0.0;
  if (o.bandwidth <= 0) throw Error(ErrorCode::kInvalidInput, "--bandwidth-hz-per-px: must be positive");
  sp.bandwidth_Hz_per_px = o.bandwidth;
  if (o.rf != "sinc" && o.rf != "hard") throw Error(ErrorCode::kInvalidInput, "--rf " + o.rf + ": expected sinc or hard");
  sp.rf_shape = o.rf == "hard" ? mri::RfShape::kHard : mri::RfShape::kSinc;
  sp.dummy_scans = o.dummy_scans;
  if (o.phase_order != "linear" && o.phase_order != "centric")
    throw Error(ErrorCode::kInvalidInput, "--phase-order " + o.phase_order + ": expected linear or centric");
  sp.phase_order = o.phase_order == "linear" ? mri::PhaseOrder::kLinear : mri::PhaseOrder::kCentric;
  const mri::BuiltSequence built = kind.build(sp);
  p.sequence = built.sequence;
  p.encoding = built.encoding;
  // As played: the flip is the builder's default when --flip-deg was not given.
  mri::record_acquisition(o.sequence, built, built.tr_s, p.acquisition);
  return p;
}

// What the exact engine's progress line counts (a 256 x 256 GRE takes minutes, a koma .seq one).
constexpr const char* kExactEngineProgress = "exact Bloch engine, spins";

void write_central_png(const Volume<float>& v, const fs::path& file) {
  const Image2D slice = slice_image(v, v.dims()[2] / 2);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(slice.pixels, &lo, &hi);
  cv::Mat u8;
  slice.pixels.convertTo(u8, CV_8U, hi > 0 ? 255.0 / hi : 1.0);
  // Square pixels on screen, as the scanner console shows them: a 260 x 110 mm field on 128 x 128
  // was drawn square (issue 22). The coarser axis is stretched, to at most 4096 pixels.
  const double pw = slice.geometry.pixel_width_m, ph = slice.geometry.pixel_height_m;
  if (pw > 0.0 && ph > 0.0 && std::abs(pw - ph) > 1e-3 * std::min(pw, ph)) {
    const double s = 1.0 / std::min(pw, ph);
    const cv::Size size(std::min(4096, static_cast<int>(std::lround(u8.cols * pw * s))), std::min(4096, static_cast<int>(std::lround(u8.rows * ph * s))));
    cv::resize(u8, u8, size, 0, 0, cv::INTER_LINEAR);
  }
  // At least 512 pixels across (whole multiples), shown as a console shows the plane, with its
  // edges' patient directions and a scale bar.
  const int zoom = std::max(1, static_cast<int>(std::ceil(512.0 / std::max(u8.cols, u8.rows))));
  cv::resize(u8, u8, cv::Size(), zoom, zoom, cv::INTER_NEAREST);
  cv::Mat picture;
  cv::cvtColor(u8, picture, cv::COLOR_GRAY2BGR);
  const PictureOrientation o = console_orientation(v.geometry());
  orient(picture, o);
  draw_orientation_and_scale(picture, o, std::min(pw > 0 ? pw : 1e-3, ph > 0 ? ph : 1e-3) * 1e3 / zoom);
  if (!cv::imwrite(file.string(), picture)) throw Error(ErrorCode::kUnavailable, file.string() + ": PNG write failed");
}

// Under mpirun the exact engine's spins are shared among the ranks (each threads its share) and
// their signals summed on rank 0, which alone reconstructs and writes (issue 21). Every rank builds
// the same scene, field and spins first: they are deterministic, and cheaper than sending them.
class RankShare {
 public:
  RankShare() {
    if (runs::launched_by_mpi()) mpi_ = std::make_unique<runs::MpiWorld>();
  }
  bool active() const { return mpi_ != nullptr; }
  int ranks() const { return mpi_ ? mpi_->size() : 1; }
  bool writes() const { return !mpi_ || mpi_->rank() == 0; }
  void apply(sim::EngineOptions& eo) const {
    if (!mpi_) return;
    eo.part = static_cast<unsigned>(mpi_->rank());
    eo.parts = static_cast<unsigned>(mpi_->size());
    eo.combine = [w = mpi_.get()](std::vector<std::complex<double>>& signal) { w->sum_to_root(signal); };
    if (!writes()) eo.progress_label.clear();
  }

 private:
  std::unique_ptr<runs::MpiWorld> mpi_;
};

int run_spins_scan(const ScanOptions& o, const RankShare& share) {
  if (!is_seq_file(o.sequence))
    throw Error(ErrorCode::kInvalidInput, "--spins needs --sequence FILE.seq (the builders need a scene for the FOV)");
  if (o.raw_out.empty()) throw Error(ErrorCode::kInvalidInput, "--spins needs --raw-out SIGNAL.csv");
  const mri::Sequence seq = mri::read_pulseq(o.sequence);
  mri::check_gradient_limits(seq, {o.max_grad_mT_per_m * 1e-3, o.max_slew_T_per_m_per_s});
  const sim::SpinSet spins = sim::read_spins_csv(o.spins_csv);
  sim::EngineOptions eo;
  eo.threads = o.threads;
  eo.mean_over_spins = true;  // the JEMRIS layout: mean over spins
  eo.progress_label = kExactEngineProgress;
  share.apply(eo);
  sim::EngineStats stats;
  const mri::RawData raw = sim::simulate(seq, spins, eo, &stats);
  if (!share.writes()) return 0;
  mri::write_raw_csv(raw, o.raw_out);
  std::cout << "simulated " << spins.size() << " spins, " << raw.sample_count() << " samples in " << stats.wall_s
            << " s; wrote " << o.raw_out.string() << "\n";
  return 0;
}

nlohmann::json scan_report(const ScanOptions& o, const sim::Scene& scene, const PreparedSequence& p,
                           const sim::SpinSampling& sampling, const sim::ScanResult& r) {
  const mri::Encoding& e = p.encoding;
  nlohmann::json j;
  j["scene"] = sim::scene_to_json(scene);
  auto ms = [](double s) { return s >= 0 ? nlohmann::json(s * 1e3) : nlohmann::json(nullptr); };  // NaN: unknown
  const mri::DicomMetadata& a = p.acquisition;
  j["sequence"] = {{"name", p.name},
                   {"te_ms", ms(a.echo_time_s)},
                   {"tr_ms", ms(a.repetition_time_s)},
                   {"flip_deg", a.flip_angle_rad >= 0 ? nlohmann::json(a.flip_angle_rad * 180.0 / kPi) : nlohmann::json(nullptr)},
                   {"echo_train_length", a.echo_train_length > 0 ? nlohmann::json(a.echo_train_length) : nlohmann::json(nullptr)},
                   {"scanning_sequence", a.scanning_sequence},
                   {"sequence_variant", a.sequence_variant.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.sequence_variant)},
                   {"acquisition_type", a.acquisition_type},
                   {"bandwidth_hz_per_px", a.pixel_bandwidth_Hz_per_pixel >= 0 ? nlohmann::json(a.pixel_bandwidth_Hz_per_pixel) : nlohmann::json(nullptr)},
                   {"plane", mri::plane_name(e.plane)},
                   {"matrix", {e.matrix[0], e.matrix[1], e.matrix[2]}},
                   {"fov_mm", {e.fov_m[0] * 1e3, e.fov_m[1] * 1e3, e.fov_m[2] * 1e3}},
                   {"slice_mm", e.slice_thickness_m * 1e3},
                   {"duration_s", p.sequence.duration_s()},
                   {"blocks", p.sequence.blocks.size()},
                   {"adc_samples", p.sequence.sample_count()},
                   {"rf", o.rf}};
  j["spins"] = {{"count", r.spins},
                {"per_voxel_inplane", o.spins_per_voxel},
                {"per_slice", sampling.per_slice},
                {"per_voxel", r.spins_per_voxel},
                {"jitter", r.jitter},
                {"seed", o.seed},
                {"ideal_spoiling", r.ideal_spoiling}};
  j["engine"] = {{"spin_steps", r.engine.spin_steps},
                 {"program_ops", r.engine.ops},
                 {"rf_table_entries", r.engine.rf_table_entries},
                 {"spin_steps_per_s", r.engine.spin_steps / std::max(1e-9, r.engine.wall_s)}};
  nlohmann::json wall;
  for (const auto& [stage, s] : r.stage_wall_s) wall[stage] = s;
  j["wall_s"] = wall;
  j["conventions"] = {{"precession", "Mxy ~ exp(-i gamma dB t), dM/dt = gamma M x B"},
                      {"image", "image(x) = (1/N) sum S exp(+i 2 pi k.x)"},
                      {"coordinates", "scanner frame = patient LPS, metres inside, mm here"},
                      {"intensity", "1.0 = a fully relaxed voxel of proton density 1"}};
  j["outputs"] = {{"dicom", "dicom/"}, {"png", "central_slice.png"}, {"report", "scan.json"}};
  return j;
}

// --engine: auto takes the fast model where it applies (the builders' gre and se, ideally spoiled, no raw
// signal asked for), the exact engine otherwise; fast where it does not apply is an error naming why.
bool use_fast_engine(const ScanOptions& o, const sim::CompileOptions& co) {
  if (o.engine != "auto" && o.engine != "exact" && o.engine != "fast")
    throw Error(ErrorCode::kInvalidInput, "--engine " + o.engine + ": expected auto, exact or fast");
  if (o.engine == "exact") return false;
  std::string why = sim::fast_model_unsupported_reason(o.sequence);
  const mri::SequenceKindInfo* kind = mri::find_sequence_kind(o.sequence);  // a kind whenever why is empty
  if (why.empty() && !kind->ideally_spoiled && co.ideal_spoiling)
    why = "the fast model's " + kind->name + " is the balanced (unspoiled) steady state (--spoiling " + o.spoiling + " spoils it)";
  if (why.empty() && kind->ideally_spoiled && !co.ideal_spoiling)
    why = "the fast model is the ideally spoiled steady state (--spoiling " + o.spoiling + " asks for real spoiling)";
  if (why.empty() && !o.raw_out.empty()) why = "the fast model makes no raw signal (--raw-out)";
  if (o.engine == "fast" && !why.empty())
    throw Error(ErrorCode::kInvalidInput, "--engine fast: " + why + "; use --engine exact");
  return why.empty();
}

double total_wall_s(const sim::ScanResult& r) {
  double t = 0.0;
  for (const auto& [stage, s] : r.stage_wall_s) t += s;
  return t;
}

sim::ScanResult run_fast_scan(const ScanOptions& o, const sim::Scene& scene, const PreparedSequence& p,
                              sim::SpinSampling sampling) {
  const auto t0 = std::chrono::steady_clock::now();
  mri::BuiltSequence built;
  built.sequence = p.sequence;
  built.encoding = p.encoding;
  built.te_s = p.acquisition.echo_time_s;
  built.tr_s = p.acquisition.repetition_time_s;
  built.bandwidth_Hz_per_px = p.acquisition.pixel_bandwidth_Hz_per_pixel;
  const sim::FastSequence fs = sim::fast_sequence(o.sequence, built);
  sim::ScanResult r;
  r.stage_wall_s.emplace_back("compile", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  // No crushers or spoilers to resolve: the spins through the slice as asked, on the lattice unless jittered.
  sampling.per_slice = o.spins_per_slice;
  sampling.jitter = o.jitter >= 0.0 ? o.jitter : 0.0;
  sim::FastScanner scanner(scene, fs, sampling);
  for (const auto& st : scanner.setup_wall_s()) r.stage_wall_s.push_back(st);
  r.image = scanner.image();
  r.stage_wall_s.emplace_back("objects", scanner.last_frame().wall_s);
  r.spins = scanner.spin_count();
  r.ideal_spoiling = true;
  r.jitter = sampling.jitter;
  r.spins_per_voxel = scanner.spins_per_voxel();
  return r;
}

int run_scan_command(const ScanOptions& o) {
  if (o.print_default_config) {
    std::cout << sim::scene_to_json(sim::read_scene(sim::example_scene("steel-in-tissue"), "default")).dump(2) << "\n";
    return 0;
  }
  const RankShare share;
  if (!o.spins_csv.empty()) return run_spins_scan(o, share);
  if (o.scene_file.empty() == o.example.empty())
    throw Error(ErrorCode::kInvalidInput, "scan: give a SCENE.json or --example NAME (one of them)");
  const sim::Scene scene = o.example.empty() ? sim::read_scene_file(o.scene_file)
                                             : sim::read_scene(sim::example_scene(o.example), "--example " + o.example);
  const PreparedSequence p = prepare_sequence(o, &scene);
  sim::CompileOptions co;
  if (o.spoiling != "auto" && o.spoiling != "ideal" && o.spoiling != "none")
    throw Error(ErrorCode::kInvalidInput, "--spoiling " + o.spoiling + ": expected auto, ideal or none");
  const mri::SequenceKindInfo* kind = mri::find_sequence_kind(o.sequence);  // nullptr for a .seq file
  co.ideal_spoiling = o.spoiling == "ideal" || (o.spoiling == "auto" && kind && kind->ideally_spoiled);
  sim::SpinSampling sampling;
  sampling.per_voxel_inplane = o.spins_per_voxel;
  // Crushers around refocusing pulses need a finer lattice through the slice than the default.
  sampling.per_slice = std::max(o.spins_per_slice, sim::crusher_resolving_per_slice(p.sequence, p.encoding));
  sampling.jitter = o.jitter >= 0.0 ? o.jitter : (co.ideal_spoiling && kind && kind->lattice_spins) ? 0.0 : 0.5;
  sampling.seed = o.seed;
  sim::EngineOptions eo;
  eo.threads = o.threads;
  eo.progress_label = kExactEngineProgress;
  share.apply(eo);
  const bool fast = use_fast_engine(o, co);
  if (fast && share.active())
    throw Error(ErrorCode::kInvalidInput, "--engine: the fast model (chosen by --engine " + o.engine +
                                              ") runs in one process; under mpirun give --engine exact, whose spins the ranks share");
  const sim::ScanResult r = fast ? run_fast_scan(o, scene, p, sampling) : sim::run_scan(scene, p.sequence, p.encoding, sampling, eo, co);
  if (!share.writes()) return 0;

  const Volume<float> magnitude = r.image.magnitude();
  StagedPath staged(o.out, StagedPath::Kind::kDirectory);
  mri::DicomWriteOptions w;
  w.meta = p.acquisition;
  w.meta.series_description = "mrnav scan " + p.name;
  w.meta.manufacturer = "mrnav";
  w.meta.field_strength_T = scene.b0_T;
  mri::write_dicom_series(magnitude, staged.staging() / "dicom", w);
  write_central_png(magnitude, staged.staging() / "central_slice.png");
  if (!o.write_seq.empty()) mri::write_pulseq(p.sequence, staged.staging() / o.write_seq.filename());
  nlohmann::json report = scan_report(o, scene, p, sampling, r);
  if (fast) {
    sim::FastOptions fo;
    report["engine"] = {{"name", "fast"},
                        {"model", "steady-state sub-voxel spins, misregistration, band-limited gridding (docs/simulator.md)"},
                        {"region_cutoff_px", fo.region_cutoff_px},
                        {"grid_oversampling", fo.grid.oversampling},
                        {"kernel_width", fo.grid.kernel_width}};
    report["spins"]["per_slice"] = o.spins_per_slice;
  } else {
    report["engine"]["name"] = "exact";
    if (share.active()) report["engine"]["mpi_ranks"] = share.ranks();  // spin_steps are rank 0's share
  }
  if (!o.raw_out.empty()) {
    // The path as given (its own staging), before the folder's commit: an error leaves neither.
    mri::write_raw_csv(r.raw, o.raw_out);
    report["outputs"]["raw"] = o.raw_out.string();
  }
  {
    std::ofstream out(staged.staging() / "scan.json");
    out << report.dump(2) << "\n";
    if (!out) throw Error(ErrorCode::kUnavailable, "scan.json: write failed");
  }
  staged.commit();
  const auto& mtx = p.encoding.matrix;
  std::cout << "scanned " << p.name << " " << mtx[0] << "x" << mtx[1] << (mtx[2] > 1 ? "x" + std::to_string(mtx[2]) : "")
            << " with " << r.spins << " spins in "
 << (fast ? total_wall_s(r) : r.engine.wall_s) << " s (" << (fast ? "fast model" : "exact engine") << "); wrote " << o.out.string() << "/{dicom/,scan.json,central_slice.png}"
            << (o.raw_out.empty() ? "" : " and " + o.raw_out.string()) << "\n";
  return 0;
}

}  // namespace

void add_scan_command(CLI::App& app) {
  auto o = std::make_shared<ScanOptions>();
  CLI::App* cmd = app.add_subcommand("scan", "simulate one MRI acquisition of a scene (fast artifact model or exact Bloch engine)");
  cmd->add_option("scene", o->scene_file, "scene JSON (see --print-default-config)");
  cmd->add_option("--example", o->example, "a shipped scene: agarose-spheres, ferrofluid, steel-in-tissue");
  cmd->add_option("--spins", o->spins_csv, "simulate this spin set (x_m,y_m,z_m,m0,t1_s,t2_s,t2star_s,db_T) instead");
  cmd->add_option("--sequence", o->sequence,
                  join(mri::sequence_kinds(), " | ", [](const mri::SequenceKindInfo& k) { return k.name; }) + " | FILE.seq")
      ->default_val("gre");
  cmd->add_option("--te-ms", o->te_ms, "echo time (default: GRE 10, SE 20 ms; SSFSE: the shortest effective TE; bSSFP TR/2)");
  cmd->add_option("--tr-ms", o->tr_ms, "repetition time (default: GRE 100, SE 500 ms, others minimal)");
  cmd->add_option("--flip-deg", o->flip_deg, "flip angle (default: GRE 30, bSSFP 40, SE/SSFSE 90 deg)");
  cmd->add_option("--matrix", o->matrix, "read x phase [x partitions for 3D]")->default_val("128x128");
  cmd->add_option("--fov-mm", o->fov_mm, "FOV read [x phase [x slab]] in mm (default: the phantom in the plane)");
  cmd->add_option("--slice-mm", o->slice_mm, "slice thickness (2D)")->default_val(5.0);
  cmd->add_option("--plane", o->plane, "axial | coronal | sagittal")->default_val("axial");
  cmd->add_option("--bandwidth-hz-per-px", o->bandwidth, "receiver bandwidth per pixel")->default_val(260.0);
  cmd->add_option("--rf", o->rf, "sinc (slice-selective) | hard")->default_val("sinc");
  cmd->add_option("--phase-order", o->phase_order,
                 "SSFSE echo order: centric (k-space centre first: effective TE = one echo spacing) | linear "
                 "(centre mid-train)")
      ->default_val("centric");
  cmd->add_option("--dummy-scans", o->dummy_scans, "TRs played before the first line (GRE, bSSFP)")->default_val(0);
  cmd->add_option("--max-grad-mT-per-m", o->max_grad_mT_per_m, "gradient amplitude limit")->default_val(40.0);
  cmd->add_option("--max-slew-T-per-m-per-s", o->max_slew_T_per_m_per_s, "gradient slew-rate limit")->default_val(150.0);
  cmd->add_option("--spins-per-voxel", o->spins_per_voxel, "isochromats per voxel along read and phase")->default_val(2);
  cmd->add_option("--spins-per-slice", o->spins_per_slice, "isochromats across one slice thickness (raised to resolve crushers)")->default_val(3);
  cmd->add_option("--jitter", o->jitter,
                 "spin position jitter, fraction of the cell (0..1; default: 0 for ideally spoiled GRE, where no "
                 "spoiler moment is left to alias on the regular lattice, 0.5 otherwise)");
  cmd->add_option("--spoiling", o->spoiling,
                 "auto (ideal for gre/se/ssfse, none for bssfp and .seq files) | ideal | none")
      ->default_val("auto");
  cmd->add_option("--seed", o->seed, "seed of the spin jitter")->default_val(1);
  cmd->add_option("--engine", o->engine,
                 "auto (the fast artifact model for gre, se, ssfse and bssfp, the exact Bloch engine otherwise) | exact | fast")
      ->default_val("auto");
  cmd->add_option("--threads", o->threads, "engine threads (0 = all cores)")->default_val(0);
  cmd->add_option("--out", o->out, "output folder: dicom/, scan.json, central_slice.png")->default_val("mrnav-scan");
  cmd->add_option("--raw-out", o->raw_out, "also write the raw signal CSV at this path (with --spins: the only output)")
      ->check(CLI::Validator(
          [](const std::string& path) -> std::string {
            return fs::path(path).extension() == ".csv"
                       ? std::string()
                       : "only CSV raw data is written (a .csv path); ISMRMRD (.h5) is not written yet, got " + path;
          },
          "FILE.csv", "csv"));
  cmd->add_option("--write-seq", o->write_seq, "also write the sequence as Pulseq into the output folder");
  cmd->add_flag("--print-default-config", o->print_default_config, "print a complete scene and exit");
  cmd->callback([o] {
    if (const int rc = run_scan_command(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
