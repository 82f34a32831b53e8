// mrnav train: an SVM model for a pipeline from labelled volumes.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <iostream>
#include <sstream>

#include "classify/image_training.hpp"
#include "classify/labelled_image.hpp"
#include "classify/oocyte_quality_check.hpp"
#include "classify/pipeline.hpp"
#include "classify/preset_oocyte_om.hpp"
#include "classify/video_source.hpp"
#include "classify/sem_ground_truth.hpp"
#include "core/error.hpp"
#include "core/opencv_adapt.hpp"
#include "core/staged_output.hpp"
#include "mri/capsule_localizer.hpp"
#include "sim/training_volumes.hpp"
#include "tools/commands.hpp"
#include "tools/training_report.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

struct TrainOptions {
  std::string pipeline = "capsule-mri";
  std::string preset;        // --preset: the same as --pipeline with a preset's name
  std::string unlabelled_class;  // 2D: the class of components no label explains (default: left out)
  bool probability = false;
  fs::path data;
  fs::path out;
  std::size_t synthetic = 0;
  unsigned seed = 1;
  std::size_t folds = 5;
  std::string kernel = "rbf";
  fs::path write_synthetic;  // also save the synthetic volumes here
  std::size_t simulated = 0;  // volumes of the simulator (sim/training_volumes.hpp)
  fs::path write_simulated;   // also save the simulated volumes, labels and acquisitions here
  std::string kinds;          // --kinds: acquisition kinds cycled over the simulated volumes (empty: the default three)
  double max_capsule_volume_mm3 = -1.0;  // < 0: 25000 for --simulated, no limit otherwise
  double capsule_weight = 1.0;  // capsule-mri: C of the capsule class is this x C (libsvm -w1)
  // --simulated: the sequence types whose readout bias is stored with the model (the localiser applies
  // it); the others are kept in the report under readout_bias_not_stored.
  std::string readout_bias_types = "gre,se";
  fs::path report;           // also write training_report.json and grid_map.png here
};

// A 2D preset (cnt-sem, oocyte-om, ...) on a labelled image folder (classify/labelled_image.hpp).
// cnt-sem --synthetic N: generated SEM scenes (classify/synthetic_sem_scene), labelled by the truth
// object holding most of each component's pixels (sem_ground_truth.hpp), as the built-in model was made.
int run_train_sem_synthetic(const TrainOptions& o, const classify::Pipeline& pipeline) {
  const std::vector<classify::SemRender> renders = classify::generate_sem_renders(o.synthetic, o.seed);
  if (!o.write_synthetic.empty())
    for (std::size_t i = 0; i < renders.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "sem_%04zu", i + 1);
      classify::write_labelled_image(classify::to_labelled_image(renders[i], name), o.write_synthetic);
    }
  classify::SvmClassifier model = classify::train_sem_model(classify::sem_training_set(pipeline, renders));
  json::Json report = model.training_report();
  report["pipeline"] = pipeline.name();
  report["data"] = "synthetic SEM scenes (classify/synthetic_sem_scene), " + std::to_string(renders.size()) + " frames, seed " +
                   std::to_string(o.seed);
  model.set_training_report(report);
  model.save(o.out);
  if (!o.report.empty()) write_training_report(report, o.report);
  // Human text like the other presets (the whole report is in the model file and --report).
  const json::Json& search = report["grid_search"];
  std::cout << "trained on " << renders.size() << " generated SEM frames: " << report.value("cnt_samples", 0) << " cnt and "
            << report.value("debris_samples", 0) << " debris samples; best C " << search["best_C"] << ", gamma " << search["best_gamma"]
            << ": cross-validated accuracy " << search["cross_validation"]["accuracy"] << ", confusion [true][predicted] "
            << search["cross_validation"]["confusion"] << "\nwrote " << o.out.string() << "\n";
  return 0;
}

