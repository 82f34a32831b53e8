#pragma once
// Shared by the peer benchmarks: the console table as usual plus the median
// items/s of each benchmark (over --benchmark_repetitions), for the ratio
// line each program prints, and the CPU model for quoting absolute times.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

namespace mrnav::bench {

class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  // Colour only on a terminal, as the default reporter's --benchmark_color=auto does.
  CollectingReporter() : ConsoleReporter(::isatty(STDOUT_FILENO) ? OO_ColorTabular : OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.run_type == Run::RT_Iteration && !run.error_occurred) {
        rates_[run.run_name.function_name].push_back(run.counters.at("items_per_second"));
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  // Median items/s of a benchmark by its name (NaN when filtered out or failed).
  double items_per_s(const std::string& name) const {
    const auto it = rates_.find(name);
    if (it == rates_.end()) return NAN;
    std::vector<double> r = it->second;
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
    return r[r.size() / 2];
  }

 private:
  std::map<std::string, std::vector<double>> rates_;
};

inline std::string cpu_model() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

}  // namespace mrnav::bench
