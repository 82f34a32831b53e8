// Connectivity on crafted masks: voxels meeting at a face, an edge or only a
// corner are one object or two depending on 6/18/26 (and 4/8 in 2D).

#include "classify/connected_components.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <tuple>

#include "core/error.hpp"
#include "tests/classify/crafted_mask.hpp"

namespace mrnav::classify {
namespace {

using testing::empty_mask;

std::size_t count(const Mask& m, Connectivity c) { return label_components(m, c).components.size(); }

TEST(ConnectedComponents, FaceEdgeCornerNeighbours) {
  Mask face = empty_mask(4, 4, 4), edge = face, corner = face;
  face(1, 1, 1) = face(2, 1, 1) = 1;
  edge(1, 1, 1) = edge(2, 2, 1) = 1;
  corner(1, 1, 1) = corner(2, 2, 2) = 1;
  EXPECT_EQ(count(face, Connectivity::k6), 1u);
  EXPECT_EQ(count(edge, Connectivity::k6), 2u);
  EXPECT_EQ(count(edge, Connectivity::k18), 1u);
  EXPECT_EQ(count(corner, Connectivity::k18), 2u);
  EXPECT_EQ(count(corner, Connectivity::k26), 1u);
}

TEST(ConnectedComponents, DiagonalChainIsOneObjectOnlyWith26) {
  // A body diagonal of 8 voxels plus a separate face-connected bar.
  Mask m = empty_mask(10, 10, 10);
  for (std::size_t t = 0; t < 8; ++t) m(t, t, t) = 1;
  for (std::size_t i = 0; i < 5; ++i) m(i, 9, 0) = 1;
  const ComponentSet c26 = label_components(m, Connectivity::k26);
  ASSERT_EQ(c26.components.size(), 2u);
  EXPECT_EQ(c26.components[0].voxel_count, 8u);  // first voxel (0,0,0) comes first in raster order
  EXPECT_EQ(c26.components[1].voxel_count, 5u);
  EXPECT_EQ(c26.components[1].runs.size(), 1u);  // one x run
  EXPECT_EQ(count(m, Connectivity::k6), 9u);
  EXPECT_EQ(count(m, Connectivity::k18), 9u);
  // Labels agree with the voxel lists.
  const Volume<std::int32_t> labels = c26.label_volume();
  for (std::size_t c = 0; c < c26.components.size(); ++c) {
    for (std::size_t idx : c26.components[c].voxels()) EXPECT_EQ(labels.voxels()[idx], static_cast<int>(c + 1));
  }
}

TEST(ConnectedComponents, UShapeMergesProvisionalLabels) {
  // Two arms that meet only at the bottom row: the raster scan sees two labels first.
  Mask m = empty_mask(5, 5, 1);
  for (std::size_t j = 0; j < 5; ++j) m(0, j, 0) = m(4, j, 0) = 1;
  for (std::size_t i = 0; i < 5; ++i) m(i, 4, 0) = 1;
  EXPECT_EQ(count(m, Connectivity::k4), 1u);
  EXPECT_EQ(label_components(m, Connectivity::k4).components[0].voxel_count, 13u);
}

TEST(ConnectedComponents, TwoDimensionalFourAndEight) {
  Mask m = empty_mask(6, 6, 1);
  m(1, 1, 0) = m(2, 2, 0) = m(3, 3, 0) = 1;
  EXPECT_EQ(count(m, Connectivity::k4), 3u);
  EXPECT_EQ(count(m, Connectivity::k8), 1u);
  EXPECT_THROW(label_components(empty_mask(3, 3, 2), Connectivity::k8), Error);
}

TEST(ConnectedComponents, DropsSmallComponentsAndRenumbers) {
  Mask m = empty_mask(8, 8, 1);
  m(0, 0, 0) = 1;                                          // 1 voxel
  for (std::size_t i = 3; i < 7; ++i) m(i, 5, 0) = 1;      // 4 voxels
  const ComponentSet c = label_components(m, Connectivity::k8, 2);
  ASSERT_EQ(c.components.size(), 1u);
  EXPECT_EQ(c.label_volume()(0, 0, 0), 0);
  EXPECT_EQ(c.label_volume()(3, 5, 0), 1);
  EXPECT_EQ(c.component_at(0, 0, 0), -1);
  EXPECT_EQ(c.component_at(4, 5, 0), 0);
}

// Breadth-first flood fill over explicit neighbour offsets, numbering
// components in raster order of their first voxel like label_components.
Volume<std::int32_t> flood_fill(const Mask& m, int max_l1, bool planar) {
  const auto& d = m.dims();
  Volume<std::int32_t> labels(m.geometry(), 0);
  std::int32_t next = 0;
  for (std::size_t start = 0; start < m.voxels().size(); ++start) {
    if (!m.voxels()[start] || labels.voxels()[start]) continue;
    labels.voxels()[start] = ++next;
    std::vector<std::size_t> queue{start};
    while (!queue.empty()) {
      const std::size_t idx = queue.back();
      queue.pop_back();
      const long i = long(idx % d[0]), j = long((idx / d[0]) % d[1]), k = long(idx / (d[0] * d[1]));
      for (int dk = planar ? 0 : -1; dk <= (planar ? 0 : 1); ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int l1 = std::abs(di) + std::abs(dj) + std::abs(dk);
            if (l1 == 0 || l1 > max_l1) continue;
            const long a = i + di, b = j + dj, c = k + dk;
            if (a < 0 || b < 0 || c < 0 || a >= long(d[0]) || b >= long(d[1]) || c >= long(d[2])) continue;
            const std::size_t n = m.linear_index(std::size_t(a), std::size_t(b), std::size_t(c));
            if (m.voxels()[n] && !labels.voxels()[n]) {
              labels.voxels()[n] = next;
              queue.push_back(n);
            }
          }
    }
  }
  return labels;
}

TEST(ConnectedComponents, RunLabellingMatchesFloodFillOnRandomMasks) {
  std::mt19937 rng(17);
  for (double density : {0.2, 0.35, 0.5}) {
    Mask m3 = empty_mask(23, 17, 9), m2 = empty_mask(41, 37, 1);
    std::bernoulli_distribution on(density);
    for (auto& v : m3.voxels()) v = on(rng);
    for (auto& v : m2.voxels()) v = on(rng);
    const std::vector<std::tuple<Mask*, Connectivity, int, bool>> cases{
        {&m3, Connectivity::k6, 1, false}, {&m3, Connectivity::k18, 2, false}, {&m3, Connectivity::k26, 3, false},
        {&m2, Connectivity::k4, 1, true}, {&m2, Connectivity::k8, 2, true}};
    for (const auto& [mask, c, l1, planar] : cases) {
      SCOPED_TRACE(::testing::Message() << "density " << density << " connectivity " << int(c));
      const ComponentSet runs = label_components(*mask, c);
      EXPECT_EQ(runs.label_volume().voxels(), flood_fill(*mask, l1, planar).voxels());
      std::size_t total = 0;
      for (const auto& comp : runs.components) total += comp.voxel_count;
      EXPECT_EQ(total, std::size_t(std::count(mask->voxels().begin(), mask->voxels().end(), 1)));
    }
  }
}

TEST(FillHoles, RingBecomesDiscAndOpenShapesStay) {
  Mask m = empty_mask(20, 20, 1);
  for (std::size_t j = 0; j < 20; ++j)
    for (std::size_t i = 0; i < 20; ++i) {
      const double r2 = (double(i) - 8) * (double(i) - 8) + (double(j) - 8) * (double(j) - 8);
      if (r2 <= 36 && r2 >= 9) m(i, j, 0) = 1;  // ring: radii 3..6 around (8, 8)
    }
  for (std::size_t j = 0; j < 6; ++j) m(17, j, 0) = m(19, j, 0) = 1;  // a slot open to the top edge
  m(18, 5, 0) = 1;
  const Mask f = fill_holes(m, Connectivity::k8);
  EXPECT_EQ(f(8, 8, 0), 1);   // the ring's hole is filled
  EXPECT_EQ(f(18, 0, 0), 0);  // the slot reaches the border: not a hole
  EXPECT_EQ(f(18, 3, 0), 0);
  EXPECT_EQ(f(0, 0, 0), 0);
  EXPECT_EQ(label_components(f, Connectivity::k8).components.size(), 2u);
}

TEST(FillHoles, HollowSphereAndDiagonalLeak) {
  Mask m = empty_mask(15, 15, 15);
  for (std::size_t k = 0; k < 15; ++k)
    for (std::size_t j = 0; j < 15; ++j)
      for (std::size_t i = 0; i < 15; ++i) {
        const double r = std::sqrt((double(i) - 7) * (double(i) - 7) + (double(j) - 7) * (double(j) - 7) + (double(k) - 7) * (double(k) - 7));
        if (r <= 6 && r >= 4) m(i, j, k) = 1;
      }
  EXPECT_EQ(fill_holes(m, Connectivity::k26)(7, 7, 7), 1);
  // A 2D box whose wall has a diagonal gap: closed for 8-connected objects
  // (the background is 4-connected), open for 4-connected ones.
  Mask box = empty_mask(7, 7, 1);
  for (std::size_t t = 1; t < 6; ++t) box(t, 1, 0) = box(t, 5, 0) = box(1, t, 0) = box(5, t, 0) = 1;
  box(5, 5, 0) = 0;  // the corner: (4, 5) and (5, 4) meet only diagonally
  EXPECT_EQ(fill_holes(box, Connectivity::k8)(3, 3, 0), 1);
  EXPECT_EQ(fill_holes(box, Connectivity::k4)(3, 3, 0), 0);
}

TEST(ConnectedComponents, ConnectivityFromInt) {
  EXPECT_EQ(connectivity_from_int(26), Connectivity::k26);
  EXPECT_THROW(connectivity_from_int(10), Error);
}

}  // namespace
}  // namespace mrnav::classify
