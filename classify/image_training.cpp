#include "classify/image_training.hpp"

#include <algorithm>
#include <map>

#include "core/error.hpp"

namespace mrnav::classify {

PipelineResult run_on(const Pipeline& pipeline, const LabelledImage& image, const SvmClassifier* model, PipelineState* state) {
  if (pipeline.reads_color()) {
    if (!image.rgb) throw Error(ErrorCode::kInvalidInput, image.name + ": pipeline " + pipeline.name() + " reads colour images, this one is grey");
    return pipeline.run(*image.rgb, model, state);
  }
  return pipeline.run(image.grey, model, state);
}

SvmClassifier train_on_labelled_images(const Pipeline& pipeline, const std::vector<LabelledImage>& images,
                                       const ImageTrainingOptions& options) {
  const std::string where = "train " + pipeline.name();
  if (!pipeline.has_classifier()) throw Error(ErrorCode::kInvalidInput, where + ": the pipeline has no svm node to train");
  if (images.empty()) throw Error(ErrorCode::kInvalidInput, where + ": no images");
  if (!options.unlabelled_class.empty()) pipeline.class_label(options.unlabelled_class);  // throws naming an unknown class
  TrainingSet set;
  set.feature_names = pipeline.feature_names();
  std::map<std::string, std::size_t> per_class, listed_per_class;
  std::size_t listed = 0, matched_objects = 0, left_out = 0;
  json::Json missed = json::Json::array();
  PipelineState state;
  for (const LabelledImage& image : images) {
    for (const auto& o : image.objects) {
      pipeline.class_label(o.class_name);  // an unknown class is an error naming it, before any work
      ++listed_per_class[o.class_name];
    }
    listed += image.objects.size();
    const PipelineResult r = run_on(pipeline, image, nullptr, &state);
    const std::vector<std::string> labels = match_labels(r.components, image.objects);
    std::vector<char> found(image.objects.size(), 0);
    for (std::size_t c = 0; c < labels.size(); ++c) {
      if (labels[c].empty() && options.unlabelled_class.empty()) {
        ++left_out;
        continue;
      }
      const std::string name = labels[c].empty() ? options.unlabelled_class : labels[c];
      set.add(r.feature_rows[c], pipeline.class_label(name));
      ++per_class[name];
      for (std::size_t i = 0; i < image.objects.size(); ++i)
        if (!labels[c].empty() && image.objects[i].class_name == labels[c] && !found[i]) {
          found[i] = 1;  // counts which listed objects a component stood for
          break;
        }
    }
    for (std::size_t i = 0; i < image.objects.size(); ++i) {
      if (found[i]) {
        ++matched_objects;
      } else {
        missed.push_back({{"image", image.name}, {"class", image.objects[i].class_name},
                          {"centroid_px", {image.objects[i].centroid_px[0], image.objects[i].centroid_px[1]}}});
      }
    }
  }
  std::vector<int> classes = set.labels;
  std::sort(classes.begin(), classes.end());
  classes.erase(std::unique(classes.begin(), classes.end()), classes.end());
  if (classes.size() < 2)
    throw Error(ErrorCode::kInvalidInput, where + ": the segmented objects hold " + std::to_string(classes.size()) +
                                              " class(es); training needs two (" + std::to_string(set.samples.size()) + " objects)");
  SvmParameters base;
  base.kernel = options.kernel;
  base.probability = options.probability;
  const GridSearchResult grid = grid_search(set, base, options.grid);
  SvmClassifier model = SvmClassifier::train(set, grid.best);
  json::Json counts = json::Json::object(), listed_counts = json::Json::object();
  for (const auto& [name, n] : per_class) counts[name] = n;
  for (const auto& [name, n] : listed_per_class) listed_counts[name] = n;
  model.set_training_report({{"pipeline", pipeline.name()},
                             {"images", images.size()},
                             {"objects", set.samples.size()},
                             {"objects_per_class", counts},
                             {"listed_per_class", listed_counts},
                             {"listed_objects", listed},
                             {"listed_objects_segmented", matched_objects},
                             {"not_segmented", missed},
                             {"unlabelled_components_left_out", left_out},
                             {"unlabelled_class", options.unlabelled_class},
                             {"folds", options.grid.folds},
                             {"grid_search", grid.to_json()}});
  return model;
}

}  // namespace mrnav::classify
