#pragma once
// The project's adapter to FFTW3: in-place complex DFTs of 1, 2 or 3 dimensions
// on x-fastest arrays (the Volume layout). Unnormalised in both directions,
// FFTW's convention: forward uses exp(-i 2 pi k n / N), backward exp(+i ...).

#include <array>
#include <complex>
#include <cstddef>
#include <vector>

namespace mrnav::fft {

enum class Direction { kForward, kBackward };

// dims = {nx, ny, nz}; a 2D transform has nz = 1, a 1D one ny = nz = 1.
void transform(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims, Direction direction);

// Moves index 0 to the centre (N/2) along every axis with more than one element: fftshift.
void shift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims);
// The inverse, ifftshift (differs from shift for odd sizes).
void unshift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims);

}  // namespace mrnav::fft
