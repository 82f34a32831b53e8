// The oocyte quality check (preset oocyte-om + tracking + pole split) on
// 640 x 480 synthetic frames, single-threaded, beside the OpenCV baseline of
// the issue measured in the same run on the same frames: MOG2 background
// subtraction, external contours, size and roundness per contour, and an
// RBF cv::ml::SVM (C 0.5, gamma 1, trained on the same samples). The
// issue's target: >= 1000 frames/s (the thesis needs 60).
//
// Both sides get the frames in their own format, converted before timing
// (Volume<float> for mrnav, 8-bit cv::Mat for OpenCV). Usage:
//   oocyte_om_bench [frames (300)] [passes (5)]

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <opencv2/ml.hpp>
#include <opencv2/video/background_segm.hpp>

#include "classify/oocyte_quality_check.hpp"
#include "classify/preset_oocyte_om.hpp"
#include "classify/synthetic_oocyte_stream.hpp"

using namespace mrnav;
using namespace mrnav::classify;
using Clock = std::chrono::steady_clock;

namespace {

cv::Mat to_u8(const Volume<float>& v) {
  cv::Mat m(static_cast<int>(v.dims()[1]), static_cast<int>(v.dims()[0]), CV_8U);
  for (std::size_t i = 0; i < v.voxels().size(); ++i) m.data[i] = static_cast<std::uint8_t>(std::lround(v.voxels()[i] * 255.0f));
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t frames = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 300;
  const int passes = argc > 2 ? std::atoi(argv[2]) : 5;
  const Pipeline pipeline = Pipeline::from_json(oocyte_om_pipeline_json(), "oocyte-om");
  OocyteStreamOptions train_options;
  train_options.seed = 21;
  train_options.frames = 300;
  const SyntheticOocyteStream training(train_options);
  const TrainingSet set = oocyte_training_set(pipeline, training, 2);
  const SvmClassifier model = SvmClassifier::train(set, oocyte_om_svm_parameters());

  OocyteStreamOptions options;
  options.seed = 22;
  options.frames = frames;
  const SyntheticOocyteStream stream(options);
  const Volume<float> calibration = stream.calibration();
  std::vector<Volume<float>> grey;
  std::vector<cv::Mat> u8;
  for (std::size_t k = 0; k < frames; ++k) {
    grey.push_back(stream.frame(k).grey);
    u8.push_back(to_u8(grey.back()));
  }
  const PixelRect roi = find_tube_lumen(calibration, 8);

  // mrnav: a fresh check per pass (frame indices restart).
  std::size_t decisions = 0;
  double mrnav_s = 0.0;
  for (int p = 0; p < passes; ++p) {
    OocyteQualityCheck check(pipeline, model, calibration);
    const auto t0 = Clock::now();
    for (std::size_t k = 0; k < frames; ++k) check.process(k, grey[k]);
    decisions = check.finish().size();
    mrnav_s += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  const double mrnav_fps = static_cast<double>(frames) * passes / mrnav_s;

  // OpenCV: MOG2 (learnt on the calibration frame), contours, features, cv::ml::SVM.
  cv::Ptr<cv::ml::SVM> svm = cv::ml::SVM::create();
  svm->setType(cv::ml::SVM::C_SVC);
  svm->setKernel(cv::ml::SVM::RBF);
  svm->setC(0.5);
  svm->setGamma(1.0);
  const cv::Rect lumen(static_cast<int>(roi.x0), static_cast<int>(roi.y0), static_cast<int>(roi.x1 - roi.x0 + 1), static_cast<int>(roi.y1 - roi.y0 + 1));
  const double half_roi = static_cast<double>(roi.pixels()) / 2.0;
  // The baseline's SVM learns its own features (contour area and polygon
  // perimeter) from the training stream's views matched to the truth.
  {
    cv::Ptr<cv::BackgroundSubtractorMOG2> mog = cv::createBackgroundSubtractorMOG2(500, 16.0, false);
    cv::Mat fg;
    const cv::Mat train_cal = to_u8(training.calibration());
    for (int i = 0; i < 10; ++i) mog->apply(train_cal(lumen), fg, i == 0 ? 1.0 : 0.1);
    cv::Mat samples(0, 2, CV_32F), labels(0, 1, CV_32S);
    std::vector<std::vector<cv::Point>> contours;
    for (std::size_t k = 0; k < training.frame_count(); k += 2) {
      const OocyteFrame f = training.frame(k);
      mog->apply(to_u8(f.grey)(lumen), fg, 0.0);
      cv::findContours(fg, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      for (const auto& c : contours) {
        const cv::Moments m = cv::moments(c);
        if (m.m00 < 20.0) continue;
        const double cx = m.m10 / m.m00 + lumen.x, cy = m.m01 / m.m00 + lumen.y;
        for (const OocyteTruth& t : f.objects) {
          if (!t.fully_in_view || std::hypot(t.centroid_px[0] - cx, t.centroid_px[1] - cy) > 20.0) continue;
          const double perimeter = cv::arcLength(c, true);
          cv::Mat row = (cv::Mat_<float>(1, 2) << static_cast<float>(m.m00 / half_roi),
                         static_cast<float>(18.0 * 4.0 * std::numbers::pi * m.m00 / (perimeter * perimeter)));
          samples.push_back(row);
          labels.push_back(t.class_name == "viable" ? 1 : 0);
        }
      }
    }
    svm->train(samples, cv::ml::ROW_SAMPLE, labels);
  }
  const cv::Mat cal8 = to_u8(calibration);
  std::size_t cv_objects = 0, cv_viable = 0;
  double opencv_s = 0.0;
  for (int p = 0; p < passes; ++p) {
    cv::Ptr<cv::BackgroundSubtractorMOG2> mog = cv::createBackgroundSubtractorMOG2(500, 16.0, false);
    cv::Mat fg;
    for (int i = 0; i < 10; ++i) mog->apply(cal8(lumen), fg, i == 0 ? 1.0 : 0.1);
    const auto t0 = Clock::now();
    std::vector<std::vector<cv::Point>> contours;
    for (std::size_t k = 0; k < frames; ++k) {
      mog->apply(u8[k](lumen), fg, 0.0);  // the learnt background, like a calibration
      cv::findContours(fg, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      for (const auto& c : contours) {
        const double area = cv::contourArea(c);
        if (area < 20.0) continue;
        const double perimeter = cv::arcLength(c, true);
        cv::Mat row = (cv::Mat_<float>(1, 2) << static_cast<float>(area / half_roi),
                       static_cast<float>(18.0 * 4.0 * std::numbers::pi * area / (perimeter * perimeter)));
        ++cv_objects;
        cv_viable += svm->predict(row) > 0.5f ? 1 : 0;
      }
    }
    opencv_s += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  const double opencv_fps = static_cast<double>(frames) * passes / opencv_s;
  std::printf("oocyte-om, 640x480, %zu frames x %d passes, single thread\n", frames, passes);
  std::printf("  mrnav  preset + tracking + poles: %8.0f frames/s (%.3f ms/frame), %zu tracked decisions per pass\n", mrnav_fps,
              1e3 / mrnav_fps, decisions);
  std::printf("  opencv MOG2 + contours + ml::SVM: %8.0f frames/s (%.3f ms/frame), %zu objects per pass (%zu viable)\n", opencv_fps,
              1e3 / opencv_fps, cv_objects / static_cast<std::size_t>(passes), cv_viable / static_cast<std::size_t>(passes));
  std::printf("  ratio mrnav / opencv: %.2f  (target >= 1000 frames/s: %s)\n", mrnav_fps / opencv_fps, mrnav_fps >= 1000.0 ? "met" : "NOT met");
  return 0;
}
