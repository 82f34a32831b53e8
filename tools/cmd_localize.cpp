// mrnav localize: capsule artifacts in an MR volume (DICOM series or NRRD),
// by the capsule-mri pipeline and an SVM model, with the readout-direction
// bias taken off when the readout axis, bandwidth and sequence type are known
// (DICOM tags or flags; mri/localize_readout.hpp); or (--method model, and
// auto where the tags allow) by fitting the object's artifact as the fast
// model predicts it under the series' acquisition (sim/artifact_fit.hpp).

#include <cmath>
#include <cstdio>
#include <iostream>

#include "classify/pipeline.hpp"
#include "core/constants.hpp"
#include "core/error.hpp"
#include "mri/capsule_localizer.hpp"
#include "mri/dicom_series.hpp"
#include "mri/localize_readout.hpp"
#include "sim/artifact_fit.hpp"
#include "sim/material.hpp"
#include "sim/scene.hpp"
#include "tools/commands.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

// The built-in object: the navigation scenarios' capsule as the simulator images it
// (sim/world_scene.hpp): its saturated ferrofluid core, 28 mm3 at mu0 Ms = 30 mT, as a sphere.
constexpr const char* kBuiltinCapsule =
    R"({"name": "capsule", "shape": "sphere", "radius_mm": 1.8842, "material": "ferrofluid"})";

struct LocalizeOptions {
  fs::path input;
  fs::path model;  // empty: the built-in model
  std::string pipeline = "capsule-mri";
  bool json = false;
  mri::ReadoutOverrides readout;
  std::string method = "auto";
  fs::path object;  // empty: the built-in capsule
  std::string series_uid;
  bool allow_gaps = false;
  // The acquisition where the tags do not say (NRRD, missing tags).
  std::optional<double> b0_T, te_ms, tr_ms, flip_deg, slice_mm;
  std::optional<std::string> acquisition;  // "2d" | "3d"
  bool fit_moment = false;
};

// --fit-moment: the moment on a grid of 1/8 to 8 times the object's in factors of 2, then within
// a factor sqrt(2) of the best scale (the best capsule's).
std::vector<mri::CapsuleDetection> localize_fitting_moment(const mri::CapsuleLocalizer& localizer, const sim::MagneticObject& object,
                                                           const sim::Material& medium, const sim::ArtifactAcquisition& acquisition,
                                                           const Volume<float>& volume) {
  std::vector<double> coarse;
  for (int k = -3; k <= 3; ++k) coarse.push_back(std::ldexp(1.0, k));
  const std::vector<mri::CapsuleDetection> first = sim::localize_by_model_and_moment(localizer, object, medium, acquisition, volume, coarse);
  const double nominal = std::abs(object.moment_A_m2(acquisition.b0_T));
  double best = 1.0, best_score = 0.0;
  for (const mri::CapsuleDetection& d : first)
    if (d.object_class == "capsule" && d.fit && d.score > best_score) best_score = d.score, best = std::abs(d.fit->moment_A_m2) / nominal;
  if (best_score <= 0.0) return first;
  return sim::localize_by_model_and_moment(localizer, object, medium, acquisition, volume,
                                           {best, best / std::sqrt(2.0), best * std::sqrt(2.0)});
}

// The object to fit and the medium around it: an entry of a scene's "objects", with an optional
// "medium" (a material name or object; default water).
std::pair<sim::MagneticObject, sim::Material> read_object_file(const fs::path& path) {
  json::Json j = path.empty() ? json::parse_text(kBuiltinCapsule, "built-in capsule") : json::parse_file(path);
  const std::string where = path.empty() ? "built-in capsule" : path.string();
  sim::Material medium = sim::find_material("water", where);
  if (j.is_object() && j.contains("medium")) {
    medium = sim::read_material(j["medium"], where + ".medium");
    j.erase("medium");
  }
  return {sim::read_magnetic_object(j, where), medium};
}

// The acquisition the series was made with, from its tags and the flags; empty `why` when complete.
struct ModelAcquisition {
  sim::ArtifactAcquisition acquisition;
  std::string why;  // what is missing for the model
};

