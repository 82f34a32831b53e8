#include "tools/plot.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <limits>

#include "tests/testing/test_paths.hpp"

namespace mrnav::tools {
namespace {
namespace fs = std::filesystem;

// PLplot's tick placement never ended on a range at the limit of a double's precision: a sweep
// whose runs all lapped in 3.1739799 s drew its lap panel from mean - sd to mean + sd, sd 4e-16,
// and `mrnav sweep` hung in plbox. Such ranges (and empty or non-finite ones) are widened.
TEST(PlotPng, DegenerateRangesAreWidenedAndTheHeatMapCellsDrawn) {
  const fs::path file = testing::scratch_dir() / "plot.png";
  const auto panel = [](const char* title, double x0, double x1, double y0, double y1) {
    PlotPanel p;
    p.title = title;
    p.x_min = x0, p.x_max = x1, p.y_min = y0, p.y_max = y1;
    return p;
  };
  const double lap = 3.1739799000000053, inf = std::numeric_limits<double>::infinity();
  PlotPanel tiny = panel("lap", 0.0, 1.0, lap - 4e-16, lap + 4e-16);
  tiny.series.push_back({"mean", {0.0, 1.0}, {lap, lap}, PlotColour::kBlue, true});
  PlotPanel empty = panel("nothing", 2.0, 2.0, inf, -inf);
  PlotPanel heat = panel("heat", -0.5, 1.5, -0.5, 0.5);
  heat.rects.push_back({-0.5, 0.5, -0.5, 0.5, PlotColour::kLightGrey, true, 0x440154});
  heat.labels.push_back({0.0, 0.0, "1.5", PlotColour::kWhite});
  heat.x_tick = heat.y_tick = 1.0;
  heat.grid = false;
  write_plot_png({{tiny, empty, heat}, 600, 900}, file);
  EXPECT_GT(fs::file_size(file), 1000u);
}

}  // namespace
}  // namespace mrnav::tools
