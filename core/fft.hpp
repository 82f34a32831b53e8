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

// The same on an array whose rows are `row_pitch` elements apart and planes `plane_rows` rows apart.
// FFTW's estimated plans run the strided passes of power-of-two arrays into cache conflicts (a 512 x 512
// transform: 15 ms contiguous, 1.6 ms with rows of 513; bench/fft_bench): arrays transformed every
// frame are best kept with padded_pitch() rows (and planes).
void transform_pitched(std::complex<double>* data, const std::array<std::size_t, 3>& dims, std::size_t row_pitch,
                       std::size_t plane_rows, Direction direction);
std::size_t padded_pitch(std::size_t n);

// Moves index 0 to the centre (N/2) along every axis with more than one element: fftshift.
void shift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims);
// The inverse, ifftshift (differs from shift for odd sizes).
void unshift(std::vector<std::complex<double>>& data, const std::array<std::size_t, 3>& dims);

}  // namespace mrnav::fft
