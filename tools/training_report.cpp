#include "tools/training_report.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/staged_output.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

// Accuracy per (log2 C, log2 gamma) cell, viridis-coloured, best cell framed,
// axes labelled with the exponents.
cv::Mat grid_map_image(const json::Json& grid_search) {
  std::set<double> cs, gammas;
  for (const auto& p : grid_search.at("grid")) {
    cs.insert(p.at(0).get<double>());
    gammas.insert(p.at(1).get<double>());
  }
  const std::vector<double> c_axis(cs.begin(), cs.end()), g_axis(gammas.begin(), gammas.end());
  constexpr int kCell = 36, kLeft = 70, kTop = 30, kBottom = 50;
  const int width = kLeft + kCell * static_cast<int>(c_axis.size()) + 10;
  const int height = kTop + kCell * static_cast<int>(g_axis.size()) + kBottom;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 1.0, hi = 0.0, best = -1.0;
  for (const auto& p : grid_search.at("grid")) {
    lo = std::min(lo, p.at(2).get<double>());
    hi = std::max(hi, p.at(2).get<double>());
    best = std::max(best, p.at(2).get<double>());
  }
  for (const auto& p : grid_search.at("grid")) {
    const auto ci = std::find(c_axis.begin(), c_axis.end(), p.at(0).get<double>()) - c_axis.begin();
    const auto gi = std::find(g_axis.begin(), g_axis.end(), p.at(1).get<double>()) - g_axis.begin();
    const double accuracy = p.at(2).get<double>();
    cv::Mat one(1, 1, CV_8UC1, cv::Scalar(hi > lo ? 255.0 * (accuracy - lo) / (hi - lo) : 255.0));
    cv::Mat coloured;
    cv::applyColorMap(one, coloured, cv::COLORMAP_VIRIDIS);
    // gamma grows upwards
    const cv::Rect cell(kLeft + static_cast<int>(ci) * kCell, kTop + (static_cast<int>(g_axis.size()) - 1 - static_cast<int>(gi)) * kCell,
                        kCell, kCell);
    cv::rectangle(image, cell, cv::Scalar(coloured.at<cv::Vec3b>(0, 0)), cv::FILLED);
    if (accuracy == best) cv::rectangle(image, cell, cv::Scalar(0, 0, 255), 2);
  }
  const auto text = [&](const std::string& s, int x, int y) {
    cv::putText(image, s, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  };
  for (std::size_t i = 0; i < c_axis.size(); ++i) {
    text(std::to_string(static_cast<int>(c_axis[i])), kLeft + static_cast<int>(i) * kCell + 10,
         kTop + kCell * static_cast<int>(g_axis.size()) + 15);
  }
  for (std::size_t i = 0; i < g_axis.size(); ++i) {
    text(std::to_string(static_cast<int>(g_axis[i])), kLeft - 30, kTop + (static_cast<int>(g_axis.size()) - 1 - static_cast<int>(i)) * kCell + 22);
  }
  text("log2 C", kLeft + kCell * static_cast<int>(c_axis.size()) / 2 - 20, height - 12);
  text("log2 gamma", 2, kTop - 10);
  char range[96];
  std::snprintf(range, sizeof range, "CV accuracy %.3f (dark) .. %.3f (bright), red: best", lo, hi);
  text(range, kLeft + 60, kTop - 10);
  return image;
}

}  // namespace

void write_training_report(const json::Json& report, const fs::path& folder) {
  fs::create_directories(folder);
  {
    StagedPath staged(folder / "training_report.json", StagedPath::Kind::kFile);
    std::ofstream(staged.staging()) << report.dump(1) << "\n";
    staged.commit();
  }
  StagedPath staged(folder / "grid_map.png", StagedPath::Kind::kFile);
  const fs::path png = staged.staging().string() + ".png";  // OpenCV picks the encoder by extension
  if (!cv::imwrite(png.string(), grid_map_image(report.at("grid_search")))) {
    throw Error(ErrorCode::kUnavailable, (folder / "grid_map.png").string() + ": cannot write the PNG");
  }
  fs::rename(png, staged.staging());
  staged.commit();
}

}  // namespace mrnav::tools
