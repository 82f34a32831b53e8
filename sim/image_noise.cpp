#include "sim/image_noise.hpp"

#include <random>

#include "core/error.hpp"

namespace mrnav::sim {

double noise_sigma(double level, double snr) {
  if (!(snr > 0.0)) throw Error(ErrorCode::kInvalidInput, "noise: SNR must be positive");
  return level / snr;
}

void add_complex_noise(mri::Image& image, double sigma, std::uint64_t seed) {
  if (!(sigma >= 0.0)) throw Error(ErrorCode::kInvalidInput, "noise: sigma must be >= 0");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  for (auto& v : image.complex.voxels()) v += std::complex<float>(static_cast<float>(n(rng)), static_cast<float>(n(rng)));
}

}  // namespace mrnav::sim
