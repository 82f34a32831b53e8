#include "tools/navigation_report.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "control/waypoint_follower.hpp"
#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "mri/acquisition_record.hpp"
#include "mri/dicom_writer.hpp"
#include "sim/frame_imager.hpp"
#include "tools/html_text.hpp"
#include "tools/picture_orientation.hpp"
#include "tools/plot.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

constexpr double kMm = 1e3;

struct Stat {
  double sum = 0.0, sum2 = 0.0, max = 0.0;
  std::size_t n = 0;
  void add(double v) { sum += v, sum2 += v * v, max = std::max(max, v), ++n; }
  double mean() const { return n ? sum / static_cast<double>(n) : 0.0; }
  double rms() const { return n ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0; }
};

json::Json stat_json(const Stat& s, double scale) { return {{"mean", s.mean() * scale}, {"max", s.max * scale}, {"count", s.n}}; }

std::vector<Eigen::Vector3d> planned(const Scenario& s) {
  std::vector<Eigen::Vector3d> w = s.navigator.waypoints_m;
  if (s.navigator.loop_back_to_start) w.push_back(s.navigator.expected_start_m[s.navigator.target]);
  return control::planned_path(s.navigator.expected_start_m[s.navigator.target], w);
}

// The detection of a frame nearest to the target's true position, if any.
const Eigen::Vector3d* nearest(const std::vector<Eigen::Vector3d>& detections, const Eigen::Vector3d& truth) {
  const Eigen::Vector3d* best = nullptr;
  for (const Eigen::Vector3d& d : detections)
    if (!best || (d - truth).norm() < (*best - truth).norm()) best = &d;
  return best;
}

const control::CycleRecord& cycle_of(const NavigationResult& r, const FrameRecord& f) { return r.run.cycles.at(f.cycle); }

// The target's true place at a projection's echo (recorded by k-space centre time); null when not recorded.
const Eigen::Vector3d* projection_truth(const NavigationResult& r, const control::ProjectionRecord& p) {
  for (const auto& [t, truth] : r.projection_truth_m)
    if (t == p.k_center_s) return &truth;
  return nullptr;
}

// The two axes of the top view: the controlled plane in 2D, the horizontal plane in 3D.
std::array<int, 2> view_axes(const Scenario& s) {
  std::vector<int> axes;
  for (int a = 0; a < 3; ++a)
    if (s.navigator.controlled_axes[a]) axes.push_back(a);
  if (axes.size() != 2) {
    axes.clear();
    const Eigen::Vector3d up = s.world.up().cwiseAbs();
    int vertical = 0;
    up.maxCoeff(&vertical);
    for (int a = 0; a < 3; ++a)
      if (a != vertical) axes.push_back(a);
  }
  return {axes[0], axes[1]};
}

const char* axis_name(int a) { return a == 0 ? "x" : a == 1 ? "y" : "z"; }

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out) throw Error(ErrorCode::kUnavailable, file.string() + ": write failed");
}

// ---- trajectory.csv --------------------------------------------------------------------------

std::string trajectory_csv(const Scenario& s, const NavigationResult& r) {
  const std::size_t target = s.navigator.target;
  std::map<std::size_t, const FrameRecord*> frame_of_cycle;
  for (const FrameRecord& f : r.frames) frame_of_cycle[f.cycle] = &f;
  std::ostringstream out;
  out << "cycle,time_s,true_x_mm,true_y_mm,true_z_mm,est_x_mm,est_y_mm,est_z_mm,detected,det_x_mm,det_y_mm,det_z_mm,"
         "gx_mT_per_m,gy_mT_per_m,gz_mT_per_m,duty_cycle,waypoint,track_status,events,measurement,fit_residual,"
         "sigma_x_mm,sigma_y_mm,sigma_z_mm\n";
  char buf[512];
  for (const control::CycleRecord& c : r.run.cycles) {
    const auto it = frame_of_cycle.find(c.cycle);
    const FrameRecord* f = it == frame_of_cycle.end() ? nullptr : it->second;
    std::string truth = ",,", est = ",,", det = ",,", status = "none", fit = ",,,";
    bool detected = false;
    if (f) {
      const Eigen::Vector3d t = f->truth_m.at(target) * kMm;
      std::snprintf(buf, sizeof buf, "%.3f,%.3f,%.3f", t.x(), t.y(), t.z());
      truth = buf;
      if (const Eigen::Vector3d* d = nearest(c.detections_m, f->truth_m[target])) {
        std::snprintf(buf, sizeof buf, "%.3f,%.3f,%.3f", d->x() * kMm, d->y() * kMm, d->z() * kMm);
        det = buf;
        detected = true;
        const mri::CapsuleDetection& m = c.capsules.at(static_cast<std::size_t>(d - c.detections_m.data()));
        if (m.fit) {
          const Eigen::Vector3d u = m.fit->uncertainty_m * kMm;
          std::snprintf(buf, sizeof buf, "%.4f,%.3f,%.3f,%.3f", m.fit->residual, u.x(), u.y(), u.z());
          fit = buf;
        }
      }
    }
    if (target < c.tracks.size()) {
      const Eigen::Vector3d e = c.tracks[target].position_m() * kMm;
      std::snprintf(buf, sizeof buf, "%.3f,%.3f,%.3f", e.x(), e.y(), e.z());
      est = buf;
      status = std::string(control::to_string(c.tracks[target].status));
    }
    const std::string events = join(c.events, ";", [](const auto& e) { return e.kind; });
    const Eigen::Vector3d g = c.command_T_per_m * kMm;
    std::snprintf(buf, sizeof buf, "%zu,%.4f,%s,%s,%d,%s,%.4f,%.4f,%.4f,%.4f,%zu,%s,%s,%s,%s\n", c.cycle, f ? f->k_center_s : c.end_s,
                  truth.c_str(), est.c_str(), detected ? 1 : 0, det.c_str(), g.x(), g.y(), g.z(), c.duty_cycle, c.waypoint_index,
                  status.c_str(), events.c_str(), f ? "frame" : "", fit.c_str());
    out << buf;
  }
  return out.str();
}

