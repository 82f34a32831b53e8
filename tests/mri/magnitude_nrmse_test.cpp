// mri::magnitude_nrmse, the comparison the fast model's checks use: zero for
// the same magnitudes whatever the phase, the relative error otherwise, and a
// refusal of images of different sizes.

#include <gtest/gtest.h>

#include <complex>

#include "core/error.hpp"
#include "mri/cartesian_recon.hpp"

namespace mrnav::mri {
namespace {

Image filled(std::size_t n, std::complex<float> value) {
  VolumeGeometry g;
  g.dims = {n, n, 1};
  Image img;
  img.complex = Volume<std::complex<float>>(g, value);
  return img;
}

TEST(MagnitudeNrmse, IsTheRelativeErrorOfTheMagnitudesOnly) {
  const Image ref = filled(4, {3.0F, 4.0F});  // |.| = 5
  EXPECT_DOUBLE_EQ(magnitude_nrmse(ref, ref), 0.0);
  EXPECT_NEAR(magnitude_nrmse(filled(4, {0.0F, -5.0F}), ref), 0.0, 1e-7);  // another phase
  EXPECT_NEAR(magnitude_nrmse(filled(4, {5.5F, 0.0F}), ref), 0.1, 1e-6);   // 10 % brighter everywhere
  EXPECT_THROW(magnitude_nrmse(filled(3, {5.0F, 0.0F}), ref), Error);
}

}  // namespace
}  // namespace mrnav::mri
