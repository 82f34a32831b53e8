#include "tools/builtin_models.hpp"

#include "classify/preset_cnt_sem.hpp"
#include "classify/preset_oocyte_om.hpp"
#include "core/error.hpp"
#include "mri/capsule_localizer.hpp"

namespace mrnav::tools {

std::optional<classify::SvmClassifier> builtin_model(std::string_view pipeline_name) {
  struct Builtin {
    std::string_view pipeline;
    std::string_view (*text)();
  };
  static constexpr Builtin kModels[] = {{"capsule-mri", mri::default_capsule_model_text},
                                        {"cnt-sem", classify::default_cnt_sem_model_text},
                                        {"oocyte-om", classify::default_oocyte_om_model_text}};
  for (const Builtin& b : kModels) {
    if (b.pipeline != pipeline_name) continue;
    const std::string where = "built-in " + std::string(b.pipeline) + " model";
    return classify::SvmClassifier::from_json(json::parse_text(b.text(), where), where);
  }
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
