// Border objects' necks cut before labelling (classify/border_detach.hpp): crafted masks whose
// components are counted by hand.

#include <gtest/gtest.h>

#include <algorithm>

#include "classify/border_detach.hpp"
#include "core/error.hpp"
#include "tests/classify/crafted_mask.hpp"

namespace mrnav::classify {
namespace {

using testing::box;
using testing::empty_mask;

std::vector<std::size_t> sizes(const ComponentSet& s) {
  std::vector<std::size_t> out;
  for (const Component& c : s.components) out.push_back(c.voxel_count);
  return out;
}

// "Air" along the x = 0 face (x 0..3), a 5 x 5 x 5 "artifact" at x 10..14, joined by a one-voxel neck
// along x (x 4..9, y 10, z 4), and a 3 x 3 x 3 object on its own.
Mask air_neck_artifact(std::size_t neck_width_y) {
  Mask m = empty_mask(20, 20, 9);
  box(m, 0, 3, 0, 19, 0, 8);                               // 4 x 20 x 9 = 720
  box(m, 4, 9, 10, 10 + neck_width_y - 1, 4, 4);            // the neck
  box(m, 10, 14, 8, 12, 2, 6);                             // 125
  box(m, 16, 18, 1, 3, 1, 3);                              // 27, touches nothing
  return m;
}

TEST(BorderDetach, AOneVoxelNeckIsCutAndTheArtifactKeepsItsVoxels) {
  const Mask m = air_neck_artifact(1);
  // Plain 26-connected labelling: air + neck + artifact is one object.
  EXPECT_EQ(sizes(label_components(m, Connectivity::k26)), (std::vector<std::size_t>{720 + 6 + 125, 27}));
  EXPECT_EQ(sizes(label_components_detached(m, Connectivity::k26, 1, 0)), sizes(label_components(m, Connectivity::k26)));
  // Radius 1: the neck does not survive the in-plane erosion; the eroded artifact (x 11..13, y 9..11,
  // all 5 slices) grows back by one step to exactly its 5 x 5 x 5 (the neck voxel at x 9 is two steps
  // from the eroded core), and the neck stays with the air. Raster order of the first voxels: air,
  // then the object at (16, 1, 1), then the artifact.
  const ComponentSet d = label_components_detached(m, Connectivity::k26, 1, 1);
  EXPECT_EQ(sizes(d), (std::vector<std::size_t>{720 + 6, 27, 125}));
  // The same with a minimum size: the 27-voxel object goes, the split artifact stays.
  EXPECT_EQ(sizes(label_components_detached(m, Connectivity::k26, 100, 1)), (std::vector<std::size_t>{726, 125}));
}

TEST(BorderDetach, ANeckAsWideAsTheErosionIsKept) {
  // A neck 3 voxels wide in plane keeps its middle line through a radius-1 erosion: nothing is cut.
  const Mask m = air_neck_artifact(3);
  EXPECT_EQ(sizes(label_components_detached(m, Connectivity::k26, 1, 1)), sizes(label_components(m, Connectivity::k26)));
  // Radius 2 cuts it.
  EXPECT_EQ(label_components_detached(m, Connectivity::k26, 1, 2).components.size(), 3u);
}

TEST(BorderDetach, ObjectsAwayFromTheBorderAndThinSlicesAreUntouched) {
  // No border object: the labelling is label_components'.
  Mask m = empty_mask(12, 12, 5);
  box(m, 2, 4, 2, 4, 1, 3);
  box(m, 5, 5, 5, 5, 2, 2);  // corner neighbour of the first: one object under 26
  box(m, 8, 9, 8, 9, 2, 2);
  EXPECT_EQ(sizes(label_components_detached(m, Connectivity::k26, 1, 2)), sizes(label_components(m, Connectivity::k26)));
  // The erosion is in plane: a one-slice-thin artifact (5 x 5 x 1) joined to the air by a neck
  // still splits off with exactly its voxels (a 3D erosion would remove it).
  Mask thin = empty_mask(20, 20, 5);
  box(thin, 0, 3, 0, 19, 0, 4);   // 400
  box(thin, 4, 9, 10, 10, 2, 2);  // neck, 6
  box(thin, 10, 14, 8, 12, 2, 2); // 25
  EXPECT_EQ(sizes(label_components_detached(thin, Connectivity::k26, 1, 1)), (std::vector<std::size_t>{406, 25}));
  // A 2D (one-slice) mask with 8-connectivity.
  Mask flat = empty_mask(20, 20, 1);
  box(flat, 0, 3, 0, 19, 0, 0);
  box(flat, 4, 9, 10, 10, 0, 0);
  box(flat, 10, 14, 8, 12, 0, 0);
  EXPECT_EQ(sizes(label_components_detached(flat, Connectivity::k8, 1, 1)), (std::vector<std::size_t>{86, 25}));
  EXPECT_THROW(label_components_detached(flat, Connectivity::k8, 1, -1), Error);
}

}  // namespace
}  // namespace mrnav::classify
