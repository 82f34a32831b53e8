#pragma once
// The k-space position of every ADC sample of a sequence, and the label
// counters in force at each readout: what Cartesian reconstruction grids
// with, and what tests check builders and files against.
//
// k = gamma_bar * integral of G dt [1/m] on the physical axes, set to 0 at each
// excitation's RF centre and negated at each refocusing pulse's centre (RF
// taken as instantaneous at RfPulse::center_s). The role of a pulse is its
// `use` ('e' excitation; 'r' refocusing; 'i', 's' inversion/saturation reset
// k like an excitation), or for 'u'/'p' its flip angle as the Pulseq
// toolboxes decide (below 90.01 deg: excitation, else refocusing).

#include <Eigen/Core>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "mri/sequence.hpp"

namespace mrnav::mri {

// |2 pi * integral of B1 dt| [rad]: held samples on the raster, or piecewise linear for time shapes.
double flip_angle_rad(const RfPulse& rf);
// 'e' or 'r' as described above.
char rf_role(const RfPulse& rf);

struct KSpaceSample {
  std::size_t block = 0;       // index into Sequence::blocks
  std::size_t readout = 0;     // ADC event number in acquisition order
  std::size_t sample = 0;      // within the readout
  double time_s = 0.0;         // from the sequence start
  double since_excitation_s = 0.0;
  Eigen::Vector3d k_per_m = Eigen::Vector3d::Zero();
};

struct KSpaceTrajectory {
  std::vector<KSpaceSample> samples;  // every ADC sample, in order
  // Label counters (LABELSET/LABELINC applied block by block) at each readout, e.g. labels[r]["LIN"].
  std::vector<std::map<std::string, int>> labels;
  std::vector<double> excitation_times_s;  // RF centres of the excitations
};

KSpaceTrajectory kspace_trajectory(const Sequence& sequence);

}  // namespace mrnav::mri
