#include "tools/registration_report.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "core/units.hpp"
#include "register/fusion.hpp"
#include "tools/picture_orientation.hpp"

namespace mrnav::tools {

nlohmann::json transform_json(const reg::RegistrationResult& r, const reg::Scan& base, const reg::Scan& target, double read_s) {
  nlohmann::json j;
  j["model"] = std::string(reg::to_string(r.model));
  nlohmann::json m = nlohmann::json::array();
  for (int row = 0; row < 3; ++row) m.push_back({r.T_base_target(row, 0), r.T_base_target(row, 1), r.T_base_target(row, 2)});
  j["matrix"] = m;
  const reg::SraParameters p = reg::sra_parameters(r.T_base_target);
  nlohmann::json params;
  params["pixels"] = {{"s_x", p.s_x}, {"s_y", p.s_y}, {"theta_rad", p.theta_rad}, {"theta_deg", units::rad_to_deg(p.theta_rad)},
                      {"t_x", p.t_x}, {"t_y", p.t_y}};
  const auto& gb = base.image.geometry;
  const auto& gt = target.image.geometry;
  if (gb.pixel_width_m > 0 && gb.pixel_height_m > 0 && gt.pixel_width_m > 0 && gt.pixel_height_m > 0) {
    // A target length L (m) covers L / pt pixels, which T scales to s L / pt base pixels = s L pb / pt metres.
    params["metres"] = {{"s_x", p.s_x * gb.pixel_width_m / gt.pixel_width_m},
                        {"s_y", p.s_y * gb.pixel_height_m / gt.pixel_height_m},
                        {"theta_rad", p.theta_rad},
                        {"t_x_m", p.t_x * gb.pixel_width_m},
                        {"t_y_m", p.t_y * gb.pixel_height_m}};
  } else {
    params["metres"] = nullptr;
  }
  j["parameters"] = params;
  // What the colours of fused_colour.png are (reg::colour_fusion).
  j["fused_colour"] = {{"red", "base"}, {"green", "target, warped onto the base"}, {"yellow", "both bright"}};
  j["inliers"] = r.distinct_inliers;
  j["e_consistency_px"] = r.e_consistency_px;
  const auto& t = r.timings;
  j["timings"] = {{"read_s", read_s},       {"preprocess_s", t.preprocess_s}, {"detect_s", t.detect_s},
                  {"describe_s", t.describe_s}, {"match_s", t.match_s},     {"fit_s", t.fit_s},
                  {"refine_s", t.refine_s}, {"total_s", t.total_s + read_s}};
  return j;
}

std::vector<NamedFile> fused_pngs(const cv::Mat& base, const cv::Mat& target, const Eigen::Matrix3d& T, double base_pixel_m) {
  cv::Mat coverage;
  const cv::Mat warped = reg::warp_to_base(target, T, base.size(), &coverage);
  std::pair<const char*, cv::Mat> images[] = {{"fused_colour.png", reg::colour_fusion(base, warped, coverage)},
                                              {"checkerboard.png", reg::checkerboard(base, warped, coverage)},
                                              {"fused_pyramid.png", reg::pyramid_fusion(base, warped, coverage)}};
  std::vector<NamedFile> out;
  for (auto& [name, image] : images) {
    if (base_pixel_m > 0.0) {  // the scale bar, in colour on every picture (they lie on the base's grid)
      if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
      draw_scale_bar(image, units::m_to_mm(base_pixel_m));
    }
    NamedFile f{name, {}};
    if (!cv::imencode(".png", image, f.bytes)) throw Error(ErrorCode::kInternal, std::string(name) + ": PNG encoding failed");
    out.push_back(std::move(f));
  }
  return out;
}

NamedFile matches_png(const cv::Mat& base_f32, const cv::Mat& target_f32, const reg::RegistrationResult& r) {
  cv::Mat b8, t8;
  base_f32.convertTo(b8, CV_8U, 255.0);
  target_f32.convertTo(t8, CV_8U, 255.0);
  const int gap = 8;
  cv::Mat canvas(std::max(b8.rows, t8.rows), b8.cols + gap + t8.cols, CV_8UC3, cv::Scalar::all(40));
  cv::cvtColor(b8, canvas(cv::Rect(0, 0, b8.cols, b8.rows)), cv::COLOR_GRAY2BGR);
  cv::cvtColor(t8, canvas(cv::Rect(b8.cols + gap, 0, t8.cols, t8.rows)), cv::COLOR_GRAY2BGR);
  const double s = std::min(1.0, 2000.0 / canvas.cols);
  if (s < 1.0) cv::resize(canvas, canvas, cv::Size(), s, s, cv::INTER_AREA);
  const auto at = [&](const Eigen::Vector2d& px, bool target) {
    return cv::Point2d((px.x() + (target ? b8.cols + gap : 0)) * s, px.y() * s);
  };
  // The rejected matches as their two ends only (there are often ten times more of them), the
  // inliers joined across.
  for (const reg::InlierPair& p : r.rejected)
    for (const cv::Point2d& q : {at(p.base_px, false), at(p.target_px, true)}) cv::circle(canvas, q, 2, cv::Scalar(60, 60, 230), 1, cv::LINE_AA);
  for (const reg::InlierPair& p : r.inliers) {
    const cv::Point2d a = at(p.base_px, false), b = at(p.target_px, true);
    cv::line(canvas, a, b, cv::Scalar(60, 200, 60), 1, cv::LINE_AA);
    cv::circle(canvas, a, 3, cv::Scalar(60, 200, 60), 1, cv::LINE_AA);
    cv::circle(canvas, b, 3, cv::Scalar(60, 200, 60), 1, cv::LINE_AA);
  }
  const std::string caption = "base (left), target (right): " + std::to_string(r.distinct_inliers) + " inliers (green lines), " +
                              std::to_string(r.rejected.size()) + " rejected matches (red ends)";
  cv::putText(canvas, caption, {8, canvas.rows - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(canvas, caption, {8, canvas.rows - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 220, 255), 1, cv::LINE_AA);
  NamedFile f{"matches.png", {}};
  if (!cv::imencode(".png", canvas, f.bytes)) throw Error(ErrorCode::kInternal, "matches.png: PNG encoding failed");
  return f;
}

}  // namespace mrnav::tools
