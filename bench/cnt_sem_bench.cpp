// Per-frame time of the cnt-sem preset (Gaussian low-pass, Kapur threshold
// with its noise floor, hole filling, 8-connected components, PC_E / P_A /
// endpoints, SVM with the built-in model) on a generated 1024 x 768 SEM frame,
// beside an OpenCV baseline of the same steps run in this process on the same
// frame: GaussianBlur (the same 11-tap kernel) + 256-bin calcHist + threshold
// (at the preset's value) + connectedComponentsWithStats (8) + moments per
// component. Both single-threaded (cv::setNumThreads(1)). Median and minimum
// wall time over the repeats, and the median of the thread's CPU time (on a
// shared machine the wall median grows with the load average, printed too).
// Usage: cnt_sem_bench [repeats=200]

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "classify/pipeline.hpp"
#include "classify/preset_cnt_sem.hpp"
#include "classify/synthetic_sem_scene.hpp"

using namespace mrnav::classify;
using Clock = std::chrono::steady_clock;

namespace {

std::string cpu_model() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

struct Timing {
  double median_ms = 0.0, min_ms = 0.0;
  double cpu_median_ms = 0.0;  // this thread's CPU time: what other processes on the machine do not add
};

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

template <typename F>
Timing time_it(int repeats, F f) {
  std::vector<double> ms, cpu;
  for (int i = 0; i < repeats; ++i) {
    const double c0 = thread_cpu_ms();
    const auto t0 = Clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    cpu.push_back(thread_cpu_ms() - c0);
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu.begin(), cpu.end());
  return {ms[ms.size() / 2], ms.front(), cpu[cpu.size() / 2]};
}

double load_average() {
  std::ifstream in("/proc/loadavg");
  double one = -1.0;
  in >> one;
  return one;
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 200;
  cv::setNumThreads(1);
  std::mt19937 rng(3);
  SemSceneOptions options;
  options.tubes_max = 4;
  SemScene scene = random_sem_scene(options, rng);
  const SemRender frame = render_sem_scene(scene, 17);
  const Pipeline pipeline = pipeline_from_name_or_file("cnt-sem");
  const SvmClassifier model = SvmClassifier::from_json(mrnav::json::parse_text(default_cnt_sem_model_text(), "built-in model"), "built-in model");

  PipelineResult result;
  const Timing ours = time_it(repeats, [&] { result = pipeline.run(frame.image, &model); });
  std::size_t cnts = 0;
  for (const auto& p : result.predictions) cnts += p.label == 1;

  const double threshold = result.segmentation.threshold;
  const cv::Mat image(static_cast<int>(frame.image.dims()[1]), static_cast<int>(frame.image.dims()[0]), CV_32F,
                      const_cast<float*>(frame.image.voxels().data()));
  std::size_t cv_objects = 0;
  const Timing opencv = time_it(repeats, [&] {
    cv::Mat smooth, mask, labels, stats, centroids, hist;
    cv::GaussianBlur(image, smooth, cv::Size(11, 11), 1.5, 1.5, cv::BORDER_REPLICATE);
    const int channels[] = {0}, bins[] = {256};
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(smooth, &lo, &hi);
    const float range[] = {static_cast<float>(lo), static_cast<float>(hi) + 1e-3f};
    const float* ranges[] = {range};
    cv::calcHist(&smooth, 1, channels, cv::Mat(), hist, 1, bins, ranges);
    cv::threshold(smooth, mask, threshold, 255.0, cv::THRESH_BINARY);
    mask.convertTo(mask, CV_8U);
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    cv_objects = 0;
    for (int l = 1; l < n; ++l) {
      if (stats.at<int>(l, cv::CC_STAT_AREA) < 20) continue;
      const cv::Rect box(stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP), stats.at<int>(l, cv::CC_STAT_WIDTH),
                         stats.at<int>(l, cv::CC_STAT_HEIGHT));
      const cv::Moments m = cv::moments(labels(box) == l, true);
      cv_objects += m.m00 > 0.0;
    }
  });

  std::cout << "cnt-sem per frame, 1024 x 768 generated SEM frame (M = " << scene.imaging.magnification << ", "
            << scene.objects.size() << " objects in truth), " << repeats << " repeats, CPU " << cpu_model() << ", load average "
            << load_average() << "\n";
  std::cout << "  mrnav cnt-sem preset (with SVM)     median " << ours.median_ms << " ms, min " << ours.min_ms << " ms, CPU time median "
            << ours.cpu_median_ms << " ms; " << result.objects.size() << " objects, " << cnts << " cnt\n";
  std::cout << "  OpenCV blur+hist+threshold+CC+moments median " << opencv.median_ms << " ms, min " << opencv.min_ms << " ms, CPU time median "
            << opencv.cpu_median_ms << " ms; " << cv_objects << " objects (no hole filling, no features beyond moments, no SVM)\n";
  std::cout << "  ratio mrnav / OpenCV (median) " << ours.median_ms / opencv.median_ms << "; target < 5 ms per frame: "
            << (ours.median_ms < 5.0 ? "met" : "NOT met") << "\n";
  return 0;
}
