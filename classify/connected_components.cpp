#include "classify/connected_components.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

// A neighbouring row (dj, dk) already visited in raster order, and how far
// along x a run there may be offset and still touch (-1: not a neighbour).
struct RowNeighbour {
  int dj, dk, reach;
};

std::vector<RowNeighbour> row_neighbours(Connectivity c) {
  // The largest L1 length of an offset that counts as adjacent.
  const int max_l1 = c == Connectivity::k4 || c == Connectivity::k6 ? 1 : c == Connectivity::k8 || c == Connectivity::k18 ? 2 : 3;
  const bool planar = c == Connectivity::k4 || c == Connectivity::k8;
  std::vector<RowNeighbour> out;
  for (const auto& [dj, dk] : {std::pair{-1, 0}, std::pair{-1, -1}, std::pair{0, -1}, std::pair{1, -1}}) {
    if (planar && dk != 0) continue;
    const int reach = std::min(1, max_l1 - std::abs(dj) - std::abs(dk));
    if (reach >= 0) out.push_back({dj, dk, reach});
  }
  return out;
}

struct Run {
  std::size_t x0, x1;  // inclusive
  std::size_t row;     // j + ny * k
};

// The first x >= `x` below `nx` where (line[x] != 0) differs from `set`, or
// `nx`: eight bytes at a time while they are all 0 (or all 1, a filled mask's
// inside), so a frame's long background stretches cost a load per 8 pixels.
std::size_t skip_while(const std::uint8_t* line, std::size_t x, std::size_t nx, bool set) {
  const std::uint64_t same = set ? 0x0101010101010101ull : 0;
  while (x + 8 <= nx) {
    std::uint64_t word;
    std::memcpy(&word, line + x, 8);
    if (word != same) break;
    x += 8;
  }
  while (x < nx && (line[x] != 0) == set) ++x;
  return x;
}

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace

Connectivity connectivity_from_int(int neighbours) {
  switch (neighbours) {
    case 4: return Connectivity::k4;
    case 8: return Connectivity::k8;
    case 6: return Connectivity::k6;
    case 18: return Connectivity::k18;
    case 26: return Connectivity::k26;
    default:
      throw Error(ErrorCode::kInvalidInput,
                  "connectivity: " + std::to_string(neighbours) + " is not one of 4, 8 (2D) or 6, 18, 26 (3D)");
  }
}

std::vector<std::size_t> Component::voxels() const {
  std::vector<std::size_t> out;
  out.reserve(voxel_count);
  for (const VoxelRun& r : runs) {
    for (std::size_t i = 0; i < r.length; ++i) out.push_back(r.start + i);
  }
  return out;
}

