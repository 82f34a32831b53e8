#pragma once
// Receiver noise on a simulated image: independent complex Gaussian noise of
// standard deviation sigma per real and imaginary part in every voxel (white
// k-space noise stays white through the unitary-scaled Cartesian transform),
// so magnitude images have Rician statistics: mean sigma sqrt(pi/2) where
// there is no signal, ~ Gaussian of sigma where signal >> sigma.

#include <cstdint>

#include "mri/cartesian_recon.hpp"

namespace mrnav::sim {

// sigma for an SNR defined as signal level / sigma (the magnitude SNR of a voxel at `level`).
double noise_sigma(double level, double snr);

void add_complex_noise(mri::Image& image, double sigma, std::uint64_t seed);

}  // namespace mrnav::sim
