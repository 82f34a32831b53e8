#include "tools/builtin_models.hpp"

#include "classify/preset_cnt_sem.hpp"
#include "core/error.hpp"
#include "mri/capsule_localizer.hpp"

namespace mrnav::tools {

std::string_view default_oocyte_om_model_text();  // generated from classify/default_oocyte_om_model.json

std::optional<classify::SvmClassifier> builtin_model(std::string_view pipeline_name) {
  if (pipeline_name == "capsule-mri")
    return classify::SvmClassifier::from_json(json::parse_text(mri::default_capsule_model_text(), "built-in model"), "built-in capsule-mri model");
  if (pipeline_name == "cnt-sem")
    return classify::SvmClassifier::from_json(json::parse_text(classify::default_cnt_sem_model_text(), "built-in model"), "built-in cnt-sem model");
  if (pipeline_name == "oocyte-om")
    return classify::SvmClassifier::from_json(json::parse_text(default_oocyte_om_model_text(), "built-in model"), "built-in oocyte-om model");
  return std::nullopt;
}

std::optional<classify::SvmClassifier> model_for(const classify::Pipeline& pipeline, const std::filesystem::path& path) {
  if (path.empty()) return builtin_model(pipeline.name());
  classify::SvmClassifier model = classify::SvmClassifier::load(path);
  const json::Json& report = model.training_report();
  if (report.is_object() && report.contains("pipeline") && report["pipeline"].is_string() &&
      report["pipeline"].get<std::string>() != pipeline.name()) {
    throw Error(ErrorCode::kInvalidInput, path.string() + ": a model for pipeline \"" + report["pipeline"].get<std::string>() +
                                              "\", not \"" + pipeline.name() + "\"");
  }
  model.require_features(pipeline.feature_names(), path.string());
  return model;
}

}  // namespace mrnav::tools