ComponentSet label_components(const Mask& mask, Connectivity connectivity, std::size_t min_voxels) {
  const auto& d = mask.dims();
  if ((connectivity == Connectivity::k4 || connectivity == Connectivity::k8) && d[2] > 1) {
    throw Error(ErrorCode::kInvalidInput, "connected components: " + std::to_string(static_cast<int>(connectivity)) +
                                              "-connectivity is 2D but the mask has " + std::to_string(d[2]) + " slices");
  }
  const std::vector<RowNeighbour> neighbours = row_neighbours(connectivity);
  const std::size_t nx = d[0], ny = d[1], rows = d[1] * d[2];
  // Pass 1: runs row by row; each run joins the touching runs of earlier rows.
  std::vector<Run> runs;
  std::vector<std::size_t> row_begin(rows + 1, 0);
  std::vector<std::uint32_t> parent;
  const std::uint8_t* m = mask.voxels().data();
  for (std::size_t row = 0; row < rows; ++row) {
    row_begin[row] = runs.size();
    const std::uint8_t* line = m + row * nx;
    const std::size_t j = row % ny, k = row / ny;
    for (std::size_t x = 0; x < nx;) {
      x = skip_while(line, x, nx, false);
      if (x == nx) break;
      const std::size_t x0 = x;
      x = skip_while(line, x, nx, true);
      const auto id = static_cast<std::uint32_t>(runs.size());
      runs.push_back({x0, x - 1, row});
      parent.push_back(id);
      for (const RowNeighbour& n : neighbours) {
        const std::ptrdiff_t nj = static_cast<std::ptrdiff_t>(j) + n.dj, nk = static_cast<std::ptrdiff_t>(k) + n.dk;
        if (nj < 0 || nk < 0 || nj >= static_cast<std::ptrdiff_t>(ny)) continue;
        const std::size_t other = static_cast<std::size_t>(nj) + ny * static_cast<std::size_t>(nk);
        // `other` is an earlier row: its runs are complete and row_begin[other + 1] is set.
        const std::size_t end = row_begin[other + 1];
        for (std::size_t r = row_begin[other]; r < end; ++r) {
          const Run& o = runs[r];
          if (o.x0 > x - 1 + static_cast<std::size_t>(n.reach)) break;  // sorted by x: none further touch
          if (o.x1 + static_cast<std::size_t>(n.reach) < x0) continue;
          const std::uint32_t a = find_root(parent, id), b = find_root(parent, static_cast<std::uint32_t>(r));
          if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
      }
    }
  }
  row_begin[rows] = runs.size();
  // Pass 2: roots -> components in raster order of their first run; drop small ones.
  std::vector<std::int64_t> root_to_component(runs.size(), -1);
  std::vector<Component> found;
  for (std::uint32_t r = 0; r < runs.size(); ++r) {
    const std::uint32_t root = find_root(parent, r);
    if (root_to_component[root] < 0) {
      root_to_component[root] = static_cast<std::int64_t>(found.size());
      found.emplace_back();
    }
    Component& c = found[static_cast<std::size_t>(root_to_component[root])];
    const std::size_t length = runs[r].x1 - runs[r].x0 + 1;
    c.runs.push_back({runs[r].row * nx + runs[r].x0, length});
    c.voxel_count += length;
  }
  ComponentSet out;
  out.geometry = mask.geometry();
  for (auto& c : found) {
    if (c.voxel_count >= min_voxels) out.components.push_back(std::move(c));
  }
  return out;
}

Volume<std::int32_t> ComponentSet::label_volume() const {
  Volume<std::int32_t> labels(geometry, 0);
  std::int32_t* l = labels.voxels().data();
  for (std::size_t c = 0; c < components.size(); ++c) {
    for (const VoxelRun& r : components[c].runs) std::fill(l + r.start, l + r.start + r.length, static_cast<std::int32_t>(c + 1));
  }
  return labels;
}

int ComponentSet::component_at(std::size_t i, std::size_t j, std::size_t k) const {
  const std::size_t idx = i + geometry.dims[0] * (j + geometry.dims[1] * k);
  for (std::size_t c = 0; c < components.size(); ++c) {
    for (const VoxelRun& r : components[c].runs) {
      if (idx >= r.start && idx < r.start + r.length) return static_cast<int>(c);
    }
  }
  return -1;
}

Mask fill_holes(const Mask& mask, Connectivity foreground) {
  const Connectivity background = foreground == Connectivity::k4   ? Connectivity::k8
                                  : foreground == Connectivity::k8 ? Connectivity::k4
                                  : foreground == Connectivity::k6 ? Connectivity::k26
                                                                   : Connectivity::k6;
  Mask inverse(mask.geometry(), 0);
  for (std::size_t i = 0; i < mask.voxels().size(); ++i) inverse.voxels()[i] = mask.voxels()[i] ? 0 : 1;
  const ComponentSet regions = label_components(inverse, background);
  const auto& d = mask.dims();
  Mask out = mask;
  for (const Component& region : regions.components) {
    bool border = false;
    for (const VoxelRun& r : region.runs) {
      const std::size_t row = r.start / d[0], x0 = r.start % d[0], j = row % d[1], k = row / d[1];
      if (x0 == 0 || x0 + r.length == d[0] || j == 0 || j + 1 == d[1] || (d[2] > 1 && (k == 0 || k + 1 == d[2]))) {
        border = true;
        break;
      }
    }
    if (border) continue;
    for (const VoxelRun& r : region.runs) std::fill(out.voxels().begin() + static_cast<std::ptrdiff_t>(r.start),
                                                    out.voxels().begin() + static_cast<std::ptrdiff_t>(r.start + r.length), 1);
  }
  return out;
}

}  // namespace mrnav::classify
