// Figures that cannot go stale (issue 22): the scenarios table of the README and docs/navigation.md
// is printed by bench/scenarios_table.sh and spliced in by `./run figures` (bench/figures.py). Its
// deterministic columns (outcome, lap, path and localisation error, detection rate, collisions; not
// the realtime factor, which depends on the load) of the model-localiser rows must equal those of
// the golden runs of tests/golden/simulate-*/run.json, which e2e_golden_outputs_test holds to the
// code bit for bit: a change of result that is not followed by ./run figures fails here.

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kSource = MRNAV_SOURCE_DIR;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The rows of the block between "<!-- figures: NAME -->" and "<!-- /figures -->"; empty if none.
std::vector<std::vector<std::string>> table_rows(const std::string& text, const std::string& name) {
  const std::string open = "<!-- figures: " + name + " -->\n";
  const std::size_t begin = text.find(open);
  if (begin == std::string::npos) return {};
  const std::size_t end = text.find("<!-- /figures -->", begin);
  std::istringstream block(text.substr(begin + open.size(), end - begin - open.size()));
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(block, line);) {
    if (line.size() < 2 || line.front() != '|' || line.find("---") != std::string::npos) continue;
    std::vector<std::string> cells;
    std::istringstream cols(line.substr(1));
    for (std::string cell; std::getline(cols, cell, '|');) {
      const std::size_t a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    rows.push_back(cells);
  }
  return rows;
}

std::string format(const char* pattern, double a, double b = 0.0) {
  char s[64];
  std::snprintf(s, sizeof s, pattern, a, b);
  return s;
}

// The deterministic cells bench/scenarios_table.sh prints for a run.json (the same formats).
std::vector<std::string> expected_cells(const json& run) {
  const json& o = run.at("outcome");
  const json& m = run.at("metrics");
  std::string outcome = std::to_string(o.at("waypoints_reached").get<int>()) + "/" + std::to_string(o.at("waypoints").get<int>());
  if (!o.at("completed").get<bool>()) outcome += " (not completed)";
  return {outcome,
          format("%.1f s", o.at("lap_time_s").get<double>()),
          format("%.1f mm", m.at("path_error_mm").at("rms").get<double>()),
          format("%.1f / %.1f mm", m.at("localization_error_mm").at("mean").get<double>(),
                 m.at("localization_error_mm").at("max").get<double>()),
          format("%.0f %%", 100.0 * m.at("detection_rate").get<double>()),
          std::to_string(o.at("collisions").get<int>())};
}

TEST(DocumentedFigures, ScenariosTableMatchesTheGoldenRuns) {
  for (const char* doc : {"README.md", "docs/navigation.md"}) {
    const auto rows = table_rows(read_text(kSource / doc), "scenarios_table");
    ASSERT_GE(rows.size(), 6u) << doc << ": no scenarios_table block (header and five model rows)";
    std::size_t checked = 0;
    for (const auto& cells : rows) {
      if (cells.size() < 9 || cells[1] != "model") continue;
      const fs::path golden = kSource / "tests" / "golden" / ("simulate-" + cells[0]) / "run.json";
      ASSERT_TRUE(fs::exists(golden)) << doc << ": " << cells[0] << " has no golden run";
      const json run = json::parse(read_text(golden));
      const std::vector<std::string> want = expected_cells(run);
      const std::vector<std::string> have(cells.begin() + 2, cells.begin() + 8);
      EXPECT_EQ(have, want) << doc << ", " << cells[0] << ": the documented figures no longer match the code; run ./run figures";
      ++checked;
    }
    EXPECT_EQ(checked, 5u) << doc << ": one model row per example scenario";
  }
}

}  // namespace
