// The exact Bloch engine against JEMRIS 2.9.2 on JEMRIS's own cases
// (../shared/data/jemris): the same spins (phantom.csv) and the same sequence
// (JEMRIS's Pulseq export). JEMRIS cannot run here, so its side is the wall
// time recorded on this kind of machine (2 cores, timing.txt); mrnav's side is
// measured now, best of 3, beside the NRMSE against JEMRIS's signal and the
// independent exact solution. Also: spin-steps per second, 1 and all threads.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "mri/pulseq_reader.hpp"
#include "mri/raw_data.hpp"
#include "sim/bloch_engine.hpp"
#include "sim/spin_set.hpp"

namespace fs = std::filesystem;
using namespace mrnav;

namespace {

fs::path shared_data() {
  if (const char* env = std::getenv("MRNAV_SHARED_DATA")) return env;
  return fs::path(MRNAV_SOURCE_DIR) / ".." / "shared" / "data";
}

double recorded_wall_s(const fs::path& timing) {
  std::ifstream in(timing);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("Wall time (s):", 0) == 0) return std::stod(line.substr(14));
  return 0.0;
}

}  // namespace

int main() {
  const fs::path root = shared_data() / "jemris";
  if (!fs::exists(root)) {
    std::printf("bloch_engine_bench: %s absent, nothing to compare\n", root.c_str());
    return 0;
  }
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  std::printf("%-14s %7s %8s %10s %10s %9s %11s %11s\n", "case", "spins", "samples", "JEMRIS s", "mrnav s", "ratio",
              "NRMSE JEM", "NRMSE exact");
  for (const char* name : {"gre_disc", "gre_sphere", "se_sphere", "bssfp_offres", "timing_gre64"}) {
    const fs::path dir = root / name;
    const mri::Sequence seq = mri::read_pulseq(dir / "sequence.seq");
    const sim::SpinSet spins = sim::read_spins_csv(dir / "phantom.csv");
    const sim::SequenceProgram prog = sim::compile_program(seq);
    sim::EngineOptions o;
    o.mean_over_spins = true;
    double best = 1e300;
    mri::RawData raw;
    for (int rep = 0; rep < 3; ++rep) {
      sim::EngineStats stats;
      raw = sim::simulate(prog, spins, o, &stats);
      best = std::min(best, stats.wall_s);
    }
    const double jemris = recorded_wall_s(dir / "timing.txt");
    std::printf("%-14s %7zu %8zu %10.1f %10.4f %8.0fx %11.2e %11.2e\n", name, spins.size(), raw.sample_count(), jemris,
                best, jemris / best, mri::nrmse(raw, mri::read_raw_csv(dir / "signal.csv")),
                mri::nrmse(raw, mri::read_raw_csv(dir / "signal_exact_check.csv")));
  }
  // Throughput on the speed anchor, single and multi-threaded.
  const fs::path dir = root / "timing_gre64";
  const sim::SequenceProgram prog = sim::compile_program(mri::read_pulseq(dir / "sequence.seq"));
  const sim::SpinSet spins = sim::read_spins_csv(dir / "phantom.csv");
  for (unsigned threads : {1u, hw}) {
    sim::EngineOptions o;
    o.threads = threads;
    double best = 1e300, steps = 0.0;
    for (int rep = 0; rep < 3; ++rep) {
      sim::EngineStats stats;
      sim::simulate(prog, spins, o, &stats);
      best = std::min(best, stats.wall_s);
      steps = stats.spin_steps;
    }
    std::printf("timing_gre64, %u thread(s): %.3f s, %.3g spin-steps/s (a step: one closed-form event or sample)\n",
                threads, best, steps / best);
  }
  return 0;
}
