#include "tools/sweep_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "runs/sweep_statistics.hpp"
#include "tools/html_text.hpp"
#include "tools/plot.hpp"
#include "tools/record_table.hpp"

namespace mrnav::tools {
namespace {

double number_at(const json::Json& j, const json::Json::json_pointer& p) {
  return j.contains(p) && j.at(p).is_number() ? j.at(p).get<double>() : SweepRow::kNone;
}

std::string number_text(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// A CSV field: quoted (tools/record_table.hpp) when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& text) {
  return text.find_first_of(",\"\n\r") == std::string::npos ? text : csv_quoted(text);
}

// A swept value as a table cell: strings as they are, everything else as JSON.
std::string value_text(const json::Json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

bool all_numbers(const std::vector<json::Json>& values) {
  return std::all_of(values.begin(), values.end(), [](const json::Json& v) { return v.is_number(); });
}

// A key's axis: its distinct values in the order of first appearance, which of them each run
// holds (found once per run: a drawn key has as many values as runs), and where a value is drawn:
// at itself when every value is a number, else at its index, with a legend in the label.
struct KeyAxis {
  std::vector<json::Json> values;
  std::vector<std::size_t> value_of_run;
  bool numeric = true;
  std::string label;
  double at(std::size_t value) const { return numeric ? values[value].get<double>() : static_cast<double>(value); }
};

// "/scanner/snr (0: 20, 1: 40)": a key whose values are drawn at 0, 1, ...
std::string indexed_label(const std::string& key, const std::vector<json::Json>& values) {
  std::string label = key + " (";
  for (std::size_t i = 0; i < values.size() && i < 6; ++i) label += (i ? ", " : "") + std::to_string(i) + ": " + value_text(values[i]);
  return label + (values.size() > 6 ? ", ...)" : ")");
}

KeyAxis key_axis(const runs::SweepPlan& plan, std::size_t key) {
  KeyAxis a;
  std::map<json::Json, std::size_t> index;
  for (const runs::SweepRun& r : plan.runs) {
    const auto [it, added] = index.emplace(r.parameters[key].second, a.values.size());
    if (added) a.values.push_back(it->first);
    a.value_of_run.push_back(it->second);
  }
  a.numeric = all_numbers(a.values);
  a.label = a.numeric ? plan.keys[key] : indexed_label(plan.keys[key], a.values);
  return a;
}

// Room around [lo, hi] so markers at the ends stay inside the box.
std::pair<double, double> padded(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0, 1.0};
  const double pad = hi > lo ? 0.08 * (hi - lo) : std::max(0.5, 0.1 * std::fabs(lo));
  return {lo - pad, hi + pad};
}

// One metric against one key: the mean over the runs at each value with an error bar of one
// standard deviation (of the runs; for the completion rate, the proportion's standard error), or,
// for a key with many values (drawn), every run as a dot.
PlotPanel metric_panel(const runs::SweepPlan& plan, const std::vector<SweepRow>& rows, std::size_t key, const SweepMetric& m) {
  const KeyAxis axis = key_axis(plan, key);
  PlotPanel p;
  p.title = std::string(m.label) + " against " + plan.keys[key];
  p.x_label = axis.label;
  p.y_label = m.label;
  double y_lo = INFINITY, y_hi = -INFINITY, x_lo = INFINITY, x_hi = -INFINITY;
  const bool completion = std::string(m.name) == "completed";
  if (axis.values.size() > 12) {
    PlotSeries dots{"runs", {}, {}, PlotColour::kBlue, true, false, 1.2};
    for (const runs::SweepRun& r : plan.runs) {
      const double y = m.value(rows[r.index]);
      if (std::isnan(y)) continue;
      dots.x.push_back(axis.at(axis.value_of_run[r.index]));
      dots.y.push_back(y);
      y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
      x_lo = std::min(x_lo, dots.x.back()), x_hi = std::max(x_hi, dots.x.back());
    }
    p.series.push_back(dots);
  } else {
    PlotSeries means{completion ? "rate (bar: its s.e.)" : "mean (bar: sd)", {}, {}, PlotColour::kBlue, true, false, 2.0};
    std::vector<std::vector<double>> at_value(axis.values.size());
    for (const runs::SweepRun& r : plan.runs) at_value[axis.value_of_run[r.index]].push_back(m.value(rows[r.index]));
    for (std::size_t v = 0; v < axis.values.size(); ++v) {
      const runs::Summary s = runs::summarize(at_value[v]);
      if (s.n == 0) continue;
      const double x = axis.at(v);
      double bar = std::isnan(s.sd) ? 0.0 : s.sd;
      if (completion) bar = std::sqrt(s.mean * (1.0 - s.mean) / static_cast<double>(s.n));
      means.x.push_back(x);
      means.y.push_back(s.mean);
      p.series.push_back({"", {x, x}, {s.mean - bar, s.mean + bar}, PlotColour::kBlack, false, false, 1.5});
      y_lo = std::min(y_lo, s.mean - bar), y_hi = std::max(y_hi, s.mean + bar);
      x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
    }
    p.series.push_back(means);
  }
  if (completion) y_lo = std::min(y_lo, 0.0), y_hi = std::max(y_hi, 1.0);
  std::tie(p.x_min, p.x_max) = padded(x_lo, x_hi);
  std::tie(p.y_min, p.y_max) = padded(y_lo, y_hi);
  if (!axis.numeric) p.x_tick = 1.0;  // one tick per value's index
  return p;
}

// A colour ramp from dark blue through green to yellow (close to viridis), t in [0, 1].
int ramp_rgb(double t) {
  static const int anchors[5][3] = {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(std::isnan(t) ? 0.0 : t, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  int rgb = 0;
  for (int c = 0; c < 3; ++c) rgb = rgb * 256 + static_cast<int>(std::lround(anchors[i][c] + f * (anchors[i + 1][c] - anchors[i][c])));
  return rgb;
}

// The two grid keys' plane, each cell the metric's mean over its runs, written in the cell too.
PlotPanel heat_map(const runs::SweepPlan& plan, const std::vector<SweepRow>& rows, const SweepMetric& m) {
  const KeyAxis ax = key_axis(plan, 0), ay = key_axis(plan, 1);
  PlotPanel p;
  p.title = std::string(m.label) + ": mean per grid point";
  p.x_label = indexed_label(plan.keys[0], ax.values);
  p.y_label = indexed_label(plan.keys[1], ay.values);
  p.x_min = -0.5, p.x_max = static_cast<double>(ax.values.size()) - 0.5;
  p.y_min = -0.5, p.y_max = static_cast<double>(ay.values.size()) - 0.5;
  p.x_tick = p.y_tick = 1.0;
  p.grid = false;
  std::vector<std::vector<std::vector<double>>> runs_at(ax.values.size(), std::vector<std::vector<double>>(ay.values.size()));
  for (const runs::SweepRun& r : plan.runs) runs_at[ax.value_of_run[r.index]][ay.value_of_run[r.index]].push_back(m.value(rows[r.index]));
  std::vector<std::vector<double>> cell(ax.values.size(), std::vector<double>(ay.values.size(), SweepRow::kNone));
  double lo = INFINITY, hi = -INFINITY;
  for (std::size_t i = 0; i < ax.values.size(); ++i)
    for (std::size_t j = 0; j < ay.values.size(); ++j) {
      cell[i][j] = runs::summarize(runs_at[i][j]).mean;
      if (!std::isnan(cell[i][j])) lo = std::min(lo, cell[i][j]), hi = std::max(hi, cell[i][j]);
    }
  for (std::size_t i = 0; i < ax.values.size(); ++i)
    for (std::size_t j = 0; j < ay.values.size(); ++j) {
      const double x = static_cast<double>(i), y = static_cast<double>(j), v = cell[i][j];
      const double t = hi > lo ? (v - lo) / (hi - lo) : 0.5;
      PlotRect r{x - 0.5, x + 0.5, y - 0.5, y + 0.5, PlotColour::kLightGrey, true, -1};
      if (!std::isnan(v)) r.rgb = ramp_rgb(t);
      p.rects.push_back(r);
      char text[32];
      std::snprintf(text, sizeof text, "%.3g", v);
      // White on the dark half of the ramp.
      p.labels.push_back({x, y, std::isnan(v) ? "-" : text, !std::isnan(v) && t < 0.55 ? PlotColour::kWhite : PlotColour::kBlack});
    }
  return p;
}

}  // namespace

std::string sweep_run_name(std::size_t index) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%05zu", index);
  return buf;
}

SweepRow sweep_row(const json::Json& run) {
  using P = json::Json::json_pointer;
  SweepRow row;
  if (run.contains("error")) {
    row.error = run.at("error").is_string() ? run.at("error").get<std::string>() : run.at("error").dump();
    return row;
  }
  row.completed = run.contains(P("/outcome/completed")) && run.at(P("/outcome/completed")).get<bool>();
  row.waypoints_reached = static_cast<int>(number_at(run, P("/outcome/waypoints_reached")));
  row.waypoints = static_cast<int>(number_at(run, P("/outcome/waypoints")));
  row.collisions = static_cast<int>(number_at(run, P("/outcome/collisions")));
  if (row.completed) row.lap_s = number_at(run, P("/outcome/lap_time_s"));
  row.simulated_s = number_at(run, P("/outcome/simulated_s"));
  row.path_error_rms_mm = number_at(run, P("/metrics/path_error_mm/rms"));
  row.localization_error_mean_mm = number_at(run, P("/metrics/localization_error_mm/mean"));
  row.localization_error_max_mm = number_at(run, P("/metrics/localization_error_mm/max"));
  row.detection_rate = number_at(run, P("/metrics/detection_rate"));
  return row;
}

const std::vector<SweepMetric>& sweep_metrics() {
  static const std::vector<SweepMetric> metrics = {
      {"completed", "completion rate", [](const SweepRow& r) { return r.completed ? 1.0 : 0.0; }},
      {"lap_s", "lap (s)", [](const SweepRow& r) { return r.lap_s; }},
      {"path_error_rms_mm", "path error RMS (mm)", [](const SweepRow& r) { return r.path_error_rms_mm; }},
      {"localization_error_mean_mm", "localisation error mean (mm)", [](const SweepRow& r) { return r.localization_error_mean_mm; }},
      {"localization_error_max_mm", "localisation error max (mm)", [](const SweepRow& r) { return r.localization_error_max_mm; }},
      {"detection_rate", "detection rate", [](const SweepRow& r) { return r.detection_rate; }},
      {"collisions", "collisions", [](const SweepRow& r) { return r.error.empty() ? double(r.collisions) : SweepRow::kNone; }},
  };
  return metrics;
}

std::string sweep_csv(const runs::SweepPlan& plan, const std::vector<SweepRow>& rows) {
  std::ostringstream out;
  out << "run,point,repeat,seed";
  for (const std::string& k : plan.keys) out << "," << csv_field(k);
  out << ",completed,waypoints_reached,waypoints,lap_s,path_error_rms_mm,localization_error_mean_mm,localization_error_max_mm,"
         "detection_rate,collisions,simulated_s,error\n";
  for (const runs::SweepRun& r : plan.runs) {
    const SweepRow& row = rows[r.index];
    out << r.index << "," << r.point << "," << r.repeat << "," << r.seed;
    for (const auto& [key, value] : r.parameters) out << "," << csv_field(value_text(value));
    const bool ran = row.error.empty();
    out << "," << (row.completed ? "true" : "false") << "," << (ran ? std::to_string(row.waypoints_reached) : "") << ","
        << (ran ? std::to_string(row.waypoints) : "") << "," << number_text(row.lap_s) << "," << number_text(row.path_error_rms_mm)
        << "," << number_text(row.localization_error_mean_mm) << "," << number_text(row.localization_error_max_mm) << ","
        << number_text(row.detection_rate) << "," << (ran ? std::to_string(row.collisions) : "") << ","
        << number_text(row.simulated_s) << "," << csv_field(row.error) << "\n";
  }
  return out.str();
}

json::Json sweep_json(const runs::SweepPlan& plan, const std::vector<SweepRow>& rows) {
  json::Json points = json::Json::array();
  for (std::size_t p = 0; p < plan.points; ++p) {
    json::Json parameters = json::Json::object(), seeds = json::Json::array(), run_ids = json::Json::array();
    std::vector<const SweepRow*> at;
    std::size_t failed = 0;
    for (const auto& [key, value] : plan.runs[p * plan.repeats].parameters) parameters[key] = value;
    for (std::size_t k = p * plan.repeats; k < (p + 1) * plan.repeats; ++k) {  // point p's runs (runs/sweep_plan.hpp)
      const runs::SweepRun& r = plan.runs[k];
      seeds.push_back(r.seed);
      run_ids.push_back(r.index);
      at.push_back(&rows[r.index]);
      failed += rows[r.index].error.empty() ? 0 : 1;
    }
    json::Json point = {{"point", p}, {"parameters", parameters}, {"runs", run_ids}, {"seeds", seeds}, {"failed", failed}};
    for (const SweepMetric& m : sweep_metrics()) {
      std::vector<double> values;
      for (const SweepRow* row : at) values.push_back(m.value(*row));
      const runs::Summary s = runs::summarize(values);
      if (std::string(m.name) == "completed")
        point["completion_rate"] = s.mean;
      else
        point[m.name] = runs::summary_json(s);
    }
    points.push_back(point);
  }
  std::size_t failed = 0, completed = 0;
  for (const SweepRow& r : rows) failed += r.error.empty() ? 0 : 1, completed += r.completed ? 1 : 0;
  return {{"scenario", plan.scenario}, {"keys", plan.keys}, {"repeats", plan.repeats}, {"runs", plan.runs.size()},
          {"completed", completed}, {"failed", failed}, {"points", points}};
}

void write_sweep_png(const runs::SweepPlan& plan, const std::vector<SweepRow>& rows, const std::filesystem::path& file) {
  const std::vector<SweepMetric>& all = sweep_metrics();
  const std::vector<const SweepMetric*> shown = {&all[0], &all[1], &all[3]};  // completion, lap, localisation error
  Plot plot;
  if (plan.grid_keys == 2 && plan.keys.size() == 2)
    for (const SweepMetric* m : {&all[0], &all[1]}) plot.panels.push_back(heat_map(plan, rows, *m));
  for (std::size_t k = 0; k < plan.keys.size(); ++k)
    for (const SweepMetric* m : shown) plot.panels.push_back(metric_panel(plan, rows, k, *m));
  if (plot.panels.empty()) {  // a sweep of repeats only: the metrics over the runs
    PlotPanel p;
    p.title = "localisation error mean over the repeats";
    p.x_label = "run";
    p.y_label = all[3].label;
    PlotSeries dots{"runs", {}, {}, PlotColour::kBlue, true, false, 1.0};
    for (const runs::SweepRun& r : plan.runs)
      if (!std::isnan(all[3].value(rows[r.index]))) dots.x.push_back(double(r.index)), dots.y.push_back(all[3].value(rows[r.index]));
    double lo = INFINITY, hi = -INFINITY;
    for (double y : dots.y) lo = std::min(lo, y), hi = std::max(hi, y);
    std::tie(p.x_min, p.x_max) = padded(0.0, double(plan.runs.size() - 1));
    std::tie(p.y_min, p.y_max) = padded(lo, hi);
    p.series.push_back(dots);
    plot.panels.push_back(p);
  }
  plot.width_px = 900;
  plot.height_px = 380 * static_cast<int>(plot.panels.size());
  write_plot_png(plot, file);
}

std::string sweep_report_html(const runs::SweepPlan& plan, const json::Json& summary) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>mrnav sweep: " << html_escape(plan.scenario)
    << "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:auto}td,th{padding:2px 8px;text-align:left}"
       "table{border-collapse:collapse}tr:nth-child(even){background:#f3f3f3}img{max-width:100%}</style></head><body>\n";
  h << "<h1>Sweep of " << html_escape(plan.scenario) << "</h1>\n<p>" << plan.runs.size() << " runs: " << plan.points
    << " points x " << plan.repeats << " repeats (noise seeds); " << summary.at("completed").get<std::size_t>() << " completed, "
    << summary.at("failed").get<std::size_t>() << " failed. Files: <a href=\"sweep.csv\">sweep.csv</a> (one row per run), "
    << "<a href=\"sweep.json\">sweep.json</a> (per point), <a href=\"plan.json\">plan.json</a>.</p>\n";
  h << "<h2>Points</h2>\n<table>\n<tr><th>point</th>";
  for (const std::string& k : plan.keys) h << "<th>" << html_escape(k) << "</th>";
  h << "<th>completed</th><th>lap (s), mean &plusmn; sd</th><th>localisation error mean (mm)</th><th>path error RMS (mm)</th>"
       "<th>runs</th></tr>\n";
  const auto mean_sd = [](const json::Json& s) {
    if (s.at("mean").is_null()) return std::string("-");
    char buf[64];
    if (s.at("sd").is_null())
      std::snprintf(buf, sizeof buf, "%.2f", s.at("mean").get<double>());
    else
      std::snprintf(buf, sizeof buf, "%.2f &plusmn; %.2f", s.at("mean").get<double>(), s.at("sd").get<double>());
    return std::string(buf);
  };
  for (const json::Json& p : summary.at("points")) {
    h << "<tr><td>" << p.at("point").get<std::size_t>() << "</td>";
    for (const std::string& k : plan.keys) h << "<td>" << html_escape(value_text(p.at("parameters").at(k))) << "</td>";
    char rate[32];
    std::snprintf(rate, sizeof rate, "%.0f %%", 100.0 * p.at("completion_rate").get<double>());
    h << "<td>" << rate << "</td><td>" << mean_sd(p.at("lap_s")) << "</td><td>" << mean_sd(p.at("localization_error_mean_mm"))
      << "</td><td>" << mean_sd(p.at("path_error_rms_mm")) << "</td><td>";
    for (const json::Json& id : p.at("runs")) {
      const std::string name = sweep_run_name(id.get<std::size_t>());
      h << "<a href=\"runs/" << name << "/run.json\">" << name << "</a> ";
    }
    h << "</td></tr>\n";
  }
  h << "</table>\n<h2>Metrics against the swept keys</h2>\n<img src=\"sweep.png\" alt=\"each metric against each swept key\">\n";
  h << "</body></html>\n";
  return h.str();
}

}  // namespace mrnav::tools
