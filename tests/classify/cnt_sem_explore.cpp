#include <gtest/gtest.h>
#include <chrono>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include "classify/pipeline.hpp"
#include "classify/sem_ground_truth.hpp"
#include "classify/filters.hpp"
#include "classify/threshold.hpp"
#include "classify/histogram.hpp"
#include "classify/object_features.hpp"
namespace mrnav::classify {
TEST(Explore, Scenes) {
  const Pipeline p = pipeline_from_name_or_file("cnt-sem");
  std::mt19937 rng(7);
  SemSceneOptions o;
  std::map<std::string, std::pair<int,int>> found;  // kind -> (detected, total)
  int noise = 0;
  for (int s = 0; s < 30; ++s) {
    SemScene sc = s % 10 == 9 ? bare_substrate_scene(o, rng) : random_sem_scene(o, rng);
    auto t0 = std::chrono::steady_clock::now();
    SemRender r = render_sem_scene(sc, 100 + s);
    auto t1 = std::chrono::steady_clock::now();
    PipelineResult res = p.run(r.image);
    auto t2 = std::chrono::steady_clock::now();
    auto m = match_truth_objects(res.components, r.truth_labels);
    std::vector<int> hit(r.objects.size(), 0);
    for (std::size_t c = 0; c < m.size(); ++c) { if (m[c] < 0) ++noise; else hit[m[c]]++; }
    for (std::size_t i = 0; i < r.objects.size(); ++i) { auto& f = found[r.objects[i].kind]; f.second++; f.first += hit[i] > 0; }
    std::cout << "scene " << s << " M=" << sc.imaging.magnification << " dwell=" << sc.imaging.dwell_time_s*1e6 << "us objs=" << r.objects.size()
              << " comps=" << res.components.components.size() << " thr=" << res.segmentation.threshold
              << " render " << std::chrono::duration<double,std::milli>(t1-t0).count() << "ms run " << std::chrono::duration<double,std::milli>(t2-t1).count() << "ms\n";
    for (std::size_t c = 0; c < m.size(); ++c) {
      std::cout << "   comp " << c << " n=" << res.objects[c].voxel_count << " pce=" << res.feature_rows[c][0] << " pa_um=" << res.feature_rows[c][1]*1e3
                << " truth=" << (m[c] >= 0 ? r.objects[m[c]].kind + (r.objects[m[c]].isolated ? "" : "(ni)") : "-") << "\n";
    }
    if (s < 4) {
      cv::Mat img(768, 1024, CV_32F, r.image.voxels().data());
      cv::Mat u8; img.convertTo(u8, CV_8U);
      cv::imwrite("/tmp/cnt_scene" + std::to_string(s) + ".png", u8);
    }
  }
  for (auto& [k, v] : found) std::cout << k << ": " << v.first << "/" << v.second << "\n";
  std::cout << "noise components: " << noise << "\n";
}
TEST(Explore, Timing) {
  std::mt19937 rng(7);
  SemSceneOptions o;
  SemScene sc = random_sem_scene(o, rng);
  SemRender r = render_sem_scene(sc, 3);
  auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  for (int rep = 0; rep < 12; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    auto range = require_segmentable(r.image.voxels(), "x");
    auto t1 = std::chrono::steady_clock::now();
    Volume<float> s = gaussian_filter_voxels(r.image, 1.5);
    auto t2 = std::chrono::steady_clock::now();
    auto h = make_histogram(s.voxels(), 256, "x");
    auto t3 = std::chrono::steady_clock::now();
    auto k = kapur_threshold(h); auto lv = robust_level(h);
    double thr = std::max(k.threshold, lv.median + 5 * lv.sigma);
    Mask m(s.geometry(), 0);
    for (std::size_t i = 0; i < m.voxels().size(); ++i) m.voxels()[i] = s.voxels()[i] > thr;
    auto t4 = std::chrono::steady_clock::now();
    Mask f = fill_holes(m, Connectivity::k8);
    auto t5 = std::chrono::steady_clock::now();
    ComponentSet cs = label_components(f, Connectivity::k8, 6);
    auto t6 = std::chrono::steady_clock::now();
    FeatureOptions fo; fo.entropy = false; fo.bending_energy = false;
    auto feats = compute_object_features(cs, r.image, fo);
    auto t7 = std::chrono::steady_clock::now();
    std::cout << "range " << ms(t0,t1) << " gauss " << ms(t1,t2) << " hist " << ms(t2,t3) << " thr " << ms(t3,t4) << " fill " << ms(t4,t5)
              << " cc " << ms(t5,t6) << " feat " << ms(t6,t7) << " kapur=" << k.threshold << " floor=" << lv.median + 5*lv.sigma << " med " << lv.median << " sig " << lv.sigma << "\n";
  }
}
}
#include "register/sem_tiff_reader.hpp"
namespace mrnav::classify {
TEST(Explore, Real) {
  for (std::string f : {"rsciio_test_tiff_Zeiss_SEM_1k.tif", "rsciio_test_tiff_Zeiss_SEM_512pix.tif"}) {
    auto scan = reg::read_sem_tiff("/work/shared/data/sem/" + f);
    double lo, hi; cv::minMaxLoc(scan.image.pixels, &lo, &hi);
    std::cout << f << " " << scan.image.pixels.cols << "x" << scan.image.pixels.rows << " px " << scan.image.geometry.pixel_width_m << " range " << lo << " " << hi << "\n";
    cv::Mat u8; scan.image.pixels.convertTo(u8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
    cv::imwrite("/tmp/" + f + ".png", u8);
  }
}
}