// oocyte-om: a synthetic stream (--synthetic N frames; --write-synthetic writes its frames as a labelled
// folder with calibration.png) or such a folder (--data), with the thesis' SVM settings (RBF, C = 0.5).
int run_train_oocyte(const TrainOptions& o, const classify::Pipeline& pipeline) {
  if (o.synthetic > 0 && !o.data.empty()) throw Error(ErrorCode::kInvalidInput, "train: give --data DIR or --synthetic N, not both");
  if (o.synthetic == 0 && o.data.empty()) throw Error(ErrorCode::kInvalidInput, "train: oocyte-om needs --data DIR or --synthetic N");
  classify::TrainingSet set;
  json::Json data;
  if (o.synthetic > 0) {
    classify::OocyteStreamOptions so;
    so.frames = o.synthetic;
    so.seed = o.seed;
    const classify::SyntheticOocyteStream stream(so);
    if (!o.write_synthetic.empty()) {
      StagedPath staged(o.write_synthetic, StagedPath::Kind::kDirectory);
      // [0, 1] to 0..65535, the scale the frames are written on (value_range below).
      const cv::Mat cal = window_to_u16(slice_image(stream.calibration(), 0).pixels, 0.0, 1.0);
      if (!cv::imwrite((staged.staging() / "calibration.png").string(), cal))
        throw Error(ErrorCode::kDataLoss, o.write_synthetic.string() + ": could not write calibration.png");
      for (std::size_t k = 0; k < stream.frame_count(); ++k) {
        const classify::OocyteFrame f = stream.frame(k);
        classify::LabelledImage im;
        char name[32];
        std::snprintf(name, sizeof name, "%04zu", k);
        im.name = name;
        im.grey = f.grey;
        im.pixel_size_m = stream.pixel_size_m();
        im.value_range = std::array<double, 2>{0.0, 1.0};  // one scale for every frame and the calibration
        for (const auto& t : f.objects)
          im.objects.push_back({t.class_name, t.centroid_px, t.bbox_px,
                                json::Json{{"track", t.track_id}, {"fully_in_view", t.fully_in_view}, {"kind", classify::to_string(t.kind)}}});
        classify::write_labelled_image(im, staged.staging());
      }
      staged.commit();
    }
    set = classify::oocyte_training_set(pipeline, stream);
    data = "synthetic oocyte stream (classify/synthetic_oocyte_stream), " + std::to_string(o.synthetic) + " frames, seed " +
           std::to_string(o.seed);
  } else {
    const std::vector<classify::LabelledImage> images = classify::read_labelled_images(o.data);
    const fs::path calibration = o.data / "calibration.png";
    if (!fs::exists(calibration)) throw Error(ErrorCode::kInvalidInput, calibration.string() + ": the stream's calibration image is missing");
    std::vector<classify::LabelledFrame> frames;
    for (const auto& im : images) {
      classify::LabelledFrame f;
      f.grey = &im.grey;
      for (const auto& ob : im.objects) f.objects.emplace_back(ob.centroid_px, ob.class_name);
      frames.push_back(std::move(f));
    }
    set = classify::oocyte_training_set(pipeline, classify::read_grey_image(calibration), frames);
    data = o.data.string();
  }
  classify::SvmClassifier model = classify::SvmClassifier::train(set, classify::oocyte_om_svm_parameters());
  const classify::CrossValidation cv = classify::cross_validate(set, classify::oocyte_om_svm_parameters(), o.folds);
  std::size_t viable = 0;
  for (int l : set.labels) viable += l == 1;
  model.set_training_report({{"pipeline", pipeline.name()}, {"data", data}, {"objects", set.samples.size()}, {"viable_objects", viable},
                             {"folds", o.folds}, {"cross_validation", cv.to_json()}});
  model.save(o.out);
  std::cout << "trained on " << set.samples.size() << " object views (" << viable << " viable); " << o.folds
            << "-fold cross-validated accuracy " << cv.accuracy << "\nwrote " << o.out.string() << "\n";
  return 0;
}

