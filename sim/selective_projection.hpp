#pragma once
// 1D projections with an off-resonance-selective excitation, as MS-SET tracks
// magnetic carriers between images (Felfoul, Martel et al.): a sinc pulse
// without a slice gradient, centred `offset_Hz` above the water, excites only
// the spins an object's field moves into its band (offset +- half the
// time-bandwidth over the duration); a readout along a unit axis, without phase
// encoding, places each spin at its position along the axis plus its
// misregistration f / (gamma_bar G_read). Tissue away from the objects is off
// band and silent, so one TR gives the objects' field lobes along the axis,
// with no image of the phantom behind them.
//
// Spins lie on a cubic lattice that moves with each object, out to where its
// dipole field falls below the band's lower edge (only lattice points whose
// own object field lies within one band of the offset are kept, and their
// field, in the object's frame, is computed once; at |f - offset| beyond one
// band a windowed sinc excites less than 1e-3 of its flip). Each spin in signal-carrying tissue (the
// scene's material where it lies now: walls and the water surface cut the
// lobes) carries its longitudinal magnetisation times the transverse part the
// pulse gives it (the pulse's rotation over df = f - offset, tabulated as
// sim/rf_table.hpp, its precession taken off), its T2 decay and the phase
// exp(-i 2 pi f TE), f its object field plus the scene's background field. The
// longitudinal magnetisation is either the ideally spoiled steady state of an
// endless train at TR (kspace(), project(): the fit's template), or the
// tissue's own history (acquire(t)): every projection tips the spins it
// excites, which then recover by T1 until the next one; the history belongs
// to the water, on a grid of the lattice's step fixed in the scanner, so
// water the object moves into is fresh. Between a loop's frames and
// projections this is what the scanner sees: the first projections after a
// frame see nearly relaxed spins, tens of times the steady state at TR 10 ms.
// The N acquired samples are the sum of the spins' phasors (the exact
// band-limited response), and the projection their inverse DFT (FFT). Not
// modelled: T2' within a spin's cell, relaxation during the pulse and the
// readout, motion during the readout, the frames' own pulses on these spins
// (their slice lies elsewhere for spins kilohertz off the water).

#include <Eigen/Core>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <unordered_map>
#include <vector>

#include "mri/projection.hpp"
#include "mri/sequence.hpp"
#include "sim/scene.hpp"
#include "sim/spin_set.hpp"

namespace mrnav::sim {

class FieldModel;
class RfTable;

// The protocol (mri/projection.hpp) aimed along a unit axis, with the simulation's spin lattice.
struct ProjectionAcquisition : mri::ProjectionProtocol {
  ProjectionAcquisition() = default;
  explicit ProjectionAcquisition(const mri::ProjectionProtocol& protocol, const Eigen::Vector3d& axis_ = Eigen::Vector3d::UnitX(),
                                 const Eigen::Vector3d& center = Eigen::Vector3d::Zero())
      : mri::ProjectionProtocol(protocol), axis(axis_), center_m(center) {}

  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();   // readout direction, patient (unit)
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // where sample N/2 lies
  double spin_spacing_m = 1e-3;  // the moving lattice's step
};

// The excitation as a scanner plays it: a Hamming-windowed sinc of time_bandwidth zero crossings over
// pulse_s (4 us raster), flip_rad at the band's centre, frequency offset offset_Hz, phase 0.
mri::RfPulse selective_excitation(const ProjectionAcquisition& acquisition);

// Throws mrnav::Error(kInvalidInput) naming the field of a value that makes no acquisition.
void validate_projection_acquisition(const ProjectionAcquisition& acquisition);

class SelectiveProjector {
 public:
  // The scene's background field (its bodies' susceptibility) is computed here, once.
  SelectiveProjector(const Scene& scene, const ProjectionAcquisition& acquisition);
  ~SelectiveProjector();
  SelectiveProjector(SelectiveProjector&&) noexcept;
  SelectiveProjector& operator=(SelectiveProjector&&) noexcept;

  void set_object_center(std::size_t index, const Eigen::Vector3d& center_m);
  // Points the readout along another unit axis and centre (the lattices do not depend on them).
  void aim(const Eigen::Vector3d& axis, const Eigen::Vector3d& center_m);
  // The complex projection (sample n at acquisition().sample_position_m(n)) with the objects where they are now.
  std::vector<std::complex<double>> project() const;
  // Its acquired samples (k = (n - N/2) / FOV), before the inverse transform.
  std::vector<std::complex<double>> kspace() const;
  // The projection excited at scanner time t_s from the tissue's own history (every earlier
  // acquire()'s pulses, T1 recovery since), which it then updates. t_s must not precede the last.
  std::vector<std::complex<double>> acquire(double t_s);

  // The spins the pulse may excite now (within one band of the offset, in tissue), their m0 a spin's
  // share of a sample-sized cube of PD 1 and their off-resonance the objects' and background field: what
  // kspace() sums, for other engines (the exact Bloch engine in the tests).
  SpinSet spins() const;

  const ProjectionAcquisition& acquisition() const { return acq_; }
  std::size_t spin_count() const;  // of the lattices

 private:
  // One object's moving lattice: offsets from its magnetic centre and their object field [Hz].
  struct Lattice {
    std::vector<Eigen::Vector3f> offset_m;
    std::vector<float> object_Hz;
  };

  void for_each_candidate(const std::function<void(const Eigen::Vector3d& p_m, const Material& tissue, double f_Hz)>& visit) const;
  double spin_m0() const;
  // The samples with each spin's longitudinal magnetisation before the pulse from `mz(p, tissue, r_zz)`,
  // r_zz the pulse's z-to-z element there.
  std::vector<std::complex<double>> samples(
      const std::function<double(const Eigen::Vector3d& p_m, const Material& tissue, double r_zz)>& mz) const;

  // The water's longitudinal magnetisation (of M0) after the last pulse that tipped it, and when.
  struct Saturation {
    float mz = 1.0f;
    double t_s = 0.0;
  };
  std::unordered_map<std::uint64_t, Saturation> saturation_;
  double last_acquire_s_ = -std::numeric_limits<double>::infinity();

  Scene scene_;
  ProjectionAcquisition acq_;
  std::unique_ptr<FieldModel> objects_field_, background_;
  std::shared_ptr<const RfTable> pulse_;
  std::vector<Lattice> lattices_;
  double cell_m3_ = 0.0;
};

// The inverse DFT of acquired samples (sample n at k = (n - N/2) / FOV): the projection at the
// sample positions, divided like an image (a point of signal s gives s at its sample).
std::vector<std::complex<double>> projection_from_kspace(const std::vector<std::complex<double>>& kspace);

}  // namespace mrnav::sim
