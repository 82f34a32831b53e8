#pragma once
// The SVM models mrnav ships for its presets, and the check that a model
// given with --model belongs to the pipeline it is used with.

#include <filesystem>
#include <optional>
#include <string_view>

#include "classify/pipeline.hpp"
#include "classify/svm_classifier.hpp"

namespace mrnav::tools {

// The built-in model of a preset (capsule-mri: mri/default_capsule_model.json, cnt-sem:
// classify/default_cnt_sem_model.json, oocyte-om: classify/default_oocyte_om_model.json), or none.
std::optional<classify::SvmClassifier> builtin_model(std::string_view pipeline_name);

// `path` when given (refused with kInvalidInput, naming both, when its training report names
// another pipeline or its features differ), else the pipeline's built-in model, else none.
std::optional<classify::SvmClassifier> model_for(const classify::Pipeline& pipeline, const std::filesystem::path& path);

}  // namespace mrnav::tools
