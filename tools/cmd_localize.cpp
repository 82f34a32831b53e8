// mrnav localize: capsule artifacts in an MR volume (DICOM series or NRRD),
// by the capsule-mri pipeline and an SVM model.

#include <cstdio>
#include <iostream>

#include "classify/pipeline.hpp"
#include "mri/capsule_localizer.hpp"
#include "tools/commands.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct LocalizeOptions {
  fs::path input;
  fs::path model;  // empty: the built-in model
  std::string pipeline = "capsule-mri";
  bool json = false;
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
  const mri::CapsuleLocalizer localizer =
      o.model.empty() && o.pipeline == "capsule-mri"
          ? mri::CapsuleLocalizer::with_default_model()
          : mri::CapsuleLocalizer(classify::pipeline_from_name_or_file(o.pipeline),
                                  o.model.empty() ? classify::SvmClassifier::from_json(
                                                        json::parse_text(mri::default_capsule_model_text(), "built-in model"),
                                                        "built-in model")
                                                  : classify::SvmClassifier::load(o.model));
  const auto detections = localizer.localize(mri::read_localize_input(o.input));
  if (o.json) std::cout << mri::detections_json(detections).dump(2) << "\n";
  else print_table(detections, std::cout);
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
  cmd->add_flag("--json", o->json, "print a JSON array of {centroid_mm, volume_mm3, mean_intensity, class, score}");
  cmd->callback([o] {
    if (const int rc = run_localize(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
