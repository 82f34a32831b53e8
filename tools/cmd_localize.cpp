// mrnav localize: capsule artifacts in an MR volume (DICOM series or NRRD),
// by the capsule-mri pipeline and an SVM model, with the readout-direction
// bias taken off when the readout axis, bandwidth and sequence type are known
// (DICOM tags or flags; mri/localize_readout.hpp).

#include <cstdio>
#include <iostream>

#include "classify/pipeline.hpp"
#include "mri/capsule_localizer.hpp"
#include "mri/localize_readout.hpp"
#include "tools/commands.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct LocalizeOptions {
  fs::path input;
  fs::path model;  // empty: the built-in model
  std::string pipeline = "capsule-mri";
  bool json = false;
  mri::ReadoutOverrides readout;
};

void print_table(const std::vector<mri::CapsuleDetection>& detections, std::ostream& out) {
  if (detections.empty()) {
    out << "no objects\n";
    return;
  }
  char line[200];
  std::snprintf(line, sizeof line, "%-11s %10s %10s %10s %13s %14s %9s\n", "class", "x (mm)", "y (mm)", "z (mm)", "volume (mm3)",
                "mean intensity", "score");
  out << line;
  for (const auto& d : detections) {
    const Eigen::Vector3d c = d.centroid_patient_m * 1e3;
    std::snprintf(line, sizeof line, "%-11s %10.2f %10.2f %10.2f %13.1f %14.1f %9.3f\n", d.object_class.c_str(), c.x(), c.y(), c.z(),
                  d.volume_m3 * 1e9, d.mean_intensity, d.score);
    out << line;
  }
}

int run_localize(const LocalizeOptions& o) {
  mri::validate(o.readout);  // bad flag values exit 2 before anything is read
  mri::CapsuleLocalizer localizer =
      o.model.empty() && o.pipeline == "capsule-mri"
          ? mri::CapsuleLocalizer::with_default_model()
          : mri::CapsuleLocalizer(classify::pipeline_from_name_or_file(o.pipeline),
                                  o.model.empty() ? classify::SvmClassifier::from_json(
                                                        json::parse_text(mri::default_capsule_model_text(), "built-in model"),
                                                        "built-in model")
                                                  : classify::SvmClassifier::load(o.model));
  const Volume<float> volume = mri::read_localize_input(o.input);
  const bool nrrd = o.input.extension() == ".nrrd" || o.input.extension() == ".nhdr";
  const mri::ReadoutInfo readout = mri::apply_overrides(
      nrrd ? mri::readout_unknown("NRRD carries no readout tags; pass --readout-axis, --bandwidth-hz-per-px and --sequence")
           : mri::readout_from_dicom(o.input, volume.geometry()),
      o.readout);
  const mri::ReadoutCorrection correction = mri::apply_readout_correction(localizer, readout, volume.geometry());
  const auto detections = localizer.localize(volume);
  if (o.json) {
    std::cout << mri::detections_json(detections, correction).dump(2) << "\n";
  } else {
    if (correction.shift_m) {
      const Eigen::Vector3d mm = *correction.shift_m * 1e3;
      char line[120];
      std::snprintf(line, sizeof line, "readout correction (mm, added to every centroid): %+.3f %+.3f %+.3f\n", mm.x(), mm.y(), mm.z());
      std::cout << line << "  " << correction.note << "\n";
    } else {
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
                                                 "class (capsule | background | anatomy) and SVM score (> 0: capsule)");
  cmd->add_option("PATH", o->input, "DICOM folder or file (one readable series) or .nrrd volume")->required();
  cmd->add_option("--model", o->model, "SVM model from `mrnav train` (default: the built-in capsule-mri model)");
  cmd->add_option("--pipeline", o->pipeline, "pipeline preset or .json file")->default_val("capsule-mri");
  cmd->add_flag("--json", o->json,
                "print a JSON array of {centroid_mm, volume_mm3, mean_intensity, class, score, readout_correction_mm, "
                "readout_correction_note}");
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
  cmd->callback([o] {
    if (const int rc = run_localize(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
