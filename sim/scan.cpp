#include "sim/scan.hpp"

#include <chrono>

#include "mri/kspace_trajectory.hpp"
#include "sim/field_model.hpp"

namespace mrnav::sim {
namespace {

class StageClock {
 public:
  explicit StageClock(std::vector<std::pair<std::string, double>>& out) : out_(out) {}
  void lap(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    out_.emplace_back(stage, std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }

 private:
  std::vector<std::pair<std::string, double>>& out_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace

ScanResult run_scan(const Scene& scene, const mri::Sequence& sequence, const mri::Encoding& encoding,
                    const SpinSampling& sampling, const EngineOptions& engine, const CompileOptions& compile) {
  ScanResult r;
  StageClock clock(r.stage_wall_s);
  const SequenceProgram program = compile_program(sequence, compile);  // first: a bad sequence fails before any work
  const mri::KSpaceTrajectory k = mri::kspace_trajectory(sequence);
  clock.lap("compile");
  const FieldModel field(scene);
  clock.lap("field");
  SampledSpins sampled = sample_spins(scene, field, encoding, sampling);
  r.spins = sampled.spins.size();
  r.ideal_spoiling = compile.ideal_spoiling;
  r.jitter = sampling.jitter;
  r.spins_per_voxel = sampled.spins_per_voxel;
  clock.lap("spins");
  EngineOptions o = engine;
  o.mean_over_spins = false;
  r.raw = simulate(program, sampled.spins, o, &r.engine);
  for (mri::Readout& ro : r.raw.readouts)
    for (auto& s : ro.samples) s /= sampled.spins_per_voxel;
  clock.lap("simulate");
  r.image = mri::reconstruct_cartesian(r.raw, k, encoding);
  clock.lap("reconstruct");
  return r;
}

}  // namespace mrnav::sim
