// mrnav register BASE TARGET --out DIR: AFM/SEM (or any two scans) registered
// by features, then area-based refinement (thesis ch. 5/7). Exit 0 with
// transform.json and fused PNGs, 1 when no registration is found (nothing
// written), 2 for bad input.

#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/staged_output.hpp"
#include "core/units.hpp"
#include "register/fused_surface.hpp"
#include "register/pipeline.hpp"
#include "register/scan_reader.hpp"
#include "tools/commands.hpp"
#include "tools/register_profile.hpp"
#include "tools/registration_report.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct RegisterOptions {
  fs::path base, target, out;
  bool json = false;
  std::optional<double> prior_scale;
  double prior_scale_tol = 0.25;
  std::optional<double> prior_rot_deg;
  double prior_rot_tol_deg = 11.25;
  std::string detectors = "sift";
  std::string descriptor = "sift";
  std::string profile;  // NAME or FILE from mrnav register-study: replaces detectors and descriptor
  std::string model = "sra";
  std::string refine = "nmi";
  std::string regularise = "none";
  std::string robust = "msac";
  std::string matcher = "exact";
  double ratio = 0.8;
  bool mutual = false;
  double threshold_px = 3.0;
  int min_inliers = 10;
  double base_pixel_nm = 0, target_pixel_nm = 0;
  std::string base_channel, target_channel;
  bool no_level = false;
  bool fused_3d = false;
};

// Thesis figs. 7.25/7.26: the AFM scan's height (the target's when neither or both are
// AFM) textured by the other, registered scan.
reg::FusedSurface fused_surface(const reg::Scan& base, const reg::Scan& target, const reg::RegistrationResult& r, bool level_afm) {
  const bool base_is_height = base.modality == reg::Modality::kAfm && target.modality != reg::Modality::kAfm;
  const reg::Scan& height = base_is_height ? base : target;
  const reg::Scan& skin = base_is_height ? target : base;
  const Eigen::Matrix3d T_height_skin = base_is_height ? r.T_base_target : Eigen::Matrix3d(r.T_base_target.inverse());
  return reg::make_fused_surface(reg::levelled_values(height, level_afm), reg::prepare_image(reg::levelled_values(skin, level_afm), "texture").f32,
                                 T_height_skin, height.image.geometry.pixel_width_m, height.image.geometry.pixel_height_m);
}

std::vector<std::vector<std::string>> parse_profiles(const std::string& text) {
  if (text == "auto") return reg::ranked_detector_profiles();
  std::vector<std::string> names;
  std::stringstream in(text);
  for (std::string n; std::getline(in, n, ',');)
    if (!n.empty()) names.push_back(n);
  if (names.empty()) throw Error(ErrorCode::kInvalidInput, "--detectors: empty list");
  for (const auto& n : names) reg::make_detector(n);  // an unknown or unavailable name fails before any reading
  return {names};
}

