#pragma once
// Report files of `mrnav train`: the training report as JSON and the
// grid-search map (cross-validated accuracy over log2 C x log2 gamma) as a PNG.

#include <filesystem>

#include "core/json.hpp"

namespace mrnav::tools {

// Writes DIR/training_report.json and DIR/grid_map.png (staged, renamed into place).
void write_training_report(const json::Json& report, const std::filesystem::path& folder);

}  // namespace mrnav::tools