int run_train_images(const TrainOptions& o, const classify::Pipeline& pipeline) {
  if (pipeline.name() == "oocyte-om") return run_train_oocyte(o, pipeline);
  if (o.simulated > 0 || (o.synthetic > 0 && pipeline.name() != "cnt-sem"))
    throw Error(ErrorCode::kInvalidInput, "train: --synthetic (but for cnt-sem) and --simulated make MR volumes; pipeline " +
                                              pipeline.name() + " trains on --data DIR of labelled images (the scene generators write them)");
  if (o.synthetic > 0) {
    if (!o.data.empty()) throw Error(ErrorCode::kInvalidInput, "train: give --data DIR or --synthetic N, not both");
    return run_train_sem_synthetic(o, pipeline);
  }
  if (o.data.empty()) throw Error(ErrorCode::kInvalidInput, "train: pipeline " + pipeline.name() + " needs --data DIR of labelled images");
  const std::vector<classify::LabelledImage> images = classify::read_labelled_images(o.data);
  classify::ImageTrainingOptions options;
  options.grid.folds = o.folds;
  options.kernel = classify::kernel_from_string(o.kernel);
  options.unlabelled_class = o.unlabelled_class;
  options.probability = o.probability;
  classify::SvmClassifier model = classify::train_on_labelled_images(pipeline, images, options);
  json::Json report = model.training_report();
  report["data"] = o.data.string();
  model.set_training_report(report);
  model.save(o.out);
  if (!o.report.empty()) write_training_report(report, o.report);
  const auto& cv = report["grid_search"]["cross_validation"];
  std::cout << "trained on " << report["objects"] << " objects " << report["objects_per_class"].dump() << " from " << report["images"]
            << " images; " << report["listed_objects_segmented"] << " of " << report["listed_objects"] << " labelled objects segmented\n"
            << "best C " << report["grid_search"]["best_C"] << ", gamma " << report["grid_search"]["best_gamma"] << ": " << o.folds
            << "-fold cross-validated accuracy " << cv["accuracy"] << ", confusion [true][predicted] over classes " << cv["classes"]
            << ": " << cv["confusion"] << "\n"
            << "wrote " << o.out.string() << "\n";
  return 0;
}

// Volumes (capsule-mri and pipelines like it): a folder of NAME.nrrd, or generated ones.
bool is_volume_folder(const fs::path& dir) {
  if (!fs::is_directory(dir)) return false;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".nrrd") return true;
  return false;
}