// ---- plots --------------------------------------------------------------------------------------

// The vertical axis of a 3D run (its world's up), or none for a run in a plane.
std::optional<int> side_axis(const Scenario& s) {
  if (std::count(s.navigator.controlled_axes.begin(), s.navigator.controlled_axes.end(), true) != 3) return std::nullopt;
  int vertical = 0;
  s.world.up().cwiseAbs().maxCoeff(&vertical);
  return vertical;
}

// The run seen along the axis that is neither a nor b: the container, obstacles, the planned path,
// waypoints, the true tracks, detections and the estimate.
PlotPanel view(const Scenario& s, const NavigationResult& r, int a, int b, const std::string& title, double b_sign = 1.0) {
  const sim::World& w = s.world;
  const auto vb = [b_sign](double m) { return b_sign * m * kMm; };  // the vertical plot axis: b, or -b where that is up
  PlotPanel p;
  p.title = s.name + ": " + title;
  p.x_label = std::string(axis_name(a)) + " (mm)";
  p.y_label = (b_sign < 0 ? "-" : "") + std::string(axis_name(b)) + (b_sign < 0 ? " (mm, up)" : " (mm)");
  const double pad = 10.0;
  p.x_min = w.container.min_m[a] * kMm - pad, p.x_max = w.container.max_m[a] * kMm + pad;
  p.y_min = std::min(vb(w.container.min_m[b]), vb(w.container.max_m[b])) - pad;
  p.y_max = std::max(vb(w.container.min_m[b]), vb(w.container.max_m[b])) + pad;
  p.equal_aspect = true;
  p.rects.push_back({w.container.min_m[a] * kMm, w.container.max_m[a] * kMm, vb(w.container.min_m[b]),
                     vb(w.container.max_m[b]), PlotColour::kBlack, false});
  for (const sim::Obstacle& o : w.obstacles)
    p.rects.push_back({o.min_m[a] * kMm, o.max_m[a] * kMm, vb(o.min_m[b]), vb(o.max_m[b]), PlotColour::kLightGrey, true});
  PlotSeries path{"planned path", {}, {}, PlotColour::kGrey, false, true, 1.5};
  for (const Eigen::Vector3d& v : planned(s)) path.x.push_back(v[a] * kMm), path.y.push_back(vb(v[b]));
  PlotSeries waypoints{"waypoints", {}, {}, PlotColour::kOrange, true, false, 2.0};
  for (const Eigen::Vector3d& v : s.navigator.waypoints_m) waypoints.x.push_back(v[a] * kMm), waypoints.y.push_back(vb(v[b]));
  p.series.push_back(path);
  p.series.push_back(waypoints);
  // The acceptance radius (measured on the controlled axes: drawn where this view shows only those).
  if (s.navigator.controlled_axes[static_cast<std::size_t>(a)] && s.navigator.controlled_axes[static_cast<std::size_t>(b)]) {
    const std::vector<Eigen::Vector3d> route = planned(s);
    for (std::size_t i = 1; i < route.size(); ++i) {
      PlotSeries ball{i == 1 ? "acceptance radius" : "", {}, {}, PlotColour::kOrange, false, true, 1.0};
      for (int k = 0; k <= 72; ++k) {
        const double phi = 2.0 * kPi * k / 72.0, r_mm = s.navigator.acceptance_radius_m * kMm;
        ball.x.push_back(route[i][a] * kMm + r_mm * std::cos(phi));
        ball.y.push_back(vb(route[i][b]) + r_mm * std::sin(phi));
      }
      p.series.push_back(std::move(ball));
    }
  }
  const PlotColour truth_colours[] = {PlotColour::kGreen, PlotColour::kPurple};
  for (std::size_t c = 0; c < w.capsules.size(); ++c) {
    PlotSeries truth{c == s.navigator.target ? "true track" : "true track (" + w.capsules[c].name + ")", {}, {},
                     truth_colours[std::min<std::size_t>(c == s.navigator.target ? 0 : 1, 1)], false, false, 2.0};
    for (const auto& [t, pos] : r.history) truth.x.push_back(pos[c][a] * kMm), truth.y.push_back(vb(pos[c][b]));
    p.series.push_back(truth);
  }
  PlotSeries estimate{"estimated (Kalman)", {}, {}, PlotColour::kBlue, true, false, 0.9};
  PlotSeries detections{"detections", {}, {}, PlotColour::kRed, true, false, 1.8};
  for (const control::CycleRecord& c : r.run.cycles) {
    if (s.navigator.target < c.tracks.size()) {
      const Eigen::Vector3d e = c.tracks[s.navigator.target].position_m();
      estimate.x.push_back(e[a] * kMm), estimate.y.push_back(vb(e[b]));
    }
    for (const Eigen::Vector3d& d : c.detections_m) detections.x.push_back(d[a] * kMm), detections.y.push_back(vb(d[b]));
  }
  p.series.push_back(detections);
  p.series.push_back(estimate);
  return p;
}

