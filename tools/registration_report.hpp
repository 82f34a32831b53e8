#pragma once
// The outputs of `mrnav register`: transform.json (the transform as data) and
// the fused PNGs (colour-channel fusion, checkerboard) in the base frame.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "register/pipeline.hpp"
#include "register/scan.hpp"

namespace mrnav::tools {

// Keys: model, matrix (3x3, TARGET pixels -> BASE pixels), parameters
// ({pixels: s_x, s_y, theta_rad, theta_deg, t_x, t_y}, {metres: s_x, s_y (physical
// scale ratios), theta_rad, t_x_m, t_y_m} or null without pixel sizes), inliers
// (count of consistent matches at distinct positions), e_consistency_px, timings (seconds per stage).
nlohmann::json transform_json(const reg::RegistrationResult& result, const reg::Scan& base, const reg::Scan& target,
                              double read_s);

struct NamedFile {
  std::string name;
  std::vector<unsigned char> bytes;
};
// fused_colour.png, checkerboard.png and fused_pyramid.png, encoded (the caller stages and writes them),
// with a scale bar where the base's pixel size is known (> 0).
std::vector<NamedFile> fused_pngs(const cv::Mat& base_f32, const cv::Mat& target_f32, const Eigen::Matrix3d& T_base_target,
                                  double base_pixel_m);
// matches.png: base (left) and target (right) side by side, the fit's inliers joined in green and the
// ends of the matches it rejected in red, at most 2000 pixels wide.
NamedFile matches_png(const cv::Mat& base_f32, const cv::Mat& target_f32, const reg::RegistrationResult& r);

}  // namespace mrnav::tools
