#pragma once
// Sub-voxel isochromats of a scene for an acquisition: cells of
// voxel / spins_per_voxel along each image axis over the imaged region, one
// spin per cell at a jittered position (uniform within `jitter` of the cell),
// carrying its tissue's PD/T1/T2/T2* and the scene's dBz there. Spins in air,
// acrylic or inside magnetic objects carry no signal and are left out.
// Discrete regular spins alias strong spoiler moments into ghosts along phase
// encoding (PHYSICS.md); jitter breaks that regularity (tested in sim tests).

#include <cstdint>

#include "mri/encoding.hpp"
#include "mri/sequence.hpp"
#include "sim/field_model.hpp"
#include "sim/scene.hpp"
#include "sim/spin_set.hpp"

namespace mrnav::sim {

struct SpinSampling {
  int per_voxel_inplane = 2;  // spins per voxel along read and phase
  int per_slice = 3;          // 2D: spins across one slice thickness; 3D: per partition
  double slab_factor = 2.0;   // 2D: spins cover this many slice thicknesses (profile tails, dB/Gz shifts)
  double jitter = 1.0;        // 0: cell centres; 1: anywhere in the cell
  std::uint64_t seed = 1;
};

struct SampledSpins {
  SpinSet spins;
  double spins_per_voxel = 1.0;  // the signal of one fully relaxed voxel of PD 1 is this many M0
  std::size_t cells = 0;         // cells visited (spins + left-out cells)
};

// Spins across one slice thickness needed to resolve crushers: in a sequence with refocusing
// pulses, the largest slice-axis gradient area of a block without ADC sampled by 8 spins per
// cycle (a coarser lattice aliases the crusher and lets the refocusing pulse's own FID and
// stimulated paths through as un-encoded ghosts). 1 when nothing needs resolving; 2D only.
int crusher_resolving_per_slice(const mri::Sequence& sequence, const mri::Encoding& encoding);

SampledSpins sample_spins(const Scene& scene, const FieldModel& field, const mri::Encoding& encoding,
                          const SpinSampling& sampling);

}  // namespace mrnav::sim