// `series`: null for an NRRD volume (no tags).
ModelAcquisition model_acquisition(const LocalizeOptions& o, const mri::ReadoutInfo& readout, const mri::DicomSeries* series) {
  const mri::DicomMetadata* tags = series ? &series->meta : nullptr;
  ModelAcquisition m;
  sim::ArtifactAcquisition& a = m.acquisition;
  std::vector<std::string> missing;
  auto pick = [&](const std::optional<double>& flag, double tag, double scale, double& out, const char* what) {
    if (flag) out = *flag * scale;
    else if (std::isfinite(tag)) out = tag;
    else if (what) missing.push_back(what);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  pick(o.b0_T, tags ? tags->field_strength_T : nan, 1.0, a.b0_T, "B0 (MagneticFieldStrength; --b0-t)");
  pick(o.te_ms, tags ? tags->echo_time_s : nan, 1e-3, a.te_s, "TE (EchoTime; --te-ms)");
  pick(o.tr_ms, tags ? tags->repetition_time_s : nan, 1e-3, a.tr_s, nullptr);
  pick(o.flip_deg, tags ? tags->flip_angle_rad : nan, kPi / 180.0, a.flip_rad, nullptr);
  if (readout.axis < 0 || readout.axis > 1) missing.push_back("the readout axis (" + readout.axis_note + ")");
  else a.read_axis = readout.axis, a.read_sign = readout.sign;
  if (readout.bandwidth_Hz_per_px > 0.0) a.bandwidth_Hz_per_px = readout.bandwidth_Hz_per_px;
  else missing.push_back("the bandwidth (" + readout.bandwidth_note + ")");
  if (readout.sequence_type == "gre" || readout.sequence_type == "se") a.sequence = readout.sequence_type;
  else missing.push_back("a gre or se sequence (" + (readout.sequence_type.empty() ? readout.sequence_note : readout.sequence_type) + ")");
  std::string type = o.acquisition ? *o.acquisition : tags ? tags->acquisition_type : std::string();
  for (char& c : type) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (type == "3d" || type == "2d") a.is_3d = type == "3d";
  else missing.push_back("2D or 3D (MRAcquisitionType; --acquisition 2d|3d)");
  if (o.slice_mm) a.slice_thickness_m = *o.slice_mm * 1e-3;
  else if (series && !series->frames.empty() && std::isfinite(series->frames.front().slice_thickness_m))
    a.slice_thickness_m = series->frames.front().slice_thickness_m;
  for (std::size_t i = 0; i < missing.size(); ++i) m.why += (i ? "; " : "") + missing[i];
  return m;
}

void print_table(const std::vector<mri::CapsuleDetection>& detections, std::ostream& out) {
  if (detections.empty()) {
    out << "no objects\n";
    return;
  }
  char line[240];
  std::snprintf(line, sizeof line, "%-11s %10s %10s %10s %13s %14s %9s %6s %16s\n", "class", "x (mm)", "y (mm)", "z (mm)",
                "volume (mm3)", "mean intensity", "score", "method", "1 sigma (mm)");
  out << line;
  for (const auto& d : detections) {
    const Eigen::Vector3d c = d.centroid_patient_m * 1e3;
    char sigma[64] = "-";
    if (d.fit) {
      const Eigen::Vector3d u = d.fit->uncertainty_m * 1e3;
      std::snprintf(sigma, sizeof sigma, "%.2f %.2f %.2f", u.x(), u.y(), u.z());
    }
    std::snprintf(line, sizeof line, "%-11s %10.2f %10.2f %10.2f %13.1f %14.1f %9.3f %6s %16s\n", d.object_class.c_str(), c.x(),
                  c.y(), c.z(), d.volume_m3 * 1e9, d.mean_intensity, d.score, d.method.c_str(), sigma);
    out << line;
  }
}

int run_localize(const LocalizeOptions& o) {
  mri::validate(o.readout);  // bad flag values exit 2 before anything is read
  if (o.method != "auto" && o.method != "svm" && o.method != "model")
    throw Error(ErrorCode::kInvalidInput, "--method \"" + o.method + "\": expected auto, svm or model");
  if (o.acquisition && *o.acquisition != "2d" && *o.acquisition != "3d")
    throw Error(ErrorCode::kInvalidInput, "--acquisition \"" + *o.acquisition + "\": expected 2d or 3d");
  const auto [object, medium] = read_object_file(o.object);  // a bad object file exits 2 before the volume is read
  mri::CapsuleLocalizer localizer =
      o.model.empty() && o.pipeline == "capsule-mri"
          ? mri::CapsuleLocalizer::with_default_model()
          : mri::CapsuleLocalizer(classify::pipeline_from_name_or_file(o.pipeline),
                                  o.model.empty() ? classify::SvmClassifier::from_json(
                                                        json::parse_text(mri::default_capsule_model_text(), "built-in model"),
                                                        "built-in model")
                                                  : classify::SvmClassifier::load(o.model));
  const bool nrrd = o.input.extension() == ".nrrd" || o.input.extension() == ".nhdr";
  if (!fs::exists(o.input)) throw Error(ErrorCode::kNotFound, o.input.string() + ": no such file or folder");
  Volume<float> volume;
  mri::ReadoutInfo readout;
  std::optional<mri::DicomSeries> series;
  if (nrrd) {
    if (!o.series_uid.empty()) throw Error(ErrorCode::kInvalidInput, "--series: " + o.input.string() + " is an NRRD volume, not DICOM");
    volume = mri::read_localize_input(o.input);
    readout = mri::readout_unknown("NRRD carries no readout tags; pass --readout-axis, --bandwidth-hz-per-px and --sequence");
  } else {
    mri::DicomReadOptions read;
    read.allow_gaps = o.allow_gaps;
    const mri::DicomScan scan = mri::scan_dicom(o.input, read);
    series = mri::single_series(scan, o.input, o.series_uid);
    volume = mri::read_volume(*series, read);
    readout = mri::readout_from_series(*series, volume.geometry());
  }
  readout = mri::apply_overrides(readout, o.readout);

  // The model where it applies: everything the forward model needs is known.
  std::string method_note;
  std::optional<sim::ArtifactModel> model;
  if (o.method != "svm") {
    const ModelAcquisition acq = model_acquisition(o, readout, series ? &*series : nullptr);
    std::string why = acq.why;
    if (why.empty()) {
      try {
        model.emplace(object, medium, acq.acquisition, volume.geometry());
      } catch (const Error& e) {
        why = e.what();
      }
    }
    if (!model && o.method == "model") throw Error(ErrorCode::kInvalidInput, "--method model: " + why);
    method_note = model ? "method: model (" + acq.acquisition.sequence + (acq.acquisition.is_3d ? " 3D" : " 2D") + ", object " +
                              (object.name.empty() ? o.object.string() : object.name) + ")"
                        : "method: svm (the model needs " + why + ")";
  } else {
    method_note = "method: svm (--method svm)";
  }
  const mri::ReadoutCorrection correction = mri::apply_readout_correction(localizer, readout, volume.geometry());
  std::vector<mri::CapsuleDetection> detections;
  if (model && o.fit_moment)
    detections = localize_fitting_moment(localizer, object, medium, model->acquisition(), volume);
  else
    detections = model ? sim::localize_by_model(localizer, *model, volume) : localizer.localize(volume);
  if (o.fit_moment && !model) method_note += "; --fit-moment needs the model";
  if (o.json) {
    std::cerr << method_note << "\n";
    std::cout << mri::detections_json(detections, correction).dump(2) << "\n";
  } else {
    std::cout << method_note << "\n";
    if (correction.shift_m && !model) {
      const Eigen::Vector3d mm = *correction.shift_m * 1e3;
      char line[120];
      std::snprintf(line, sizeof line, "readout correction (mm, added to every centroid): %+.3f %+.3f %+.3f\n", mm.x(), mm.y(), mm.z());
      std::cout << line << "  " << correction.note << "\n";
    } else if (!model) {
      std::cout << correction.note << "\n";
    }
    print_table(detections, std::cout);
  }
  return 0;
}

}  // namespace

