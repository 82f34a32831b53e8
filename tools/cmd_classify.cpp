// mrnav classify: objects in SEM, optical-microscope and MR images by a
// pipeline preset (cnt-sem, oocyte-om, capsule-mri) or a pipeline JSON, with
// its SVM model: a table (or --json, an array of object records) on stdout,
// and with --out an overlay PNG per input, objects.json and objects.csv (the same table).

#include <cstdio>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "classify/pipeline.hpp"
#include "core/error.hpp"
#include "core/staged_output.hpp"
#include "core/text.hpp"
#include "tools/builtin_models.hpp"
#include "tools/classify_input.hpp"
#include "tools/classify_report.hpp"
#include "tools/classify_stream.hpp"
#include "tools/commands.hpp"
#include "tools/record_table.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;

namespace {

// objects.json and objects.csv: the same records, as JSON and as one table.
void write_object_records(const std::vector<json::Json>& records, const fs::path& folder) {
  std::ofstream(folder / "objects.json") << json::Json(records).dump(1) << "\n";
  std::ofstream(folder / "objects.csv") << records_csv(records);
}

struct ClassifyOptions {
  std::string preset;
  std::string pipeline;
  std::vector<fs::path> inputs;
  fs::path model;
  bool json = false;
  fs::path out;
  double pixel_size_m = 0.0;
  fs::path calibration;
  bool frame_pngs = false;
  bool print_node_kinds = false;
};

void print_table(const std::vector<json::Json>& objects, std::ostream& out) {
  char line[256];
  std::snprintf(line, sizeof line, "%-28s %4s %-12s %9s %16s %9s %9s\n", "input", "#", "class", "score", "centroid (px)", "pixels", "length");
  out << line;
  for (const json::Json& o : objects) {
    const std::string input = fs::path(o["input"].get<std::string>()).filename().string();
    const auto& c = o["centroid_px"];
    char centre[64];
    std::snprintf(centre, sizeof centre, "%.1f, %.1f", c[0].get<double>(), c[1].get<double>());
    char length[32] = "-";
    if (o.contains("length_m")) std::snprintf(length, sizeof length, "%.2f um", o["length_m"].get<double>() * 1e6);
    char score[32] = "-";
    if (!o["score"].is_null()) std::snprintf(score, sizeof score, "%.3g", o["score"].get<double>());
    std::snprintf(line, sizeof line, "%-28s %4zu %-12s %9s %16s %9zu %9s\n", input.c_str(), o["index"].get<std::size_t>(),
                  o["class"].get<std::string>().c_str(), score, centre, o["pixels"].get<std::size_t>(), length);
    out << line;
  }
}

// oocyte-om: one stream (a video or a frame folder), one decision per tracked object.
int run_stream(const ClassifyOptions& o, const classify::Pipeline& pipeline, const std::optional<classify::SvmClassifier>& model) {
  if (o.inputs.size() != 1) throw Error(ErrorCode::kInvalidInput, "classify: oocyte-om takes one stream (a video or a frame folder)");
  if (!model) throw Error(ErrorCode::kInvalidInput, "classify: pipeline " + pipeline.name() + " needs --model M (mrnav train)");
  StreamInput in{o.inputs[0], o.calibration, o.pixel_size_m};
  if (!fs::exists(in.source)) throw Error(ErrorCode::kInvalidInput, in.source.string() + ": no such file or folder");
  if (o.frame_pngs && o.out.empty()) throw Error(ErrorCode::kInvalidInput, "classify: --frame-pngs needs --out DIR");
  std::vector<json::Json> all;
  if (o.out.empty()) {
    all = classify_stream(pipeline, *model, in, {});
  } else {
    StagedPath staged(o.out, StagedPath::Kind::kDirectory);
    StreamAnnotation annotation{staged.staging() / "annotated.avi", {}};
    if (o.frame_pngs) fs::create_directories(annotation.frames_dir = staged.staging() / "frames");
    all = classify_stream(pipeline, *model, in, annotation);
    write_object_records(all, staged.staging());
    staged.commit();
  }
  if (o.json) {
    std::cout << json::Json(all).dump(2) << "\n";
  } else {
    std::cout << "track  class    score   frames  first  last\n";
    for (const json::Json& j : all) {
      char line[128];
      std::snprintf(line, sizeof line, "%5d  %-7s %7.3f  %6zu  %5zu  %4zu\n", j["track"].get<int>(), j["class"].get<std::string>().c_str(),
                    j["score"].get<double>(), j["frames"].size(), j["first_frame"].get<std::size_t>(), j["last_frame"].get<std::size_t>());
      std::cout << line;
    }
  }
  return 0;
}

int run_classify(const ClassifyOptions& o) {
  if (o.print_node_kinds) {
    std::cout << classify::node_kinds_json().dump(2) << "\n";
    return 0;
  }
  if (o.inputs.empty()) throw Error(ErrorCode::kInvalidInput, "classify: give at least one INPUT (an image, volume or stream)");
  if (o.preset.empty() == o.pipeline.empty())
    throw Error(ErrorCode::kInvalidInput, "classify: give exactly one of --preset NAME or --pipeline P.json");
  if (!o.preset.empty()) {
    const auto presets = classify::preset_names();
    if (std::find(presets.begin(), presets.end(), o.preset) == presets.end()) classify::preset_pipeline_json(o.preset);  // throws, listing them
  }
  const classify::Pipeline pipeline = classify::pipeline_from_name_or_file(o.preset.empty() ? o.pipeline : o.preset);
  const std::optional<classify::SvmClassifier> model = pipeline.has_classifier() ? model_for(pipeline, o.model) : std::nullopt;
  if (!o.model.empty() && !pipeline.has_classifier())
    throw Error(ErrorCode::kInvalidInput, "classify: pipeline " + pipeline.name() + " has no svm node for --model");
  if (pipeline.name() == "oocyte-om") return run_stream(o, pipeline, model);
  if (!o.calibration.empty()) throw Error(ErrorCode::kInvalidInput, "classify: --calibration is for oocyte-om streams");
  if (o.frame_pngs) throw Error(ErrorCode::kInvalidInput, "classify: --frame-pngs is for oocyte-om streams");
  // Read every input before writing anything: a bad one is an error, and nothing is half-written.
  std::vector<ClassifyInput> inputs;
  for (const fs::path& p : o.inputs) inputs.push_back(read_classify_input(p, o.pixel_size_m));
  // cnt-sem's model measures tubes in metres: an image without a pixel size (1 mm assumed) made
  // every object debris without a word.
  for (const ClassifyInput& in : inputs)
    if (pipeline.name() == "cnt-sem" && !in.volume && !(in.pixel_size_m > 0))
      throw Error(ErrorCode::kInvalidInput, in.path.string() +
                                                ": cnt-sem measures tube lengths and widths in metres and this image has no pixel "
                                                "size in its metadata: pass --pixel-size-m (the SEM's, e.g. 5e-8)");
  std::vector<json::Json> all;
  std::vector<std::pair<std::string, cv::Mat>> overlays;
  std::set<std::string> names;
  classify::PipelineState state;  // inputs in order, as frames of one scene
  for (const ClassifyInput& in : inputs) {
    const classify::SvmClassifier* m = model ? &*model : nullptr;
    classify::PipelineResult r;
    if (pipeline.reads_color()) {
      if (!in.rgb) throw Error(ErrorCode::kInvalidInput, in.path.string() + ": pipeline " + pipeline.name() + " reads colour images, this one is grey");
      r = pipeline.run(*in.rgb, m, &state);
    } else {
      r = pipeline.run(in.grey, m, &state);
    }
    std::vector<json::Json> objects;
    // capsule-mri names its objects as `mrnav localize` does (mri::capsule_class).
    const classify::SvmClassifier* capsule_model = pipeline.name() == "capsule-mri" ? m : nullptr;
    for (std::size_t i = 0; i < r.objects.size(); ++i) objects.push_back(object_json(in, pipeline, r, i, capsule_model));
    if (!o.out.empty()) {
      std::string name = in.path.stem().string();
      for (int k = 2; names.count(name); ++k) name = in.path.stem().string() + "-" + std::to_string(k);
      names.insert(name);
      overlays.emplace_back(name + ".overlay.png", overlay_image(in, r, objects));
    }
    all.insert(all.end(), objects.begin(), objects.end());
  }
  if (!o.out.empty()) {
    StagedPath staged(o.out, StagedPath::Kind::kDirectory);
    for (const auto& [name, image] : overlays)
      if (!cv::imwrite((staged.staging() / name).string(), image))
        throw Error(ErrorCode::kDataLoss, (o.out / name).string() + ": could not write the overlay");
    write_object_records(all, staged.staging());
    staged.commit();
  }
  if (o.json) std::cout << json::Json(all).dump(2) << "\n";
  else if (all.empty()) std::cout << "no objects\n";
  else print_table(all, std::cout);
  return 0;
}

}  // namespace

