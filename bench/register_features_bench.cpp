// Features per second per detector and descriptor on a 1024 x 1024 image, and
// the register-study procedure on 5 synthetic pairs (issue 9). A plain
// program: the named peer is OpenCV's SIFT (detection, and description of the
// same regions), measured in the same run; each figure is the best of 3 runs.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <opencv2/features2d.hpp>
#include <thread>

#include "register/descriptors.hpp"
#include "register/detectors.hpp"
#include "register/patch_sampler.hpp"
#include "register/study.hpp"
#include "register/synthetic.hpp"

namespace {

using Clock = std::chrono::steady_clock;

template <typename Fn>
double best_of_3(Fn fn) {
  double best = 1e30;
  for (int i = 0; i < 3; ++i) {
    const auto t0 = Clock::now();
    fn();
    best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return best;
}

}  // namespace

int main() {
  using namespace mrnav::reg;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // line by line: progress shows when redirected
  SceneOptions so;
  so.width_px = so.height_px = 1024;
  so.objects_per_side = 28;
  const SyntheticPair pair = make_synthetic_pair(render_scene(so), Eigen::Matrix3d::Identity(), 1024, 1024, {.noise_sigma = 0.03});
  cv::Mat image;
  pair.target.convertTo(image, CV_8U, 255.0);

  std::vector<cv::KeyPoint> kps;
  const double peer_detect_s = best_of_3([&] { cv::SIFT::create(4000)->detect(image, kps); });
  std::printf("peer OpenCV SIFT detect: %zu features in %.3f s = %.0f features/s\n", kps.size(), peer_detect_s, kps.size() / peer_detect_s);
  std::printf("%-16s %9s %9s %12s %10s\n", "detector", "features", "time_s", "features/s", "vs_peer");
  for (const auto& name : detector_names()) {
    const auto det = make_detector(name);
    Features f;
    const double s = best_of_3([&] { f = det->detect(image); });
    std::printf("%-16s %9zu %9.3f %12.0f %10.2f\n", name.c_str(), f.size(), s, f.size() / s, (f.size() / s) / (kps.size() / peer_detect_s));
  }

  DetectorOptions o;
  o.max_features = 2000;
  const Features regions = assign_orientations(PatchSampler(image), make_detector("sift", o)->detect(image));
  cv::Mat peer_desc;
  std::vector<cv::KeyPoint> peer_kps = kps;
  peer_kps.resize(std::min(peer_kps.size(), regions.size()));
  const double peer_desc_s = best_of_3([&] {
    std::vector<cv::KeyPoint> k = peer_kps;
    cv::SIFT::create()->compute(image, k, peer_desc);
  });
  std::printf("\npeer OpenCV SIFT compute: %zu regions in %.3f s = %.0f features/s\n", peer_kps.size(), peer_desc_s, peer_kps.size() / peer_desc_s);
  std::printf("%-22s %9s %9s %12s %10s\n", "descriptor", "rows", "time_s", "features/s", "vs_peer");
  std::vector<std::string> names = descriptor_names();
  names.push_back("sift+inverted");
  for (const auto& name : names) {
    const auto d = make_descriptor(name);
    std::size_t rows = 0;
    const double s = best_of_3([&] {
      Features f = regions;
      rows = static_cast<std::size_t>(d->compute(image, f).rows());
    });
    std::printf("%-22s %9zu %9.3f %12.0f %10.2f\n", name.c_str(), rows, s, regions.size() / s,
                (regions.size() / s) / (peer_kps.size() / peer_desc_s));
  }

  // The study on 5 synthetic pairs (400 px), every built-in detector but random, all descriptors.
  const auto pairs = synthetic_study_pairs(5, 1, 400);
  StudyOptions so_study;
  for (int threads : {1, 0}) {
    so_study.threads = threads;
    const auto t0 = Clock::now();
    const StudyResult r = run_study(pairs, so_study);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::string chosen;
    for (const auto& n : r.chosen) chosen += (chosen.empty() ? "" : "+") + n;
    std::printf("\nstudy, 5 synthetic pairs of 400 px, %zu detectors, %zu descriptors, threads %s: %.1f s wall; chose %s\n",
                r.detectors.size(), r.descriptors.size(), threads == 0 ? std::to_string(std::thread::hardware_concurrency()).c_str() : "1", s,
                chosen.c_str());
  }
  return 0;
}
