#pragma once
// One simulated acquisition: scene -> field -> spins -> exact Bloch engine ->
// k-space -> Cartesian image with patient geometry. The stage timings are kept
// for the scan report.

#include <string>
#include <utility>
#include <vector>

#include "mri/cartesian_recon.hpp"
#include "mri/encoding.hpp"
#include "mri/raw_data.hpp"
#include "mri/sequence.hpp"
#include "sim/bloch_engine.hpp"
#include "sim/scene.hpp"
#include "sim/spin_sampler.hpp"

namespace mrnav::sim {

struct ScanResult {
  mri::RawData raw;  // summed over spins, divided by the spins per voxel (PD 1, fully relaxed voxel -> 1)
  mri::Image image;
  std::size_t spins = 0;
  bool ideal_spoiling = false;
  double jitter = 0.0;
  double spins_per_voxel = 0.0;
  std::vector<std::pair<std::string, double>> stage_wall_s;  // field, spins, simulate, reconstruct
  EngineStats engine;
};

ScanResult run_scan(const Scene& scene, const mri::Sequence& sequence, const mri::Encoding& encoding,
                    const SpinSampling& sampling, const EngineOptions& engine = {},
                    const CompileOptions& compile = {});

}  // namespace mrnav::sim
