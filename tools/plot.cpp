#include "tools/plot.hpp"

#include <plplot/plplot.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/staged_output.hpp"

namespace mrnav::tools {
namespace {

// The cmap0 entry a rectangle with a colour of its own is drawn in (after PlotColour's).
constexpr PLINT kOwnColour = 9;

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

// The legend in its own column right of the axes, drawn here rather than by pllegend (PLplot
// 5.15's put the symbols of an entry one row below their text, and the box covered the data).
void draw_legend(const std::vector<const PlotSeries*>& entries, double left) {
  plvpor(left, 0.99, 0.1, 0.9);
  plwind(0.0, 1.0, 0.0, 1.0);
  plschr(0.0, 0.8);
  const double row = 0.07;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const PlotSeries& s = *entries[i];
    const double y = 0.97 - row * static_cast<double>(i);
    plcol0(static_cast<PLINT>(s.colour));
    if (s.markers) {
      PLFLT x[2] = {0.06, 0.16}, yy[2] = {y, y};
      plssym(0.0, s.width);
      plpoin(2, x, yy, 17);
    } else {
      PLFLT x[2] = {0.02, 0.2}, yy[2] = {y, y};
      plwidth(s.width);
      pllsty(s.dashed ? 2 : 1);
      plline(2, x, yy);
      pllsty(1);
      plwidth(1.0);
    }
    plcol0(1);
    plptex(0.25, y, 1.0, 0.0, 0.0, s.label.c_str());
  }
  plschr(0.0, 1.0);
}

// PLplot's tick placement does not end on a range at the limit of a double's precision (a
// sweep's lap panel whose runs all lapped alike spanned 1e-15 s): such a range, or an empty or
// non-finite one, is widened to one PLplot can label.
std::pair<double, double> drawable_range(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0, 1.0};
  if (lo > hi) std::swap(lo, hi);
  const double scale = std::max({1.0, std::fabs(lo), std::fabs(hi)});
  if (hi - lo > 1e-9 * scale) return {lo, hi};
  const double pad = std::max(0.5, 0.1 * std::fabs(lo));
  return {lo - pad, hi + pad};
}

void draw_panel(const PlotPanel& p) {
  const auto [x_min, x_max] = drawable_range(p.x_min, p.x_max);
  const auto [y_min, y_max] = drawable_range(p.y_min, p.y_max);
  std::vector<const PlotSeries*> legend;
  for (const PlotSeries& s : p.series)
    if (!s.label.empty() && !s.x.empty()) legend.push_back(&s);
  // The axes leave the right quarter to the legend when there is one, and room below for the
  // tick labels and the axis label (at 0.12 the label ran into the panel below).
  constexpr double kBottom = 0.17;
  const double right = legend.empty() ? 0.93 : 0.7;
  pladv(0);
  plcol0(1);
  plwidth(1.0);
  if (p.equal_aspect) {
    plvpas(0.12, right, kBottom, 0.9, (y_max - y_min) / (x_max - x_min));
  } else {
    plvpor(0.12, right, kBottom, 0.9);
  }
  plwind(x_min, x_max, y_min, y_max);
  // As plenv's axis style 2: box, ticks, labels, a grid.
  plbox(p.grid ? "bcnstg" : "bcnst", p.x_tick, 0, p.grid ? "bcnstvg" : "bcnstv", p.y_tick, 0);
  pllab(p.x_label.c_str(), p.y_label.c_str(), p.title.c_str());
  for (const PlotRect& r : p.rects) {
    PLFLT x[5] = {r.x0, r.x1, r.x1, r.x0, r.x0}, y[5] = {r.y0, r.y0, r.y1, r.y1, r.y0};
    if (r.rgb >= 0) {
      plscol0(kOwnColour, (r.rgb >> 16) & 255, (r.rgb >> 8) & 255, r.rgb & 255);
      plcol0(kOwnColour);
    } else {
      plcol0(static_cast<PLINT>(r.colour));
    }
    if (r.filled) plfill(4, x, y);
    else plline(5, x, y);
  }
  for (const PlotSeries& s : p.series) {
    if (s.x.empty()) continue;
    std::vector<PLFLT> x(s.x.begin(), s.x.end()), y(s.y.begin(), s.y.end());
    plcol0(static_cast<PLINT>(s.colour));
    plwidth(s.width);
    pllsty(s.dashed ? 2 : 1);
    if (s.markers) {
      plssym(0.0, s.width);  // markers: width is the symbol scale
      plpoin(static_cast<PLINT>(x.size()), x.data(), y.data(), 17);  // a filled dot
    } else {
      plline(static_cast<PLINT>(x.size()), x.data(), y.data());
    }
    pllsty(1);
  }
  plwidth(1.0);
  for (const PlotLabel& l : p.labels) {
    plcol0(static_cast<PLINT>(l.colour));
    plptex(l.x, l.y, 1.0, 0.0, 0.5, l.text.c_str());
  }
  plcol0(1);
  if (!legend.empty()) draw_legend(legend, right + 0.03);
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
