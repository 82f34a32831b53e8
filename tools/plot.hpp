#pragma once
// PNG plots of a run drawn with PLplot (pngcairo): panels stacked vertically,
// each with its axes, labels, lines or markers, filled rectangles (walls) and a
// legend. A plot is a value; write_plot_png draws it in one PLplot stream.

#include <filesystem>
#include <string>
#include <vector>

namespace mrnav::tools {

enum class PlotColour { kWhite = 0, kBlack = 1, kBlue, kRed, kGreen, kGrey, kOrange, kPurple, kLightGrey };

struct PlotSeries {
  std::string label;  // empty: not in the legend
  std::vector<double> x, y;
  PlotColour colour = PlotColour::kBlue;
  bool markers = false;  // points instead of a line
  bool dashed = false;
  double width = 1.5;  // line width; for markers their scale
};

struct PlotRect {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  PlotColour colour = PlotColour::kLightGrey;
  bool filled = true;
  int rgb = -1;  // >= 0: a fill colour of its own, 0xRRGGBB, instead of `colour` (a heat map's cell)
};
struct PlotLabel {  // text centred at (x, y) in the panel's data coordinates
  double x = 0, y = 0;
  std::string text;
  PlotColour colour = PlotColour::kBlack;
};

struct PlotPanel {
  std::string title, x_label, y_label;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  bool equal_aspect = false;  // the same scale on both axes (a top view in mm)
  std::vector<PlotRect> rects;
  std::vector<PlotSeries> series;
  std::vector<PlotLabel> labels{};
  double x_tick = 0.0, y_tick = 0.0;  // tick spacing (0: PLplot's choice)
  bool grid = true;
};

struct Plot {
  std::vector<PlotPanel> panels;
  int width_px = 900, height_px = 800;
};

// Written under a temporary name and renamed into place. Throws mrnav::Error when PLplot fails.
void write_plot_png(const Plot& plot, const std::filesystem::path& file);

}  // namespace mrnav::tools
