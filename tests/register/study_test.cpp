// The detector-combination selection (thesis 5.2.2) on synthetic pairs with
// known transforms.

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "register/detectors.hpp"
#include "register/study.hpp"
#include "register/synthetic.hpp"
#include "tests/testing/sanitizers.hpp"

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

// IBR needs intensity extrema, and the bars' flat interiors have only noise ones: it is
// the detector that fails here. The selection must not take it, and must join a
// scale-space detector with one that finds other regions (MSER's segmented bars),
// not two that find the same blobs (Hessian- and Harris-Laplace, inter-detector
// repeatability about 0.7 here against about 0.15 for the chosen pair).
TEST(Study, EdgeOnlyStructuresGetAComplementaryDetector) {
  MRNAV_SKIP_UNDER_ASAN("five detectors on two 400x400 pairs run 230 s; Study.SmallStudyRunsEveryStage covers the code");
  try {
    make_detector("hessian-laplace");
  } catch (const Error& e) {
    GTEST_SKIP() << e.what();
  }
  StudyOptions o;
  o.detectors = {"sift", "hessian-laplace", "harris-laplace", "mser", "ibr"};
  o.evaluate = false;
  const StudyResult r = run_study(edge_pairs(2, 1), o);
  print(r);
  ASSERT_EQ(r.chosen.size(), 2u);
  EXPECT_EQ(r.ranking.back(), "ibr");
  EXPECT_EQ(std::count(r.chosen.begin(), r.chosen.end(), "ibr"), 0);
  EXPECT_EQ(std::count(r.chosen.begin(), r.chosen.end(), "mser"), 1);
  double chosen_inter = 1, similar_inter = 0;
  for (const auto& c : r.combinations) {
    if (c.detectors == r.chosen) chosen_inter = c.inter_repeatability;
    similar_inter = std::max(similar_inter, c.inter_repeatability);
  }
  EXPECT_LT(chosen_inter, 0.5 * similar_inter);
}

bool same(const StudyResult& a, const StudyResult& b) {
  if (a.chosen != b.chosen || a.ranking != b.ranking || a.detectors.size() != b.detectors.size() ||
      a.combinations.size() != b.combinations.size() || a.descriptors.size() != b.descriptors.size())
    return false;
  for (std::size_t k = 0; k < a.detectors.size(); ++k)
    if (a.detectors[k].repeatability != b.detectors[k].repeatability || a.detectors[k].features_per_mpx != b.detectors[k].features_per_mpx)
      return false;
  for (std::size_t k = 0; k < a.combinations.size(); ++k)
    if (a.combinations[k].inter_repeatability != b.combinations[k].inter_repeatability ||
        a.combinations[k].matching_score != b.combinations[k].matching_score)
      return false;
  for (std::size_t k = 0; k < a.descriptors.size(); ++k)
    if (a.descriptors[k].correct_matches != b.descriptors[k].correct_matches) return false;
  for (std::size_t k = 0; k < a.recall.size(); ++k)
    for (std::size_t i = 0; i < a.recall[k].points.size(); ++i)
      if (a.recall[k].points[i].recall != b.recall[k].points[i].recall) return false;
  return a.erms.feature == b.erms.feature && a.erms.nmi == b.erms.nmi && a.erms.mi == b.erms.mi && a.erms.cc == b.erms.cc;
}

// Bit-identical numbers with the same seed, whatever the thread count; another seed
// for the random detector changes its repeatability.
TEST(Study, ReproducibleWithAFixedSeed) {
#if defined(__SANITIZE_ADDRESS__)
  // Three full studies (every descriptor's evaluation and the area-based refinements) run past
  // 500 s under ASan; the Release suite runs this test, the edge-only study covers the code here.
  GTEST_SKIP() << "three full studies are too slow under ASan (the Release suite runs this test)";
#endif
  StudyOptions o;
  o.detectors = {"sift", "mser", "random"};
  o.descriptors = {"sift", "ncc"};
  o.max_features = 500;
  const auto pairs = synthetic_study_pairs(2, 5, 256);
  o.threads = 1;
  const StudyResult a = run_study(pairs, o);
  o.threads = 2;
  const StudyResult b = run_study(pairs, o);
  EXPECT_TRUE(same(a, b));
  ASSERT_EQ(a.erms.feature.size(), 2u);
  for (double e : a.erms.nmi) EXPECT_LT(e, 2.0);  // registered: the evaluation ran end to end
  o.seed = 2;
  const StudyResult c = run_study(pairs, o);
  EXPECT_NE(a.detectors[2].repeatability, c.detectors[2].repeatability);
  EXPECT_EQ(a.detectors[0].repeatability, c.detectors[0].repeatability);
}

// Every stage of the study (selection, descriptor evaluation, recall, E_RMS) on one small
// pair with two detectors and one descriptor: the run ASan checks (the larger studies skip there).
TEST(Study, SmallStudyRunsEveryStage) {
  StudyOptions o;
  o.detectors = {"sift", "mser"};
  o.descriptors = {"sift"};
  o.max_features = 300;
  o.threads = 2;
  const StudyResult r = run_study(synthetic_study_pairs(1, 3, 128), o);
  ASSERT_EQ(r.detectors.size(), 2u);
  ASSERT_EQ(r.chosen.size(), 2u);
  EXPECT_EQ(r.combinations.size(), 1u);
  ASSERT_EQ(r.descriptors.size(), 1u);
  EXPECT_FALSE(r.recall.empty());
  for (const auto& d : r.detectors) EXPECT_GT(d.mean_features_per_mpx, 0.0) << d.name;
}

TEST(Study, RefusesWhenNoDetectorIsInTheDensityWindow) {
  StudyOptions o;
  o.detectors = {"sift"};
  o.min_features_per_mpx = 1e6;
  o.max_features_per_mpx = 2e6;
  EXPECT_THROW(run_study(synthetic_study_pairs(1, 1, 128), o), Error);
  EXPECT_THROW(run_study({}, o), Error);
}

}  // namespace
}  // namespace mrnav::reg