int run_register(const RegisterOptions& o) {
  reg::RegistrationOptions ro;
  ro.detector_profiles = parse_profiles(o.detectors);
  ro.descriptor = o.descriptor;
  if (!o.profile.empty()) {
    const RegisterProfile p = load_profile(o.profile);
    ro.detector_profiles = {p.detectors};
    ro.descriptor = p.descriptor;
  }
  reg::make_descriptor(ro.descriptor);
  ro.fit.model = reg::parse_model(o.model);
  ro.fit.method = reg::parse_robust_method(o.robust);
  ro.fit.threshold_px = o.threshold_px;
  ro.fit.min_inliers = o.min_inliers;
  ro.matching.method = o.matcher == "flann" ? reg::MatchMethod::kFlann : reg::MatchMethod::kExact;
  ro.matching.ratio = o.ratio;
  ro.matching.mutual = o.mutual;
  if (o.prior_scale) {
    if (!(*o.prior_scale > 0)) throw Error(ErrorCode::kInvalidInput, "--prior-scale must be positive");
    ro.prior.scale = *o.prior_scale;
  }
  ro.prior.scale_tolerance = o.prior_scale_tol;
  if (o.prior_rot_deg) ro.prior.rotation_rad = units::deg_to_rad(*o.prior_rot_deg);
  ro.prior.rotation_tolerance_rad = units::deg_to_rad(o.prior_rot_tol_deg);
  ro.refine = o.refine != "none";
  if (ro.refine) ro.refinement.measure = reg::parse_similarity(o.refine);
  ro.refinement.regularisation = reg::parse_regularisation(o.regularise);
  ro.level_afm = !o.no_level;

  const auto t0 = std::chrono::steady_clock::now();
  constexpr double kNmToM = 1e-9;  // the CLI's pixel sizes are in nm
  const reg::Scan base = reg::read_scan(o.base, {.pixel_size_m = o.base_pixel_nm * kNmToM, .channel = o.base_channel});
  const reg::Scan target = reg::read_scan(o.target, {.pixel_size_m = o.target_pixel_nm * kNmToM, .channel = o.target_channel});
  const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const reg::RegistrationResult r = reg::register_scans(base, target, ro);
  if (!r.found) {
    std::cerr << "mrnav: no registration found: " << r.failure << "\n";
    return 1;
  }
  const nlohmann::json j = transform_json(r, base, target, read_s);
  const cv::Mat base_f32 = reg::prepare_image(reg::levelled_values(base, ro.level_afm), o.base.string()).f32;
  const cv::Mat target_f32 = reg::prepare_image(reg::levelled_values(target, ro.level_afm), o.target.string()).f32;
  std::vector<NamedFile> fused = fused_pngs(base_f32, target_f32, r.T_base_target, base.image.geometry.pixel_width_m);
  fused.push_back(matches_png(base_f32, target_f32, r));
  // Everything staged first, then renamed into place: no half set of outputs.
  std::vector<std::unique_ptr<StagedPath>> staged;
  auto stage = [&](const std::string& name, const std::string& bytes) {
    staged.push_back(std::make_unique<StagedPath>(o.out / name, StagedPath::Kind::kFile));
    std::ofstream f(staged.back()->staging(), std::ios::binary);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!f.flush()) throw Error(ErrorCode::kInvalidInput, (o.out / name).string() + ": cannot write");
  };
  stage("transform.json", j.dump(2) + "\n");
  for (const auto& f : fused) stage(f.name, std::string(f.bytes.begin(), f.bytes.end()));
  if (o.fused_3d) {
    const reg::FusedSurface surface = fused_surface(base, target, r, ro.level_afm);
    stage("fused_3d.gltf", reg::fused_surface_gltf(surface));
    std::vector<unsigned char> png;
    cv::imencode(".png", reg::render_fused_surface(surface), png);
    stage("fused_3d.png", std::string(png.begin(), png.end()));
  }
  for (auto& s : staged) s->commit();
  if (o.json) std::cout << j.dump(2) << "\n";
  std::cerr << "registered " << o.target.string() << " onto " << o.base.string() << ": " << reg::to_string(r.model) << ", "
            << r.distinct_inliers << " inliers (" << r.profile << "), e_consistency " << r.e_consistency_px << " px, refinement "
            << (ro.refine ? r.refinement.termination : std::string("off")) << "; wrote " << o.out.string() << "\n";
  return 0;
}

}  // namespace