// Each controlled axis over time: the target's true position, its detections (the one nearest
// the truth in each frame) and the Kalman estimate at the end of each cycle.
Plot axes_over_time(const Scenario& s, const NavigationResult& r) {
  const std::size_t target = s.navigator.target;
  const double t_end = std::max(1.0, r.simulated_s);
  std::vector<PlotPanel> panels;
  for (int a = 0; a < 3; ++a) {
    if (!s.navigator.controlled_axes[a]) continue;
    PlotPanel p{std::string(axis_name(a)) + ": estimate and detections against the truth", "time (s)",
                std::string(axis_name(a)) + " (mm)", 0.0, t_end, s.world.container.min_m[a] * kMm, s.world.container.max_m[a] * kMm,
                false, {}, {}};
    PlotSeries truth{"truth", {}, {}, PlotColour::kGreen, false, false, 2.0};
    for (const auto& [t, pos] : r.history) truth.x.push_back(t), truth.y.push_back(pos.at(target)[a] * kMm);
    PlotSeries detections{"detection", {}, {}, PlotColour::kRed, true, false, 1.6};
    for (const FrameRecord& f : r.frames)
      if (const Eigen::Vector3d* d = nearest(cycle_of(r, f).detections_m, f.truth_m.at(target)))
        detections.x.push_back(f.k_center_s), detections.y.push_back((*d)[a] * kMm);
    PlotSeries estimate{"estimate (Kalman)", {}, {}, PlotColour::kBlue, true, false, 0.9};
    for (const control::CycleRecord& c : r.run.cycles)
      if (target < c.tracks.size()) estimate.x.push_back(c.end_s), estimate.y.push_back(c.tracks[target].position_m()[a] * kMm);
    p.series = {truth, detections, estimate};
    panels.push_back(std::move(p));
  }
  return {panels, 1000, static_cast<int>(420 * panels.size())};
}

Plot timeline(const Scenario& s, const NavigationResult& r) {
  const double t_end = std::max(1.0, r.simulated_s);
  PlotPanel g{"propulsion command (lobe amplitude)", "time (s)", "G (mT/m)", 0.0, t_end, 0, 0, false, {}, {}};
  const double gmax = s.navigator.limits.max_amplitude_T_per_m * kMm;
  g.y_min = -1.1 * gmax, g.y_max = 1.1 * gmax;
  const PlotColour colours[] = {PlotColour::kRed, PlotColour::kGreen, PlotColour::kBlue};
  for (int a = 0; a < 3; ++a) {
    PlotSeries line{std::string("G") + axis_name(a), {}, {}, colours[a], false, false, 1.5};
    for (const control::CycleRecord& c : r.run.cycles) {  // held over the frame, then over each projection
      const double frame_end_s = c.projections.empty() ? c.end_s : c.projections.front().start_s;
      line.x.push_back(c.start_s), line.y.push_back(c.command_T_per_m[a] * kMm);
      line.x.push_back(frame_end_s), line.y.push_back(c.command_T_per_m[a] * kMm);
      for (const control::ProjectionRecord& p : c.projections) {
        line.x.push_back(p.start_s), line.y.push_back(p.command_T_per_m[a] * kMm);
        line.x.push_back(p.end_s), line.y.push_back(p.command_T_per_m[a] * kMm);
      }
    }
    g.series.push_back(line);
  }
  g.series.push_back({"limit", {0.0, t_end}, {gmax, gmax}, PlotColour::kGrey, false, true, 1.0});
  g.series.push_back({"", {0.0, t_end}, {-gmax, -gmax}, PlotColour::kGrey, false, true, 1.0});
  PlotPanel d{"duty cycle (sliding " + std::to_string(static_cast<int>(s.navigator.limits.duty_window_s)) + " s window)",
              "time (s)", "duty", 0.0, t_end, 0.0, 1.0, false, {}, {}};
  PlotSeries used{"used", {}, {}, PlotColour::kBlue, false, false, 1.5};
  for (const control::CycleRecord& c : r.run.cycles) used.x.push_back(c.end_s), used.y.push_back(c.duty_cycle);
  d.series.push_back(used);
  d.series.push_back({"budget", {0.0, t_end}, {s.navigator.limits.max_duty_cycle, s.navigator.limits.max_duty_cycle},
                      PlotColour::kGrey, false, true, 1.0});
  PlotPanel e{"localisation error of the target", "time (s)", "error (mm)", 0.0, t_end, 0.0, 1.0, false, {}, {}};
  PlotSeries err{"frame detection", {}, {}, PlotColour::kRed, true, false, 1.5};
  PlotSeries projection_err{"projection fit (along its axis)", {}, {}, PlotColour::kGreen, true, false, 1.0};
  PlotSeries est{"Kalman estimate", {}, {}, PlotColour::kBlue, false, false, 1.5};
  std::vector<std::pair<double, double>> estimate_error;  // at frames and used projections, in time order
  double worst = 1.0;
  for (const FrameRecord& f : r.frames) {
    const control::CycleRecord& c = cycle_of(r, f);
    const Eigen::Vector3d& truth = f.truth_m.at(s.navigator.target);
    if (const Eigen::Vector3d* det = nearest(c.detections_m, truth)) {
      err.x.push_back(f.k_center_s), err.y.push_back((*det - truth).norm() * kMm);
      worst = std::max(worst, err.y.back());
    }
    if (s.navigator.target < c.tracks.size())
      estimate_error.emplace_back(f.k_center_s, (c.tracks[s.navigator.target].position_m() - truth).norm() * kMm);
  }
  for (const control::CycleRecord& c : r.run.cycles)
    for (const control::ProjectionRecord& p : c.projections) {
      const Eigen::Vector3d* truth = projection_truth(r, p);
      if (!truth) continue;
      if (p.measurement) {
        projection_err.x.push_back(p.k_center_s);
        projection_err.y.push_back(std::abs(p.measurement->position_m - truth->dot(Eigen::Vector3d::Unit(static_cast<Eigen::Index>(p.axis)))) * kMm);
        worst = std::max(worst, projection_err.y.back());
      }
      if (p.used) estimate_error.emplace_back(p.k_center_s, (p.estimate_m - *truth).norm() * kMm);
    }
  std::sort(estimate_error.begin(), estimate_error.end());
  for (const auto& [t, v] : estimate_error) est.x.push_back(t), est.y.push_back(v), worst = std::max(worst, v);
  e.y_max = std::min(worst * 1.1, 100.0);
  e.series.push_back(err);
  if (!projection_err.x.empty()) e.series.push_back(projection_err);
  e.series.push_back(est);
  // When each waypoint was reached and when the watchdog acted, as vertical lines on every panel.
  std::vector<double> reached_s, event_s;
  for (std::size_t i = 1; i < r.run.cycles.size(); ++i)
    if (r.run.cycles[i].waypoint_index > r.run.cycles[i - 1].waypoint_index) reached_s.push_back(r.run.cycles[i].end_s);
  if (r.run.completed && !r.run.cycles.empty() && (reached_s.empty() || reached_s.back() < r.run.cycles.back().end_s))
    reached_s.push_back(r.run.cycles.back().end_s);  // the last acceptance ends the run
  for (const control::Event& ev : r.run.events) event_s.push_back(ev.time_s);
  for (PlotPanel* panel : {&g, &d, &e}) {
    const auto mark = [&](const std::vector<double>& times, const std::string& label, PlotColour colour, bool dashed) {
      for (std::size_t i = 0; i < times.size(); ++i)
        panel->series.push_back({i == 0 ? label : "", {times[i], times[i]}, {panel->y_min, panel->y_max}, colour, false, dashed, 1.0});
    };
    mark(reached_s, "waypoint reached", PlotColour::kPurple, false);
    mark(event_s, "watchdog event", PlotColour::kOrange, true);
  }
  return {{g, d, e}, 900, 1000};
}

