#include "tools/plot.hpp"

#include <plplot/plplot.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/staged_output.hpp"

namespace mrnav::tools {
namespace {

// cmap0 entries by PlotColour (0 is the white background).
void set_palette() {
  plscol0(0, 255, 255, 255);
  plscol0(1, 0, 0, 0);
  plscol0(2, 31, 119, 180);
  plscol0(3, 214, 39, 40);
  plscol0(4, 44, 160, 44);
  plscol0(5, 127, 127, 127);
  plscol0(6, 255, 127, 14);
  plscol0(7, 148, 103, 189);
  plscol0(8, 215, 215, 215);
}

void draw_panel(const PlotPanel& p) {
  plcol0(1);
  plwidth(1.0);
  plenv(p.x_min, p.x_max, p.y_min, p.y_max, p.equal_aspect ? 1 : 0, 2);  // 2: axes with a grid
  pllab(p.x_label.c_str(), p.y_label.c_str(), p.title.c_str());
  for (const PlotRect& r : p.rects) {
    PLFLT x[5] = {r.x0, r.x1, r.x1, r.x0, r.x0}, y[5] = {r.y0, r.y0, r.y1, r.y1, r.y0};
    plcol0(static_cast<PLINT>(r.colour));
    if (r.filled) plfill(4, x, y);
    else plline(5, x, y);
  }
  std::vector<PLINT> opts, colours, line_styles, symbol_colours, symbol_numbers;
  std::vector<PLFLT> widths, symbol_scales;
  std::vector<std::string> texts;
  for (const PlotSeries& s : p.series) {
    if (s.x.empty()) continue;
    std::vector<PLFLT> x(s.x.begin(), s.x.end()), y(s.y.begin(), s.y.end());
    plcol0(static_cast<PLINT>(s.colour));
    plwidth(s.width);
    pllsty(s.dashed ? 2 : 1);
    if (s.markers) {
      plssym(0.0, s.width);  // markers: width is the symbol scale
      plpoin(static_cast<PLINT>(x.size()), x.data(), y.data(), 17);  // a filled dot
    }
    else plline(static_cast<PLINT>(x.size()), x.data(), y.data());
    pllsty(1);
    if (s.label.empty()) continue;
    opts.push_back(s.markers ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE);
    colours.push_back(static_cast<PLINT>(s.colour));
    line_styles.push_back(s.dashed ? 2 : 1);
    widths.push_back(s.width);
    symbol_colours.push_back(static_cast<PLINT>(s.colour));
    symbol_scales.push_back(2.0 * s.width);
    symbol_numbers.push_back(3);
    texts.push_back(s.label);
  }
  if (texts.empty()) return;
  std::vector<const char*> text_ptrs, symbols(texts.size(), "#(210)");
  for (const std::string& t : texts) text_ptrs.push_back(t.c_str());
  std::vector<PLINT> text_colours(texts.size(), 1), zeros(texts.size(), 0);
  std::vector<PLFLT> zeros_f(texts.size(), 0.0);
  PLFLT legend_w = 0, legend_h = 0;
  plwidth(1.0);
  pllegend(&legend_w, &legend_h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, PL_POSITION_TOP | PL_POSITION_RIGHT |
           PL_POSITION_INSIDE, 0.01, 0.01, 0.08, 0, 1, 1, 0, 0, static_cast<PLINT>(texts.size()), opts.data(), 0.8, 0.8,
           1.8, 0.0, text_colours.data(), text_ptrs.data(), zeros.data(), zeros.data(), zeros_f.data(), zeros_f.data(),
           colours.data(), line_styles.data(), widths.data(), symbol_colours.data(), symbol_scales.data(),
           symbol_numbers.data(), symbols.data());
}

}  // namespace

void write_plot_png(const Plot& plot, const std::filesystem::path& file) {
  if (plot.panels.empty()) throw Error(ErrorCode::kInvalidInput, file.string() + ": a plot needs a panel");
  StagedPath staged(file, StagedPath::Kind::kFile);
  const std::string staging = staged.staging().string();
  const std::string geometry = std::to_string(plot.width_px) + "x" + std::to_string(plot.height_px);
  PLINT stream = 0;
  plmkstrm(&stream);  // a fresh stream per plot: PLplot keeps its state per stream
  plsdev("pngcairo");
  plsfnam(staging.c_str());
  plsetopt("geometry", geometry.c_str());
  set_palette();
  plstar(1, static_cast<PLINT>(plot.panels.size()));
  plfontld(1);
  for (const PlotPanel& p : plot.panels) draw_panel(p);
  plend1();
  if (!std::filesystem::exists(staging) || std::filesystem::file_size(staging) == 0)
    throw Error(ErrorCode::kUnavailable, file.string() + ": PLplot wrote no PNG (is plplot-driver-cairo installed?)");
  staged.commit();
}

}  // namespace mrnav::tools
