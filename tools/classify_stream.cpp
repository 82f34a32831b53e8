#include "tools/classify_stream.hpp"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "classify/oocyte_quality_check.hpp"
#include "classify/video_source.hpp"
#include "core/error.hpp"
#include "core/opencv_adapt.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;
namespace {

// The frame (grey in [0, 1]) with each object's box, track number and class.
cv::Mat annotated(const Volume<float>& grey, const classify::OocyteFrameResult& r) {
  cv::Mat u8;
  slice_image(grey, 0).pixels.convertTo(u8, CV_8U, 255.0);
  cv::Mat bgr;
  cv::cvtColor(u8, bgr, cv::COLOR_GRAY2BGR);
  for (const auto& o : r.objects) {
    const cv::Scalar colour = o.label == 1 ? cv::Scalar(60, 200, 60) : cv::Scalar(60, 60, 230);
    cv::rectangle(bgr, cv::Point(o.bbox_px[0], o.bbox_px[1]), cv::Point(o.bbox_px[2], o.bbox_px[3]), colour, 2);
    cv::putText(bgr, "#" + std::to_string(o.track_id) + " " + o.class_name, cv::Point(o.bbox_px[0], std::max(12, o.bbox_px[1] - 4)),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv::LINE_AA);
  }
  return bgr;
}

}  // namespace

fs::path calibration_path(const StreamInput& input) {
  if (!input.calibration.empty()) return input.calibration;
  if (fs::is_directory(input.source)) return input.source / "calibration.png";
  // A still image as much as a video (issue 22: this said "a video needs" of a PNG).
  throw Error(ErrorCode::kInvalidInput, input.source.string() +
                                            ": the pipeline subtracts the empty scene: pass --calibration IMAGE (a frame without "
                                            "objects), or a folder of frames holding calibration.png");
}

std::vector<json::Json> classify_stream(const classify::Pipeline& pipeline, const classify::SvmClassifier& model,
                                        const StreamInput& input, const StreamAnnotation& annotation) {
  const fs::path calibration = calibration_path(input);
  if (!fs::exists(calibration))
    throw Error(ErrorCode::kInvalidInput, calibration.string() + ": no calibration image (the empty scene; --calibration IMAGE)");
  classify::VideoSourceOptions options;
  options.pixel_size_m = input.pixel_size_m;
  const auto source = classify::open_frame_source(input.source, options, {calibration.filename().string()});
  classify::OocyteQualityCheck check(pipeline, model, classify::read_grey_image(calibration, input.pixel_size_m));
  std::vector<classify::OocyteDecision> decisions;
  cv::VideoWriter video;
  while (auto frame = source->next()) {
    const classify::OocyteFrameResult r = check.process(frame->index, frame->grey);
    if (!annotation.video.empty() || !annotation.frames_dir.empty()) {
      const cv::Mat picture = annotated(frame->grey, r);
      if (!annotation.video.empty()) {
        // OpenCV's built-in Motion-JPEG writer: needs no codec library, and every player reads it.
        if (!video.isOpened() && !video.open(annotation.video.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                                             source->fps(), picture.size(), true))
          throw Error(ErrorCode::kDataLoss, annotation.video.string() + ": could not open the video for writing");
        video.write(picture);
      }
      if (!annotation.frames_dir.empty()) {
        char name[32];
        std::snprintf(name, sizeof name, "%04zu.png", frame->index);
        if (!cv::imwrite((annotation.frames_dir / name).string(), picture))
          throw Error(ErrorCode::kDataLoss, (annotation.frames_dir / name).string() + ": could not write the frame");
      }
    }
    for (auto& d : check.take_decisions()) decisions.push_back(std::move(d));
  }
  video.release();
  for (auto& d : check.finish()) decisions.push_back(std::move(d));
  std::vector<json::Json> out;
  for (const auto& d : decisions) {
    json::Json j = classify::to_json(d, pipeline.feature_names());
    j["input"] = input.source.string();
    for (const auto& [name, value] : j["features"].items()) j[name] = value;  // by name, as for still images
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace mrnav::tools