// ---- frames -----------------------------------------------------------------------------------

cv::Point pixel(const VolumeGeometry& g, const Eigen::Vector3d& p, double scale) {
  const Eigen::Vector3d ijk = g.patient_to_index(p);
  return {static_cast<int>(std::lround((ijk.x() + 0.5) * scale)), static_cast<int>(std::lround((ijk.y() + 0.5) * scale))};
}

cv::Mat overlay_frame(const Scenario& s, const FrameRecord& f, const control::CycleRecord& c) {
  // The central partition of a 3D frame; a 2D frame as it is.
  const std::size_t k = f.image.dims()[2] / 2;
  const VolumeGeometry& g = f.image.geometry();
  cv::Mat slice(static_cast<int>(g.dims[1]), static_cast<int>(g.dims[0]), CV_32F, const_cast<float*>(f.image.slice_data(k)));
  std::vector<float> v(f.image.slice_data(k), f.image.slice_data(k) + g.dims[0] * g.dims[1]);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(0.995 * static_cast<double>(v.size() - 1)), v.end());
  const double high = std::max(1e-12, static_cast<double>(v[static_cast<std::size_t>(0.995 * static_cast<double>(v.size() - 1))]));
  cv::Mat grey;
  slice.convertTo(grey, CV_8U, 255.0 / high);
  const double scale = std::max(1.0, std::round(512.0 / static_cast<double>(std::max(g.dims[0], g.dims[1]))));
  cv::Mat big;
  cv::resize(grey, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
  cv::Mat out;
  cv::cvtColor(big, out, cv::COLOR_GRAY2BGR);
  const std::vector<Eigen::Vector3d> path = planned(s);
  for (std::size_t i = 1; i < path.size(); ++i)
    cv::line(out, pixel(g, path[i - 1], scale), pixel(g, path[i], scale), cv::Scalar(160, 160, 160), 1, cv::LINE_AA);
  for (std::size_t i = 0; i < s.navigator.waypoints_m.size(); ++i)
    cv::circle(out, pixel(g, s.navigator.waypoints_m[i], scale), 6, cv::Scalar(14, 127, 255),
               i == c.waypoint_index ? cv::FILLED : 2, cv::LINE_AA);
  for (const Eigen::Vector3d& d : c.detections_m)
    cv::circle(out, pixel(g, d, scale), static_cast<int>(2.5 * scale), cv::Scalar(40, 39, 214), 2, cv::LINE_AA);
  for (const Eigen::Vector3d& t : f.truth_m)
    cv::drawMarker(out, pixel(g, t, scale), cv::Scalar(44, 160, 44), cv::MARKER_CROSS, 14, 2, cv::LINE_AA);
  for (const control::Track& t : c.tracks) {
    const cv::Point p = pixel(g, t.position_m(), scale);
    cv::drawMarker(out, p, cv::Scalar(180, 119, 31), cv::MARKER_TILTED_CROSS, 12, 2, cv::LINE_AA);
    cv::line(out, p, pixel(g, t.position_m() + t.velocity_m_per_s() * 1.0, scale), cv::Scalar(180, 119, 31), 1, cv::LINE_AA);
  }
  // As a console shows the plane (coronal frames: superior up, as in trajectory.png), then the text.
  const PictureOrientation orientation = console_orientation(g);
  orient(out, orientation);
  char label[160];
  std::snprintf(label, sizeof label, "t %.2f s  cycle %zu  waypoint %zu  G (%.1f, %.1f, %.1f) mT/m", f.k_center_s, c.cycle,
                c.waypoint_index, c.command_T_per_m.x() * kMm, c.command_T_per_m.y() * kMm, c.command_T_per_m.z() * kMm);
  cv::putText(out, label, {6, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 220, 255), 1, cv::LINE_AA);
  cv::putText(out, "green +: truth  red o: detection  blue x: track  orange: waypoints", {6, out.rows - 8},
              cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 220, 255), 1, cv::LINE_AA);
  draw_orientation_and_scale(out, orientation, g.spacing_m[0] * 1e3 / scale, 20);
  return out;
}