void add_classify_command(CLI::App& app) {
  auto o = std::make_shared<ClassifyOptions>();
  CLI::App* cmd = app.add_subcommand("classify", "classify the objects of SEM, optical-microscope or MR images with a pipeline "
                                                 "preset or JSON and its SVM model (docs/classify.md)");
  const auto presets = classify::preset_names();
  const std::string list = join(presets, " | ");
  cmd->add_option("--preset", o->preset, "pipeline preset: " + list);
  cmd->add_option("--pipeline", o->pipeline, "pipeline JSON file (instead of --preset)");
  cmd->add_option("INPUT", o->inputs, "images (PNG, JPEG, TIFF; SEM TIFFs give their pixel size), MR volumes (NRRD, DICOM folder), or for oocyte-om one stream (a video file or a folder of frames)");
  cmd->add_option("--model", o->model, "SVM model from `mrnav train` (default: the preset's built-in model, where it has one)");
  cmd->add_flag("--json", o->json, "print a JSON array of objects {input, class, score, centroid_px, bbox_px, features by name, "
                                   "endpoints_px and length_m for elongated objects}");
  cmd->add_option("--out", o->out, "write NAME.overlay.png per input (streams: annotated.avi), objects.json and objects.csv into this folder");
  cmd->add_flag("--frame-pngs", o->frame_pngs, "oocyte-om with --out: also write each annotated frame as frames/NNNN.png");
  cmd->add_option("--calibration", o->calibration, "oocyte-om: the image of the empty scene (default: calibration.png in the frame folder)");
  cmd->add_option("--pixel-size-m", o->pixel_size_m, "pixel size of 2D images in metres (overrides the file's)")->check(CLI::PositiveNumber);
  cmd->add_flag("--print-node-kinds", o->print_node_kinds,
                "print every pipeline op of --pipeline JSON files (ports, parameters with type, unit, default, range, choices) as JSON and exit");
  cmd->callback([o] {
    if (const int rc = run_classify(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
