#pragma once
// The k-space position of every ADC sample, k = gamma_bar int G dt [1/m],
// from the sequence's gradients: an excitation pulse resets k to 0 at its
// centre, a refocusing pulse (flip >= 150 deg or Pulseq use 'r') negates it
// there, as Pulseq's calculateKspacePP does. Samples in acquisition order.

#include <Eigen/Core>
#include <vector>

#include "mri/sequence.hpp"

namespace mrnav::mri {

std::vector<Eigen::Vector3d> kspace_trajectory(const Sequence& sequence);

// The flip angle of a pulse from its B1 area: 2 pi int |B1| dt [rad] (on resonance).
double flip_angle_rad(const RfPulse& rf);

}  // namespace mrnav::mri