// ---- report.html ------------------------------------------------------------------------------

// `run`: run.json's content (metrics, outcome, and the outputs written).
// The parameters a reader of the run asks for first (sequence, gains, limits, scanner, localiser,
// tracking), then the whole scenario as JSON.
void scenario_section(std::ostringstream& h, const json::Json& sc) {
  const json::Json& n = sc.at("navigator");
  const json::Json& im = n.at("imaging");
  const auto num = [](const json::Json& v) {  // a number as %g; anything else (null: the minimum) as written
    if (!v.is_number()) return v.is_string() ? v.get<std::string>() : v.dump();
    char b[32];
    std::snprintf(b, sizeof b, "%g", v.get<double>());
    return std::string(b);
  };
  const auto vec = [&](const json::Json& v) {
    std::string out;
    for (const json::Json& x : v) out += (out.empty() ? "" : " x ") + num(x);
    return out;
  };
  h << "<h2>Scenario</h2>\n<table>\n";
  const auto row = [&](const std::string& k, const std::string& v) { h << "<tr><th>" << k << "</th><td>" << html_escape(v) << "</td></tr>\n"; };
  row("frames", num(im.at("sequence")) + " " + num(im.at("plane")) + ", matrix " + vec(im.at("matrix")) +
                    ", FOV " + vec(im.at("fov_mm")) + " mm, TE " + num(im.at("te_ms")) + " ms, TR " + num(im.at("tr_ms")) + " ms, flip " +
                    num(im.at("flip_deg")) + " deg, " + num(im.at("bandwidth_hz_per_px")) + " Hz/px");
  row("scanner", "B0 " + num(sc.at("scanner").at("b0_T")) + " T, SNR " + num(sc.at("scanner").at("snr")));
  row("gains", "kp " + num(n.at("gains").at("kp_mT_per_m_per_mm")) + " mT/m per mm, ki " + num(n.at("gains").at("ki_mT_per_m_per_mm_s")) +
                   " mT/m per mm s");
  const json::Json& l = n.at("limits");
  row("limits", "gradient " + num(l.at("max_gradient_mT_per_m")) + " mT/m, slew " + num(l.at("max_slew_T_per_m_per_s")) +
                    " T/m/s, duty cycle " + num(l.at("max_duty_cycle")) + " over " + num(l.at("duty_window_s")) + " s");
  row("scheduling", num(n.at("scheduling")) + ", duty cycle " + num(n.at("duty_cycle")));
  row("localiser", num(sc.at("localizer").at("method")) + " (model " + num(sc.at("localizer").at("model")) + ")");
  if (sc.contains("tracking") && sc.at("tracking").value("projections_per_frame", 0) > 0)
    row("projections per frame", num(sc.at("tracking").at("projections_per_frame")));
  h << "</table>\n<details><summary>the whole scenario (JSON)</summary><pre>" << html_escape(sc.dump(1)) << "</pre></details>\n";
}

// The frames as a movie (one image, a slider and a play button; frames/ holds them all) at their
// own size, so that the overlay text stays readable.
void frames_section(std::ostringstream& h, const std::vector<std::string>& frame_files) {
  if (frame_files.empty()) return;
  h << "<h2>Frames</h2>\n<p>The acquired frames with the detections (red), the truth (green), the track (blue) and the "
       "waypoints (orange), as a console shows the plane; all of them are in frames/.</p>\n"
       "<div><button id=\"play\">play</button> <input id=\"at\" type=\"range\" min=\"0\" max=\""
    << frame_files.size() - 1 << "\" value=\"0\" style=\"width:60%\"> <span id=\"name\"></span></div>\n"
    << "<img id=\"frame\" src=\"frames/" << frame_files.front() << "\" alt=\"frame\" style=\"width:512px\">\n<script>\n{\n"
    << "const files = [";
  for (std::size_t i = 0; i < frame_files.size(); ++i) h << (i ? "," : "") << "\"" << frame_files[i] << "\"";
  h << "];\nconst at = document.getElementById('at'), img = document.getElementById('frame'), label = document.getElementById('name');\n"
       "const show = (i) => { at.value = i; img.src = 'frames/' + files[i]; label.textContent = files[i]; };\n"
       "at.oninput = () => show(+at.value);\nlet timer = null;\n"
       "document.getElementById('play').onclick = () => {\n"
       "  if (timer) { clearInterval(timer); timer = null; return; }\n"
       "  timer = setInterval(() => show((+at.value + 1) % files.length), 250);\n};\nshow(0);\n}\n</script>\n";
}

