#pragma once
// Cartesian reconstruction: every sample's k (kspace_trajectory.hpp) is expressed along
// the image axes, placed on the grid k = k_min + n / FOV, and transformed with
// image(x) = (1/N) sum S exp(+i 2 pi k.x) (the sign that puts an object at its
// true position under this project's precession convention, PHYSICS.md).
// Voxel p sits at x = centre + (p - floor(N/2)) FOV/N, so the magnitude equals the
// plain abs(fftshift(ifft(ifftshift(S)))) of the JEMRIS reference images.

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "core/volume.hpp"
#include "mri/encoding.hpp"
#include "mri/kspace_trajectory.hpp"
#include "mri/raw_data.hpp"
#include "mri/sequence.hpp"

namespace mrnav::mri {

struct ReconOptions {
  // Output matrix per image axis (0: the acquired size). Larger than acquired: zero-filling.
  std::array<std::size_t, 3> matrix{0, 0, 0};
};

struct Image {
  Volume<std::complex<float>> complex;  // geometry in patient coordinates (scanner frame = LPS)
  Volume<float> magnitude() const;
  Volume<float> phase_rad() const;
};

// sqrt(sum (|a| - |ref|)^2 / sum |ref|^2) over every voxel: how far one simulation's image is from another's
// of the same geometry (the fast model's checks against its references).
double magnitude_nrmse(const Image& a, const Image& ref);

// Encoding of a sequence read from a file: the plane spanned by the two axes along which k varies
// most, FOV from the "FOV" definition (or from the k spacing), matrix from the distinct k lines.
Encoding infer_encoding(const Sequence& sequence, const KSpaceTrajectory& k);

Image reconstruct_cartesian(const RawData& raw, const KSpaceTrajectory& k, const Encoding& encoding,
                            const ReconOptions& options = {});

}  // namespace mrnav::mri
