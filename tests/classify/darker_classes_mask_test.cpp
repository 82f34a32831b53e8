// em_segment's darker_classes_masked guard (docs/classify.md "Bright-fluid and thick-slice
// contrasts"): a reference class as wide as its distance from the air keeps the voids in the tissue
// under the 4-sigma rule; the Bayes split against the darker classes masks them. Where the 4-sigma
// band does not reach the air class, the mask is the same bit for bit.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "classify/pipeline.hpp"

namespace mrnav::classify {
namespace {

constexpr double kVoidRadiusVoxels = 4.0;

// 64 x 64 x 24 voxels of 1 mm: magnitude noise in air (sigma 0.0015 per channel), a box body of
// tissue N(mean, texture_sigma), a void of air noise at its centre with a bright half-shell beside it
// (the pile-up of a susceptibility artifact).
Volume<float> textured_body(double tissue_mean, double texture_sigma, unsigned seed) {
  VolumeGeometry g;
  g.dims = {64, 64, 24};
  g.spacing_m = Eigen::Vector3d::Constant(1e-3);
  Volume<float> v(g, 0.0f);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.0015), texture(0.0, texture_sigma);
  const Eigen::Vector3d centre(32.0, 32.0, 12.0);
  for (std::size_t k = 0; k < 24; ++k)
    for (std::size_t j = 0; j < 64; ++j)
      for (std::size_t i = 0; i < 64; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(double(i), double(j), double(k)) - centre;
        const bool body = i >= 12 && i < 52 && j >= 12 && j < 52 && k >= 4 && k < 20;
        double value = std::hypot(noise(rng), noise(rng));
        if (body && d.norm() > kVoidRadiusVoxels) value = std::max(0.0, tissue_mean + texture(rng));
        if (body && d.norm() > kVoidRadiusVoxels && d.norm() <= kVoidRadiusVoxels + 1.5 && d.x() > 0.0) value = 4.0 * tissue_mean;
        v(i, j, k) = static_cast<float>(value);
      }
  return v;
}

Pipeline segmentation(bool darker_classes_masked) {
  json::Json j = json::parse_text(R"({"pipeline": "t", "version": 1, "nodes": [
    {"name": "volume", "op": "input"},
    {"name": "segment", "op": "em_segment", "inputs": {"image": "volume"},
     "params": {"classes": 3, "mask": "outliers", "reference": "heaviest_signal", "separation_sigmas": 4.0}},
    {"name": "objects", "op": "connected_components", "inputs": {"mask": "segment"}, "params": {"connectivity": 26, "min_volume_mm3": 4.0}},
    {"name": "features", "op": "features", "inputs": {"objects": "objects", "image": "volume"}, "params": {"features": ["log10_volume_mm3"]}}]})",
                                  "test");
  j["nodes"][1]["params"]["darker_classes_masked"] = darker_classes_masked;
  return Pipeline::from_json(j, "test");
}

// The object inside the body whose centroid is within 2 voxels of the void's centre, or nullptr
// (the air around the body has its centroid there too).
const ObjectFeatures* object_at_void(const PipelineResult& r) {
  for (const ObjectFeatures& o : r.objects)
    if (!o.touches_border && (o.centroid_patient_m - Eigen::Vector3d(32e-3, 32e-3, 12e-3)).norm() < 2e-3) return &o;
  return nullptr;
}

TEST(DarkerClassesMasked, WideTissueClassNoLongerHidesTheVoid) {
  // Tissue 0.03 +- 0.012: 4 sigma below its mean is -0.018, past the air (~0.002).
  const Volume<float> v = textured_body(0.03, 0.012, 5);
  const PipelineResult without = segmentation(false).run(v);
  ASSERT_TRUE(without.segmentation.gmm.has_value());
  const GaussianClass& ref = without.segmentation.gmm->classes[without.segmentation.reference_class];
  ASSERT_LE(ref.mean - 4.0 * ref.sigma, without.segmentation.gmm->classes[0].mean);
  // Only the bright half-shell is masked: the object near the centre, if any, is the shell alone,
  // whose centroid lies off the void's centre.
  EXPECT_EQ(object_at_void(without), nullptr);
  const PipelineResult with = segmentation(true).run(v);
  const ObjectFeatures* o = object_at_void(with);
  ASSERT_NE(o, nullptr);
  // Void (radius 4 voxels: 268 mm^3) plus half-shell (4..5.5 voxels: 214 mm^3); on the voxel grid
  // and with the texture's low voxels beside it (~2.5 sigma low falls to the air class) within 10 %.
  const double void_mm3 = 4.0 / 3.0 * M_PI * std::pow(kVoidRadiusVoxels, 3);
  const double shell_mm3 = 2.0 / 3.0 * M_PI * (std::pow(kVoidRadiusVoxels + 1.5, 3) - std::pow(kVoidRadiusVoxels, 3));
  EXPECT_NEAR(o->volume_m3 * 1e9, void_mm3 + shell_mm3, 0.1 * (void_mm3 + shell_mm3));
  // The air around the body is masked too, one object at the edge of the field of view.
  std::size_t border = 0;
  for (const ObjectFeatures& b : with.objects) border += b.touches_border;
  EXPECT_EQ(border, 1u);
}

TEST(DarkerClassesMasked, NarrowTissueClassKeepsItsMaskBitForBit) {
  // Tissue 0.03 +- 0.003: 4 sigma below it is 0.018, well above the air class.
  const Volume<float> v = textured_body(0.03, 0.003, 6);
  const PipelineResult without = segmentation(false).run(v), with = segmentation(true).run(v);
  EXPECT_EQ(without.segmentation.masked_voxels, with.segmentation.masked_voxels);
  ASSERT_EQ(without.objects.size(), with.objects.size());
  for (std::size_t i = 0; i < with.objects.size(); ++i) EXPECT_EQ(without.objects[i].voxel_count, with.objects[i].voxel_count);
  ASSERT_NE(object_at_void(with), nullptr);  // the 4-sigma rule finds this void by itself
}

}  // namespace
}  // namespace mrnav::classify