int run_train(TrainOptions o) {
  if (!o.preset.empty()) {
    if (o.pipeline != "capsule-mri") throw Error(ErrorCode::kInvalidInput, "train: give --preset or --pipeline, not both");
    const auto presets = classify::preset_names();
    if (std::find(presets.begin(), presets.end(), o.preset) == presets.end()) classify::preset_pipeline_json(o.preset);  // throws, listing them
    o.pipeline = o.preset;
  }
  {
    const classify::Pipeline pipeline = classify::pipeline_from_name_or_file(o.pipeline);
    const bool volumes = pipeline.name() == "capsule-mri" || (!o.data.empty() && is_volume_folder(o.data));
    if (!volumes && (!o.data.empty() || pipeline.name() == "cnt-sem" || pipeline.name() == "oocyte-om")) return run_train_images(o, pipeline);
    if (!o.unlabelled_class.empty() || o.probability)
      throw Error(ErrorCode::kInvalidInput, "train: --unlabelled-class and --probability are for labelled image folders");
  }
  // One source, or simulated and synthetic volumes together (the built-in model, docs/classify.md).
  const int sources = int(!o.data.empty()) + int(o.synthetic > 0) + int(o.simulated > 0);
  if (sources == 0 || (sources > 1 && !(sources == 2 && o.synthetic > 0 && o.simulated > 0))) {
    throw Error(ErrorCode::kInvalidInput,
                "train: give exactly one of --data DIR, --synthetic N or --simulated N (or --simulated N with --synthetic M)");
  }
  if (!o.write_synthetic.empty() && o.synthetic == 0)
    throw Error(ErrorCode::kInvalidInput, "train: --write-synthetic needs --synthetic N");
  if (!o.write_simulated.empty() && o.simulated == 0)
    throw Error(ErrorCode::kInvalidInput, "train: --write-simulated needs --simulated N");
  if (!o.kinds.empty() && o.simulated == 0) throw Error(ErrorCode::kInvalidInput, "train: --kinds needs --simulated N");
  if (!(o.capsule_weight > 0.0 && std::isfinite(o.capsule_weight)))
    throw Error(ErrorCode::kInvalidInput, "train: --capsule-weight: must be a number > 0");
  std::vector<std::string> bias_types;
  {
    std::stringstream list(o.readout_bias_types);
    for (std::string t; std::getline(list, t, ',');) {
      const std::vector<std::string>& known = sim::sequence_types();
      if (std::find(known.begin(), known.end(), t) == known.end())
        throw Error(ErrorCode::kInvalidInput, "train: --readout-bias-types: \"" + t + "\" is not one of gre, se, ssfse, bssfp");
      bias_types.push_back(t);
    }
  }
  sim::TrainingSetOptions set_options;
  if (!o.kinds.empty()) {
    try {
      set_options.kinds = sim::acquisition_kinds_from_list(o.kinds);
    } catch (const Error& e) {
      throw Error(ErrorCode::kInvalidInput, std::string("train: --kinds: ") + e.what());
    }
  }
  const classify::Pipeline pipeline = classify::pipeline_from_name_or_file(o.pipeline);
  std::vector<mri::LabelledVolume> data;
  std::vector<sim::SimulatedVolume> simulated;
  if (o.simulated > 0) {
    simulated = sim::simulated_training_set(o.simulated, o.seed, set_options);
    for (const sim::SimulatedVolume& v : simulated) {
      if (!o.write_simulated.empty()) {
        mri::write_training_volume(v.labelled, o.write_simulated);
        // Beside NAME.json (the labels read back by --data): what was simulated and how it was imaged.
        StagedPath staged(o.write_simulated / (v.labelled.name + ".acquisition.json"), StagedPath::Kind::kFile);
        std::ofstream(staged.staging()) << v.description().dump(1) << "\n";
        staged.commit();
      }
      data.push_back(v.labelled);
    }
  }
  if (o.synthetic > 0) {
    std::vector<mri::LabelledVolume> synthetic = mri::synthetic_training_set(o.synthetic, o.seed);
    if (!o.write_synthetic.empty())
      for (const auto& v : synthetic) mri::write_training_volume(v, o.write_synthetic);
    for (auto& v : synthetic) data.push_back(std::move(v));
  }
  if (!o.data.empty()) data = mri::read_training_folder(o.data);
  // Said before the training's grid search, and in the words of the volumes (the SVM would say
  // "the samples hold fewer than two classes").
  if (std::none_of(data.begin(), data.end(), [](const mri::LabelledVolume& v) { return !v.capsule_centers_patient_m.empty(); }))
    throw Error(ErrorCode::kInvalidInput, "train: none of the " + std::to_string(data.size()) +
                                              " volumes holds a labelled capsule: nothing to learn a capsule from");
  mri::CapsuleTrainingOptions options;
  options.grid.folds = o.folds;
  options.kernel = classify::kernel_from_string(o.kernel);
  options.label_search_m = o.simulated > 0 ? 3e-3 : 0.0;
  options.store_volume_range = true;
  options.max_capsule_volume_m3 = (o.max_capsule_volume_mm3 >= 0.0 ? o.max_capsule_volume_mm3 : o.simulated > 0 ? 25000.0 : 0.0) * 1e-9;
  if (o.capsule_weight != 1.0) options.class_weights = {{mri::kCapsuleLabel, o.capsule_weight}};
  classify::SvmClassifier model = mri::train_capsule_model(pipeline, data, options);
  json::Json report = model.training_report();
  if (o.capsule_weight != 1.0) report["capsule_weight"] = o.capsule_weight;
  if (o.simulated > 0) {
    report["data"] = "simulated (sim/training_volumes: fast-model " +
                     (o.kinds.empty() ? std::string("GRE 3D, GRE and SE multi-slice") : "kinds " + o.kinds) + "), " +
                     std::to_string(o.simulated) + " volumes, seed " + std::to_string(o.seed);
    if (o.synthetic > 0)
      report["data"] = report["data"].get<std::string>() + "; and synthetic (classify/synthetic_capsule_scene), " +
                       std::to_string(o.synthetic) + " volumes, seed " + std::to_string(o.seed);
  } else if (o.synthetic > 0) {
    report["data"] = "synthetic (classify/synthetic_capsule_scene), " + std::to_string(o.synthetic) + " volumes, seed " +
                     std::to_string(o.seed);
  } else {
    report["data"] = o.data.string();
  }
  if (o.simulated > 0) {
    // Localisation error on the training volumes per sequence type, and the readout-direction bias
    // stored with the model (CapsuleLocalizer::correct_readout_bias applies it).
    const mri::CapsuleLocalizer localizer(pipeline, model);
    const json::Json errors = sim::localization_errors(localizer, simulated);
    report["localization_training_set"] = errors;
    const json::Json bias = sim::readout_bias_from_errors(errors);
    report["readout_bias"] = json::Json::object();
    for (const auto& [type, entry] : bias.items()) {
      if (std::find(bias_types.begin(), bias_types.end(), type) != bias_types.end()) {
        report["readout_bias"][type] = entry;
      } else {
        report["readout_bias_not_stored"][type] = entry;
      }
    }
    if (report.contains("readout_bias_not_stored"))
      report["readout_bias_not_stored"]["note"] = "measured on the training volumes but not applied by the localiser: "
                                                  "not in --readout-bias-types (" + o.readout_bias_types + ")";
    std::cout << "localisation on the training volumes (capsule detections within 10 mm): " << errors.dump() << "\n";
  }
  model.set_training_report(report);
  model.save(o.out);
  if (!o.report.empty()) write_training_report(report, o.report);
  const auto& cv = report["grid_search"]["cross_validation"];
  std::cout << "trained on " << report["objects"] << " objects (" << report["capsule_objects"] << " capsules) from "
            << report["volumes"] << " volumes; " << report["capsules_not_segmented"] << " listed capsules not segmented\n"
            << "best C " << report["grid_search"]["best_C"] << ", gamma " << report["grid_search"]["best_gamma"] << ": "
            << o.folds << "-fold cross-validated accuracy " << cv["accuracy"] << ", confusion [true][predicted] over classes "
            << cv["classes"] << ": " << cv["confusion"] << "\n"
            << "wrote " << o.out.string() << "\n";
  return 0;
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", "train the SVM of a pipeline on labelled volumes (grid search over C and gamma "
                                              "with k-fold cross-validation); the model stores its feature list and report");
  cmd->add_option("--pipeline", o->pipeline, "pipeline preset or .json file")->default_val("capsule-mri");
  cmd->add_option("--preset", o->preset, "pipeline preset (the same as --pipeline NAME)");
  cmd->add_option("--data", o->data, "capsule-mri: folder of NAME.nrrd volumes with NAME.json {\"capsules_mm\": [[x,y,z],...]} (LPS, mm); "
                                     "2D presets: folder of NAME.png with NAME.json {\"pixel_size_m\", \"objects\": [{\"class\", "
                                     "\"centroid_px\", \"bbox_px\"}]} (docs/classify.md)");
  cmd->add_option("--unlabelled-class", o->unlabelled_class,
                  "2D: the class of segmented objects no label explains (default: they are left out of training)");
  cmd->add_flag("--probability", o->probability, "2D: also fit class probabilities (Platt scaling)");
  cmd->add_option("--synthetic", o->synthetic, "train on N generated synthetic volumes (cnt-sem: SEM scenes) instead of --data");
  cmd->add_option("--simulated", o->simulated, "train on N simulator volumes (fast-model GRE/SE of random phantoms with "
                                               "0-2 steel spheres, ferrofluid spheres or capsules) instead of --data");
  cmd->add_option("--kinds", o->kinds, "--simulated: acquisition kinds cycled over the volumes, comma-separated from "
                                       "gre3d, gre2d, se2d, ssfse2d, bssfp3d (default gre3d,gre2d,se2d)");
  cmd->add_option("--seed", o->seed, "seed of the synthetic or simulated volumes")->default_val(1);
  cmd->add_option("--write-simulated", o->write_simulated,
                  "also write the simulated volumes, labels and NAME.acquisition.json to this folder");
  cmd->add_option("--write-synthetic", o->write_synthetic, "also write the synthetic volumes (cnt-sem: a labelled image folder) to this folder");
  cmd->add_option("--report", o->report, "also write training_report.json and grid_map.png (CV accuracy over log2 C x log2 gamma) here");
  cmd->add_option("--max-capsule-volume-mm3", o->max_capsule_volume_mm3,
                  "leave out of training a labelled object larger than this (a capsule merged with air or phantom); "
                  "0: no limit; default 25000 with --simulated, no limit otherwise");
  cmd->add_option("--capsule-weight", o->capsule_weight,
                  "capsule-mri: C of the capsule class is this x C (< 1: fewer false detections, more misses)")->default_val(1.0);
  cmd->add_option("--readout-bias-types", o->readout_bias_types,
                  "--simulated: sequence types whose readout bias is stored with the model, comma-separated from gre, se, "
                  "ssfse, bssfp (the others go to the report's readout_bias_not_stored)")->default_val("gre,se");
  cmd->add_option("--folds", o->folds, "cross-validation folds")->default_val(5);
  cmd->add_option("--kernel", o->kernel, "linear | polynomial | rbf")->default_val("rbf");
  cmd->add_option("--out", o->out, "model file to write (JSON)")->required();
  cmd->callback([o] {
    if (const int rc = run_train(*o); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace mrnav::tools