void add_localize_command(CLI::App& app) {
  auto o = std::make_shared<LocalizeOptions>();
  CLI::App* cmd = app.add_subcommand("localize", "find magnetic capsules in an MR volume: prints every segmented object "
                                                 "with centroid (patient LPS, mm), artifact volume (mm3), mean raw intensity, "
                                                 "class (capsule | background | anatomy) and score (> 0 exactly for capsules), by the "
                                                 "physics model's fit where the tags allow (--method)");
  cmd->add_option("PATH", o->input, "DICOM folder or file (one readable series) or .nrrd volume")->required();
  cmd->add_option("--model", o->model, "SVM model from `mrnav train` (default: the built-in capsule-mri model)");
  cmd->add_option("--pipeline", o->pipeline, "pipeline preset or .json file")->default_val("capsule-mri");
  cmd->add_flag("--json", o->json,
                "print a JSON array of {centroid_mm, volume_mm3, mean_intensity, class, score, method, uncertainty_mm, "
                "fit: {residual, explained, iterations, moment_A_m2}, readout_correction_mm, readout_correction_note} "
                "(the method note goes to stderr)");
  cmd->add_option_function<std::string>(
      "--readout-axis", [o](const std::string& v) { o->readout.axis = v; },
      "image index axis of the readout, x|y|z|-x|-y|-z (sign: the readout gradient's direction) or none "
      "(no correction); default: from DICOM InPlanePhaseEncodingDirection");
  cmd->add_option_function<double>(
      "--bandwidth-hz-per-px", [o](const double& v) { o->readout.bandwidth_Hz_per_px = v; },
      "receiver bandwidth per pixel along the readout (Hz); default: DICOM PixelBandwidth");
  cmd->add_option_function<std::string>(
      "--sequence", [o](const std::string& v) { o->readout.sequence_type = v; },
      "gre|se|ssfse|bssfp, the sequence type of the stored readout bias; default: from DICOM ScanningSequence");
  cmd->add_option("--method", o->method,
                  "auto (default): fit the object's artifact by the physics model when the tags (or flags) give B0, TE, "
                  "bandwidth, readout axis, gre/se and 2D/3D, else the SVM; svm: the SVM's class and centroid; model: the fit, "
                  "or exit 2 naming what is missing");
  cmd->add_option("--object", o->object,
                  "the object to fit, as an entry of a scene's \"objects\" (shape, size, material; optional \"medium\", "
                  "default water); default: the navigation capsule's core (28 mm3 ferrofluid sphere)");
  cmd->add_flag("--fit-moment", o->fit_moment,
                "model: fit the object's moment too (1/8 to 8 times the object's by factors of 2, then sqrt(2) about the best: "
                "10 models; fit.moment_A_m2 is the one that explains the object best)");
  cmd->add_option("--series", o->series_uid, "the SeriesInstanceUID (or `mrnav dicom info` name) to read where PATH holds several");
  cmd->add_flag("--allow-gaps", o->allow_gaps, "resample a series with missing slices or uneven gaps (as mrnav dicom)");
  cmd->add_option_function<double>("--b0-t", [o](const double& v) { o->b0_T = v; }, "B0 (T); default: MagneticFieldStrength");
  cmd->add_option_function<double>("--te-ms", [o](const double& v) { o->te_ms = v; }, "echo time (ms); default: EchoTime");
  cmd->add_option_function<double>("--tr-ms", [o](const double& v) { o->tr_ms = v; }, "repetition time (ms); default: RepetitionTime (else the minimum)");
  cmd->add_option_function<double>("--flip-deg", [o](const double& v) { o->flip_deg = v; }, "flip angle (deg); default: FlipAngle (else the builder's)");
  cmd->add_option_function<double>("--slice-mm", [o](const double& v) { o->slice_mm = v; }, "2D slice thickness (mm); default: SliceThickness");
  cmd->add_option_function<std::string>("--acquisition", [o](const std::string& v) { o->acquisition = v; },
                                        "2d|3d; default: MRAcquisitionType");
  cmd->callback([o] {
    if (const int rc = run_localize(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
