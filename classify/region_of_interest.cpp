#include "classify/region_of_interest.hpp"

#include <algorithm>
#include <cstdint>

#include "core/error.hpp"

namespace mrnav::classify {

void fill_outside_roi(Volume<float>& image, const Volume<std::uint8_t>& roi) {
  if (roi.dims() != image.dims())
    throw Error(ErrorCode::kInvalidInput, "region of interest: the mask's dims differ from the image's");
  std::vector<float> inside;
  inside.reserve(image.voxels().size());
  for (std::size_t i = 0; i < roi.voxels().size(); ++i)
    if (roi.voxels()[i]) inside.push_back(image.voxels()[i]);
  if (inside.empty()) throw Error(ErrorCode::kInvalidInput, "region of interest: the mask is empty");
  // Outside voxels take values of the inside's central 80 % (10th to 90th percentile), picked by a
  // hash of the voxel index: the dominant class keeps its spread. A constant fill would be a class of
  // zero variance that a histogram EM takes for the tissue, making every real tissue voxel an outlier.
  std::sort(inside.begin(), inside.end());
  const std::size_t lo = inside.size() / 10, span = std::max<std::size_t>(1, inside.size() * 8 / 10);
  for (std::size_t i = 0; i < roi.voxels().size(); ++i) {
    if (roi.voxels()[i]) continue;
    std::uint64_t h = (i + 1) * 0x9E3779B97F4A7C15ull;  // splitmix64 finaliser
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
    h ^= h >> 31;
    image.voxels()[i] = inside[std::min(inside.size() - 1, lo + static_cast<std::size_t>(h % span))];
  }
}

}  // namespace mrnav::classify
