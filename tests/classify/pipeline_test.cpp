// Pipeline graphs: JSON round trip, refusal of bad graphs, and runs of the
// capsule-mri preset (without a model) on synthetic volumes with known
// capsule positions, plus a 2D graph.

#include "classify/pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "classify/synthetic_capsule_scene.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

json::Json graph(const std::string& nodes) {
  return json::parse_text(R"({"pipeline": "t", "version": 1, "nodes": )" + nodes + "}", "test");
}

void expect_refused(const json::Json& g, const std::string& fragment) {
  try {
    Pipeline::from_json(g, "p.json");
    FAIL() << "accepted: " << g.dump();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("p.json"), std::string::npos) << e.what();
  }
}

TEST(Pipeline, PresetRoundTrips) {
  const Pipeline p = pipeline_from_name_or_file("capsule-mri");
  EXPECT_EQ(p.name(), "capsule-mri");
  EXPECT_EQ(p.feature_names(), (std::vector<std::string>{"log10_volume_mm3", "mean_intensity_rel"}));
  EXPECT_TRUE(p.has_classifier());
  const json::Json saved = p.to_json();
  EXPECT_EQ(Pipeline::from_json(saved, "saved").to_json(), saved);
  EXPECT_THROW(pipeline_from_name_or_file("cnt-sem-typo"), Error);
}

TEST(Pipeline, RefusesBadGraphs) {
  expect_refused(graph(R"([{"name": "in", "op": "input"},
    {"name": "a", "op": "gaussian", "inputs": {"image": "b"}},
    {"name": "b", "op": "gaussian", "inputs": {"image": "a"}}])"), "cycle");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "a", "op": "gaussian", "inputs": {"image": "nowhere"}}])"),
                 "unknown node \"nowhere\"");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "a", "op": "watershed", "inputs": {"image": "in"}}])"),
                 "unknown op");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "m", "op": "threshold", "inputs": {"image": "in"}},
    {"name": "c", "op": "connected_components", "inputs": {"mask": "in"}}])"), "wants mask");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "a", "op": "gaussian", "inputs": {"image": "in"},
    "params": {"sigma": 2}}])"), "sigma");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "a", "op": "gaussian"}])"), "missing input");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "in2", "op": "input"}])"), "exactly one input");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "in", "op": "gaussian", "inputs": {"image": "in"}}])"),
                 "duplicate");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "m", "op": "threshold", "inputs": {"image": "in"},
    "params": {"method": "fixed"}}])"), "value");
  expect_refused(graph(R"([{"name": "in", "op": "input"}, {"name": "m", "op": "threshold", "inputs": {"image": "in"}},
    {"name": "c", "op": "connected_components", "inputs": {"mask": "m"}},
    {"name": "f", "op": "features", "inputs": {"objects": "c", "image": "in"}, "params": {"features": ["colour"]}}])"),
                 "unknown feature");
}

// The component whose centroid is nearest to `p`, and that distance.
std::pair<std::size_t, double> nearest(const PipelineResult& r, const Eigen::Vector3d& p) {
  std::pair<std::size_t, double> best{0, 1e9};
  for (std::size_t i = 0; i < r.objects.size(); ++i) {
    const double d = (r.objects[i].centroid_patient_m - p).norm();
    if (d < best.second) best = {i, d};
  }
  return best;
}

TEST(Pipeline, CapsulePresetFindsKnownCapsules) {
  const Pipeline p = pipeline_from_name_or_file("capsule-mri");
  std::mt19937 rng(21);
  for (int trial = 0; trial < 4; ++trial) {
    SCOPED_TRACE(trial);
    const SyntheticScene scene = random_scene(default_scene_geometry(), 2, 3, rng);
    ASSERT_EQ(scene.capsules.size(), 2u);
    const PipelineResult r = p.run(render_scene(scene, 50 + trial));
    ASSERT_TRUE(r.segmentation.gmm && r.segmentation.gmm->converged());
    // The tissue level (1000) is the reference; noise sigma 30 moves the mean of ~450k voxels by < 1.
    EXPECT_NEAR(r.segmentation.reference_intensity, 1000.0, 5.0);
    for (const auto& c : scene.capsules) {
      const auto [index, distance] = nearest(r, c.center_m);
      // The synthetic artifact is symmetric about the centre: its centroid is
      // within half a voxel (0.5 mm) up to noise in the rim's edge voxels.
      EXPECT_LT(distance, 0.7e-3);
      // Void plus rim lobes (|cos| > 0.55 covers 45 % of the shell). Voxels
      // partly in the void or rim are masked once they leave the tissue's
      // 4 sigma band (> 12-15 % void or rim), so the mask reaches up to half
      // a voxel (0.5 mm) past the sharp edges: the volume lies between the
      // sharp one and the one dilated by 0.5 mm (10 % margin for noise and
      // the dilated cone edges).
      const auto artifact_m3 = [&](double grow_m) {
        const double r0 = c.void_radius_m + grow_m, r1 = c.void_radius_m + c.rim_thickness_m + grow_m;
        return 4.0 / 3.0 * M_PI * (r0 * r0 * r0 + 0.45 * (r1 * r1 * r1 - r0 * r0 * r0));
      };
      EXPECT_GT(r.objects[index].volume_m3, 0.9 * artifact_m3(0.0));
      EXPECT_LT(r.objects[index].volume_m3, 1.1 * artifact_m3(0.5e-3));
    }
    // The air around the phantom is one object touching the border.
    std::size_t border = 0;
    for (const auto& o : r.objects) border += o.touches_border;
    EXPECT_EQ(border, 1u);
  }
}

