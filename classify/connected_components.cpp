#include "classify/connected_components.hpp"

#include <array>
#include <numeric>

#include "core/error.hpp"

namespace mrnav::classify {
namespace {

struct Offset {
  int di, dj, dk;
};

// The neighbours already visited in raster order (half the neighbourhood).
std::vector<Offset> backward_offsets(Connectivity c) {
  std::vector<Offset> out;
  const bool planar = c == Connectivity::k4 || c == Connectivity::k8;
  for (int dk = planar ? 0 : -1; dk <= 0; ++dk) {
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        const bool before = dk < 0 || (dk == 0 && (dj < 0 || (dj == 0 && di < 0)));
        if (!before) continue;
        const int order = std::abs(di) + std::abs(dj) + std::abs(dk);
        const bool keep = (c == Connectivity::k4 || c == Connectivity::k6) ? order == 1
                          : c == Connectivity::k18                         ? order <= 2
                                                                           : true;
        if (keep) out.push_back({di, dj, dk});
      }
    }
  }
  return out;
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

ComponentSet label_components(const Mask& mask, Connectivity connectivity, std::size_t min_voxels) {
  const auto& d = mask.dims();
  if ((connectivity == Connectivity::k4 || connectivity == Connectivity::k8) && d[2] > 1) {
    throw Error(ErrorCode::kInvalidInput, "connected components: " + std::to_string(static_cast<int>(connectivity)) +
                                              "-connectivity is 2D but the mask has " + std::to_string(d[2]) + " slices");
  }
  const std::vector<Offset> offsets = backward_offsets(connectivity);
  // First pass: provisional labels (1-based) joined by union-find.
  std::vector<std::uint32_t> provisional(mask.voxels().size(), 0);
  std::vector<std::uint32_t> parent{0};
  const std::uint8_t* m = mask.voxels().data();
  for (std::size_t k = 0; k < d[2]; ++k) {
    for (std::size_t j = 0; j < d[1]; ++j) {
      for (std::size_t i = 0; i < d[0]; ++i) {
        const std::size_t idx = mask.linear_index(i, j, k);
        if (!m[idx]) continue;
        std::uint32_t label = 0;
        for (const Offset& o : offsets) {
          const std::ptrdiff_t ni = static_cast<std::ptrdiff_t>(i) + o.di, nj = static_cast<std::ptrdiff_t>(j) + o.dj,
                               nk = static_cast<std::ptrdiff_t>(k) + o.dk;
          if (ni < 0 || nj < 0 || nk < 0 || ni >= static_cast<std::ptrdiff_t>(d[0]) || nj >= static_cast<std::ptrdiff_t>(d[1])) continue;
          const std::uint32_t nl = provisional[mask.linear_index(static_cast<std::size_t>(ni), static_cast<std::size_t>(nj),
                                                                 static_cast<std::size_t>(nk))];
          if (nl == 0) continue;
          if (label == 0) {
            label = find_root(parent, nl);
          } else {
            const std::uint32_t a = find_root(parent, label), b = find_root(parent, nl);
            if (a != b) parent[std::max(a, b)] = std::min(a, b);
            label = std::min(a, b);
          }
        }
        if (label == 0) {
          label = static_cast<std::uint32_t>(parent.size());
          parent.push_back(label);
        }
        provisional[idx] = label;
      }
    }
  }
  // Second pass: roots -> components in raster order of first voxel.
  std::vector<std::int64_t> root_to_component(parent.size(), -1);
  ComponentSet out;
  out.labels = Volume<std::int32_t>(mask.geometry(), 0);
  for (std::size_t idx = 0; idx < provisional.size(); ++idx) {
    if (provisional[idx] == 0) continue;
    const std::uint32_t root = find_root(parent, provisional[idx]);
    if (root_to_component[root] < 0) {
      root_to_component[root] = static_cast<std::int64_t>(out.components.size());
      out.components.emplace_back();
    }
    out.components[static_cast<std::size_t>(root_to_component[root])].voxels.push_back(idx);
  }
  // Drop small components and renumber the rest.
  std::vector<Component> kept;
  for (auto& c : out.components) {
    if (c.voxels.size() < min_voxels) continue;
    const auto label = static_cast<std::int32_t>(kept.size() + 1);
    for (std::size_t idx : c.voxels) out.labels.voxels()[idx] = label;
    kept.push_back(std::move(c));
  }
  out.components = std::move(kept);
  return out;
}

}  // namespace mrnav::classify
