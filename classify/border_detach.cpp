#include "classify/border_detach.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

// Neighbour offsets (di, dj, dk) of a connectivity, without the centre.
std::vector<std::array<int, 3>> offsets(Connectivity c, bool planar) {
  std::vector<std::array<int, 3>> out;
  for (int dk = planar ? 0 : -1; dk <= (planar ? 0 : 1); ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const int n = std::abs(di) + std::abs(dj) + std::abs(dk);
        if (n == 0) continue;
        const bool in = c == Connectivity::k26 || c == Connectivity::k8 ? true
                        : c == Connectivity::k18                        ? n <= 2
                                                                        : n == 1;  // 6, 4
        if (in) out.push_back({di, dj, dk});
      }
  return out;
}

// One in-plane erosion step by the 3 x 3 square, separable (x, then y), row by row so that every pass
// reads contiguous memory. Outside the volume counts as foreground, so the edge erodes nothing.
void erode_in_plane(std::vector<std::uint8_t>& m, const std::array<std::size_t, 3>& d) {
  const std::size_t nx = d[0], ny = d[1], rows = d[1] * d[2];
  std::vector<std::uint8_t> tmp(m.size());
  for (std::size_t r = 0; r < rows; ++r) {
    const std::uint8_t* in = m.data() + r * nx;
    std::uint8_t* out = tmp.data() + r * nx;
    if (nx == 1) {
      out[0] = in[0];
      continue;
    }
    out[0] = in[0] & in[1];
    for (std::size_t i = 1; i + 1 < nx; ++i) out[i] = in[i - 1] & in[i] & in[i + 1];
    out[nx - 1] = in[nx - 2] & in[nx - 1];
  }
  for (std::size_t r = 0; r < rows; ++r) {
    const std::size_t j = r % ny;
    const std::uint8_t* mid = tmp.data() + r * nx;
    const std::uint8_t* lo = j > 0 ? mid - nx : mid;
    const std::uint8_t* hi = j + 1 < ny ? mid + nx : mid;
    std::uint8_t* out = m.data() + r * nx;
    for (std::size_t i = 0; i < nx; ++i) out[i] = lo[i] & mid[i] & hi[i];
  }
}

// Components of a label volume (0 = none), numbered in raster order of their first voxel.
ComponentSet from_labels(const Volume<std::int32_t>& labels, std::size_t min_voxels) {
  const auto& d = labels.dims();
  const std::int32_t* l = labels.voxels().data();
  std::vector<std::int64_t> index;  // label -> position in `found`
  std::vector<Component> found;
  for (std::size_t row = 0; row < d[1] * d[2]; ++row) {
    const std::size_t base = row * d[0];
    for (std::size_t x = 0; x < d[0];) {
      const std::int32_t v = l[base + x];
      std::size_t end = x + 1;
      while (end < d[0] && l[base + end] == v) ++end;
      if (v > 0) {
        if (index.size() <= static_cast<std::size_t>(v)) index.resize(static_cast<std::size_t>(v) + 1, -1);
        if (index[static_cast<std::size_t>(v)] < 0) {
          index[static_cast<std::size_t>(v)] = static_cast<std::int64_t>(found.size());
          found.emplace_back();
        }
        Component& c = found[static_cast<std::size_t>(index[static_cast<std::size_t>(v)])];
        c.runs.push_back({base + x, end - x});
        c.voxel_count += end - x;
      }
      x = end;
    }
  }
  ComponentSet out;
  out.geometry = labels.geometry();
  for (Component& c : found)
    if (c.voxel_count >= min_voxels) out.components.push_back(std::move(c));
  return out;
}

// On the in-plane edge of the field of view (index axes 0 and 1). The slice axis' faces do not count:
// a body usually reaches through the stack's first and last slices, and so does an artifact near them.
bool on_border(std::size_t idx, const std::array<std::size_t, 3>& d) {
  const std::size_t i = idx % d[0], j = (idx / d[0]) % d[1];
  return i == 0 || i + 1 == d[0] || j == 0 || j + 1 == d[1];
}

}  // namespace

