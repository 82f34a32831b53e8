// The detector-combination selection (thesis 5.2.2) on synthetic pairs with
// known transforms.

#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgproc.hpp>

#include "register/study.hpp"
#include "register/synthetic.hpp"

namespace mrnav::reg {
namespace {

void print(const StudyResult& r) {
  for (const auto& d : r.detectors)
    std::cout << d.name << ": repeatability " << d.mean_repeatability << ", " << d.mean_features_per_mpx << " /Mpx" << (d.kept ? "" : " (dropped)") << "\n";
  for (const auto& c : r.combinations)
    std::cout << c.detectors[0] << "+" << c.detectors[1] << ": inter " << c.inter_repeatability << ", rank " << c.rank_score
              << (c.matched ? ", matching " + std::to_string(c.mean_matching_score) + " correct " + std::to_string(c.total_correct) : "") << "\n";
  std::cout << "chosen:";
  for (const auto& n : r.chosen) std::cout << " " << n;
  std::cout << "\n";
}

// Edge-only structures: long bars (straight edges, four corners each far apart) in
// one half, rounded blobs in the other.
std::vector<StudyPair> edge_pairs(int count, unsigned seed) {
  std::vector<StudyPair> pairs = synthetic_study_pairs(count, seed);
  for (int i = 0; i < count; ++i) {
    SceneOptions so;
    so.width_px = so.height_px = 400;
    so.objects_per_side = 10;
    so.seed = seed * 1000 + static_cast<unsigned>(i);
    cv::Mat scene = render_scene(so);
    cv::Mat bars = cv::Mat::zeros(400, 200, CV_32F);
    for (int k = 0; k < 6; ++k)
      cv::rectangle(bars, cv::Rect(10 + 31 * k, 10 + 13 * (k % 3), 14, 330 - 20 * (k % 2)), cv::Scalar(k % 2 ? 0.8 : -0.6), cv::FILLED);
    bars.copyTo(scene(cv::Rect(200, 0, 200, 400)));
    ModalityEffects e;
    e.noise_sigma = 0.03;
    e.dilation_x_px = e.dilation_y_px = 1;
    const SyntheticPair p = make_synthetic_pair(scene, pairs[static_cast<std::size_t>(i)].T_base_target, 400, 400, e);
    pairs[static_cast<std::size_t>(i)] = {"edges-" + std::to_string(i + 1), p.base, p.target, p.T_base_target};
  }
  return pairs;
}

TEST(Study, Explore) {
  StudyOptions o;
  o.detectors = {"sift", "surf", "hessian-laplace", "mser", "harris-laplace", "ibr", "salient"};
  o.evaluate = false;
  print(run_study(synthetic_study_pairs(3, 1), o));
  print(run_study(edge_pairs(3, 1), o));
}

}  // namespace
}  // namespace mrnav::reg
