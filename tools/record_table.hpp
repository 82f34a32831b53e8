#pragma once
// A list of JSON records (objects.json) as one CSV table, as CellProfiler and
// spreadsheet users expect: one row per record, one column per scalar, nested
// arrays and objects flattened into columns ("centroid_px_0", "fit.residual").

#include <string>
#include <vector>

#include "core/json.hpp"

namespace mrnav::tools {

// Columns in the order they first appear over the records; a record without a
// column leaves its cell empty. Strings are quoted (RFC 4180).
std::string records_csv(const std::vector<json::Json>& records);

// `text` as one quoted CSV field (RFC 4180: quotes doubled).
std::string csv_quoted(const std::string& text);

}  // namespace mrnav::tools