std::string report_html(const Scenario& s, const json::Json& run, const std::vector<std::string>& frame_files) {
  std::ostringstream h;
  const json::Json& o = run.at("outcome");
  const json::Json& m = run.at("metrics");
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>mrnav simulate: " << html_escape(s.name)
    << "</title>\n<style>body{font-family:sans-serif;max-width:1000px;margin:auto}td,th{padding:2px 10px;text-align:left}"
       "img{max-width:100%}</style></head><body>\n";
  h << "<h1>" << html_escape(s.name) << "</h1>\n<p>" << html_escape(s.description) << "</p>\n";
  h << "<h2>Outcome</h2>\n<table>\n";
  auto row = [&](const std::string& k, const std::string& v) { h << "<tr><th>" << k << "</th><td>" << html_escape(v) << "</td></tr>\n"; };
  row("completed", o.at("completed").get<bool>() ? "yes" : "no");
  row("waypoints reached", std::to_string(o.at("waypoints_reached").get<int>()) + " of " + std::to_string(o.at("waypoints").get<int>()));
  char buf[160];
  row("lap", lap_summary(s, o));
  row("collisions", std::to_string(o.at("collisions").get<int>()));
  std::snprintf(buf, sizeof buf, "RMS %.1f mm, max %.1f mm", m["path_error_mm"]["rms"].get<double>(), m["path_error_mm"]["max"].get<double>());
  row("distance from the planned path", buf);
  std::snprintf(buf, sizeof buf, "mean %.1f mm, max %.1f mm (Kalman estimate: mean %.1f mm)",
                m["localization_error_mm"]["mean"].get<double>(), m["localization_error_mm"]["max"].get<double>(),
                m["estimate_error_mm"]["mean"].get<double>());
  row("localisation error", buf);
  std::snprintf(buf, sizeof buf, "%.0f %%", 100.0 * m["detection_rate"].get<double>());
  row("detection rate", buf);
  std::snprintf(buf, sizeof buf, "max %.2f (budget %.2f)", m["duty_cycle"]["max"].get<double>(), s.navigator.limits.max_duty_cycle);
  row("duty cycle", buf);
  std::snprintf(buf, sizeof buf, "%.1f", run.at("realtime_factor").get<double>());
  row("realtime factor (simulated / wall time)", buf);
  h << "</table>\n";
  scenario_section(h, run.at("scenario"));
  h << "<h2>Trajectory</h2>\n<img src=\"trajectory.png\" alt=\"the run from above (and from the side in 3D)\">\n";
  h << "<h2>Position over time</h2>\n<img src=\"axes.png\" alt=\"estimate and detections against the truth, per axis\">\n";
  h << "<h2>Timeline</h2>\n<img src=\"timeline.png\" alt=\"commands and duty cycle\">\n";
  frames_section(h, frame_files);
  h << "<h2>Events</h2>\n";
  const json::Json& events = run.at("outcome").at("events");
  if (events.empty()) {
    h << "<p>none: no watchdog or safety event in the run.</p>\n";
  } else {
    h << "<table>\n<tr><th>time (s)</th><th>kind</th><th>detail</th></tr>\n";
    for (const json::Json& e : events) {
      char t[32];
      std::snprintf(t, sizeof t, "%.2f", e.at("time_s").get<double>());
      h << "<tr><td>" << t << "</td><td>" << html_escape(e.at("kind").get<std::string>()) << "</td><td>"
        << html_escape(e.at("detail").get<std::string>()) << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  h << "<p>Everything as data: <a href=\"run.json\">run.json</a>, <a href=\"trajectory.csv\">trajectory.csv</a>"
    << (run.at("outputs").contains("dicom") ? ", the frames as a DICOM series: <a href=\"dicom/\">dicom/</a>" : "") << ".</p>\n";
  h << "</body></html>\n";
  return h.str();
}

// Every projection of the run as data: when, along which axis, where aimed, what the fit found.
json::Json projections_json(const NavigationResult& r) {
  json::Json out = json::Json::array();
  for (const control::CycleRecord& c : r.run.cycles)
    for (const control::ProjectionRecord& p : c.projections) {
      json::Json j = {{"cycle", c.cycle},
                      {"k_center_s", p.k_center_s},
                      {"axis", std::string(1, static_cast<char>('x' + p.axis))},
                      {"center_mm", {p.center_m.x() * kMm, p.center_m.y() * kMm, p.center_m.z() * kMm}},
                      {"used", p.used},
                      {"command_mT_per_m", {p.command_T_per_m.x() * kMm, p.command_T_per_m.y() * kMm, p.command_T_per_m.z() * kMm}}};
      if (p.measurement) {
        j["measured_mm"] = p.measurement->position_m * kMm;
        j["uncertainty_mm"] = p.measurement->uncertainty_m * kMm;
        j["sigma_mm"] = p.sigma_m * kMm;
        j["residual"] = p.measurement->residual;
        j["explained"] = p.measurement->explained;
        j["significance"] = p.measurement->significance;
        j["innovation_mm"] = p.innovation_m * kMm;
      }
      if (const Eigen::Vector3d* truth = projection_truth(r, p)) j["truth_mm"] = truth->dot(Eigen::Vector3d::Unit(static_cast<Eigen::Index>(p.axis))) * kMm;
      if (!p.failure.empty()) j["failure"] = p.failure;
      out.push_back(std::move(j));
    }
  return out;
}

}  // namespace

json::Json navigation_metrics(const Scenario& s, const NavigationResult& r) {
  const std::size_t target = s.navigator.target;
  const std::vector<Eigen::Vector3d> path = planned(s);
  // Distance of the true target from the planned path, up to the end of the lap (or the run).
  const double lap_end = r.run.completed ? r.run.lap_time_s : r.simulated_s;
  Stat path_error;
  // How close the true target came to each waypoint (on the controlled axes, as the follower
  // measures): within the acceptance radius for a stop by construction, the check of a fly-by.
  const std::vector<Eigen::Vector3d> route(path.begin() + 1, path.end());
  const control::WaypointFollower on_axes(route, s.navigator.acceptance_radius_m, s.navigator.controlled_axes);
  std::vector<double> closest(route.size(), std::numeric_limits<double>::infinity());
  for (const auto& [t, pos] : r.history)
    if (t <= lap_end + 1e-9) {
      path_error.add(control::distance_to_polyline(pos.at(target), path));
      for (std::size_t w = 0; w < route.size(); ++w) closest[w] = std::min(closest[w], on_axes.distance_m(pos.at(target), route[w]));
    }
  json::Json closest_mm = json::Json::array();
  for (const double d : closest) closest_mm.push_back(std::isfinite(d) ? json::Json(d * kMm) : json::Json(nullptr));
  Stat localization, estimate, residual, uncertainty;
  std::size_t detected = 0;
  for (const FrameRecord& f : r.frames) {
    const control::CycleRecord& c = cycle_of(r, f);
    const Eigen::Vector3d& truth = f.truth_m.at(target);
    if (const Eigen::Vector3d* d = nearest(c.detections_m, truth); d && (*d - truth).norm() <= s.localizer.match_radius_m) {
      localization.add((*d - truth).norm());
      ++detected;
      if (const auto& fit = c.capsules.at(static_cast<std::size_t>(d - c.detections_m.data())).fit) {
        residual.add(fit->residual);
        uncertainty.add(fit->uncertainty_m.norm());
      }
    }
    if (target < c.tracks.size() && c.tracks[target].status != control::TrackStatus::kLost)
      estimate.add((c.tracks[target].position_m() - truth).norm());
  }
  // Projections: the fit's error along its axis, the estimate's after it, the uncertainty and residual.
  Stat projection_error, projection_sigma, projection_residual, projection_fit;
  std::size_t projections = 0, measured = 0, used = 0;
  for (const control::CycleRecord& c : r.run.cycles)
    for (const control::ProjectionRecord& p : c.projections) {
      ++projections;
      const Eigen::Vector3d* truth = projection_truth(r, p);
      if (p.used) {
        ++used;
        if (truth) estimate.add((p.estimate_m - *truth).norm());
      }
      if (!p.measurement) continue;
      ++measured;
      if (truth) projection_error.add(std::abs(p.measurement->position_m - truth->dot(Eigen::Vector3d::Unit(static_cast<Eigen::Index>(p.axis)))));
      projection_sigma.add(p.measurement->uncertainty_m);
      projection_residual.add(p.measurement->residual);
      projection_fit.add(p.fit_wall_s);
    }
  Stat duty, acquire, localize, track, control_stage, age;
  for (const control::CycleRecord& c : r.run.cycles) {
    duty.add(c.duty_cycle);
    acquire.add(c.wall.acquire_s), localize.add(c.wall.localize_s), track.add(c.wall.track_s), control_stage.add(c.wall.control_s);
    if (c.arrival_s > 0.0) age.add(c.end_s - c.k_center_s);
  }
  std::map<std::string, int> event_counts;
  for (const control::Event& e : r.run.events) ++event_counts[e.kind];
  json::Json events = json::Json::array();
  for (const control::Event& e : r.run.events) events.push_back({{"time_s", e.time_s}, {"kind", e.kind}, {"detail", e.detail}});
  const std::size_t waypoints = s.navigator.waypoints_m.size() + (s.navigator.loop_back_to_start ? 1 : 0);
  json::Json outcome = {{"completed", r.run.completed},
                        {"ended_by", r.run.ended_by},
                        {"waypoints_reached", r.run.waypoints_reached},
                        {"waypoints", waypoints},
                        {"lap_time_s", r.run.lap_time_s},
                        {"collisions", r.collisions},
                        {"cycles", r.run.cycles.size()},
                        {"frames", r.frames.size()},
                        {"simulated_s", r.simulated_s},
                        {"event_counts", event_counts},
                        {"events", events}};
  json::Json metrics = {
      {"path_error_mm", {{"rms", path_error.rms() * kMm}, {"max", path_error.max * kMm}, {"samples", path_error.n}}},
      {"waypoint_closest_mm", closest_mm},
      {"localization_error_mm", stat_json(localization, kMm)},
      {"estimate_error_mm", stat_json(estimate, kMm)},
      {"detection_rate", r.frames.empty() ? 0.0 : static_cast<double>(detected) / static_cast<double>(r.frames.size())},
      // Position measurements by kind: frames; projections played, fitted, and used by the tracker
      // (gated, explained enough). The update rate: frames and used projections per second of scanner time.
      {"measurements",
       {{"frame", r.frames.size()}, {"projection", projections}, {"projection_fitted", measured}, {"projection_used", used}}},
      {"update_rate_hz", r.simulated_s > 0.0 ? static_cast<double>(r.frames.size() + used) / r.simulated_s : 0.0},
      // The projection fits: |measured - true| along the axis, the fit's 1-sigma uncertainty, its RMS residual
      // over the fitted peak, and its wall time.
      {"projection_error_mm", stat_json(projection_error, kMm)},
      {"projection_uncertainty_mm", stat_json(projection_sigma, kMm)},
      {"projection_residual", stat_json(projection_residual, 1.0)},
      // The model fit of the target's matched detections (localizer.method model): RMS residual over the
      // medium level, and the 1-sigma position uncertainty (length of the x, y, z sigmas).
      {"fit_residual", stat_json(residual, 1.0)},
      {"uncertainty_mm", stat_json(uncertainty, kMm)},
      {"duty_cycle", {{"mean", duty.mean()}, {"max", duty.max}, {"budget", s.navigator.limits.max_duty_cycle}}},
      {"latency_ms",
       {{"acquire_wall", stat_json(acquire, 1e3)},
        {"localize_wall", stat_json(localize, 1e3)},
        {"track_wall", stat_json(track, 1e3)},
        {"control_wall", stat_json(control_stage, 1e3)},
        {"projection_fit_wall", stat_json(projection_fit, 1e3)},
        {"image_age_at_command", stat_json(age, 1e3)}}}};
  return {{"outcome", outcome},
          {"metrics", metrics},
          {"realtime_factor", r.realtime_factor()},
          {"wall_s",
           {{"setup", r.wall.setup_s},
            {"localizer_calibration", r.wall.calibration_s},
            {"loop", r.wall.loop_s},
            {"imaging", r.wall.imaging_s},
            {"dynamics", r.wall.dynamics_s}}},
          {"localizer", r.localizer}};
}

std::string lap_summary(const Scenario& s, const json::Json& outcome) {
  char text[96];
  if (outcome.at("completed").get<bool>()) {
    // Thesis 6.3.4: the parcours' lap took 37 s; other scenarios have no figure to compare with.
    std::snprintf(text, sizeof text, "lap %.1f s%s", outcome.at("lap_time_s").get<double>(), s.name == "parcours" ? " (thesis: 37 s)" : "");
  } else {
    const std::string by = outcome.value("ended_by", std::string());
    std::snprintf(text, sizeof text, "no lap (stopped at %.1f s%s)", outcome.at("simulated_s").get<double>(),
                  by == "scanner lost" ? ": scanner lost" : "");
  }
  return text;
}

json::Json navigation_record(const Scenario& s, const NavigationResult& r, const json::Json& metrics) {
  json::Json run = metrics;
  run["scenario"] = scenario_to_json(s);
  run["outputs"] = {{"trajectory_csv", "trajectory.csv"}};
  run["projections"] = projections_json(r);
  return run;
}

void write_navigation_record(const Scenario& s, const NavigationResult& r, const json::Json& run, const fs::path& folder) {
  write_text(folder / "trajectory.csv", trajectory_csv(s, r));
  write_text(folder / "run.json", run.dump(2) + "\n");
}

void write_navigation_outputs(const Scenario& s, const NavigationResult& r, const json::Json& metrics, const fs::path& folder,
                              const json::Json& extra) {
  json::Json run = navigation_record(s, r, metrics);
  run["outputs"].update({{"trajectory_png", "trajectory.png"}, {"timeline_png", "timeline.png"}, {"axes_png", "axes.png"}});
  run.update(extra);
  write_text(folder / "trajectory.csv", trajectory_csv(s, r));
  // The legend column right of the square view; a 3D run also from the side (its climb).
  const auto [a, b] = view_axes(s);
  if (const std::optional<int> up = side_axis(s))
    write_plot_png({{view(s, r, a, b, "top view"), view(s, r, a, *up, "side view", s.world.up()[*up] < 0 ? -1.0 : 1.0)}, 1100, 1500},
                   folder / "trajectory.png");
  else
    write_plot_png({{view(s, r, a, b, "top view")}, 1100, 850}, folder / "trajectory.png");
  write_plot_png(timeline(s, r), folder / "timeline.png");
  write_plot_png(axes_over_time(s, r), folder / "axes.png");
  std::vector<std::string> frame_files;
  if (s.outputs.frames) {
    fs::create_directories(folder / "frames");
    for (const FrameRecord& f : r.frames) {
      if (f.image.voxels().empty()) continue;
      char name[32];
      std::snprintf(name, sizeof name, "%04zu.png", f.cycle);
      if (!cv::imwrite((folder / "frames" / name).string(), overlay_frame(s, f, cycle_of(r, f))))
        throw Error(ErrorCode::kUnavailable, (folder / "frames" / name).string() + ": write failed");
      frame_files.push_back(name);
    }
    run["outputs"]["frames"] = "frames/";
  }
  if (s.outputs.dicom && !r.frames.empty() && !r.frames.front().image.voxels().empty()) {
    std::vector<Volume<float>> images;
    std::vector<double> times;
    for (const FrameRecord& f : r.frames) images.push_back(f.image), times.push_back(f.k_center_s);
    mri::DicomWriteOptions w;
    // The frames' sequence as the loop played it: TR with the propulsion lobe.
    const mri::ImagingRequest request = loop_request(s);
    const sim::PlayedSequence played = sim::play_sequence(request);
    mri::record_acquisition(request.sequence, played.built, played.repetition_s, w.meta);
    w.meta.series_description = "mrnav simulate " + s.name;
    w.meta.manufacturer = "mrnav";
    w.meta.field_strength_T = s.scanner.b0_T;
    mri::write_dicom_time_series(images, times, folder / "dicom", w);
    run["outputs"]["dicom"] = "dicom/";
  }
  run["outputs"]["report"] = "report.html";
  write_text(folder / "run.json", run.dump(2) + "\n");
  write_text(folder / "report.html", report_html(s, run, frame_files));
}

}  // namespace mrnav::tools
