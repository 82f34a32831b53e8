#include "tools/classify_report.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "classify/color_space.hpp"
#include "core/units.hpp"
#include "mri/capsule_localizer.hpp"
#include "tools/picture_orientation.hpp"

namespace mrnav::tools {
namespace {

json::Json index_point(const VolumeGeometry& g, const Eigen::Vector3d& p_patient_m, bool volume) {
  const Eigen::Vector3d ijk = g.patient_to_index(p_patient_m);
  if (volume) return {ijk.x(), ijk.y(), ijk.z()};
  return {ijk.x(), ijk.y()};
}

cv::Mat to_8bit(const Volume<float>& v) {
  const auto& d = v.dims();
  cv::Mat f(static_cast<int>(d[1]), static_cast<int>(d[0]), CV_32F);
  for (std::size_t y = 0; y < d[1]; ++y)
    for (std::size_t x = 0; x < d[0]; ++x) {
      float m = v(x, y, 0);
      for (std::size_t k = 1; k < d[2]; ++k) m = std::min(m, v(x, y, k));
      f.at<float>(static_cast<int>(y), static_cast<int>(x)) = m;
    }
  std::vector<float> values(f.begin<float>(), f.end<float>());
  const auto at = [&](double q) {
    auto it = values.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(values.size() - 1));
    std::nth_element(values.begin(), it, values.end());
    return static_cast<double>(*it);
  };
  const double lo = at(0.01), hi = std::max(at(0.99), lo + 1e-12);
  cv::Mat u8;
  f.convertTo(u8, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
  cv::Mat bgr;
  cv::cvtColor(u8, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

}  // namespace

json::Json object_json(const ClassifyInput& input, const classify::Pipeline& pipeline, const classify::PipelineResult& r,
                       std::size_t i, const classify::SvmClassifier* capsule_model) {
  const classify::ObjectFeatures& f = r.objects[i];
  const VolumeGeometry& g = input.grey.geometry();
  json::Json j = json::Json::object();
  j["input"] = input.path.string();
  j["index"] = i;
  if (i < r.predictions.size()) {
    const classify::SvmPrediction& p = r.predictions[i];
    j["class"] = pipeline.class_name(p.label);
    j["label"] = p.label;
    j["score"] = p.decision_value;
    if (capsule_model) {
      const mri::CapsuleClass c = mri::capsule_class(f, p, *capsule_model);
      j["class"] = c.name;
      j["score"] = c.score;
    }
    if (!p.probabilities.empty()) j["probabilities"] = p.probabilities;
  } else {
    j["class"] = "unclassified";
    j["score"] = nullptr;
  }
  j["centroid_px"] = index_point(g, f.centroid_patient_m, input.volume);
  const auto& lo = f.bbox_min_ijk;
  const auto& hi = f.bbox_max_ijk;
  j["bbox_px"] = input.volume ? json::Json{lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]} : json::Json{lo[0], lo[1], hi[0], hi[1]};
  j["pixels"] = f.voxel_count;
  j["touches_border"] = f.touches_border;
  for (std::size_t k = 0; k < r.feature_names.size(); ++k) j[r.feature_names[k]] = r.feature_rows[i][k];
  if (!input.volume && f.pc_e >= kElongatedPcE) {
    j["endpoints_px"] = {index_point(g, f.endpoint_first_patient_m, false), index_point(g, f.endpoint_second_patient_m, false)};
    const Eigen::Vector3d axis = f.endpoint_second_patient_m - f.endpoint_first_patient_m;
    const Eigen::Vector3d axis_px = g.direction.transpose() * axis;  // along the image's columns and rows
    double deg = std::atan2(axis_px.y(), axis_px.x()) * 180.0 / 3.14159265358979323846;
    if (deg < 0) deg += 180.0;
    if (deg >= 180.0) deg -= 180.0;
    j["orientation_deg"] = deg;  // of the principal axis from +x (columns) towards +y (rows), in [0, 180)
    if (input.pixel_size_m > 0) {
      j["length_m"] = axis.norm();
      j["endpoints_m"] = {{f.endpoint_first_patient_m.x(), f.endpoint_first_patient_m.y()},
                          {f.endpoint_second_patient_m.x(), f.endpoint_second_patient_m.y()}};
    }
  }
  return j;
}

cv::Mat overlay_image(const ClassifyInput& input, const classify::PipelineResult& r, const std::vector<json::Json>& objects) {
  cv::Mat out = input.rgb ? classify::color_image_to_bgr8(*input.rgb).pixels : to_8bit(input.grey);
  int largest_label = 0;
  for (const auto& p : r.predictions) largest_label = std::max(largest_label, p.label);
  const std::size_t nx = input.grey.dims()[0], ny = input.grey.dims()[1];
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const json::Json& o = objects[i];
    const cv::Scalar colour = o["score"].is_null() ? cv::Scalar(0, 220, 255)
                              : o["label"].get<int>() == largest_label ? cv::Scalar(60, 220, 60)
                                                                       : cv::Scalar(60, 60, 240);
    if (input.volume) {
      const auto& b = o["bbox_px"];
      cv::rectangle(out, cv::Point(b[0].get<int>(), b[1].get<int>()), cv::Point(b[3].get<int>(), b[4].get<int>()), colour, 1);
    } else {
      for (const classify::VoxelRun& run : r.components.components[i].runs) {
        const auto x0 = static_cast<int>(run.start % nx), y = static_cast<int>((run.start / nx) % ny);
        const int x1 = x0 + static_cast<int>(run.length) - 1;
        // Outline only: the run's ends, and the whole run where the row above or below is not the object.
        out.at<cv::Vec3b>(y, x0) = cv::Vec3b(colour[0], colour[1], colour[2]);
        out.at<cv::Vec3b>(y, x1) = cv::Vec3b(colour[0], colour[1], colour[2]);
        for (int x = x0; x <= x1; ++x) {
          const bool edge = y == 0 || y + 1 == static_cast<int>(ny) ||
                            r.components.component_at(static_cast<std::size_t>(x), static_cast<std::size_t>(y - 1), 0) != static_cast<int>(i) ||
                            r.components.component_at(static_cast<std::size_t>(x), static_cast<std::size_t>(y + 1), 0) != static_cast<int>(i);
          if (edge) out.at<cv::Vec3b>(y, x) = cv::Vec3b(colour[0], colour[1], colour[2]);
        }
      }
      if (o.contains("endpoints_px")) {
        const auto& e = o["endpoints_px"];
        cv::line(out, cv::Point2d(e[0][0].get<double>(), e[0][1].get<double>()), cv::Point2d(e[1][0].get<double>(), e[1][1].get<double>()),
                 cv::Scalar(255, 160, 0), 1, cv::LINE_AA);
      }
    }
    const auto& c = o["centroid_px"];
    cv::putText(out, std::to_string(i), cv::Point(static_cast<int>(c[0].get<double>()) + 4, static_cast<int>(c[1].get<double>()) - 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv::LINE_AA);
  }
  // A scale bar where the pixel size is known (a 2D image's own or --pixel-size-m; a volume's voxels).
  const double pixel_m = input.volume ? input.grey.geometry().spacing_m[0] : input.pixel_size_m;
  draw_scale_bar(out, units::m_to_mm(pixel_m));
  return out;
}

}  // namespace mrnav::tools