TEST(Pipeline, PhantomWithoutObjectsYieldsNone) {
  SyntheticScene scene;
  scene.geometry = default_scene_geometry();
  scene.phantom_half_size_m = Eigen::Vector3d::Constant(1.0);  // fills the field of view: no air
  const PipelineResult r = pipeline_from_name_or_file("capsule-mri").run(render_scene(scene, 9));
  EXPECT_TRUE(r.objects.empty()) << r.objects.size() << " objects, " << r.segmentation.masked_voxels << " voxels masked";
}

TEST(Pipeline, RefusesBadVolumes) {
  const Pipeline p = pipeline_from_name_or_file("capsule-mri");
  Volume<float> constant(default_scene_geometry(), 7.0f), with_nan = constant;
  with_nan(3, 4, 5) = std::nanf("");
  with_nan(0, 0, 0) = 1.0f;
  EXPECT_THROW(p.run(Volume<float>()), Error);
  EXPECT_THROW(p.run(constant), Error);
  EXPECT_THROW(p.run(with_nan), Error);
}

TEST(Pipeline, TwoDimensionalGraph) {
  const Pipeline p = Pipeline::from_json(graph(R"([{"name": "in", "op": "input"},
    {"name": "smooth", "op": "median", "inputs": {"image": "in"}, "params": {"radius_voxels": 1}},
    {"name": "seg", "op": "threshold", "inputs": {"image": "smooth"}, "params": {"method": "kapur"}},
    {"name": "filled", "op": "fill_holes", "inputs": {"mask": "seg"}, "params": {"connectivity": 8}},
    {"name": "cc", "op": "connected_components", "inputs": {"mask": "filled"}, "params": {"connectivity": 8, "min_voxels": 20}},
    {"name": "f", "op": "features", "inputs": {"objects": "cc", "image": "in"}, "params": {"features": ["area_mm2", "roundness", "pc_e"]}}])"),
                                         "2d");
  VolumeGeometry g;
  g.dims = {128, 128, 1};
  g.spacing_m = Eigen::Vector3d(1e-4, 1e-4, 1e-4);
  Volume<float> img(g, 10.0f);
  std::mt19937 rng(4);
  std::normal_distribution<float> n(0.0f, 2.0f);
  for (std::size_t j = 0; j < 128; ++j)
    for (std::size_t i = 0; i < 128; ++i) {
      const double dx = double(i) - 40, dy = double(j) - 60;
      const double ex = double(i) - 95, ey = (double(j) - 60) / 6.0;
      if (dx * dx + dy * dy <= 400 && dx * dx + dy * dy > 16) img(i, j, 0) = 100.0f;  // disc r = 20 px with a hole r = 4
      if (ex * ex + ey * ey <= 9) img(i, j, 0) = 100.0f;    // needle 3 x 18 px
      img(i, j, 0) += n(rng);
    }
  const PipelineResult r = p.run(img);
  ASSERT_EQ(r.objects.size(), 2u);
  // Area in mm^2 (0.1 mm pixels) of the whole disc: fill_holes closed the hole.
  EXPECT_NEAR(r.feature_rows[0][0], M_PI * 400 * 0.01, 0.03 * M_PI * 400 * 0.01);
  // Thresholding a noisy edge roughens the contour (measured R2D 0.93 here, 0.99 without noise).
  EXPECT_NEAR(r.feature_rows[0][1], 1.0, 0.1);
  EXPECT_GT(r.feature_rows[1][2], 0.9);  // the needle is elongated
}

}  // namespace
}  // namespace mrnav::classify