ComponentSet label_components_detached(const Mask& mask, Connectivity connectivity, std::size_t min_voxels,
                                       int radius_voxels) {
  if (radius_voxels < 0) throw Error(ErrorCode::kInvalidInput, "border detach: radius_voxels must be >= 0");
  ComponentSet all = label_components(mask, connectivity, 1);
  const auto filtered = [&](ComponentSet s) {
    std::erase_if(s.components, [&](const Component& c) { return c.voxel_count < min_voxels; });
    return s;
  };
  if (radius_voxels == 0) return filtered(std::move(all));
  const auto& d = mask.dims();
  // The components that touch the border, as a mask.
  std::vector<bool> touches(all.components.size(), false);
  bool any = false;
  for (std::size_t c = 0; c < all.components.size(); ++c)
    for (const VoxelRun& r : all.components[c].runs)
      if (on_border(r.start, d) || on_border(r.start + r.length - 1, d)) {
        touches[c] = any = true;
        break;
      }
  if (!any) return filtered(std::move(all));
  Mask border_mask(mask.geometry(), 0);
  std::vector<std::uint8_t>& b = border_mask.voxels();
  for (std::size_t c = 0; c < all.components.size(); ++c)
    if (touches[c])
      for (const VoxelRun& r : all.components[c].runs) std::fill(b.begin() + static_cast<std::ptrdiff_t>(r.start),
                                                                  b.begin() + static_cast<std::ptrdiff_t>(r.start + r.length), 1);
  Mask eroded = border_mask;
  for (int s = 0; s < radius_voxels; ++s) erode_in_plane(eroded.voxels(), d);
  const ComponentSet pieces = label_components(eroded, connectivity, 1);
  // Inner pieces: no voxel on the border.
  std::vector<std::size_t> inner;
  for (std::size_t p = 0; p < pieces.components.size(); ++p) {
    bool border = false;
    for (const VoxelRun& r : pieces.components[p].runs)
      if (on_border(r.start, d) || on_border(r.start + r.length - 1, d)) {
        border = true;
        break;
      }
    if (!border) inner.push_back(p);
  }
  if (inner.empty()) return filtered(std::move(all));

  // Grow each inner piece back by radius_voxels steps inside the border objects (breadth first, the
  // pieces in turn per step, so a voxel between two pieces goes to the one it is nearer to).
  Volume<std::int32_t> labels = all.label_volume();
  std::int32_t* l = labels.voxels().data();
  const bool planar = d[2] == 1;
  const std::vector<std::array<int, 3>> nb = offsets(connectivity, planar);
  std::vector<std::uint8_t> claimed(b.size(), 0);
  auto next_label = static_cast<std::int32_t>(all.components.size());
  std::vector<std::vector<std::size_t>> fronts;
  std::vector<std::int32_t> piece_label;
  for (std::size_t p : inner) {
    piece_label.push_back(++next_label);
    fronts.push_back(pieces.components[p].voxels());
    for (std::size_t v : fronts.back()) l[v] = next_label, claimed[v] = 1;
  }
  for (int s = 0; s < radius_voxels; ++s) {
    for (std::size_t p = 0; p < fronts.size(); ++p) {
      std::vector<std::size_t> next;
      for (std::size_t v : fronts[p]) {
        const long i = static_cast<long>(v % d[0]), j = static_cast<long>((v / d[0]) % d[1]), k = static_cast<long>(v / (d[0] * d[1]));
        for (const auto& o : nb) {
          const long ni = i + o[0], nj = j + o[1], nk = k + o[2];
          if (ni < 0 || nj < 0 || nk < 0 || ni >= static_cast<long>(d[0]) || nj >= static_cast<long>(d[1]) || nk >= static_cast<long>(d[2]))
            continue;
          const std::size_t u = static_cast<std::size_t>(ni) + d[0] * (static_cast<std::size_t>(nj) + d[1] * static_cast<std::size_t>(nk));
          if (!b[u] || claimed[u]) continue;
          claimed[u] = 1;
          l[u] = piece_label[p];
          next.push_back(u);
        }
      }
      fronts[p] = std::move(next);
    }
  }
  return from_labels(labels, min_voxels);
}

}  // namespace mrnav::classify
