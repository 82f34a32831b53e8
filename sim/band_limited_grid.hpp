#pragma once
// The band-limited voxel response of a Cartesian acquisition: point sources
// (complex amplitude at an arbitrary position) turned into exactly the image
// the Cartesian reconstruction makes from their N samples per axis, i.e. the
// Dirichlet kernel of N samples, by gridding (a non-uniform FFT of type 1):
// spread onto a grid oversampled by `oversampling` with a Kaiser-Bessel kernel
// of `kernel_width` grid points, FFT, keep the acquired k-space, divide by the
// kernel's transform, then the reconstruction's inverse transform and phase
// conventions (mri/cartesian_recon.hpp: same geometry, voxel for voxel).
// Positions wrap around the FOV as aliasing does on a scanner. A 2D encoding of
// one phase line (matrix N x 1) is a 1D readout: the kernel spreads along it only.
// Accuracy (tests/sim/fast_model_test.cpp, against the direct Dirichlet sum):
// width 4 at 2x oversampling ~1e-3 of the peak, width 6 ~1e-5.

#include <Eigen/Core>
#include <array>
#include <complex>
#include <vector>

#include "mri/cartesian_recon.hpp"
#include "mri/encoding.hpp"

namespace mrnav::sim {

struct GridOptions {
  double oversampling = 2.0;
  int kernel_width = 4;
};

class BandLimitedGrid {
 public:
  BandLimitedGrid(const mri::Encoding& encoding, const GridOptions& options = {});

  // Adds `value` (already divided by the spins per voxel) at `u_m`: the position relative to the
  // encoding centre along read, phase and slice/partition [m] (the slice coordinate is ignored in 2D).
  void deposit(const Eigen::Vector3d& u_m, std::complex<double> value);
  void clear();  // zeroes the oversampled grid (only the rows deposits touched)
  // Adds the deposits of `other` (same encoding and options: threads deposit into their own grids)
  // and clears it.
  void absorb(BandLimitedGrid& other);

  // The acquired k-space (N per axis, sample n at k = (n - floor(N/2)) / FOV, demodulated to the
  // FOV centre) of everything deposited since the last clear or take; leaves the grid empty.
  std::vector<std::complex<double>> take_kspace();
  // The reconstruction of such a k-space (Image geometry as reconstruct_cartesian).
  mri::Image image(const std::vector<std::complex<double>>& kspace) const;

  const std::array<std::size_t, 3>& acquired() const { return n_; }

 private:
  mri::Encoding enc_;
  GridOptions opt_;
  int dims_ = 2;
  std::array<std::size_t, 3> n_{1, 1, 1}, m_{1, 1, 1};  // acquired and oversampled sizes
  double beta_ = 0.0;
  std::array<std::vector<double>, 3> deapod_;  // 1 / kernel transform per acquired k index
  std::vector<double> table_;  // the kernel over half its width
  std::size_t pitch_ = 1, plane_rows_ = 1;  // elements per grid row (>= m_[0]), rows per plane (>= m_[1])
  std::vector<std::complex<double>> grid_;
  std::vector<char> touched_;  // per grid row (phase, slice): holds a deposit
  double kernel(double t) const;  // t in grid points, |t| <= W/2
};

}  // namespace mrnav::sim
