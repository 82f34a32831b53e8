// The table of named features, walked: each row has a unique name, a doc and a finite value on an
// object measured with every option on; what a row needs decides the options; a feature whose
// pass did not run, or whose reference is missing, is refused naming it.

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "classify/feature_kind.hpp"
#include "core/error.hpp"

namespace mrnav::classify {
namespace {

// A 12 x 6 bar with a gradient of values in a 20 x 20 image, and its HSV planes.
struct Bar {
  Volume<float> image;
  ColorImage hsv;
  ComponentSet set;
};

Bar make_bar() {
  VolumeGeometry g;
  g.dims = {20, 20, 1};
  g.spacing_m = {1e-6, 1e-6, 1e-6};
  Bar b{Volume<float>(g, 0.1f), {{Volume<float>(g), Volume<float>(g), Volume<float>(g)}}, {}};
  Mask m(g, 0);
  for (std::size_t j = 7; j < 13; ++j)
    for (std::size_t i = 4; i < 16; ++i) {
      m(i, j, 0) = 1;
      b.image(i, j, 0) = 0.5f + 0.02f * static_cast<float>(i + j % 2);
      b.hsv.planes[0](i, j, 0) = 30.0f + static_cast<float>(i);
      b.hsv.planes[1](i, j, 0) = 0.5f;
      b.hsv.planes[2](i, j, 0) = b.image(i, j, 0);
    }
  b.set = label_components(m, Connectivity::k8);
  return b;
}

TEST(FeatureKinds, EveryRowHasAUniqueNameAndAFiniteValueWithEveryOptionOn) {
  const Bar b = make_bar();
  FeatureOptions all = feature_options_for(feature_names(), GlcmOptions{});
  all.hsv = &b.hsv;
  EXPECT_TRUE(all.entropy && all.bending_energy && all.width_excess && all.glcm);
  ObjectFeatures f = compute_object_features(b.set, b.image, all).at(0);
  f.reference_intensity = 0.1;
  f.roi_voxels = 400;
  std::set<std::string> names;
  for (const FeatureKind& k : feature_kinds()) {
    EXPECT_TRUE(names.insert(k.name).second) << k.name;
    EXPECT_FALSE(k.doc.empty()) << k.name;
    EXPECT_EQ(find_feature(k.name), &k);
    EXPECT_TRUE(std::isfinite(feature_value(f, k.name))) << k.name;
  }
  EXPECT_EQ(feature_names().size(), feature_kinds().size());
  EXPECT_DOUBLE_EQ(feature_value(f, "size_half_roi"), 72.0 / 200.0);
  EXPECT_DOUBLE_EQ(feature_value(f, "area_mm2"), 72e-12 * 1e6);
}

TEST(FeatureKinds, TheNeedsDecideTheOptions) {
  const FeatureOptions plain = feature_options_for({"area_mm2", "roundness"});
  EXPECT_FALSE(plain.entropy || plain.bending_energy || plain.width_excess || plain.glcm);
  EXPECT_TRUE(feature_options_for({"entropy_bits"}).entropy);
  EXPECT_TRUE(feature_options_for({"bending_energy_per_mm2"}).bending_energy);
  EXPECT_TRUE(feature_options_for({"width_excess"}).width_excess);
  EXPECT_TRUE(feature_options_for({"glcm_energy"}).glcm.has_value());
  EXPECT_TRUE(is_texture_feature("glcm_contrast"));
  EXPECT_TRUE(is_color_feature("hue_std_deg"));
  EXPECT_FALSE(is_color_feature("value"));
}

TEST(FeatureKinds, MissingPassesAndReferencesAreRefusedNamingTheFeature) {
  const Bar b = make_bar();
  const ObjectFeatures f = compute_object_features(b.set, b.image, FeatureOptions{}).at(0);
  for (const char* name : {"glcm_contrast", "hue_mean_deg", "mean_intensity_rel", "size_half_roi", "no_such_feature"}) {
    try {
      feature_value(f, name);
      ADD_FAILURE() << name << " gave a value";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mrnav::classify
