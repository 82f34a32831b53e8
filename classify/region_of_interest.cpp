#include "classify/region_of_interest.hpp"

#include <algorithm>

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
  const auto mid = inside.begin() + static_cast<std::ptrdiff_t>(inside.size() / 2);
  std::nth_element(inside.begin(), mid, inside.end());
  for (std::size_t i = 0; i < roi.voxels().size(); ++i)
    if (!roi.voxels()[i]) image.voxels()[i] = *mid;
}

}  // namespace mrnav::classify