void add_register_command(CLI::App& app) {
  auto o = std::make_shared<RegisterOptions>();
  CLI::App* cmd = app.add_subcommand(
      "register", "register TARGET onto BASE (AFM to SEM, thesis ch. 5/7): local features, robust fit, area-based "
                  "refinement; writes transform.json (3x3 matrix TARGET pixels -> BASE pixels) and fused PNGs. "
                  "Exit 1: no registration found; 2: bad input");
  cmd->add_option("BASE", o->base, "base scan (.gwy, NanoScope, SEM TIFF, TIFF, CSV, PNG ...)")->required();
  cmd->add_option("TARGET", o->target, "target scan, mapped onto the base")->required();
  cmd->add_option("--out", o->out, "output folder (transform.json, fused_colour.png: base red, target green; checkerboard.png)")->required();
  cmd->add_flag("--json", o->json, "also print transform.json on stdout");
  cmd->add_option("--prior-scale", o->prior_scale, "expected scale s = base pixels per target pixel (window on feature scale ratios)");
  cmd->add_option("--prior-scale-tol", o->prior_scale_tol, "relative half width of the scale window")->default_val(0.25);
  cmd->add_option("--prior-rot-deg", o->prior_rot_deg, "expected rotation (deg) target -> base (window on orientation differences)");
  cmd->add_option("--prior-rot-tol-deg", o->prior_rot_tol_deg, "half width of the rotation window (deg)")->default_val(11.25);
  cmd->add_option("--detectors", o->detectors, "comma-separated detector union (sift, surf, mser, ibr, salient, random, hessian-laplace, "
                                               "hesaff, harris-laplace, haraff), or 'auto' for ranked profiles")
      ->default_val("sift");
  cmd->add_option("--descriptor", o->descriptor, "sift | surf64 | surf128 | ncc | gloh | gloh272 | shape-context | shape-context4 | "
                                                 "spin | steerable | complex | moments | generalized-moments; NAME+inverted adds contrast-inverted copies")
      ->default_val("sift");
  cmd->add_option("--profile", o->profile, "a profile from mrnav register-study (NAME in $MRNAV_PROFILE_DIR, or a profile.json): "
                                           "its detectors and descriptor replace --detectors and --descriptor");
  cmd->add_option("--model", o->model, "sra (S.R + t, anisotropic scale) | similarity | affine | translation | homography")
      ->default_val("sra")
      ->check(CLI::IsMember({"sra", "similarity", "affine", "translation", "homography"}));
  cmd->add_option("--refine", o->refine, "area-based refinement measure: nmi | mi | cc | none")
      ->default_val("nmi")
      ->check(CLI::IsMember({"nmi", "mi", "cc", "none"}));
  cmd->add_option("--regularise", o->regularise, "refinement penalty: none | r1 (inverted Gaussian) | r2 (flat zone, soft border)")
      ->default_val("none")
      ->check(CLI::IsMember({"none", "r1", "r2"}));
  cmd->add_option("--robust", o->robust, "msac | ransac | mlesac")->default_val("msac")->check(CLI::IsMember({"msac", "ransac", "mlesac"}));
  cmd->add_option("--matcher", o->matcher, "exact | flann")->default_val("exact")->check(CLI::IsMember({"exact", "flann"}));
  cmd->add_option("--ratio", o->ratio, "distance ratio test threshold (1 = off)")->default_val(0.8);
  cmd->add_flag("--mutual", o->mutual, "keep only mutual nearest neighbours");
  cmd->add_option("--threshold-px", o->threshold_px, "inlier transfer error (base pixels)")->default_val(3.0);
  cmd->add_option("--min-inliers", o->min_inliers, "fewest distinct consistent matches for a registration")->default_val(10);
  cmd->add_option("--base-pixel-nm", o->base_pixel_nm, "pixel size (nm) of a base file that carries none (CSV, plain TIFF, PNG)");
  cmd->add_option("--target-pixel-nm", o->target_pixel_nm, "pixel size (nm) of a target file that carries none");
  cmd->add_option("--base-channel", o->base_channel, "Gwyddion channel of the base (title or index; default: height)");
  cmd->add_option("--target-channel", o->target_channel, "Gwyddion channel of the target");
  cmd->add_flag("--fused-3d", o->fused_3d, "also write fused_3d.gltf (AFM height textured by the registered SEM, thesis fig. 7.25) "
                                           "and fused_3d.png (a rendered view)");
  cmd->add_flag("--no-level", o->no_level, "skip AFM levelling (row medians, order-2 ground of eq. 7.1)");
  cmd->callback([o] {
    if (const int rc = run_register(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
